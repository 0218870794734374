//! Fixtures for the explorer's tests and frame benchmark: an app driven by events alone,
//! synthetic and real fronts, and rendering into a `TestBackend`.
#![allow(dead_code)] // each test binary uses its own part of the fixtures

use std::sync::Arc;

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use ratatui::symbols::Marker;
use ratatui::Terminal;

use servopt::design::file::parse_design;
use servopt::design::problem::DesignProblem;
use servopt::design::{Constraint, Design, Evaluator};
use servopt::moo::{self, GenerationReport, Problem};
use servopt::scenario::{load_default, Loaded};
use servopt::sim::Mode;
use servopt::tui::{App, Event, Options, Theme};

pub fn loaded() -> Arc<Loaded> {
    Arc::new(load_default().expect("the embedded scenario loads"))
}

pub fn app_with(loaded: Arc<Loaded>, width: u16, height: u16, color: bool) -> App {
    let options = Options {
        marker: Marker::Braille,
        theme: Theme { color },
        seed: 7,
        generations: 1300,
        population: 100,
        size: (width, height),
        mouse: true,
    };
    App::new(loaded, options)
}

pub fn app(width: u16, height: u16) -> App {
    app_with(loaded(), width, height, true)
}

/// The app after run 0 reported `report`.
pub fn app_with_report(width: u16, height: u16, report: GenerationReport) -> App {
    let mut app = app(width, height);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report),
    });
    app
}

pub fn press(code: KeyCode) -> Event {
    Event::Key(KeyEvent::new_with_kind(
        code,
        KeyModifiers::NONE,
        KeyEventKind::Press,
    ))
}

pub fn ch(c: char) -> Event {
    press(KeyCode::Char(c))
}

/// The screen as text, one line per row, trailing blanks trimmed.
pub fn render(app: &App) -> String {
    let backend = TestBackend::new(app.size.width, app.size.height);
    let mut terminal = Terminal::new(backend).expect("a test terminal");
    terminal
        .draw(|frame| servopt::tui::render::draw(frame, app))
        .expect("drawing into a test buffer");
    let buffer = terminal.backend().buffer();
    let mut text = String::new();
    for y in 0..buffer.area.height {
        let line: String = (0..buffer.area.width)
            .map(|x| buffer[(x, y)].symbol())
            .collect();
        text.push_str(line.trim_end());
        text.push('\n');
    }
    text
}

/// A smooth three-objective front of `n` designs with fixed numbers: energy over two decades,
/// tracking falling as energy rises, weight in a repeating pattern. With `infeasible`, every
/// design violates a constraint, as a report with `no_feasible` holds.
pub fn synthetic_report(generation: usize, n: usize, infeasible: bool) -> GenerationReport {
    let loaded = loaded();
    let joints = loaded.scenario.actuators.len();
    let motors = loaded.catalog.motors.len();
    let margins = joints * Constraint::ALL.len();
    let front = (0..n)
        .map(|i| {
            let u = i as f64 / (n.max(2) - 1) as f64;
            let mut x: Vec<f64> = (0..joints).map(|k| ((i + 3 * k) % motors) as f64).collect();
            x.extend((0..6 * joints).map(|g| 1.0 + (g + i) as f64 * 0.5));
            let violation = if infeasible {
                0.05 + 0.01 * i as f64
            } else {
                0.0
            };
            let mut constraints = vec![0.25; margins + 1];
            constraints[margins] = 0.0;
            constraints[0] = if infeasible {
                -violation
            } else {
                0.1 + 0.001 * i as f64
            };
            moo::Design {
                x,
                objectives: vec![
                    2.0e5 * 10f64.powf(2.0 * u),
                    4.0 - 3.0 * u.sqrt(),
                    70.0 + 7.0 * ((i * 7) % 9) as f64,
                ],
                constraints,
                violation,
                // Ids follow the design, not its position, as the engine's do.
                id: 101 + 3 * i as u64,
                label: 0,
            }
        })
        .collect();
    GenerationReport {
        generation,
        evaluations: 100 * (generation + 1),
        feasible: if infeasible { 0 } else { 64 },
        no_feasible: infeasible,
        front,
        hypervolume: if infeasible { 0.0 } else { 0.8125 },
        eval_seconds: 0.125,
        engine_seconds: 0.0,
    }
}

