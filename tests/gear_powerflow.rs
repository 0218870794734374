//! The power-flow reducer (`scenario.efficiency_model = "power-flow"`) over whole runs of the
//! paper's case: its smoothing against a much sharper switch, and its energy balance.

#[path = "design_common/mod.rs"]
mod design_common;

use servopt::design::{Constraint, Design, Evaluator};
use servopt::model::powertrain::PowerFlow;
use servopt::scenario::{
    parse_catalog, parse_scenario, Catalog, Scenario, DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS,
};
use servopt::sim::trace::Trace;
use servopt::sim::{Mode, RunEnd};

fn catalog() -> Catalog {
    parse_catalog(EMBEDDED_CATALOGS[0].1, "catalog").expect("catalog")
}

fn scenario(model: &str) -> Scenario {
    let text = DEFAULT_SCENARIO_TOML.replacen(
        "efficiency_model = \"paper\"",
        &format!("efficiency_model = \"{model}\""),
        1,
    );
    parse_scenario(&text, model).expect("scenario")
}

fn design() -> Design {
    design_common::tuned(1.5, 3.0)
}

#[test]
fn the_smoothed_switch_agrees_with_a_hundred_times_sharper_one() {
    let (cat, s) = (catalog(), scenario("power-flow"));
    let mut ev = Evaluator::new(&s, &cat).unwrap();
    let smooth = ev.evaluate(&design(), Mode::Fast, None).expect("runs");
    assert_eq!(smooth.end, RunEnd::Completed);
    for m in smooth.margins.iter().filter(|m| m.margin < 0.0) {
        eprintln!(
            "violated: {:?} joint {} value {} limit {}",
            m.constraint,
            m.joint + 1,
            m.value,
            m.limit
        );
    }
    // the reference: the explicit integrator, whose error control finds the switch by
    // rejecting the steps across it, with a band 100 times smaller (1-4 mW)
    ev.flow_band /= 100.0;
    let sharp = ev.evaluate(&design(), Mode::Reference, None).expect("runs");
    assert_eq!(sharp.end, RunEnd::Completed);
    eprintln!(
        "f1 {} vs {}, f2 {} vs {}, steps {} vs {}",
        smooth.objectives.energy,
        sharp.objectives.energy,
        smooth.objectives.tracking,
        sharp.objectives.tracking,
        smooth.steps,
        sharp.steps
    );
    let close = |what: &str, a: f64, b: f64, tol: f64| {
        assert!(
            (a - b).abs() <= tol * b.abs(),
            "{what}: smoothed {a}, sharp {b}"
        );
    };
    close(
        "f1",
        smooth.objectives.energy,
        sharp.objectives.energy,
        5e-3,
    );
    close(
        "f2",
        smooth.objectives.tracking,
        sharp.objectives.tracking,
        5e-3,
    );
    for (a, b) in smooth.margins.iter().zip(&sharp.margins) {
        // within 0.5 % of the limit, the accuracy asked of the fast integrator; the settling
        // error of a held arm is where the band matters most (near zero power the smoothed
        // factor is ~1, the sharp one flips between 1/eta and eta_b): within 5 % of itself
        let tol = match a.constraint {
            Constraint::Settling => 5e-2 * b.value.abs(),
            _ => 5e-3 * a.limit.abs(),
        };
        assert!(
            (a.value - b.value).abs() <= tol,
            "{:?} joint {}: smoothed {}, sharp {}",
            a.constraint,
            a.joint,
            a.value,
            b.value
        );
    }
}

/// Per joint over a sampled run: the reducer's input work int T_in n_r qdot dt, from the
/// motor's side (T_m less the rotor's acceleration and the viscous torque) and from the
/// reducer model at the run's tau_a; its output work int tau_a qdot dt; the smallest
/// instantaneous loss.
struct Balance {
    input_motor_side: f64,
    input_model: f64,
    output: f64,
    min_loss: f64,
}

