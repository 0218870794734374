//! Load cases on a duty cycle: a 3-case evaluation of a 4-move cycle against ONE move of the
//! same simulated length, fast mode, one core. The goal: the cost per case within
//! 1.5x of the one move, so that neither the cases nor the cycle's moves, payload events and
//! settling windows add more than the simulated time itself.
//!
//! The cycle is the pick-and-place of `scenarios/nachi-pick-place.toml` laid out twice in one
//! cycle (pick at P1, place at P2, back; again: 4 s-curve moves, 8 payload events, 14.8 s);
//! the cases are its two (max-payload, nominal) and the nominal one on a bus sagged to 90 %.
//! The one move carries the plate from P1 to P2 on the file's first s-curve, then holds P2
//! until the cycle's length. The design is `benches/cases.design.toml`, feasible in all four
//! runs (the shipped design is not: see that file), and every run goes to its end: the
//! evaluator is not the search's (no step budget, no early stop), and the bench refuses to
//! start unless each run completed feasible. Compare `cases/cycle_3_cases` / (3 x
//! `cases/one_move`); the steps of each run are printed.
//!
//! "One move of the same simulated length" also reads as a move that lasts the whole cycle:
//! `cases/long_move` carries the plate from P1 to P2 on the same s-curve stretched to the
//! cycle's length (the profile's duration form). It only has to complete (the bench's
//! evaluator never stops a run early); its feasibility is printed.
//!
//! What the ratio measures (docs/duty-cycles.md, "What a cycle's steps cost"): the cost
//! follows the time the arm moves, not the simulated time: a move costs about 300 steps a
//! second, a dwell 5 to 40, and the cycle moves 8.8 s of its 14.8 against the one move's 1.9.

use criterion::{criterion_group, criterion_main, Criterion};
use servopt::design::file::parse_design;
use servopt::design::Evaluator;
use servopt::scenario::{self, Case, Scenario, Segment, Task};
use servopt::sim::{Mode, RunEnd};
use std::hint::black_box;
use std::path::Path;

/// The task's segments twice over: two pick-and-place round trips in one cycle.
fn doubled(t: &Task) -> Task {
    let mut t = t.clone();
    t.segments = [t.segments.clone(), t.segments.clone()].concat();
    t
}

fn cycle_3_cases(s: &Scenario) -> Scenario {
    let mut three = s.clone();
    for c in &mut three.cases {
        c.task = doubled(&c.task);
    }
    let nominal = three.cases.iter().find(|c| c.name == "nominal");
    let sag = Case {
        name: "sag".into(),
        bus_voltage_scale: 0.9,
        ..nominal.expect("the example's nominal case").clone()
    };
    three.cases.push(sag);
    three.tasks.clear();
    three
}

/// The plate carried from P1 to P2 on the file's first move, then P2 held to `length` s.
fn one_move(s: &Scenario, length: f64, move_time: f64) -> Scenario {
    let mut one = s.clone();
    one.cases.clear();
    one.tasks.clear();
    let payload = |s: &&Segment| matches!(s, Segment::Payload { .. });
    let first_move = |s: &&Segment| matches!(s, Segment::Move(_));
    let segs = &s.task.segments;
    let carry = segs.iter().filter(payload).nth(1).expect("the pick event");
    let to_p2 = segs.iter().find(first_move).expect("a move");
    one.task.segments = vec![
        carry.clone(),
        to_p2.clone(),
        Segment::Dwell(length - move_time),
    ];
    one
}

/// The plate carried from P1 to P2 on the file's first move, stretched to `length` s.
fn long_move(s: &Scenario, length: f64) -> Scenario {
    let mut long = one_move(s, length, length);
    long.task
        .segments
        .retain(|g| !matches!(g, Segment::Dwell(_)));
    for g in &mut long.task.segments {
        if let Segment::Move(m) = g {
            m.duration = Some(length);
            m.limits = None;
        }
    }
    long
}

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = scenario::load(Some(&root.join("scenarios/nachi-pick-place.toml")), None)
        .expect("the pick-and-place example");
    let (s, catalog) = (&loaded.scenario, &loaded.catalog);
    let three = cycle_3_cases(s);
    let three_ev = Evaluator::new(&three, catalog).expect("IK");
    let length = three_ev.longest_duration();
    // the move's own time: the one-move task with a 1 s hold, less that second
    let probe = one_move(s, 1.0, 0.0);
    let probe = Evaluator::new(&probe, catalog).expect("IK");
    let move_time = probe.longest_duration() - 1.0;
    let one = one_move(s, length, move_time);
    let one_ev = Evaluator::new(&one, catalog).expect("IK");
    assert!((one_ev.longest_duration() - length).abs() < 1e-9);
    let (design, _) = parse_design(
        include_str!("cases.design.toml"),
        "benches/cases.design.toml",
        s,
        catalog,
    )
    .expect("design file");
    let o = three_ev
        .evaluate(&design, Mode::Fast, None)
        .expect("evaluates");
    let single = one_ev
        .evaluate(&design, Mode::Fast, None)
        .expect("evaluates");
    let long = long_move(s, length);
    let long_ev = Evaluator::new(&long, catalog).expect("IK");
    assert!((long_ev.longest_duration() - length).abs() < 1e-9);
    let stretched = long_ev
        .evaluate(&design, Mode::Fast, None)
        .expect("evaluates");
    eprintln!(
        "long move: {} steps, completed {}, feasible {} (worst margin {:.4})",
        stretched.steps,
        stretched.end == RunEnd::Completed,
        stretched.feasible(),
        stretched.worst_margin()
    );
    assert!(stretched.end == RunEnd::Completed, "long move: a full run");
    let runs = o
        .cases
        .iter()
        .map(|k| (k.name.as_str(), &k.outcome))
        .chain([("one move", &single)]);
    for (name, run) in runs {
        let completed = run.end == RunEnd::Completed;
        eprintln!(
            "{name}: {} steps, completed {completed}, feasible {} (worst margin {:.4})",
            run.steps,
            run.feasible(),
            run.worst_margin()
        );
        assert!(
            completed && run.feasible(),
            "{name}: the bench needs a full feasible run"
        );
    }
    eprintln!("cycle of {length:.3} s, one move of {move_time:.3} s held to the same length");
    c.bench_function("cases/one_move", |b| {
        b.iter(|| one_ev.evaluate(black_box(&design), Mode::Fast, None))
    });
    c.bench_function("cases/long_move", |b| {
        b.iter(|| long_ev.evaluate(black_box(&design), Mode::Fast, None))
    });
    c.bench_function("cases/cycle_3_cases", |b| {
        b.iter(|| three_ev.evaluate(black_box(&design), Mode::Fast, None))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
