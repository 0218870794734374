//! Load cases combine as documented (docs/load-cases.md): identical cases change nothing,
//! weights weight, feasibility is the AND, each margin is its worst case's, and the search
//! stops at the first infeasible case.

mod design_common;

use servopt::design::{Design, Evaluator, Outcome};
use servopt::scenario::{self, Case, Catalog, Scenario};
use servopt::sim::Mode;

fn paper() -> (Scenario, Catalog) {
    let l = scenario::load_default().expect("the embedded scenario loads");
    (l.scenario, l.catalog)
}

fn feasible() -> Design {
    design_common::tuned(1.5, 3.0)
}

fn case(s: &Scenario, name: &str, weight: f64) -> Case {
    Case {
        name: name.into(),
        weight,
        task_name: None,
        task: s.task.clone(),
        plant: s.plant,
        bus_voltage_scale: 1.0,
    }
}

fn evaluate(s: &Scenario, c: &Catalog, d: &Design) -> Outcome {
    Evaluator::new(s, c)
        .expect("prepares")
        .evaluate(d, Mode::Fast, None)
        .expect("evaluates")
}

#[test]
fn two_identical_cases_equal_the_one_case_result() {
    let (mut s, c) = paper();
    let one = evaluate(&s, &c, &feasible());
    assert_eq!(one.cases.len(), 1);
    assert_eq!(one.cases[0].name, "nominal");
    s.cases = vec![case(&s, "a", 1.0), case(&s, "b", 1.0)];
    let two = evaluate(&s, &c, &feasible());
    assert_eq!(two.cases.len(), 2);
    // 0.5 x + 0.5 x is x exactly in floating point
    assert_eq!(two.objectives, one.objectives);
    assert_eq!(two.margins, one.margins);
    assert_eq!(two.completion, one.completion);
    assert_eq!(two.feasible(), one.feasible());
    assert_eq!(two.energy_j, one.energy_j);
    assert_eq!(two.steps, 2 * one.steps);
}

/// Each case equals a one-case scenario whose [plant] has that case's scales; the combined
/// f1 and f2 are the weighted sums with the weights normalised to 1.
#[test]
fn weights_act_as_documented() {
    let (mut s, c) = paper();
    let mut heavy = case(&s, "heavy", 3.0);
    heavy.plant.payload_scale = 1.5;
    heavy.plant.friction_scale = 1.2;
    let mut alone = s.clone();
    alone.plant = heavy.plant;
    let heavy_alone = evaluate(&alone, &c, &feasible());
    let nominal_alone = evaluate(&s, &c, &feasible());
    s.cases = vec![case(&s, "nominal", 1.0), heavy];
    let both = evaluate(&s, &c, &feasible());
    assert_eq!(both.cases[0].outcome.objectives, nominal_alone.objectives);
    assert_eq!(both.cases[1].outcome.objectives, heavy_alone.objectives);
    assert_eq!(both.cases[1].outcome.margins, heavy_alone.margins);
    assert_eq!((both.cases[0].weight, both.cases[1].weight), (0.25, 0.75));
    let f1 = 0.25 * nominal_alone.objectives.energy + 0.75 * heavy_alone.objectives.energy;
    let f2 = 0.25 * nominal_alone.objectives.tracking + 0.75 * heavy_alone.objectives.tracking;
    assert_eq!(both.objectives.energy, f1);
    assert_eq!(both.objectives.tracking, f2);
    // f3 is the design's, not weighted
    assert_eq!(both.objectives.weight, nominal_alone.objectives.weight);
    // the cases differ, so the weights matter: f1 lies strictly between the two
    let (a, b) = (
        nominal_alone.objectives.energy,
        heavy_alone.objectives.energy,
    );
    assert_ne!(a, b);
    assert!(f1 > a.min(b) && f1 < a.max(b));
}

/// A bus sagged to 30 % breaks the voltage limits of a design feasible at the full bus: the
/// design is then infeasible, the broken margins are that case's, and they name it.
#[test]
fn feasibility_is_the_and_and_the_worst_case_is_named() {
    let (mut s, c) = paper();
    let nominal = evaluate(&s, &c, &feasible());
    assert!(nominal.feasible());
    let mut sag = case(&s, "sag", 1.0);
    sag.bus_voltage_scale = 0.3;
    s.cases = vec![case(&s, "nominal", 1.0), sag];
    let o = evaluate(&s, &c, &feasible());
    assert!(o.cases[0].outcome.feasible());
    assert!(!o.cases[1].outcome.feasible());
    assert!(!o.feasible());
    assert_eq!(o.governing, 1);
    for (i, m) in o.margins.iter().enumerate() {
        let per_case: Vec<f64> = o
            .cases
            .iter()
            .map(|k| k.outcome.margins[i].margin)
            .collect();
        let worst = per_case.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(m.margin, worst, "margin {i} is the minimum over the cases");
        assert_eq!(per_case[o.margin_cases[i]], worst, "and names its case");
        if m.margin < 0.0 {
            assert_eq!(
                o.margin_cases[i], 1,
                "{:?} broken in the sagged case",
                m.constraint
            );
        }
    }
    // same length as one case's: the engine's constraint vector does not grow with cases
    assert_eq!(o.margins.len(), nominal.margins.len());
    let broken_voltage = o
        .margins
        .iter()
        .any(|m| m.margin < 0.0 && m.constraint == servopt::design::Constraint::MaxVoltage);
    assert!(broken_voltage, "the sag breaks (63)");
}

/// In search mode the cases stop at the first infeasible one: the later cases do not run,
/// and the design's f1 and f2 are not available (it ranks by its violation).
#[test]
fn search_mode_stops_at_the_first_infeasible_case() {
    let (mut s, c) = paper();
    let mut sag = case(&s, "sag", 1.0);
    sag.bus_voltage_scale = 0.3;
    s.cases = vec![sag, case(&s, "nominal", 1.0)];
    let mut ev = Evaluator::new(&s, &c).expect("prepares");
    ev.budgeted = true;
    let o = ev
        .evaluate(&feasible(), Mode::Fast, None)
        .expect("evaluates");
    assert_eq!(o.cases.len(), 1, "stopped after the sagged case");
    assert!(!o.feasible());
    assert!(o.objectives.energy.is_infinite() && o.objectives.tracking.is_infinite());
    // unbudgeted, every case runs
    ev.budgeted = false;
    let all = ev
        .evaluate(&feasible(), Mode::Fast, None)
        .expect("evaluates");
    assert_eq!(all.cases.len(), 2);
    assert!(all.objectives.energy.is_finite());
}

/// `optimizer.energy_objective = "joules"` makes f1 the energy drawn from the bus.
#[test]
fn joules_objective_is_the_energy_drawn() {
    let (mut s, c) = paper();
    s.optimizer.energy_objective = scenario::EnergyObjective::Joules;
    let o = evaluate(&s, &c, &feasible());
    assert_eq!(o.objectives.energy, o.energy_j.drawn);
    assert!(o.energy_j.drawn > 0.0);
    let (paper_s, _) = paper();
    let p = evaluate(&paper_s, &c, &feasible());
    assert_eq!(p.objectives.energy, p.metrics.energy);
    assert_eq!(p.objectives.tracking, o.objectives.tracking, "f2 unchanged");
}
