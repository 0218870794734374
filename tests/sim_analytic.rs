//! The closed loop against cases with known answers, and the two integrators against each other.

use servopt::model::control::JointGains;
use servopt::model::pmsm::Pmsm;
use servopt::model::powertrain::Powertrain;
use servopt::scenario::{InitialState, Reference};
use servopt::sim::closed_loop::{ClosedLoop, Drive};
use servopt::sim::integrate::OdeSystem;
use servopt::sim::metrics::Metrics;
use servopt::sim::motion::Motion;
use servopt::sim::{run, EarlyStop, Mode, RunEnd, RunSettings};

mod sim_common;
use sim_common::{scale, Lumped};

fn motor() -> Pmsm {
    Pmsm {
        resistance: 0.5,
        lq: 3e-3,
        ld: 3e-3,
        flux: 0.26,
        pole_pairs: 4.0,
    }
}

fn drive(gains: JointGains) -> Drive {
    let pt = Powertrain {
        ratio: 100.0,
        efficiency: 1.0,
        inertia: 5e-3,
        friction: 0.0,
        power_flow: None,
    };
    Drive {
        motor: motor(),
        gains,
        plant: pt,
        nominal: pt,
    }
}

fn settings(mode: Mode, n: usize) -> RunSettings {
    RunSettings {
        mode,
        rtol: if mode == Mode::Fast { 1e-5 } else { 1e-9 },
        final_time: 8.0,
        settling_time: 7.0,
        current_limit: vec![1e4; n],
        speed_limit: vec![1e5; n],
        max_steps: 1_000_000,
        initial_state: InitialState::Unpowered,
        method: Default::default(),
    }
}

#[test]
fn fast_current_loop_recovers_the_second_order_error_dynamics() {
    // With i_q tracking I_q* closely, (45) holds: e'' = -K1 e - K2 e'. For e(0) = e0,
    // e'(0) = 0 the integral of e^2 is e0^2 (K2^2 + K1) / (2 K1 K2).
    let (k1, k2) = (4.0, 4.0);
    let gains = JointGains {
        kp_q: 500.0,
        kp_d: 500.0,
        ki_q: 5.0e4,
        ki_d: 5.0e4,
        k1,
        k2,
    };
    let mech = Lumped {
        m: vec![300.0],
        g: vec![800.0],
    };
    let motion = Motion {
        start: vec![0.0],
        goal: vec![0.5],
        kind: Reference::Step,
    };
    let mut cl = ClosedLoop::new(mech, None, vec![drive(gains)], motion, &[scale()]);
    let r = run(&mut cl, &settings(Mode::Fast, 1), None, None);
    assert_eq!(r.end, RunEnd::Completed);
    let expected = 0.25 * (k2 * k2 + k1) / (2.0 * k1 * k2);
    let rel = (r.metrics.tracking - expected).abs() / expected;
    assert!(
        rel < 2e-3,
        "f2 = {} vs analytic {expected} (rel {rel:.2e})",
        r.metrics.tracking
    );
    assert!(r.metrics.joints[0].final_error < 1e-6);
}

/// Three coupled joints with different gains, stepped from rest.
fn three_joints() -> ClosedLoop<Lumped> {
    let m = vec![320.0, 40.0, -15.0, 40.0, 210.0, 25.0, -15.0, 25.0, 150.0];
    let mech = Lumped {
        m,
        g: vec![0.0, 1500.0, -700.0],
    };
    let gains = [
        JointGains {
            kp_q: 3.0,
            kp_d: 2.0,
            ki_q: 300.0,
            ki_d: 100.0,
            k1: 2.0,
            k2: 3.0,
        },
        JointGains {
            kp_q: 0.5,
            kp_d: 1.0,
            ki_q: 40.0,
            ki_d: 10.0,
            k1: 5.0,
            k2: 4.0,
        },
        JointGains {
            kp_q: 8.0,
            kp_d: 4.0,
            ki_q: 900.0,
            ki_d: 50.0,
            k1: 1.0,
            k2: 2.5,
        },
    ];
    let motion = Motion {
        start: vec![-1.5, 1.6, 2.2],
        goal: vec![0.0, 1.7, 3.4],
        kind: Reference::Step,
    };
    let drives: Vec<Drive> = gains.iter().map(|g| drive(*g)).collect();
    ClosedLoop::new(mech, None, drives, motion, &[scale(); 3])
}

