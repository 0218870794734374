//! A plant that differs from the controller's model: a heavier payload than the computed-torque
//! law compensates leaves the steady-state error that (45) predicts is zero for a perfect model.

mod design_common;

use servopt::design::{Design, Evaluator};
use servopt::scenario::{parse_catalog, parse_scenario, DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS};
use servopt::sim::Mode;

/// A fast outer loop (poles at -4 and -5 1/s), so the nominal run has settled by t_f.
fn design() -> Design {
    design_common::tuned(20.0, 9.0)
}

#[test]
fn heavier_payload_than_modelled_leaves_a_steady_state_error() {
    let catalog = parse_catalog(EMBEDDED_CATALOGS[0].1, "catalog").expect("catalog");
    let nominal = parse_scenario(DEFAULT_SCENARIO_TOML, "nominal").expect("scenario");
    let text = DEFAULT_SCENARIO_TOML.replacen("payload_scale = 1.0", "payload_scale = 2.0", 1);
    assert_ne!(text, DEFAULT_SCENARIO_TOML, "the edit must apply");
    let heavy = parse_scenario(&text, "heavy").expect("scenario");
    let run = |s| {
        Evaluator::new(s, &catalog)
            .expect("IK")
            .evaluate(&design(), Mode::Fast, None)
            .expect("runs")
    };
    let (a, b) = (run(&nominal), run(&heavy));
    let final_error = |o: &servopt::design::Outcome| {
        o.metrics
            .joints
            .iter()
            .map(|j| j.final_error)
            .fold(0.0, f64::max)
    };
    // the nominal loop regulates to the set-point; the mismatched one sags under the extra load
    assert!(
        final_error(&a) < 1e-4,
        "nominal final error {}",
        final_error(&a)
    );
    assert!(
        final_error(&b) > 10.0 * final_error(&a).max(1e-6),
        "mismatch final error {}",
        final_error(&b)
    );
    assert!(
        b.objectives.energy > a.objectives.energy,
        "moving more mass costs more energy"
    );
}
