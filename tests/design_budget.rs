//! The search's step budgets: a run stops early only once its design is known infeasible.

mod design_common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::Evaluator;
use servopt::sim::{Mode, RunEnd};

fn feasible() -> Design {
    design_common::tuned(1.5, 3.0)
}

#[test]
fn a_feasible_design_runs_to_the_end_under_the_smallest_budget() {
    let mut loaded = servopt::scenario::load_default().unwrap();
    // below the 100 a scenario file may ask for, so that it binds on a design of 69 steps
    loaded.scenario.simulation.max_steps_infeasible = 20;
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).unwrap();
    let free = ev.evaluate(&feasible(), Mode::Fast, None).unwrap();
    ev.budgeted = true;
    let budgeted = ev.evaluate(&feasible(), Mode::Fast, None).unwrap();
    assert!(free.feasible());
    assert!(
        free.steps > 20,
        "{} steps: the budget must bind",
        free.steps
    );
    assert_eq!(budgeted, free);
}

#[test]
fn a_ringing_design_stops_once_known_infeasible_with_margins_that_bound_the_full_run() {
    let loaded = servopt::scenario::load_default().unwrap();
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // the second random design of benches/simulate.rs: its loops ring for thousands of steps
    let design = (0..2)
        .map(|_| Design::random(ev.scenario, ev.catalog, &mut rng))
        .last()
        .unwrap();
    let full = ev.evaluate(&design, Mode::Fast, None).unwrap();
    ev.budgeted = true;
    let cut = ev.evaluate(&design, Mode::Fast, None).unwrap();
    let budget = loaded.scenario.simulation.max_steps_infeasible;
    assert!(
        full.steps > budget,
        "{} steps: the budget must bind",
        full.steps
    );
    let RunEnd::StepLimit { t } = cut.end else {
        panic!("{:?}", cut.end)
    };
    assert!(t < full.metrics.t_end, "stopped at {t} s");
    assert!(cut.steps <= budget, "{} steps", cut.steps);
    assert!(cut.completion < 0.0 && !cut.feasible());
    // the stopped run is the full one's first part, so each margin so far bounds the final one
    for (a, b) in cut.margins.iter().zip(&full.margins) {
        assert_eq!((a.constraint, a.joint), (b.constraint, b.joint));
        assert!(
            a.margin >= b.margin,
            "{} joint {}: {} so far, {} at the end",
            a.constraint.key(),
            a.joint + 1,
            a.margin,
            b.margin
        );
    }
    assert!(cut.margins.iter().any(|m| m.margin < 0.0));
}
