//! The manipulator in actuated coordinates, eqs. (12)-(16):
//! tau_a = M_A qdd_a + C_A qd_a + g_A with M_A = Psi^T M Psi, C_A qd_a = Psi^T (C Psi qd_a +
//! M Psi_dot qd_a) and g_A = Psi^T g, evaluated at q = Q(q_a).

use crate::scenario::{Inertial, Robot};

use super::coupling::{AffineCoupling, CouplingMap};
use super::error::ModelError;
use super::tree::TreeModel;

/// A [`TreeModel`] seen through a coupling q = Q(q_a).
///
/// Every method reuses preallocated buffers and allocates nothing. Slices must have length
/// [`ActuatedModel::n_actuated`] (matrices `n_a * n_a`, row-major); a wrong length is a
/// programming error and panics.
#[derive(Debug, Clone)]
pub struct ActuatedModel<C: CouplingMap = AffineCoupling> {
    tree: TreeModel,
    coupling: C,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    psi: Vec<f64>,
    m: Vec<f64>,
    h: Vec<f64>,
    /// n x n_a scratch for M Psi and the TCP Jacobian.
    scratch: Vec<f64>,
}

impl ActuatedModel {
    /// The robot's affine coupling, with the bodies `extra` (mounted motors, see
    /// [`super::mounting::motor_inertial`]) added to the links they name (eqs. 69-72).
    pub fn new(robot: &Robot, extra: &[(usize, Inertial)]) -> Result<Self, ModelError> {
        let tree = TreeModel::new(robot, extra)?;
        let coupling = AffineCoupling::new(&robot.coupling, tree.dof())?;
        ActuatedModel::with_coupling(tree, coupling)
    }
}

impl<C: CouplingMap> ActuatedModel<C> {
    pub fn with_coupling(tree: TreeModel, coupling: C) -> Result<Self, ModelError> {
        let n = tree.dof();
        if coupling.n_joints() != n {
            return Err(ModelError::CouplingShape {
                what: "the number of coupled joints".to_string(),
                got: coupling.n_joints(),
                expected: n,
            });
        }
        let na = coupling.n_actuated();
        Ok(ActuatedModel {
            tree,
            coupling,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            ddq: vec![0.0; n],
            psi: vec![0.0; n * na],
            m: vec![0.0; n * n],
            h: vec![0.0; n],
            scratch: vec![0.0; n.max(3) * na],
        })
    }

    pub fn n_actuated(&self) -> usize {
        self.coupling.n_actuated()
    }

    pub fn tree(&self) -> &TreeModel {
        &self.tree
    }

    pub fn tree_mut(&mut self) -> &mut TreeModel {
        &mut self.tree
    }

    pub fn coupling(&self) -> &C {
        &self.coupling
    }

