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
    /// Dense Psi as the coupling writes it, and its nonzeros.
    dense: Vec<f64>,
    psi: SparsePsi,
    m: Vec<f64>,
    h: Vec<f64>,
    /// 3 x n scratch for the TCP Jacobian.
    jac: Vec<f64>,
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
            dense: vec![0.0; n * na],
            psi: SparsePsi {
                entries: Vec::with_capacity(n * na),
                terms: Vec::with_capacity(n * na * (n * na + 1) / 2),
                taken: false,
                n,
                na,
            },
            m: vec![0.0; n * n],
            h: vec![0.0; n],
            jac: vec![0.0; 3 * n],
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

    /// The actuated coordinates that M_A and h_A do not depend on: each drives a single tree
    /// joint that is cyclic ([`TreeModel::is_cyclic`]) through a constant Psi.
    pub fn cyclic_coordinates(&self) -> Vec<usize> {
        if !self.coupling.is_constant() {
            return Vec::new();
        }
        let (n, na) = (self.tree.dof(), self.n_actuated());
        let mut psi = vec![0.0; n * na];
        self.coupling.jacobian(&vec![0.0; na], &mut psi);
        (0..na)
            .filter(|&k| {
                let mut driven = (0..n).filter(|&r| psi[r * na + k] != 0.0);
                match (driven.next(), driven.next()) {
                    (Some(r), None) => self.tree.is_cyclic(r),
                    _ => false,
                }
            })
            .collect()
    }

    /// M_A (eq. 13) and h_A = C_A qdot_a + g_A (eqs. 14-16) in one pass.
    pub fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        self.map_state(qa, dqa);
        // a constant Psi has Psi_dot = 0: no C_0 term (16)
        let ddq = if self.coupling.is_constant() {
            None
        } else {
            self.coupling.jacobian_rate(qa, dqa, &mut self.ddq);
            Some(&self.ddq[..])
        };
        self.tree
            .mass_and_bias(&self.q, &self.dq, ddq, &mut self.m, &mut self.h);
        self.psi.congruence(&self.m, m_a);
        self.psi.transpose_times(&self.h, h_a);
    }

    /// g_A = Psi^T g (eq. 15).
    pub fn gravity(&mut self, qa: &[f64], g_a: &mut [f64]) {
        self.set_position(qa);
        self.tree.gravity(&self.q, &mut self.h);
        self.psi.transpose_times(&self.h, g_a);
    }

    /// tau_a of eq. (12), via tau_a = Psi^T tau (eq. 11) and qdd = Psi_dot qd_a + Psi qdd_a (eq. 9).
    pub fn inverse_dynamics(&mut self, qa: &[f64], dqa: &[f64], ddqa: &[f64], tau_a: &mut [f64]) {
        self.map_state(qa, dqa);
        self.coupling.jacobian_rate(qa, dqa, &mut self.ddq);
        self.psi.times_add(ddqa, &mut self.ddq);
        self.tree
            .inverse_dynamics(&self.q, &self.dq, &self.ddq, &mut self.h);
        self.psi.transpose_times(&self.h, tau_a);
    }

    pub fn tcp_position(&mut self, qa: &[f64]) -> [f64; 3] {
        self.coupling.joint_positions(qa, &mut self.q);
        self.tree.tcp_position(&self.q)
    }

    /// d(tcp)/dq_a = J(q) Psi, row-major `3 x n_a`.
    pub fn tcp_jacobian(&mut self, qa: &[f64], jac: &mut [f64]) {
        self.set_position(qa);
        self.tree.tcp_jacobian(&self.q, &mut self.jac);
        self.psi.right_multiply(&self.jac, jac);
    }

    /// World orientation of the TCP link's frame at q_a (see [`TreeModel::tcp_rotation`]).
    pub fn tcp_rotation(&mut self, qa: &[f64]) -> [[f64; 3]; 3] {
        self.coupling.joint_positions(qa, &mut self.q);
        self.tree.tcp_rotation(&self.q)
    }

    /// d(tcp angular velocity)/dqdot_a, row-major `3 x n_a`: the tree's angular Jacobian times Psi.
    pub fn tcp_angular_jacobian(&mut self, qa: &[f64], jac: &mut [f64]) {
        self.set_position(qa);
        self.tree.tcp_angular_jacobian(&self.q, &mut self.jac);
        self.psi.right_multiply(&self.jac, jac);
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
        if !(self.coupling.is_constant() && self.psi.taken) {
            self.coupling.jacobian(qa, &mut self.dense);
            self.psi.refresh(&self.dense);
        }
    }

    /// q and qdot = Psi qdot_a (eq. 8).
    fn map_state(&mut self, qa: &[f64], dqa: &[f64]) {
        self.set_position(qa);
        assert_eq!(dqa.len(), qa.len(), "actuated velocity vector");
        self.dq.fill(0.0);
        self.psi.times_add(dqa, &mut self.dq);
    }
}