/// A feasible design with real catalog motors and moderate gains (the kind a short search
/// finds), so the optimizer, the design view and the export all run it to the end.
pub const EXAMPLE_DESIGN: &str = r#"
[design]
motors = ["abb-bsm100n-4150", "abb-bsm100n-4150", "abb-bsm100n-4150"]

[gains]
kp_q_v_per_a   = [5.0, 5.0, 5.0]
kp_d_v_per_a   = [5.0, 5.0, 5.0]
ki_q_v_per_a_s = [500.0, 500.0, 500.0]
ki_d_v_per_a_s = [500.0, 500.0, 500.0]
k1_per_s2      = [1.5, 1.5, 1.5]
k2_per_s       = [3.0, 3.0, 3.0]
"#;

pub fn example_design(loaded: &Loaded) -> Design {
    parse_design(
        EXAMPLE_DESIGN,
        "example.toml",
        &loaded.scenario,
        &loaded.catalog,
    )
    .expect("the example design parses")
    .0
}

/// A report whose front holds `designs`, each evaluated for real as the optimizer would.
pub fn real_report(loaded: &Loaded, designs: &[Design], generation: usize) -> GenerationReport {
    let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("evaluator");
    let problem = DesignProblem::new(evaluator, Mode::Fast);
    // Motor and reducer genes index each joint's own list (the whole catalog in the paper's
    // case, where this is the catalog position).
    let genes = servopt::design::decision::Genes::new(&loaded.scenario, &loaded.catalog);
    let front: Vec<moo::Design> = designs
        .iter()
        .zip(1..)
        .map(|(d, id)| {
            let x = genes.vector(d).expect("each motor in its joint's list");
            let e = problem.evaluate(&x);
            let violation = e.constraints.iter().map(|c| (-c).max(0.0)).sum();
            moo::Design {
                x,
                objectives: e.objectives,
                constraints: e.constraints,
                violation,
                id,
                label: e.label,
            }
        })
        .collect();
    let feasible = front.iter().filter(|d| d.is_feasible()).count();
    GenerationReport {
        generation,
        evaluations: 100,
        feasible,
        no_feasible: feasible == 0,
        front,
        hypervolume: 0.5,
        eval_seconds: 0.1,
        engine_seconds: 0.0,
    }
}

/// Motors the compare fixtures put on every joint of the example design, one per design.
pub const COMPARE_MOTORS: [&str; 4] = [
    "abb-bsm100n-4150",
    "abb-bsm100n-2150",
    "abb-bsm100n-3250",
    "hnc-s180-2-350m10",
];

/// The example design with catalog motor `id` on every joint.
pub fn example_with_motor(loaded: &Loaded, id: &str) -> Design {
    let mut design = example_design(loaded);
    let m = loaded
        .catalog
        .motors
        .iter()
        .position(|m| m.id == id)
        .expect("a catalog motor");
    design.motors.iter_mut().for_each(|x| *x = m);
    design
}

/// `n` of the compare fixtures' designs, each re-simulated for real.
pub fn compare_entries(loaded: &Loaded, n: usize) -> Vec<servopt::tui::compare::CompareEntry> {
    COMPARE_MOTORS
        .iter()
        .take(n)
        .enumerate()
        .map(|(i, id)| {
            let design = example_with_motor(loaded, id);
            let sim = servopt::tui::worker::simulate(loaded, &design).expect("simulates");
            servopt::tui::compare::CompareEntry {
                id: format!("#{}", i + 1),
                label: String::new(),
                objectives: sim.outcome.objectives.as_array(),
                margins: sim.outcome.margins.clone(),
                design,
                request: i as u64,
                sim: servopt::tui::app::SimState::Done(Box::new(sim)),
            }
        })
        .collect()
}
