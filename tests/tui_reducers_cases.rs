//! The explorer on a scenario that chooses reducers (scenarios/nachi-reducers.toml) and on
//! the paper's case with load cases: the reducer of each joint in the tables, the
//! torque-speed plane at the reducer's output (`o`), and every case's trajectory on it.

mod tui_common;

use std::path::Path;
use std::sync::Arc;

use ratatui::crossterm::event::KeyCode;
use servopt::design::Design;
use servopt::moo::GenerationReport;
use servopt::scenario::Loaded;
use servopt::tui::app::View;
use servopt::tui::{worker, App, Effect, Event};
use tui_common::*;

fn load(path: &Path) -> Arc<Loaded> {
    Arc::new(servopt::scenario::load(Some(path), None).expect("the scenario loads"))
}

/// The example design (read against the paper's case, whose catalog this scenario shares)
/// with each joint's reducer the `pick`-th of its choices.
fn with_reducers(loaded: &Loaded, pick: usize) -> Design {
    let mut design = example_design(&tui_common::loaded());
    design.reducers = loaded
        .scenario
        .actuators
        .iter()
        .map(|a| {
            a.reducer_choices
                .get(pick.min(a.reducer_choices.len() - 1))
                .copied()
        })
        .collect();
    design
}

/// The design view of the front's first design, re-simulated for real.
fn design_app(loaded: Arc<Loaded>, designs: &[Design], width: u16, height: u16) -> App {
    let report = real_report(&loaded, designs, 5);
    let mut app = app_with(loaded.clone(), width, height, true);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report),
    });
    let effects = app.handle(press(KeyCode::Enter));
    assert_eq!(app.view, View::Design);
    for effect in effects {
        if let Effect::Simulate { request, design } = effect {
            let result = worker::simulate(&loaded, &design).map(Box::new);
            app.handle(Event::Simulated { request, result });
        }
    }
    app
}

fn reducers() -> Arc<Loaded> {
    load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/nachi-reducers.toml"))
}

#[test]
fn reducers_in_the_tables_and_at_the_output() {
    let loaded = reducers();
    let designs = [with_reducers(&loaded, 0), with_reducers(&loaded, 3)];
    let mut app = design_app(loaded.clone(), &designs, 120, 40);
    let design = render(&app);
    let first = &loaded.scenario.reducer_catalog.as_ref().unwrap().reducers
        [designs[0].reducers[0].unwrap()];
    assert!(
        design.contains(&first.model),
        "J1's reducer named:\n{design}"
    );
    app.handle(ch('v'));
    let motor_side = render(&app);
    assert!(motor_side.contains("o: reducer output"), "{motor_side}");
    app.handle(ch('o'));
    let output = render(&app);
    assert!(
        output.contains("T_peak (64)") && output.contains("τ_rms"),
        "{output}"
    );
    app.handle(press(KeyCode::Esc));
    let front = render(&app);
    // Six long ids do not fit the wide table: each motor's tail with its reducer's ratio.
    assert!(
        front.contains(&format!("4150/{:.0}", first.ratio)),
        "{front}"
    );
    insta::assert_snapshot!("reducers_design_120x40", design);
    insta::assert_snapshot!("reducers_torque_speed_output_120x40", output);
    insta::assert_snapshot!("reducers_front_120x40", front);
}

#[test]
fn reducers_at_80x24() {
    let loaded = reducers();
    let designs = [with_reducers(&loaded, 1)];
    let mut app = design_app(loaded, &designs, 80, 24);
    let summary = render(&app);
    app.handle(ch('o'));
    let output = render(&app);
    assert!(output.contains("reducer output"), "{output}");
    insta::assert_snapshot!("reducers_design_80x24_summary", summary);
    insta::assert_snapshot!("reducers_torque_speed_output_80x24", output);
}

/// Two load cases to append to a scenario (a nominal one, a sagging bus).
const CASES: &str = include_str!("fixtures/two-cases.toml");

