//! Load cases: a 3-case evaluation against the one-case evaluation of the same designs, fast
//! mode, one core. The goal: the cost per case within 1.5x of one single-case run, so
//! that the case loop adds no more than the extra simulations themselves.
//!
//! The cases are the paper's task under (a) the nominal plant, (b) 1.5x payload with 1.2x
//! friction, (c) a bus sagged to 90 %; the designs are the hand-tuned feasible one and the
//! slowest feasible design of the paper-size run (`slowest-feasible.design.toml`). Both are
//! infeasible under the heavier payload, which would stop the search's evaluation after that
//! case; the evaluators here are unbudgeted, so every case runs to t_f and the ratio is that
//! of three full simulations (for a feasible design the budget changes nothing). Compare
//! `cases/three/<design>` / (3 x `cases/one/<design>`); the step counts per case are printed,
//! since a heavier case may take more steps than the nominal one.

#[path = "../tests/design_common/mod.rs"]
mod design_common;

use criterion::{criterion_group, criterion_main, Criterion};
use servopt::design::decision::Design;
use servopt::design::file::parse_design;
use servopt::design::Evaluator;
use servopt::scenario::{Case, Scenario};
use servopt::sim::Mode;
use std::hint::black_box;

fn three_cases(s: &Scenario) -> Scenario {
    let case = |name: &str, payload: f64, friction: f64, bus: f64| {
        let mut plant = s.plant;
        plant.payload_scale = payload;
        plant.friction_scale = friction;
        Case {
            name: name.into(),
            weight: 1.0,
            task_name: None,
            task: s.task.clone(),
            plant,
            bus_voltage_scale: bus,
        }
    };
    let mut three = s.clone();
    three.cases = vec![
        case("nominal", 1.0, 1.0, 1.0),
        case("max-payload", 1.5, 1.2, 1.0),
        case("sag", 1.0, 1.0, 0.9),
    ];
    three
}

fn bench(c: &mut Criterion) {
    let loaded = servopt::scenario::load_default().expect("embedded scenario");
    let (scenario, catalog) = (&loaded.scenario, &loaded.catalog);
    let three = three_cases(scenario);
    let one_ev = Evaluator::new(scenario, catalog).expect("IK");
    let three_ev = Evaluator::new(&three, catalog).expect("IK");
    let (slow, _) = parse_design(
        include_str!("slowest-feasible.design.toml"),
        "benches/slowest-feasible.design.toml",
        scenario,
        catalog,
    )
    .expect("design file");
    let designs: [(&str, Design); 2] = [
        ("feasible", design_common::tuned(1.5, 3.0)),
        ("slowest_feasible", slow),
    ];
    for (name, d) in &designs {
        let o = three_ev.evaluate(d, Mode::Fast, None).expect("evaluates");
        let steps: Vec<(String, usize, bool)> = o
            .cases
            .iter()
            .map(|k| (k.name.clone(), k.outcome.steps, k.outcome.feasible()))
            .collect();
        eprintln!("{name}: steps and feasibility per case {steps:?}");
        c.bench_function(&format!("cases/one/{name}"), |b| {
            b.iter(|| one_ev.evaluate(black_box(d), Mode::Fast, None))
        });
        c.bench_function(&format!("cases/three/{name}"), |b| {
            b.iter(|| three_ev.evaluate(black_box(d), Mode::Fast, None))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
