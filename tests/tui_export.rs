//! Exporting a design from the explorer, loading the file and re-simulating it reproduces
//! the objectives the explorer showed.

mod tui_common;

use servopt::design::file::load_design;
use servopt::design::Evaluator;
use servopt::sim::Mode;
use servopt::tui::event::{ExportError, Target};
use servopt::tui::{worker, Effect};
use tui_common::*;

#[test]
fn export_then_load_and_resimulate_reproduces_the_objectives_shown() {
    let loaded = loaded();
    let design = example_design(&loaded);
    let report = real_report(&loaded, &[design], 42);
    let mut app = app_with(loaded.clone(), 120, 40, true);
    app.handle(servopt::tui::Event::Report {
        run: 0,
        report: Box::new(report),
    });
    let shown = app.selected_entry().expect("a selection").objectives;

    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("exported.toml");
    app.handle(ch('e'));
    app.prompt.as_mut().expect("a prompt").path = path.display().to_string();
    let effects = app.handle(press(ratatui::crossterm::event::KeyCode::Enter));
    let [Effect::Export {
        path: to,
        target,
        seed,
        overwrite,
    }] = effects.as_slice()
    else {
        panic!("expected one export, got {effects:?}");
    };
    worker::export(&loaded, to, target.clone(), *seed, *overwrite).expect("exports");

    let (reloaded, file) = load_design(&path, &loaded.scenario, &loaded.catalog).expect("loads");
    assert_eq!(file.id.as_deref(), Some("e1"));
    assert_eq!(file.design.generation, Some(42));
    assert_eq!(file.design.seed, Some(7));
    assert_eq!(
        file.design.scenario.as_deref(),
        Some(loaded.scenario.name.as_str())
    );
    assert_eq!(
        file.design.scenario_hash.as_deref(),
        Some(loaded.scenario.hash.as_str())
    );
    assert_eq!(file.margins.len(), 30);
    let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("evaluator");
    let again = evaluator
        .evaluate(&reloaded, Mode::Fast, None)
        .expect("evaluates")
        .objectives
        .as_array();
    let recorded = file.objectives.expect("objectives recorded");
    let written = [
        recorded.energy_w2_s,
        recorded.tracking_rad2_s,
        recorded.weight_kg,
    ];
    for k in 0..3 {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        assert!(
            rel(again[k], shown[k]) <= 1e-9,
            "objective {k}: {} vs shown {}",
            again[k],
            shown[k]
        );
        assert!(
            rel(written[k], shown[k]) <= 1e-9,
            "objective {k} as written"
        );
    }
}

fn target(loaded: &servopt::scenario::Loaded) -> Target {
    Target {
        design: example_design(loaded),
        id: 12,
        generation: 0,
    }
}

#[test]
fn export_reports_an_unwritable_path() {
    let loaded = loaded();
    let path = std::path::Path::new("/nonexistent-dir/x.toml");
    let err = worker::export(&loaded, path, target(&loaded), 1, false);
    assert!(matches!(err, Err(ExportError::Failed(_))));
}

#[test]
fn export_refuses_an_existing_file_unless_told_to_overwrite() {
    let loaded = loaded();
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("mine.toml");
    std::fs::write(&path, "my notes").expect("writes");
    let err = worker::export(&loaded, &path, target(&loaded), 1, false);
    assert_eq!(err.err(), Some(ExportError::Exists(target(&loaded))));
    assert_eq!(std::fs::read_to_string(&path).expect("reads"), "my notes");
    worker::export(&loaded, &path, target(&loaded), 1, true).expect("overwrites");
    assert!(std::fs::read_to_string(&path)
        .expect("reads")
        .starts_with("id = \"e12\""));
}