#[test]
fn every_case_on_the_torque_speed_plane() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cases.toml");
    let text = format!("{}{CASES}", servopt::scenario::DEFAULT_SCENARIO_TOML);
    std::fs::write(&path, text).unwrap();
    let loaded = load(&path);
    let design = example_design(&loaded);
    let mut app = design_app(loaded, &[design], 120, 40);
    let view = render(&app);
    assert!(view.contains("worst margin"), "{view}");
    app.handle(ch('v'));
    let plane = render(&app);
    assert!(plane.contains("of each case"), "{plane}");
    assert!(
        plane.contains("1 nominal:") && plane.contains("2 sagging bus:"),
        "{plane}"
    );
    insta::assert_snapshot!("cases_design_120x40", view);
    insta::assert_snapshot!("cases_torque_speed_120x40", plane);
}

/// The paper's scenario with the two load cases appended, in a temporary directory.
fn with_cases() -> (tempfile::TempDir, Arc<Loaded>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cases.toml");
    let text = format!("{}{CASES}", servopt::scenario::DEFAULT_SCENARIO_TOML);
    std::fs::write(&path, text).unwrap();
    let loaded = load(&path);
    (dir, loaded)
}

/// The compare fixtures' designs, whose worst cases differ: the front the table shows.
fn case_designs(loaded: &Loaded) -> Vec<Design> {
    COMPARE_MOTORS
        .iter()
        .map(|id| example_with_motor(loaded, id))
        .collect()
}

/// Whether `line` is the table row of design `id` (its id cell, selected or not).
fn table_row_of(line: &str, id: u64) -> bool {
    let cell = format!("e{id} ");
    line.contains(&format!("│ {cell}")) || line.contains(&format!("▶{cell}"))
}

/// The front view of `report` on `loaded`'s scenario.
fn front_app(loaded: &Arc<Loaded>, report: &GenerationReport, width: u16, height: u16) -> App {
    let mut app = app_with(loaded.clone(), width, height, true);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report.clone()),
    });
    app
}

/// The front table names each design's worst load case, as the search's evaluation found it
/// (the case of its smallest margin among the cases it ran), and the design view agrees.
#[test]
fn the_front_table_names_the_worst_case() {
    let (_dir, loaded) = with_cases();
    let designs = case_designs(&loaded);
    let report = real_report(&loaded, &designs, 5);
    let names: Vec<&str> = loaded
        .scenario
        .cases
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    // what the search's (budgeted) evaluation says, case by case, from the outcome itself
    let mut evaluator = servopt::design::Evaluator::new(&loaded.scenario, &loaded.catalog).unwrap();
    evaluator.budgeted = true;
    for (d, design) in report.front.iter().zip(&designs) {
        let o = evaluator
            .evaluate(design, servopt::sim::Mode::Fast, None)
            .unwrap();
        let worst = servopt::design::cases::worst_case(&o).unwrap();
        assert_eq!(names[d.label as usize], worst, "design e{}", d.id);
    }
    let labels: Vec<u32> = report.front.iter().map(|d| d.label).collect();
    assert!(labels.contains(&0) && labels.contains(&1), "{labels:?}");
    let wide = render(&front_app(&loaded, &report, 120, 40));
    assert!(wide.contains(" case "), "a case column:\n{wide}");
    for d in &report.front {
        let row = wide
            .lines()
            .find(|l| table_row_of(l, d.id))
            .expect("a row per design");
        assert!(row.contains(names[d.label as usize]), "{row}");
    }
    let compact = render(&front_app(&loaded, &report, 80, 24));
    for d in &report.front {
        let row = compact
            .lines()
            .find(|l| table_row_of(l, d.id))
            .expect("a row per design");
        assert!(row.contains(&format!(" {} ", d.label + 1)), "{row}");
    }
    insta::assert_snapshot!("cases_front_120x40", wide);
    insta::assert_snapshot!("cases_front_80x24", compact);
}