#[test]
fn fast_and_reference_agree_on_a_coupled_three_joint_plant() {
    let (mut a, mut b) = (three_joints(), three_joints());
    let fast = run(&mut a, &settings(Mode::Fast, 3), None, None);
    let reference = run(&mut b, &settings(Mode::Reference, 3), None, None);
    eprintln!(
        "fast: {} steps ({} rejected); reference: {} steps",
        fast.steps, fast.rejected, reference.steps
    );
    let close = |x: f64, y: f64| (x - y).abs() <= 5e-3 * y.abs().max(1e-12);
    assert!(
        close(fast.metrics.energy, reference.metrics.energy),
        "f1 {} vs {}",
        fast.metrics.energy,
        reference.metrics.energy
    );
    assert!(
        close(fast.metrics.tracking, reference.metrics.tracking),
        "f2 {} vs {}",
        fast.metrics.tracking,
        reference.metrics.tracking
    );
    for (f, r) in fast.metrics.joints.iter().zip(&reference.metrics.joints) {
        assert!(close(f.rms_current, r.rms_current), "{f:?}\n{r:?}");
        assert!(close(f.peak_current, r.peak_current), "{f:?}\n{r:?}");
        assert!(close(f.peak_voltage, r.peak_voltage), "{f:?}\n{r:?}");
        assert!(close(f.rms_torque, r.rms_torque), "{f:?}\n{r:?}");
    }
}

#[test]
fn metrics_so_far_only_grow_so_an_early_stop_is_sound() {
    // EarlyStop rests on this: peaks, RMS integrals over [0, t_f] and the settling error can
    // only grow during a run, so a constraint broken part-way stays broken.
    let seen = std::cell::RefCell::new(Vec::<Metrics>::new());
    let record = |m: &Metrics| {
        seen.borrow_mut().push(m.clone());
        false
    };
    let early = EarlyStop {
        after: 5,
        infeasible: &record,
    };
    let plain = run(&mut three_joints(), &settings(Mode::Fast, 3), None, None);
    let watched = run(
        &mut three_joints(),
        &settings(Mode::Fast, 3),
        None,
        Some(early),
    );
    assert_eq!(watched, plain, "a check that never fires changes nothing");
    let mut seen = seen.into_inner();
    assert!(seen.len() > 10, "{} checks", seen.len());
    seen.push(plain.metrics);
    for pair in seen.windows(2) {
        // (the last check may fall on the run's last step)
        assert!(pair[0].t_end <= pair[1].t_end);
        for (a, b) in pair[0].joints.iter().zip(&pair[1].joints) {
            let grow = [
                (a.rms_torque, b.rms_torque),
                (a.peak_torque, b.peak_torque),
                (a.peak_motor_speed, b.peak_motor_speed),
                (a.rms_current, b.rms_current),
                (a.peak_current, b.peak_current),
                (a.rms_voltage, b.rms_voltage),
                (a.peak_voltage, b.peak_voltage),
                (a.peak_load_torque, b.peak_load_torque),
                (a.settling_error, b.settling_error),
            ];
            assert!(grow.iter().all(|(x, y)| x <= y), "{a:?}\n{b:?}");
        }
    }
}

#[test]
fn an_early_stop_that_fires_ends_the_run_at_its_first_check() {
    let stop = |_: &Metrics| true;
    let early = EarlyStop {
        after: 40,
        infeasible: &stop,
    };
    let r = run(
        &mut three_joints(),
        &settings(Mode::Fast, 3),
        None,
        Some(early),
    );
    let RunEnd::StepLimit { t } = r.end else {
        panic!("{:?}", r.end)
    };
    assert!(t > 0.0 && t < 8.0, "t = {t}");
    // the first accepted step at or past 40 attempts
    let attempts = r.steps + r.rejected;
    assert!(
        (40..=40 + r.rejected).contains(&attempts),
        "{attempts} attempts"
    );
}

