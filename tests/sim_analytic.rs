//! The closed loop against cases with known answers, and the two integrators against each other.

use servopt::model::control::JointGains;
use servopt::model::pmsm::Pmsm;
use servopt::model::powertrain::Powertrain;
use servopt::scenario::Reference;
use servopt::sim::closed_loop::{ClosedLoop, Drive, Mechanics, Scale};
use servopt::sim::motion::Motion;
use servopt::sim::{run, Mode, RunEnd, RunSettings};

/// A mechanism with constant inertia and constant gravity torque.
struct Lumped {
    m: Vec<f64>,
    g: Vec<f64>,
}

impl Mechanics for Lumped {
    fn mass_and_bias(&mut self, _qa: &[f64], _dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        m_a.copy_from_slice(&self.m);
        h_a.copy_from_slice(&self.g);
    }
}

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
    };
    Drive {
        motor: motor(),
        gains,
        plant: pt,
        nominal: pt,
    }
}

fn scale() -> Scale {
    Scale {
        current: 20.0,
        speed: 1.0,
        voltage: 200.0,
        torque: 20.0,
        duration: 8.0,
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
    let r = run(&mut cl, &settings(Mode::Fast, 1), None);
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

#[test]
fn fast_and_reference_agree_on_a_coupled_three_joint_plant() {
    let m = vec![320.0, 40.0, -15.0, 40.0, 210.0, 25.0, -15.0, 25.0, 150.0];
    let mech = || Lumped {
        m: m.clone(),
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
    let mut a = ClosedLoop::new(mech(), None, drives.clone(), motion.clone(), &[scale(); 3]);
    let mut b = ClosedLoop::new(mech(), None, drives, motion, &[scale(); 3]);
    let fast = run(&mut a, &settings(Mode::Fast, 3), None);
    let reference = run(&mut b, &settings(Mode::Reference, 3), None);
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
