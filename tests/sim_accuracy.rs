//! The fast integrator against the tight-tolerance reference on random designs of the paper's
//! scenario, feasible and infeasible alike (issue: within 0.5 % on f1, f2 and every margin).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use servopt::design::decision::Design;
use servopt::design::{Evaluator, Outcome};
use servopt::model::control::JointGains;
use servopt::sim::{Mode, RunEnd};

fn random_design(rng: &mut ChaCha8Rng, ev: &Evaluator) -> Design {
    Design::random(ev.scenario, ev.catalog, rng)
}

/// A design near the feasible region: mid-size motors, moderate gains.
fn moderate_design(rng: &mut ChaCha8Rng, ev: &Evaluator) -> Design {
    let mut d = random_design(rng, ev);
    for g in &mut d.gains {
        g.k1 = 0.5 + 2.0 * rng.random::<f64>();
        g.k2 = 1.5 + 3.0 * rng.random::<f64>();
    }
    d.motors = (0..d.motors.len())
        .map(|_| rng.random_range(17..ev.catalog.motors.len()))
        .collect();
    d
}

/// Designs that a short search found feasible: mid-size motors, current loops a few hundred
/// rad/s fast, an outer loop that settles in about 5 s.
fn feasible_designs() -> Vec<Design> {
    let g = |kp: f64, ki: f64, k1: f64, k2: f64| JointGains {
        kp_q: kp,
        kp_d: kp,
        ki_q: ki,
        ki_d: ki,
        k1,
        k2,
    };
    vec![
        Design {
            motors: vec![21, 21, 21],
            gains: vec![g(5.0, 500.0, 1.5, 3.0); 3],
        },
        Design {
            motors: vec![19, 21, 21],
            gains: vec![
                g(3.0, 300.0, 1.2, 2.5),
                g(5.0, 500.0, 1.5, 3.0),
                g(8.0, 900.0, 2.0, 3.5),
            ],
        },
        Design {
            motors: vec![21, 22, 21],
            gains: vec![g(10.0, 2000.0, 2.0, 3.0); 3],
        },
    ]
}

/// |fast - reference| within 0.5 % of the underlying quantity.
fn check(what: &str, fast: f64, reference: f64, failures: &mut Vec<String>) {
    if (fast - reference).abs() > 5e-3 * reference.abs().max(1e-300) {
        failures.push(format!(
            "{what}: fast {fast:.6e} vs reference {reference:.6e}"
        ));
    }
}

fn compare(k: usize, fast: &Outcome, reference: &Outcome, failures: &mut Vec<String>) {
    let diverged = |o: &Outcome| !matches!(o.end, RunEnd::Completed);
    if diverged(fast) || diverged(reference) {
        // a runaway is exponential: only the verdict has to agree
        if diverged(fast) != diverged(reference) {
            failures.push(format!(
                "design {k}: fast {:?} vs reference {:?}",
                fast.end, reference.end
            ));
        }
        return;
    }
    check(
        &format!("design {k} f1"),
        fast.objectives.energy,
        reference.objectives.energy,
        failures,
    );
    check(
        &format!("design {k} f2"),
        fast.objectives.tracking,
        reference.objectives.tracking,
        failures,
    );
    for (f, r) in fast.margins.iter().zip(&reference.margins) {
        // margin = 1 - value/limit: agree within 0.5 % of the larger of value and limit
        if (f.margin - r.margin).abs() > 5e-3 * (1.0 - r.margin).abs().max(1.0) {
            failures.push(format!(
                "design {k} {} joint {}: margin fast {:.6} vs reference {:.6}",
                f.constraint.key(),
                f.joint + 1,
                f.margin,
                r.margin
            ));
        }
    }
}

#[test]
fn fast_mode_agrees_with_the_reference_on_random_designs() {
    let loaded = servopt::scenario::load_default().expect("embedded scenario");
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK of P1 and P2");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut designs: Vec<Design> = (0..12).map(|_| random_design(&mut rng, &ev)).collect();
    designs.extend((0..12).map(|_| moderate_design(&mut rng, &ev)));
    designs.extend(feasible_designs());
    let results: Vec<(Outcome, Outcome)> = designs
        .par_iter()
        .map(|d| {
            (
                ev.evaluate(d, Mode::Fast, None).expect("fast"),
                ev.evaluate(d, Mode::Reference, None).expect("reference"),
            )
        })
        .collect();
    let mut failures = Vec::new();
    let (mut feasible, mut infeasible, mut diverged) = (0, 0, 0);
    for (k, (f, r)) in results.iter().enumerate() {
        eprintln!("design {k:2}: {:?} {:>6} fast / {:>8} ref steps, f1 {:.4e}/{:.4e} f2 {:.4e}/{:.4e} feasible {}", r.end, f.steps, r.steps, f.objectives.energy, r.objectives.energy, f.objectives.tracking, r.objectives.tracking, r.feasible());
        assert!(
            f.objectives.as_array().iter().all(|v| !v.is_nan()),
            "objectives must never be NaN"
        );
        match (r.feasible(), matches!(r.end, RunEnd::Completed)) {
            (true, _) => feasible += 1,
            (false, true) => infeasible += 1,
            (false, false) => diverged += 1,
        }
        compare(k, f, r, &mut failures);
    }
    eprintln!("{feasible} feasible, {infeasible} infeasible, {diverged} diverged");
    assert!(
        feasible > 0 && infeasible + diverged > 0,
        "the sample must hold both kinds"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