/// The peak search (`servopt::sim::peak_search`) finds the maxima of the signals on the
/// interpolant between steps: a trace sampled on that interpolant 200 times per step on
/// average exceeds no peak by more than the search's convergence (1e-6), and comes as close
/// to them as its sampling allows.
#[test]
fn peaks_are_the_maxima_of_the_interpolated_signals() {
    let s = settings(Mode::Fast, 3);
    let r = run(&mut three_joints(), &s, None, None);
    let interval = s.final_time / (200.0 * r.steps as f64);
    let mut trace = servopt::sim::trace::Trace::new(3, interval);
    let traced = run(&mut three_joints(), &s, Some(&mut trace), None);
    assert_eq!(traced.metrics, r.metrics, "sampling a run changes nothing");
    let top = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0_f64, |m, x| m.max(x.abs()));
    for (k, (j, m)) in trace.joints.iter().zip(&r.metrics.joints).enumerate() {
        let pairs = [
            ("torque", m.peak_torque, top(&mut j.tm.iter().copied())),
            (
                "speed",
                m.peak_motor_speed,
                top(&mut j.qd.iter().map(|w| 100.0 * w)),
            ),
            (
                "current",
                m.peak_current,
                top(&mut j.iq.iter().zip(&j.id).map(|(q, d)| q.hypot(*d))),
            ),
            (
                "voltage",
                m.peak_voltage,
                top(&mut j.vq.iter().zip(&j.vd).map(|(q, d)| q.hypot(*d))),
            ),
            (
                "load torque",
                m.peak_load_torque,
                top(&mut j.tau.iter().copied()),
            ),
        ];
        for (what, peak, sampled) in pairs {
            let rel = (sampled - peak) / peak;
            eprintln!("joint {k} {what}: peak {peak:.9e}, sampled {sampled:.9e} ({rel:+.1e})");
            assert!(
                rel <= 1e-6 && rel > -1e-4,
                "joint {k} {what}: peak {peak} vs sampled {sampled}"
            );
        }
    }
}

/// `three_joints` with a quintic reference, and optionally a controller whose gravity model
/// is off by 10 % (a payload mismatch).
fn three_joints_quintic(mismatch: bool) -> ClosedLoop<Lumped> {
    let cl = three_joints();
    let motion = Motion {
        start: cl.motion().start.clone(),
        goal: cl.motion().goal().to_vec(),
        kind: Reference::Quintic { duration: 4.0 },
    };
    let plant = Lumped {
        m: vec![320.0, 40.0, -15.0, 40.0, 210.0, 25.0, -15.0, 25.0, 150.0],
        g: vec![0.0, 1500.0, -700.0],
    };
    let nominal = mismatch.then(|| Lumped {
        m: plant.m.clone(),
        g: plant.g.iter().map(|g| 0.9 * g).collect(),
    });
    let gains = [
        (3.0, 300.0, 2.0, 3.0),
        (0.5, 40.0, 5.0, 4.0),
        (8.0, 900.0, 1.0, 2.5),
    ];
    let drives = gains
        .iter()
        .map(|&(kp, ki, k1, k2)| drive(JointGains::equal_loops(kp, ki, k1, k2)))
        .collect();
    ClosedLoop::new(plant, nominal, drives, motion, &[scale(); 3])
}

/// The holding start is a steady state: f = 0 over the core states at t = 0, to round-off,
/// with the controller's model equal to the plant (the arm rests at the start) and off by a
/// 10 % gravity mismatch (it rests a little off the start, where K_1 e makes up for it).
#[test]
fn the_holding_start_is_a_steady_state() {
    for mismatch in [false, true] {
        let mut cl = three_joints_quintic(mismatch);
        let l = cl.layout();
        let x = cl.holding_state();
        let mut dx = vec![0.0; l.dim()];
        assert!(cl.rhs(0.0, &x, &mut dx));
        let worst = dx[..l.core()].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let offset: Vec<f64> = (0..3).map(|k| x[l.q(k)] - cl.motion().start[k]).collect();
        eprintln!("mismatch {mismatch}: max |f| {worst:.1e}, q - q_start {offset:?}, x {x:.4?}");
        // i_q' = (K_I z_q - R i_q)/L_q and qdot' = H^-1 (T_m - bias): rounding of A and N m
        // terms over mH and kg m^2
        assert!(worst < 1e-9, "max |f| = {worst:e}: {dx:?}");
        // the hold carries the load: i_q is not zero where gravity pulls
        assert!(x[l.iq(1)].abs() > 0.1 && x[l.iq(2)].abs() > 0.1);
        let moved = offset.iter().any(|d| d.abs() > 1e-6);
        assert_eq!(moved, mismatch, "{offset:?}");
    }
}

/// The unpowered start falls: at t = 0 the arm accelerates under gravity.
#[test]
fn the_unpowered_start_is_not_steady() {
    let mut cl = three_joints_quintic(false);
    let l = cl.layout();
    let x = cl.initial_state();
    let mut dx = vec![0.0; l.dim()];
    assert!(cl.rhs(0.0, &x, &mut dx));
    assert!(dx[l.w(1)].abs() > 1.0, "{dx:?}");
}
