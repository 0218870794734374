//! The stiff integrator's Jacobian against central differences of the right-hand side, in
//! every row: states and quadratures, electrical and mechanical terms.

use servopt::model::powertrain::Powertrain;
use servopt::scenario::Reference;
use servopt::sim::closed_loop::{ClosedLoop, Drive, Mechanics};
use servopt::sim::integrate::OdeSystem;
use servopt::sim::motion::Motion;
use servopt::sim::step_matrix;

mod sim_common;
use sim_common::{assert_jacobian_matches_differences, salient_drive, scale};

/// A mechanism whose inertia, gravity and velocity terms all vary with the state (not a
/// physical arm: only smoothness and the Lagrangian form matter here); `load` scales it, for a
/// plant that differs from the controller's model.
struct Swinging {
    load: f64,
}

impl Swinging {
    /// M(q) and dM/dq_j, j = 0..3.
    fn mass(qa: &[f64]) -> ([[f64; 3]; 3], [[[f64; 3]; 3]; 3]) {
        let (s1, c1) = qa[1].sin_cos();
        let (s2, c2) = qa[2].sin_cos();
        let m = [
            [2.0 + 0.5 * c1, 0.3 + 0.2 * c1, 0.1 * s2],
            [0.3 + 0.2 * c1, 1.5, 0.2],
            [0.1 * s2, 0.2, 0.8 + 0.1 * s2],
        ];
        let d1 = [[-0.5 * s1, -0.2 * s1, 0.0], [-0.2 * s1, 0.0, 0.0], [0.0; 3]];
        let d2 = [[0.0, 0.0, 0.1 * c2], [0.0; 3], [0.1 * c2, 0.0, 0.1 * c2]];
        (m, [[[0.0; 3]; 3], d1, d2])
    }
}

impl Mechanics for Swinging {
    /// h = C qdot + g with C from the Christoffel symbols of M, as the closed loop's Jacobian
    /// assumes of every mechanism.
    fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        let (m, dm) = Swinging::mass(qa);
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

fn drive(k: usize) -> Drive {
    let kf = k as f64;
    let pt = Powertrain {
        ratio: 80.0 + 20.0 * kf,
        efficiency: 1.0,
        inertia: 4e-4 * (1.0 + kf),
        friction: 1e-3 * (1.0 + kf),
        power_flow: None,
    };
    salient_drive(k, pt, pt)
}

fn closed_loop(nominal: Option<Swinging>) -> ClosedLoop<Swinging> {
    let n = 3;
    let motion = Motion {
        start: vec![0.1, 0.2, -0.3],
        goal: vec![1.0, -0.5, 0.4],
        kind: Reference::Quintic { duration: 2.0 },
    };
    let scale = scale();
    ClosedLoop::new(
        Swinging { load: 1.0 },
        nominal,
        (0..n).map(drive).collect(),
        motion,
        &[scale; 3],
    )
}

#[test]
fn jacobian_matches_central_differences_in_every_row() {
    check_against_differences(closed_loop(None));
}

#[test]
fn jacobian_matches_central_differences_with_a_mismatched_plant() {
    check_against_differences(closed_loop(Some(Swinging { load: 0.8 })));
}

fn check_against_differences(mut cl: ClosedLoop<Swinging>) {
    let (dim, core) = (cl.dim(), cl.core_dim());
    // a state away from rest: moving joints, currents of both signs, wound-up integrators
    let x: Vec<f64> = (0..dim)
        .map(|i| {
            if i < core {
                0.3 * ((i as f64) * 1.7).sin() + 0.1
            } else {
                0.0
            }
        })
        .map(|v| v * 10.0)
        .collect();
    let pattern = assert_jacobian_matches_differences(&mut cl, 0.7, &x);
    // the step matrix's block elimination reads the core rows of J at these entries only
    for &(r, c) in pattern.iter().filter(|(r, _)| *r < core) {
        assert!(
            step_matrix::covers(cl.layout(), r, c),
            "({r}, {c}) is outside the step matrix's blocks"
        );
    }
}
