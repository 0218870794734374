//! The `simulation.method` key, and the closed loop's df/dt that RODASP reads (the method
//! itself: src/sim/rodasp.rs's unit tests, tests/sim_accuracy.rs with `SIM_METHOD=rodasp`).

mod sim_common;

use servopt::model::powertrain::{PowerFlow, Powertrain};
use servopt::scenario::types::FastMethod;
use servopt::scenario::{self, Reference, DEFAULT_SCENARIO_TOML};
use servopt::sim::closed_loop::ClosedLoop;
use servopt::sim::integrate::{OdeSystem, StiffSystem};
use servopt::sim::motion::Motion;
use servopt::sim::rodasp::TimeDependent;
use sim_common::{salient_drive, scale, state_away_from_rest, Lumped};

const KEY_LINE: &str = "initial_state = \"unpowered\"";

fn with_method(value: &str) -> (String, usize) {
    let at = DEFAULT_SCENARIO_TOML
        .find(KEY_LINE)
        .expect("the [simulation] key is shipped");
    let line = DEFAULT_SCENARIO_TOML[..at].matches('\n').count() + 2;
    let text =
        DEFAULT_SCENARIO_TOML.replacen(KEY_LINE, &format!("{KEY_LINE}\nmethod = \"{value}\""), 1);
    (text, line)
}

#[test]
fn a_bad_method_is_refused_at_its_line() {
    let (text, line) = with_method("rodas9");
    let err = scenario::parse_scenario(&text, "broken.toml").expect_err("refused");
    let issue = err
        .issues()
        .iter()
        .find(|i| i.key == "simulation.method")
        .unwrap_or_else(|| panic!("{:?}", err.issues()));
    assert_eq!(issue.line, line, "{issue}");
    assert!(
        issue.message.contains("unknown variant `rodas9`"),
        "{issue}"
    );
    assert!(
        issue.message.contains("ros34pw2") && issue.message.contains("rodasp"),
        "{issue}"
    );
}

#[test]
fn the_method_defaults_to_ros34pw2_and_reads_both_values() {
    let parse = |text: &str| {
        scenario::parse_scenario(text, "s.toml")
            .expect("valid")
            .simulation
            .method
    };
    assert_eq!(parse(DEFAULT_SCENARIO_TOML), FastMethod::Ros34pw2);
    assert_eq!(parse(&with_method("ros34pw2").0), FastMethod::Ros34pw2);
    assert_eq!(parse(&with_method("rodasp").0), FastMethod::Rodasp);
}

/// Joint k's plant reducer, without power flow.
fn plant(k: usize) -> Powertrain {
    Powertrain {
        ratio: 80.0 + 20.0 * k as f64,
        efficiency: 0.8,
        inertia: 4e-4,
        friction: 1e-3,
        power_flow: None,
    }
}

/// A three-joint loop on a quintic move, its controller's reducers `nominal`, at a state away
/// from rest (moving joints, currents of both signs, wound-up integrators).
fn moving_loop(nominal: impl Fn(usize) -> Powertrain) -> (ClosedLoop<Lumped>, Vec<f64>) {
    let mechanism = Lumped {
        m: vec![2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 0.8],
        g: vec![5.0, -3.0, 1.0],
    };
    let motion = Motion {
        start: vec![0.1, 0.2, -0.3],
        goal: vec![1.0, -0.5, 0.4],
        kind: Reference::Quintic { duration: 2.0 },
    };
    let drives = (0..3)
        .map(|k| salient_drive(k, plant(k), nominal(k)))
        .collect();
    let cl = ClosedLoop::new(mechanism, None, drives, motion, &[scale(); 3]);
    let x = state_away_from_rest(cl.dim(), cl.core_dim());
    (cl, x)
}

/// df/dt against central differences of f in t, in every core row: the rows it leaves at
/// zero must be zero, the others (i_q and z_q, through the computed torque) agree.
fn assert_time_derivative_matches_differences(mut cl: ClosedLoop<Lumped>, x: &[f64], t: f64) {
    let (dim, core) = (cl.dim(), cl.core_dim());
    let mut jac = vec![0.0; dim * core];
    cl.jacobian(t, x, &mut jac);
    let mut rate = vec![0.0; dim];
    assert!(cl.time_derivative(t, x, &mut rate));
    let h = 1e-5;
    let (mut fp, mut fm) = (vec![0.0; dim], vec![0.0; dim]);
    assert!(cl.rhs(t + h, x, &mut fp) && cl.rhs(t - h, x, &mut fm));
    let mut moving = 0;
    for r in 0..core {
        let fd = (fp[r] - fm[r]) / (2.0 * h);
        let tol = 1e-6 * fd.abs().max(rate[r].abs()) + 1e-9 * fp[r].abs().max(1.0);
        assert!(
            (fd - rate[r]).abs() <= tol,
            "d f[{r}] / dt: {:.9e}, differences {fd:.9e}",
            rate[r]
        );
        moving += usize::from(rate[r] != 0.0);
    }
    assert_eq!(moving, 6, "i_q and z_q of each joint move with t");
}

#[test]
fn the_closed_loops_time_derivative_matches_differences() {
    let (cl, x) = moving_loop(plant);
    assert_time_derivative_matches_differences(cl, &x, 0.7);
}

/// ... and with the power-flow command (`flow_command`), whose slope in the output torque
/// the chain carries.
#[test]
fn the_time_derivative_follows_the_power_flow_command() {
    let flow = |k: usize| {
        let ratio = 80.0 + 20.0 * k as f64;
        Powertrain {
            ratio,
            efficiency: 0.8,
            inertia: 4e-4,
            friction: 1e-3,
            power_flow: Some(PowerFlow {
                ratio,
                efficiency: 0.8,
                backdrive_efficiency: 0.7,
                band: 0.5,
            }),
        }
    };
    let (cl, x) = moving_loop(flow);
    assert_time_derivative_matches_differences(cl, &x, 0.7);
}
