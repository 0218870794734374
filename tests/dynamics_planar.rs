//! A two-link planar arm against its textbook equations (Spong, Hutchinson and Vidyasagar,
//! *Robot Modeling and Control*, section 7.4.1), with gravity along -y.
//!
//! The robot also carries a heavy world-fixed base (which must drop out) and a tip body on a
//! rotated fixed joint (which must merge into link 2 with its inertia rotated).

mod dynamics_common;

use std::f64::consts::FRAC_PI_2;

use dynamics_common::{diag, inertial, link, rel_diff, Rng};
use servopt::model::{ActuatedModel, TreeModel};
use servopt::scenario::{Coupling, JointKind, Robot, Tcp};

const G: f64 = 9.81;
const L1: f64 = 0.8;
const L2: f64 = 0.6;
const M1: f64 = 7.0;
const LC1: f64 = 0.35;
const I1: f64 = 0.4;
/// Link 2 proper.
const M2A: f64 = 4.0;
const LC2A: f64 = 0.25;
const I2A: f64 = 0.15;
/// Tip body at the end of link 2, on a fixed joint rolled by 90 degrees: its own y axis becomes
/// link 2's z axis, so its I_yy is the one that counts.
const M2B: f64 = 1.5;
const TIP_IYY: f64 = 0.05;
const BASE_HEIGHT: f64 = 0.3;

fn planar_robot() -> Robot {
    use JointKind::{Fixed, Revolute};
    let z = [0.0, 0.0, 1.0];
    let mut tip = link(
        "tip",
        Some(2),
        "tip_fixed",
        Fixed,
        [L2, 0.0, 0.0],
        z,
        inertial(M2B, [0.0; 3], diag(0.01, TIP_IYY, 0.02)),
    );
    tip.joint.origin_rpy = [FRAC_PI_2, 0.0, 0.0];
    Robot {
        gravity: [0.0, -G, 0.0],
        links: vec![
            link(
                "base",
                None,
                "base_fixed",
                Fixed,
                [0.0; 3],
                z,
                inertial(100.0, [0.0, 0.0, 0.1], diag(5.0, 5.0, 5.0)),
            ),
            link(
                "link1",
                Some(0),
                "j1",
                Revolute,
                [0.0, 0.0, BASE_HEIGHT],
                z,
                inertial(M1, [LC1, 0.0, 0.0], diag(0.1, 0.3, I1)),
            ),
            link(
                "link2",
                Some(1),
                "j2",
                Revolute,
                [L1, 0.0, 0.0],
                z,
                inertial(M2A, [LC2A, 0.0, 0.0], diag(0.05, 0.2, I2A)),
            ),
            tip,
        ],
        coupling: Coupling {
            actuated: vec!["j1".into(), "j2".into()],
            psi: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            offset: vec![0.0, 0.0],
        },
        tcp: Tcp {
            link: 3,
            offset: [0.0; 3],
        },
        loop_closures: vec![],
    }
}

/// Link 2 and the tip as one body: mass, centre and inertia about that centre (by hand).
fn link2_lumped() -> (f64, f64, f64) {
    let m2 = M2A + M2B;
    let lc2 = (M2A * LC2A + M2B * L2) / m2;
    let i2 = I2A + M2A * (LC2A - lc2).powi(2) + TIP_IYY + M2B * (L2 - lc2).powi(2);
    (m2, lc2, i2)
}

struct ClosedForm {
    m: [f64; 4],
    c: [f64; 2],
    g: [f64; 2],
}

fn closed_form(q: &[f64], qd: &[f64]) -> ClosedForm {
    let (m2, lc2, i2) = link2_lumped();
    let c2 = q[1].cos();
    let d11 = M1 * LC1 * LC1 + m2 * (L1 * L1 + lc2 * lc2 + 2.0 * L1 * lc2 * c2) + I1 + i2;
    let d12 = m2 * (lc2 * lc2 + L1 * lc2 * c2) + i2;
    let d22 = m2 * lc2 * lc2 + i2;
    let h = -m2 * L1 * lc2 * q[1].sin();
    let c12 = (q[0] + q[1]).cos();
    ClosedForm {
        m: [d11, d12, d12, d22],
        c: [
            h * qd[1] * qd[1] + 2.0 * h * qd[0] * qd[1],
            -h * qd[0] * qd[0],
        ],
        g: [
            (M1 * LC1 + m2 * L1) * G * q[0].cos() + m2 * lc2 * G * c12,
            m2 * lc2 * G * c12,
        ],
    }
}

#[test]
fn two_link_arm_matches_closed_form() {
    let robot = planar_robot();
    let mut tree = TreeModel::new(&robot, &[]).unwrap();
    let mut actuated = ActuatedModel::new(&robot, &[]).unwrap();
    assert_eq!(tree.dof(), 2);
    let mut rng = Rng::new(21);
    for _ in 0..100 {
        let q = rng.vector(2, -3.2, 3.2);
        let qd = rng.vector(2, -3.0, 3.0);
        let qdd = rng.vector(2, -5.0, 5.0);
        let expected = closed_form(&q, &qd);
        let (mut m, mut c, mut g, mut tau) =
            (vec![0.0; 4], vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        tree.mass_matrix(&q, &mut m);
        tree.coriolis(&q, &qd, &mut c);
        tree.gravity(&q, &mut g);
        tree.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        assert!(
            rel_diff(&m, &expected.m) < 1e-13,
            "M {m:?} vs {:?}",
            expected.m
        );
        assert!(
            rel_diff(&c, &expected.c) < 1e-13,
            "C qd {c:?} vs {:?}",
            expected.c
        );
        assert!(
            rel_diff(&g, &expected.g) < 1e-13,
            "g {g:?} vs {:?}",
            expected.g
        );
        let tau_expected: Vec<f64> = (0..2)
            .map(|i| {
                expected.m[2 * i] * qdd[0]
                    + expected.m[2 * i + 1] * qdd[1]
                    + expected.c[i]
                    + expected.g[i]
            })
            .collect();
        assert!(rel_diff(&tau, &tau_expected) < 1e-13);
        let (mut m_a, mut h_a) = (vec![0.0; 4], vec![0.0; 2]);
        actuated.mass_and_bias(&q, &qd, &mut m_a, &mut h_a);
        let h_expected = [expected.c[0] + expected.g[0], expected.c[1] + expected.g[1]];
        assert!(rel_diff(&m_a, &expected.m) < 1e-13);
        assert!(rel_diff(&h_a, &h_expected) < 1e-13);
    }
}

#[test]
fn two_link_tcp_matches_closed_form() {
    let mut tree = TreeModel::new(&planar_robot(), &[]).unwrap();
    let mut rng = Rng::new(22);
    for _ in 0..100 {
        let q = rng.vector(2, -3.2, 3.2);
        let p = tree.tcp_position(&q);
        let expected = [
            L1 * q[0].cos() + L2 * (q[0] + q[1]).cos(),
            L1 * q[0].sin() + L2 * (q[0] + q[1]).sin(),
            BASE_HEIGHT,
        ];
        assert!(rel_diff(&p, &expected) < 1e-14, "{p:?} vs {expected:?}");
    }
}
