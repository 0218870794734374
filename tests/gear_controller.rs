//! The controller's model with the power-flow reducer: its computed torque inverts the
//! plant's map, so a held arm has no offset, and the stiff integrator's Jacobian carries the
//! map's derivatives (checked against central differences of the right-hand side).

use servopt::model::control::JointGains;
use servopt::model::powertrain::{PowerFlow, Powertrain};
use servopt::scenario::{InitialState, Reference};
use servopt::sim::closed_loop::{ClosedLoop, Drive, Mechanics};
use servopt::sim::integrate::OdeSystem;
use servopt::sim::motion::Motion;
use servopt::sim::{run, Mode, RunEnd, RunSettings};

mod sim_common;
use sim_common::{
    assert_jacobian_matches_differences, salient_drive, scale, state_away_from_rest, Lumped,
};

/// A mechanism whose inertia, gravity and velocity terms all vary with the state (smoothness
/// and the Lagrangian form are what matter); `load` scales it, for a mismatched plant.
struct Swinging {
    load: f64,
}

impl Mechanics for Swinging {
    fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        let (s1, c1) = qa[1].sin_cos();
        let (s2, c2) = qa[2].sin_cos();
        let m = [
            [2.0 + 0.5 * c1, 0.3 + 0.2 * c1, 0.1 * s2],
            [0.3 + 0.2 * c1, 1.5, 0.2],
            [0.1 * s2, 0.2, 0.8 + 0.1 * s2],
        ];
        let d1 = [[-0.5 * s1, -0.2 * s1, 0.0], [-0.2 * s1, 0.0, 0.0], [0.0; 3]];
        let d2 = [[0.0, 0.0, 0.1 * c2], [0.0; 3], [0.1 * c2, 0.0, 0.1 * c2]];
        let dm = [[[0.0; 3]; 3], d1, d2];
        let g = [5.0 * qa[0].sin(), -3.0 * (qa[1] + qa[2]).cos(), qa[2].cos()];
        for k in 0..3 {
            let mut c = 0.0;
            for i in 0..3 {
                m_a[k * 3 + i] = self.load * m[k][i];
                for j in 0..3 {
                    let gamma = 0.5 * (dm[j][k][i] + dm[i][k][j] - dm[k][i][j]);
                    c += gamma * dqa[i] * dqa[j];
                }
            }
            h_a[k] = self.load * (c + g[k]);
        }
    }
}

/// A lossy power-flow reducer (eta 0.8, eta_b 0.6) with output-power band `band` W, in plant
/// and controller alike unless `controller_knows` is false (then the controller keeps eq. 6).
fn flow_drive(k: usize, band: f64, controller_knows: bool) -> Drive {
    let kf = k as f64;
    let ratio = 80.0 + 20.0 * kf;
    let flow = PowerFlow {
        ratio,
        efficiency: 0.8,
        backdrive_efficiency: 0.6,
        band,
    };
    let pt = Powertrain {
        ratio,
        efficiency: 0.8,
        inertia: 4e-4 * (1.0 + kf),
        friction: 1e-3 * (1.0 + kf),
        power_flow: Some(flow),
    };
    salient_drive(
        k,
        pt,
        Powertrain {
            power_flow: controller_knows.then_some(flow),
            ..pt
        },
    )
}

/// The closed loop of three `flow_drive`s of band `band` W, or with eq. (6)'s reducers (same
/// eta) when `band` is `None`; with the tau_a^2 quadratures, so their rows are checked too.
fn swinging_loop(nominal: Option<Swinging>, band: Option<f64>) -> ClosedLoop<Swinging> {
    let motion = Motion {
        start: vec![0.1, 0.2, -0.3],
        goal: vec![1.0, -0.5, 0.4],
        kind: Reference::Quintic { duration: 2.0 },
    };
    let drives = (0..3)
        .map(|k| {
            let mut d = flow_drive(k, band.unwrap_or(1.0), true);
            if band.is_none() {
                d.plant.power_flow = None;
                d.nominal.power_flow = None;
            }
            d
        })
        .collect();
    ClosedLoop::new(
        Swinging { load: 1.0 },
        nominal,
        drives,
        motion,
        &[scale(); 3],
    )
    .with_load_torque_rms(true)
}

/// Every core column of the Jacobian against central differences, at a state away from rest
/// (moving joints, currents of both signs, wound-up integrators).
fn check_against_differences(mut cl: ClosedLoop<Swinging>) {
    let x = state_away_from_rest(cl.dim(), cl.core_dim());
    assert_jacobian_matches_differences(&mut cl, 0.7, &x);
}

