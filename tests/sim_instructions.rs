//! The workload behind the README's instruction counts, for `valgrind --tool=callgrind`:
//! the bench's 32 random designs (`benches/simulate.rs`, seed 3), each evaluated once in fast
//! mode, run to the end (`..._once`) or with the search's budgets (`..._budgeted`, what the
//! optimizer pays). Ignored in the normal suite:
//! `valgrind --tool=callgrind target/release/deps/sim_instructions-* --ignored <name>`.
//! Each prints its designs' step counts, to compare two builds' step sequences.
//! `SIM_METHOD=rodasp` runs them with that fast method.

mod sim_common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::Evaluator;
use servopt::sim::Mode;

fn workload(budgeted: bool) {
    let loaded =
        sim_common::with_method(servopt::scenario::load_default().expect("embedded scenario"));
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    ev.budgeted = budgeted;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let steps: Vec<usize> = (0..32)
        .map(|_| Design::random(ev.scenario, ev.catalog, &mut rng))
        .map(|d| ev.evaluate(&d, Mode::Fast, None).map_or(0, |o| o.steps))
        .collect();
    eprintln!("{} steps: {steps:?}", steps.iter().sum::<usize>());
}

#[test]
#[ignore = "a workload for callgrind, not a check"]
fn evaluate_the_bench_random_designs_once() {
    workload(false);
}

#[test]
#[ignore = "a workload for callgrind, not a check"]
fn evaluate_the_bench_random_designs_budgeted() {
    workload(true);
}

/// The designs of a run's front.csv (`SIM_FRONT_CSV`, as `servopt optimize` writes it), each
/// evaluated once as the search does: what the later generations cost.
#[test]
#[ignore = "a workload for callgrind, not a check"]
fn evaluate_a_front_budgeted() {
    let Some(path) = std::env::var_os("SIM_FRONT_CSV") else {
        return;
    };
    let loaded =
        sim_common::with_method(servopt::scenario::load_default().expect("embedded scenario"));
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    ev.budgeted = true;
    let text = std::fs::read_to_string(path).expect("front.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let n = ev.n_joints();
    let steps: Vec<usize> = lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let num = |name: String| f[col(&name)].parse::<f64>().expect("number");
            let motors = (1..=n)
                .map(|k| {
                    let id = f[col(&format!("motor_{k}"))];
                    let found = ev.catalog.motors.iter().position(|m| m.id == id);
                    found.expect("motor")
                })
                .collect();
            let gains = (1..=n)
                .map(|k| servopt::model::control::JointGains {
                    kp_q: num(format!("kp_q_{k}")),
                    kp_d: num(format!("kp_d_{k}")),
                    ki_q: num(format!("ki_q_{k}")),
                    ki_d: num(format!("ki_d_{k}")),
                    k1: num(format!("k1_{k}")),
                    k2: num(format!("k2_{k}")),
                })
                .collect();
            let d = Design {
                motors,
                gains,
                reducers: Vec::new(),
            };
            ev.evaluate(&d, Mode::Fast, None).map_or(0, |o| o.steps)
        })
        .collect();
    eprintln!("{} steps: {steps:?}", steps.iter().sum::<usize>());
}