    /// M_A (eq. 13) and h_A = C_A qdot_a + g_A (eqs. 14-16) in one pass.
    pub fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        self.map_state(qa, dqa);
        self.coupling.jacobian_rate(qa, dqa, &mut self.ddq);
        let ddq = Some(&self.ddq[..]);
        self.tree
            .mass_and_bias(&self.q, &self.dq, ddq, &mut self.m, &mut self.h);
        self.project_matrix(m_a);
        project_vector(&self.psi, &self.h, h_a);
    }

    /// g_A = Psi^T g (eq. 15).
    pub fn gravity(&mut self, qa: &[f64], g_a: &mut [f64]) {
        self.set_position(qa);
        self.tree.gravity(&self.q, &mut self.h);
        project_vector(&self.psi, &self.h, g_a);
    }

    /// tau_a of eq. (12), via tau_a = Psi^T tau (eq. 11) and qdd = Psi_dot qd_a + Psi qdd_a (eq. 9).
    pub fn inverse_dynamics(&mut self, qa: &[f64], dqa: &[f64], ddqa: &[f64], tau_a: &mut [f64]) {
        self.map_state(qa, dqa);
        self.coupling.jacobian_rate(qa, dqa, &mut self.ddq);
        for (a, row) in self.ddq.iter_mut().zip(self.psi.chunks_exact(ddqa.len())) {
            *a += dot(row, ddqa);
        }
        self.tree
            .inverse_dynamics(&self.q, &self.dq, &self.ddq, &mut self.h);
        project_vector(&self.psi, &self.h, tau_a);
    }

    pub fn tcp_position(&mut self, qa: &[f64]) -> [f64; 3] {
        self.coupling.joint_positions(qa, &mut self.q);
        self.tree.tcp_position(&self.q)
    }

    /// d(tcp)/dq_a = J(q) Psi, row-major `3 x n_a`.
    pub fn tcp_jacobian(&mut self, qa: &[f64], jac: &mut [f64]) {
        self.set_position(qa);
        let n = self.tree.dof();
        let full = &mut self.scratch[..3 * n];
        self.tree.tcp_jacobian(&self.q, full);
        mat_mul(full, &self.psi, n, jac);
    }

    pub fn potential_energy(&mut self, qa: &[f64]) -> f64 {
        self.coupling.joint_positions(qa, &mut self.q);
        self.tree.potential_energy(&self.q)
    }

    pub fn kinetic_energy(&mut self, qa: &[f64], dqa: &[f64]) -> f64 {
        self.map_state(qa, dqa);
        self.tree.kinetic_energy(&self.q, &self.dq)
    }

    /// q = Q(q_a) (eq. 7).
    pub fn joint_positions(&self, qa: &[f64], q: &mut [f64]) {
        self.coupling.joint_positions(qa, q);
    }

    fn set_position(&mut self, qa: &[f64]) {
        assert_eq!(qa.len(), self.n_actuated(), "actuated position vector");
        self.coupling.joint_positions(qa, &mut self.q);
        self.coupling.jacobian(qa, &mut self.psi);
    }

    /// q and qdot = Psi qdot_a (eq. 8).
    fn map_state(&mut self, qa: &[f64], dqa: &[f64]) {
        self.set_position(qa);
        assert_eq!(dqa.len(), qa.len(), "actuated velocity vector");
        for (v, row) in self.dq.iter_mut().zip(self.psi.chunks_exact(qa.len())) {
            *v = dot(row, dqa);
        }
    }

    /// Psi^T M Psi (eq. 13).
    fn project_matrix(&mut self, m_a: &mut [f64]) {
        let n = self.tree.dof();
        let na = self.n_actuated();
        let m_psi = &mut self.scratch[..n * na];
        mat_mul(&self.m, &self.psi, n, m_psi);
        assert_eq!(m_a.len(), na * na, "actuated mass matrix buffer");
        for (j, row) in m_a.chunks_exact_mut(na).enumerate() {
            for (k, out) in row.iter_mut().enumerate() {
                *out = (0..n)
                    .map(|i| self.psi[i * na + j] * m_psi[i * na + k])
                    .sum();
            }
        }
    }
}

/// out = a b for row-major a (rows x inner) and b (inner x cols).
fn mat_mul(a: &[f64], b: &[f64], inner: usize, out: &mut [f64]) {
    let cols = b.len() / inner;
    assert_eq!(out.len() * inner, a.len() * cols, "matrix product buffer");
    for (arow, orow) in a.chunks_exact(inner).zip(out.chunks_exact_mut(cols)) {
        for (k, o) in orow.iter_mut().enumerate() {
            *o = arow
                .iter()
                .enumerate()
                .map(|(i, x)| x * b[i * cols + k])
                .sum();
        }
    }
}

/// out = Psi^T v (eq. 11).
fn project_vector(psi: &[f64], v: &[f64], out: &mut [f64]) {
    let na = out.len();
    assert_eq!(na * v.len(), psi.len(), "actuated vector buffer");
    out.fill(0.0);
    for (row, vi) in psi.chunks_exact(na).zip(v) {
        for (o, p) in out.iter_mut().zip(row) {
            *o += p * vi;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
