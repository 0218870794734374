//! The free, frictionless arm conserves T + V: a check of M, C qd and g together, since a wrong
//! Coriolis term or a gravity vector that is not the gradient of V makes energy drift.

mod dynamics_common;

use std::f64::consts::PI;

use dynamics_common::{nachi_robot, solve_spd, Rng};
use servopt::model::{ActuatedModel, CouplingMap, TreeModel};

const STEP: f64 = 1e-4;
const DURATION: f64 = 1.0;

/// Unforced dynamics as a first-order system: qdd = -M^{-1} h.
trait Free {
    fn dim(&self) -> usize;
    fn mass_and_bias(&mut self, q: &[f64], qd: &[f64], m: &mut [f64], h: &mut [f64]);
    fn energy(&mut self, q: &[f64], qd: &[f64]) -> (f64, f64);

    fn acceleration(&mut self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let n = q.len();
        let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
        self.mass_and_bias(q, qd, &mut m, &mut h);
        let minus: Vec<f64> = h.iter().map(|x| -x).collect();
        solve_spd(&m, &minus).expect("mass matrix positive definite")
    }
}

impl Free for TreeModel {
    fn dim(&self) -> usize {
        self.dof()
    }
    fn mass_and_bias(&mut self, q: &[f64], qd: &[f64], m: &mut [f64], h: &mut [f64]) {
        self.mass_matrix(q, m);
        self.bias(q, qd, h);
    }
    fn energy(&mut self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        (self.kinetic_energy(q, qd), self.potential_energy(q))
    }
}

impl<C: CouplingMap> Free for ActuatedModel<C> {
    fn dim(&self) -> usize {
        self.n_actuated()
    }
    fn mass_and_bias(&mut self, q: &[f64], qd: &[f64], m: &mut [f64], h: &mut [f64]) {
        ActuatedModel::mass_and_bias(self, q, qd, m, h);
    }
    fn energy(&mut self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        (self.kinetic_energy(q, qd), self.potential_energy(q))
    }
}

fn axpy(x: &[f64], a: f64, y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(p, q)| p + a * q).collect()
}

/// Integrates one second with classical RK4 and returns the largest |E(t) - E(0)| relative to
/// the largest kinetic energy reached (a scale independent of the potential's zero).
fn energy_drift(model: &mut impl Free, seed: u64) -> f64 {
    let mut rng = Rng::new(seed);
    let n = model.dim();
    let mut q = rng.vector(n, -PI, PI);
    let mut qd = rng.vector(n, -1.0, 1.0);
    let (t0, v0) = model.energy(&q, &qd);
    let (mut drift, mut kinetic_max) = (0.0f64, t0);
    for _ in 0..(DURATION / STEP).round() as usize {
        let k1v = model.acceleration(&q, &qd);
        let k1q = qd.clone();
        let (q2, qd2) = (axpy(&q, STEP / 2.0, &k1q), axpy(&qd, STEP / 2.0, &k1v));
        let k2v = model.acceleration(&q2, &qd2);
        let (q3, qd3) = (axpy(&q, STEP / 2.0, &qd2), axpy(&qd, STEP / 2.0, &k2v));
        let k3v = model.acceleration(&q3, &qd3);
        let (q4, qd4) = (axpy(&q, STEP, &qd3), axpy(&qd, STEP, &k3v));
        let k4v = model.acceleration(&q4, &qd4);
        for i in 0..n {
            q[i] += STEP / 6.0 * (k1q[i] + 2.0 * qd2[i] + 2.0 * qd3[i] + qd4[i]);
            qd[i] += STEP / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        let (t, v) = model.energy(&q, &qd);
        kinetic_max = kinetic_max.max(t);
        drift = drift.max((t + v - t0 - v0).abs());
    }
    drift / kinetic_max
}

#[test]
fn free_tree_conserves_energy() {
    let mut model = TreeModel::new(&nachi_robot(), &[]).unwrap();
    let drift = energy_drift(&mut model, 11);
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
}

#[test]
fn free_actuated_model_conserves_energy() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let drift = energy_drift(&mut model, 12);
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
}

/// A configuration-dependent coupling, to exercise Psi_dot and C_0 of eqs. (9) and (16):
/// the parallelogram's rod and elbow coordinates with smooth nonlinear terms added.
struct Warped;

const A: f64 = 0.4;
const B: f64 = 0.3;

impl CouplingMap for Warped {
    fn n_joints(&self) -> usize {
        5
    }
    fn n_actuated(&self) -> usize {
        3
    }
    fn joint_positions(&self, qa: &[f64], q: &mut [f64]) {
        q[..3].copy_from_slice(qa);
        q[3] = qa[1] - qa[2] + A * qa[0].sin();
        q[4] = -qa[1] + qa[2] - PI + B * qa[1].cos() * qa[2];
    }
    fn jacobian(&self, qa: &[f64], psi: &mut [f64]) {
        let (s1, c1) = qa[1].sin_cos();
        psi.copy_from_slice(&[
            1.0,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            1.0,
            A * qa[0].cos(),
            1.0,
            -1.0,
            0.0,
            -1.0 - B * s1 * qa[2],
            1.0 + B * c1,
        ]);
    }
    fn jacobian_rate(&self, qa: &[f64], dqa: &[f64], out: &mut [f64]) {
        let (s1, c1) = qa[1].sin_cos();
        out[..3].fill(0.0);
        out[3] = -A * qa[0].sin() * dqa[0] * dqa[0];
        out[4] = -B * (c1 * dqa[1] * dqa[1] * qa[2] + 2.0 * s1 * dqa[1] * dqa[2]);
    }
}

#[test]
fn configuration_dependent_coupling_conserves_energy() {
    let tree = TreeModel::new(&nachi_robot(), &[]).unwrap();
    let mut model = ActuatedModel::with_coupling(tree, Warped).unwrap();
    let drift = energy_drift(&mut model, 13);
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
}