/// Bands from well inside the switch (the output powers here are some 1-30 W) to outside it.
#[test]
fn jacobian_matches_differences_with_power_flow_in_plant_and_controller() {
    for band in [2.0, 20.0, 200.0] {
        check_against_differences(swinging_loop(None, Some(band)));
    }
}

#[test]
fn jacobian_matches_differences_with_the_papers_lossy_reducer() {
    check_against_differences(swinging_loop(None, None));
    check_against_differences(swinging_loop(Some(Swinging { load: 0.8 }), None));
}

#[test]
fn jacobian_matches_differences_with_power_flow_and_a_mismatched_plant() {
    for band in [2.0, 20.0] {
        check_against_differences(swinging_loop(Some(Swinging { load: 0.8 }), Some(band)));
    }
}

/// One joint holding g = 800 N m at the output, stepped 0.3 rad and held.
fn holding(controller_knows: bool) -> ClosedLoop<Lumped> {
    let mut d = flow_drive(1, 0.5, controller_knows);
    d.gains = JointGains::equal_loops(50.0, 5.0e3, 4.0, 4.0);
    let mech = Lumped {
        m: vec![300.0],
        g: vec![800.0],
    };
    let motion = Motion {
        start: vec![0.0],
        goal: vec![0.3],
        kind: Reference::Quintic { duration: 2.0 },
    };
    ClosedLoop::new(mech, None, vec![d], motion, &[scale()])
}

fn settings() -> RunSettings {
    RunSettings {
        mode: Mode::Fast,
        rtol: 1e-6,
        final_time: 8.0,
        settling_time: 7.0,
        current_limit: vec![1e4],
        speed_limit: vec![1e5],
        max_steps: 1_000_000,
        initial_state: InitialState::Holding,
        method: Default::default(),
    }
}

/// At rest the power-flow reducer passes its load unchanged (phi = 1): the drive holds
/// i_q = g / (n_r K_t), and with the controller inverting that map it settles on the goal.
/// With the controller's model at eq. (6) it asks for g / (n_r eta) and rests where K_1 e
/// makes up the difference: e = (g/n_r)(1/eta - 1) / (H K_1), H = J n_r + M / (n_r eta).
#[test]
fn a_held_arm_settles_without_offset_under_power_flow() {
    let mut cl = holding(true);
    let l = cl.layout();
    let x = cl.holding_state();
    let d = flow_drive(1, 0.5, true);
    let kt = 1.5 * d.motor.pole_pairs * d.motor.flux;
    let n = d.plant.ratio;
    let want = 800.0 / (n * kt);
    assert!(
        (x[l.iq(0)] - want).abs() < 1e-12 * want,
        "i_q {} vs {want}",
        x[l.iq(0)]
    );
    assert_eq!(x[l.q(0)], 0.0, "the hold is at the start");
    // and it is a steady state: the controller asks for what the plant needs at rest
    let mut dx = vec![0.0; l.dim()];
    assert!(cl.rhs(0.0, &x, &mut dx));
    let worst = dx[..l.core()].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-9, "max |f| at the holding start {worst:e}");
    let r = run(&mut cl, &settings(), None, None);
    assert_eq!(r.end, RunEnd::Completed);
    let e = r.metrics.joints[0].final_error;
    assert!(e < 1e-7, "final error {e}");

    // the controller at eq. (6) asks for g / (n_r eta) at rest and creeps towards where K_1 e
    // makes up the difference, e = (g/n_r)(1/eta - 1) / (H K_1) with H = J n_r + M/(n_r eta);
    // near zero speed the smoothed reducer is a steep damper, so it has not got there by t_f
    let mut old = holding(false);
    let r = run(&mut old, &settings(), None, None);
    assert_eq!(r.end, RunEnd::Completed);
    let (eta, g) = (0.8, 800.0);
    let h = d.plant.inertia * n + 300.0 / (n * eta);
    let offset = (g / n) * (1.0 / eta - 1.0) / (h * 4.0);
    let old_e = r.metrics.joints[0].final_error;
    eprintln!("final error {e:e} rad; with the paper's model in the controller {old_e:e} rad (rest at {offset:e})");
    assert!(old_e > 1e-3 && old_e < offset, "offset {old_e} vs {offset}");
}