fn balance(s: &Scenario, cat: &Catalog, d: &Design, paper: bool) -> Vec<Balance> {
    let ev = Evaluator::new(s, cat).unwrap();
    let mut trace = Trace::new(3, 1e-4);
    let o = ev.evaluate(d, Mode::Fast, Some(&mut trace)).expect("runs");
    assert_eq!(o.end, RunEnd::Completed);
    let t = &trace.t;
    (0..3)
        .map(|k| {
            let a = &s.actuators[k];
            let r = &a.reducer;
            let m = &cat.motors[d.motors[k]];
            let (n, j) = (r.ratio, m.rotor_inertia + r.inertia);
            let c = (r.viscous_friction + r.motor_viscous_friction) * n;
            let flow = PowerFlow {
                ratio: n,
                efficiency: r.efficiency,
                backdrive_efficiency: r.efficiency,
                band: ev.flow_band * m.rated_power,
            };
            let js = &trace.joints[k];
            let t_in = |i: usize| {
                if paper {
                    js.tau[i] / (n * r.efficiency)
                } else {
                    flow.input_torque(js.tau[i], js.qd[i]).0
                }
            };
            let (mut motor, mut model, mut out) = (0.0, 0.0, 0.0);
            let mut min_loss = f64::INFINITY;
            for i in 1..t.len() {
                let dt = t[i] - t[i - 1];
                let p = |i: usize| (js.tm[i] - c * js.qd[i]) * n * js.qd[i];
                motor += 0.5 * dt * (p(i) + p(i - 1));
                let pin = |i: usize| t_in(i) * n * js.qd[i];
                model += 0.5 * dt * (pin(i) + pin(i - 1));
                out += 0.5 * dt * (js.tau[i] * js.qd[i] + js.tau[i - 1] * js.qd[i - 1]);
                min_loss = min_loss.min(pin(i) - js.tau[i] * js.qd[i]);
            }
            // less the rotor's kinetic energy, (1/2) J (n qdot)^2, gained over the run
            let last = t.len() - 1;
            let kinetic = |i: usize| 0.5 * j * (n * js.qd[i]).powi(2);
            Balance {
                input_motor_side: motor - (kinetic(last) - kinetic(0)),
                input_model: model,
                output: out,
                min_loss,
            }
        })
        .collect()
}

#[test]
fn power_flow_conserves_energy_and_never_loses_negative_power() {
    let cat = catalog();
    let d = design();
    for (k, b) in balance(&scenario("power-flow"), &cat, &d, false)
        .iter()
        .enumerate()
    {
        // input = output + losses: the motor's side delivers what the reducer model takes
        let scale = b.input_model.abs().max(b.output.abs());
        assert!(
            (b.input_motor_side - b.input_model).abs() <= 1e-2 * scale,
            "joint {k}: motor side {} J, reducer model {} J",
            b.input_motor_side,
            b.input_model
        );
        let loss = b.input_model - b.output;
        assert!(loss > 0.0, "joint {k}: loss {loss} J");
        assert!(
            b.min_loss >= -1e-9 * scale,
            "joint {k}: loss {} W",
            b.min_loss
        );
        eprintln!(
            "joint {}: in {:.1} J, out {:.1} J, loss {:.1} J",
            k + 1,
            b.input_model,
            b.output,
            loss
        );
    }
    // the paper's model makes energy from nowhere while the load back-drives the reducer
    let paper = balance(&scenario("paper"), &cat, &d, true);
    assert!(
        paper.iter().any(|b| b.min_loss < 0.0),
        "the paper's model should show negative losses when back-driven"
    );
}

/// The design of these tests is feasible under "paper"; under "power-flow" its settling band
/// once failed on joints 2 and 3 (0.061 and 0.041 rad), because the controller's model asked
/// for tau/(n_r eta) at standstill where the plant needs tau/n_r. With the controller
/// inverting the plant's map it settles within its band on every joint, and its final error
/// is as small as under "paper".
#[test]
fn the_moderate_design_settles_under_power_flow() {
    let cat = catalog();
    let settled = |model: &str| {
        let s = scenario(model);
        let ev = Evaluator::new(&s, &cat).unwrap();
        let o = ev.evaluate(&design(), Mode::Fast, None).expect("runs");
        assert_eq!(o.end, RunEnd::Completed);
        let settling: Vec<_> = o
            .margins
            .iter()
            .filter(|m| m.constraint == Constraint::Settling)
            .map(|m| (m.value, m.limit))
            .collect();
        eprintln!("{model}: settling (value, band) {settling:?}");
        assert!(
            settling.iter().all(|(v, band)| v <= band),
            "{model}: {settling:?}"
        );
        o.margins
            .iter()
            .filter(|m| m.constraint == Constraint::Settling)
            .map(|m| m.value)
            .collect::<Vec<f64>>()
    };
    let paper = settled("paper");
    let flow = settled("power-flow");
    for (k, (p, f)) in paper.iter().zip(&flow).enumerate() {
        // the two models differ in the move, not in the hold: the same order of magnitude
        assert!(*f < 10.0 * p.max(1e-6), "joint {}: {f} vs {p}", k + 1);
    }
}
