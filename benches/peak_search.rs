//! The peak search on its own (issue #20: it may add at most 10 % to a step's cost). One
//! design of the paper's scenario (the `simulate` bench's hand-picked feasible one, and the
//! random design of median steps) integrated by the fast mode's stepper over the whole cycle,
//! twice: with `PeakSearch::after_step` after every accepted step (the step-point peaks it
//! records and its evaluations between the steps), and without it. Both runs take the same
//! steps (the search reads the solution, it does not change it), so the difference of the two
//! medians is the search's cost, and their ratio what it adds to a step.
//!
//! The closed loop is built here from the public model pieces as `Evaluator` builds it, and
//! integrated in one stretch to t_f (no breakpoints, no step budget, no signals traced), so
//! the step count is close to, not equal to, an evaluation's. `cargo bench --bench peak_search`.

#[path = "../tests/design_common/mod.rs"]
mod design_common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::Evaluator;
use servopt::model::pmsm::Pmsm;
use servopt::model::powertrain::Powertrain;
use servopt::model::{motor_inertial, ActuatedModel};
use servopt::scenario::{FastMethod, Scenario};
use servopt::sim::closed_loop::{ClosedLoop, Drive, Scale};
use servopt::sim::dense::Dense;
use servopt::sim::integrate::{Flow, Integration, StepView};
use servopt::sim::metrics::Peaks;
use servopt::sim::motion::Cycle;
use servopt::sim::peak_search::PeakSearch;
use servopt::sim::rosenbrock::Rosenbrock;
use servopt::sim::{fast_control, Mode};

/// The design's closed loop on the paper's scenario (eq. (6) reducers, no plant mismatch).
fn closed_loop(
    ev: &Evaluator,
    s: &Scenario,
    d: &Design,
    cycle: &Cycle,
) -> ClosedLoop<ActuatedModel> {
    let motors: Vec<_> = d.motors.iter().map(|&m| &ev.catalog.motors[m]).collect();
    let bodies: Vec<_> = s
        .actuators
        .iter()
        .zip(&motors)
        .map(|(a, m)| motor_inertial(m, &a.mount, s.motor_body).expect("mounts"))
        .collect();
    let plant = ActuatedModel::new(&s.robot, &bodies).expect("model");
    let drives = s
        .actuators
        .iter()
        .zip(&motors)
        .zip(&d.gains)
        .map(|((a, m), &gains)| Drive {
            motor: Pmsm::from_motor(m),
            gains,
            plant: Powertrain::new(&a.reducer, m, s.plant.friction_scale),
            nominal: Powertrain::new(&a.reducer, m, 1.0),
        })
        .collect();
    let scales: Vec<Scale> = s
        .actuators
        .iter()
        .zip(&motors)
        .map(|(a, m)| Scale {
            current: s.electrical.current_to_amplitude * m.max_current,
            speed: m.max_speed / a.reducer.ratio,
            voltage: s.electrical.max_voltage_per_bus * m.bus_voltage,
            torque: m.max_torque,
            duration: cycle.duration,
        })
        .collect();
    ClosedLoop::new(plant, None, drives, cycle.clone(), &scales)
}

/// Integrates the cycle, with the peak search after each step or without; returns the steps.
/// One function per `SEARCH`, so that callgrind counts the two apart (`valgrind
/// --tool=callgrind target/release/deps/peak_search-* --bench --profile-time 2`, then
/// `callgrind_annotate --inclusive=yes`: instructions per call of `integrate::<true>` and
/// `integrate::<false>`), where wall times on a busy machine cannot tell them apart.
fn integrate<const SEARCH: bool>(cl: &mut ClosedLoop<ActuatedModel>, rtol: f64, t_f: f64) -> usize {
    let l = cl.layout();
    cl.enter(0);
    let x0 = cl.initial_state();
    let mut run = Integration::start(cl, 0.0, x0, 1e-6).expect("starts");
    let mut stepper = Rosenbrock::new(cl);
    let ctl = fast_control(cl, FastMethod::Ros34pw2, rtol, 1_000_000);
    let mut peaks = Peaks::new(l.n);
    peaks.record(cl.signals(), &run.x, l, true);
    let mut peak_search = PeakSearch::new(cl, &run.x);
    let mut dense = Dense::new(cl.current_loop_rates(), 0.0, &run.x, &run.fx);
    let mut observe = |sys: &mut ClosedLoop<ActuatedModel>, v: &StepView| {
        dense.push(false, v.t1, v.x1, v.f1);
        if SEARCH {
            peak_search.after_step(sys, &dense, v.x1, &mut peaks, true, 0.0);
        }
        Flow::Continue
    };
    run.advance(cl, &mut stepper, &ctl, t_f, &mut observe);
    black_box(&peaks);
    run.stats.accepted
}

fn bench(c: &mut Criterion) {
    let loaded = servopt::scenario::load_default().expect("embedded scenario");
    let s = &loaded.scenario;
    let ev = Evaluator::new(s, &loaded.catalog).expect("IK");
    let cycle = ev.cycle().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut random: Vec<(usize, Design)> = (0..32)
        .map(|_| Design::random(s, &loaded.catalog, &mut rng))
        .map(|d| (ev.evaluate(&d, Mode::Fast, None).map_or(0, |o| o.steps), d))
        .collect();
    random.sort_by_key(|(steps, _)| *steps);
    let designs = [
        ("feasible", design_common::tuned(1.5, 3.0)),
        ("random_median", random[random.len() / 2].1.clone()),
    ];
    let rtol = s.simulation.rtol;
    for (name, d) in &designs {
        let mut cl = closed_loop(&ev, s, d, &cycle);
        let with = integrate::<true>(&mut cl, rtol, cycle.duration);
        let without = integrate::<false>(&mut cl, rtol, cycle.duration);
        assert_eq!(with, without, "the search changed the steps");
        eprintln!("{name}: {with} steps");
        c.bench_function(&format!("peak_search {name} with"), |b| {
            b.iter(|| integrate::<true>(&mut cl, rtol, cycle.duration))
        });
        c.bench_function(&format!("peak_search {name} without"), |b| {
            b.iter(|| integrate::<false>(&mut cl, rtol, cycle.duration))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