/// Psi as its nonzero entries (row, column, value). Couplings of real mechanisms are mostly
/// zeros and ones (7 nonzeros of 15 for the Nachi arm, n of n^2 for a URDF permutation).
/// Measured with callgrind on the Nachi arm: with dense products the projections took 2500 of
/// the 8600 instructions of a `mass_and_bias` call; with these, 1700 of 7750.
#[derive(Debug, Clone)]
struct SparsePsi {
    entries: Vec<(usize, usize, f64)>,
    /// The terms of Psi^T M Psi in the order the sums take them: the diagonal one of each
    /// entry (`mirror` = None) and one per unordered pair of entries, added at (j, k) and at
    /// (k, j) (twice when j = k). Formed with the entries, so the congruence does no index
    /// arithmetic.
    terms: Vec<Term>,
    /// False until the first refresh.
    taken: bool,
    n: usize,
    na: usize,
}

/// One product of [`SparsePsi::congruence`]: coef M[from] added at `at` (and `mirror`).
#[derive(Debug, Clone, Copy)]
struct Term {
    at: usize,
    mirror: Option<usize>,
    from: usize,
    coef: f64,
}

impl SparsePsi {
    /// Within the capacity reserved at construction: no allocation.
    fn refresh(&mut self, dense: &[f64]) {
        self.taken = true;
        self.entries.clear();
        for (k, &p) in dense.iter().enumerate() {
            if p != 0.0 {
                self.entries.push((k / self.na, k % self.na, p));
            }
        }
        let (n, na) = (self.n, self.na);
        self.terms.clear();
        for (a, &(i, j, p)) in self.entries.iter().enumerate() {
            self.terms.push(Term {
                at: j * na + j,
                mirror: None,
                from: i * n + i,
                coef: p * p,
            });
            for &(l, k, r) in &self.entries[a + 1..] {
                self.terms.push(Term {
                    at: j * na + k,
                    mirror: Some(k * na + j),
                    from: i * n + l,
                    coef: p * r,
                });
            }
        }
    }

    /// out += Psi x.
    fn times_add(&self, x: &[f64], out: &mut [f64]) {
        assert_eq!(
            (x.len(), out.len()),
            (self.na, self.n),
            "actuated vector buffer"
        );
        for &(i, j, p) in &self.entries {
            out[i] += p * x[j];
        }
    }

    /// out = Psi^T v (eq. 11).
    fn transpose_times(&self, v: &[f64], out: &mut [f64]) {
        assert_eq!(
            (v.len(), out.len()),
            (self.n, self.na),
            "actuated vector buffer"
        );
        out.fill(0.0);
        for &(i, j, p) in &self.entries {
            out[j] += p * v[i];
        }
    }

    /// out = Psi^T M Psi (eq. 13) for symmetric M: each unordered pair of entries once.
    fn congruence(&self, m: &[f64], out: &mut [f64]) {
        assert_eq!(out.len(), self.na * self.na, "actuated mass matrix buffer");
        out.fill(0.0);
        for t in &self.terms {
            let v = t.coef * m[t.from];
            out[t.at] += v;
            if let Some(mirror) = t.mirror {
                out[mirror] += v;
            }
        }
    }

    /// out = A Psi for row-major A with n columns.
    fn right_multiply(&self, a: &[f64], out: &mut [f64]) {
        let rows = a.len() / self.n;
        assert_eq!(out.len(), rows * self.na, "matrix product buffer");
        out.fill(0.0);
        for r in 0..rows {
            for &(i, k, p) in &self.entries {
                out[r * self.na + k] += a[r * self.n + i] * p;
            }
        }
    }
}
