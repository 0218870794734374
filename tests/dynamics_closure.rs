//! The parallelogram's Psi (eq. 10) against the closed chain it stands for: the tree with its
//! loop closed numerically through the loop-closure points, without using Psi.

mod dynamics_common;

use std::f64::consts::PI;

use dynamics_common::{
    congruence, mat_vec, nachi_robot, rel_diff, solve_dense, solve_spd, transpose_mul, Rng,
};
use nalgebra::{DMatrix, DVector};
use servopt::model::{ActuatedModel, TreeModel};
use servopt::scenario::{LoopClosure, Robot};

/// Tree coordinates driven directly (waist, shoulder, crank) and the passive ones (rod, elbow).
const ACTUATED: [usize; 3] = [0, 1, 2];
const PASSIVE: [usize; 2] = [3, 4];
const EPS: f64 = 1e-6;

struct Chain {
    robot: Robot,
    tree: TreeModel,
    closure: LoopClosure,
}

impl Chain {
    fn new() -> Chain {
        let robot = nachi_robot();
        let tree = TreeModel::new(&robot, &[]).unwrap();
        let closure = robot.loop_closures[0];
        Chain {
            robot,
            tree,
            closure,
        }
    }

    /// phi(q): the gap between the two points the cut joint keeps together, world frame.
    fn gap(&mut self, q: &[f64]) -> DVector<f64> {
        let c = self.closure;
        let a = self.tree.point_position(q, c.link_a, c.point_a);
        let b = self.tree.point_position(q, c.link_b, c.point_b);
        DVector::from_fn(3, |i, _| a[i] - b[i])
    }

    /// d phi / dq by central differences (3 x n).
    fn constraint_jacobian(&mut self, q: &[f64]) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(3, q.len());
        for j in 0..q.len() {
            let (mut up, mut down) = (q.to_vec(), q.to_vec());
            up[j] += EPS;
            down[j] -= EPS;
            a.set_column(j, &((self.gap(&up) - self.gap(&down)) / (2.0 * EPS)));
        }
        a
    }

    /// d^2 phi(q + t qd) / dt^2 at t = 0, i.e. Adot qd.
    fn constraint_curvature(&mut self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let h = 1e-4;
        let shifted = |s: f64| -> Vec<f64> { q.iter().zip(qd).map(|(a, b)| a + s * b).collect() };
        (self.gap(&shifted(h)) - self.gap(q) * 2.0 + self.gap(&shifted(-h))) / (h * h)
    }

    /// Closes the loop: the passive coordinates that zero phi for the given actuated ones, by
    /// Gauss-Newton from `guess`.
    fn close(&mut self, qa: &[f64], guess: [f64; 2]) -> Vec<f64> {
        let mut q = vec![qa[0], qa[1], qa[2], guess[0], guess[1]];
        for _ in 0..50 {
            let phi = self.gap(&q);
            if phi.norm() < 1e-13 {
                break;
            }
            let a_u = self.constraint_jacobian(&q).select_columns(&PASSIVE);
            let step = (a_u.transpose() * &a_u)
                .lu()
                .solve(&(a_u.transpose() * phi))
                .unwrap();
            q[3] -= step[0];
            q[4] -= step[1];
        }
        assert!(self.gap(&q).norm() < 1e-12, "loop did not close at {q:?}");
        q
    }

    /// Psi from the constraint alone: qdot_u = -A_u^+ A_a qdot_a, in tree order (5 x 3).
    fn null_space_psi(&mut self, q: &[f64]) -> DMatrix<f64> {
        let a = self.constraint_jacobian(q);
        let a_u = a.select_columns(&PASSIVE);
        let a_a = a.select_columns(&ACTUATED);
        let passive = -(a_u.transpose() * &a_u)
            .lu()
            .solve(&(a_u.transpose() * a_a))
            .unwrap();
        let mut psi = DMatrix::zeros(5, 3);
        psi.view_mut((0, 0), (3, 3)).fill_with_identity();
        psi.view_mut((3, 0), (2, 3)).copy_from(&passive);
        psi
    }
}

fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// Random actuated coordinates away from the folded parallelogram (crank along the upper arm),
/// where the loop's two assembly branches meet and the passive joints are not determined.
fn unfolded(rng: &mut Rng) -> Vec<f64> {
    loop {
        let qa = rng.vector(3, -PI, PI);
        let relative = wrap(qa[1] - qa[2]).abs();
        if (0.3..PI - 0.3).contains(&relative) {
            return qa;
        }
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

#[test]
fn psi_keeps_the_loop_closed() {
    let mut chain = Chain::new();
    let model = ActuatedModel::new(&chain.robot, &[]).unwrap();
    let mut rng = Rng::new(31);
    let mut q = vec![0.0; 5];
    for _ in 0..200 {
        let qa = rng.vector(3, -PI, PI);
        model.joint_positions(&qa, &mut q);
        let gap = chain.gap(&q).norm();
        assert!(gap < 1e-12, "loop opens by {gap} m at q_a = {qa:?}");
    }
}

#[test]
fn closing_the_loop_numerically_recovers_q_of_qa() {
    let mut chain = Chain::new();
    let model = ActuatedModel::new(&chain.robot, &[]).unwrap();
    let mut rng = Rng::new(32);
    let mut q = vec![0.0; 5];
    for _ in 0..50 {
        let qa = unfolded(&mut rng);
        model.joint_positions(&qa, &mut q);
        // Start well off the answer so that the solver, not the guess, finds it.
        let closed = chain.close(&qa, [q[3] + 0.3, q[4] - 0.25]);
        for i in PASSIVE {
            assert!(wrap(closed[i] - q[i]).abs() < 1e-10, "{closed:?} vs {q:?}");
        }
        let a = chain.constraint_jacobian(&q);
        let sv = a.clone().svd(false, false).singular_values;
        let rank = sv.iter().filter(|s| **s > 1e-6).count();
        assert_eq!(rank, 2, "the planar loop removes two freedoms: {sv}");
        let psi = DMatrix::from_row_slice(5, 3, &chain.robot.coupling.psi.concat());
        assert!(
            (a * psi).amax() < 1e-8,
            "Psi leaves the null space of the constraint"
        );
    }
}

#[test]
fn actuated_model_matches_constrained_lagrangian() {
    let mut chain = Chain::new();
    let mut model = ActuatedModel::new(&chain.robot, &[]).unwrap();
    let mut rng = Rng::new(33);
    for _ in 0..30 {
        let qa = unfolded(&mut rng);
        let dqa = rng.vector(3, -1.5, 1.5);
        let tau_a = rng.vector(3, -5e3, 5e3);
        let mut q = vec![0.0; 5];
        model.joint_positions(&qa, &mut q);
        let q = chain.close(&qa, [q[3] + 0.1, q[4] + 0.1]);

        // Null-space projection of the tree with Psi from the constraint Jacobian.
        let psi = chain.null_space_psi(&q);
        let psi_rm = row_major(&psi);
        let qd = mat_vec(&psi_rm, &dqa);
        let curvature = chain.constraint_curvature(&q, &qd);
        let a = chain.constraint_jacobian(&q);
        let a_u = a.select_columns(&PASSIVE);
        let qdd_u = -(a_u.transpose() * &a_u)
            .lu()
            .solve(&(a_u.transpose() * &curvature))
            .unwrap();
        let psi_dot_dqa = [0.0, 0.0, 0.0, qdd_u[0], qdd_u[1]];
        let mut m = vec![0.0; 25];
        let mut h = vec![0.0; 5];
        chain.tree.mass_matrix(&q, &mut m);
        chain.tree.bias(&q, &qd, &mut h);
        let extra = mat_vec(&m, &psi_dot_dqa);
        let h_full: Vec<f64> = h.iter().zip(&extra).map(|(a, b)| a + b).collect();
        let m_a_ref = congruence(&m, &psi_rm, 5);
        let h_a_ref = transpose_mul(&psi_rm, &h_full);

        let (mut m_a, mut h_a) = (vec![0.0; 9], vec![0.0; 3]);
        model.mass_and_bias(&qa, &dqa, &mut m_a, &mut h_a);
        assert!(
            rel_diff(&m_a, &m_a_ref) < 1e-7,
            "M_A {m_a:?} vs {m_a_ref:?}"
        );
        assert!(
            rel_diff(&h_a, &h_a_ref) < 1e-6,
            "h_A {h_a:?} vs {h_a_ref:?}"
        );

        // Lagrange multipliers: [M A_r^T; A_r 0] [qdd; lambda] = [tau - h; -Adot_r qd], with
        // A_r the two independent constraint rows, against qdd_a = M_A^{-1} (tau_a - h_A).
        let svd = a.clone().svd(true, false);
        let u = svd.u.unwrap();
        let mut order: Vec<usize> = (0..3).collect();
        order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        let basis = u.select_columns(&order[..2]);
        let a_r = basis.transpose() * &a;
        let rhs_r = -(basis.transpose() * &curvature);
        let mut kkt = DMatrix::zeros(7, 7);
        kkt.view_mut((0, 0), (5, 5))
            .copy_from(&DMatrix::from_row_slice(5, 5, &m));
        kkt.view_mut((5, 0), (2, 5)).copy_from(&a_r);
        kkt.view_mut((0, 5), (5, 2)).copy_from(&a_r.transpose());
        let mut rhs = vec![0.0; 7];
        for i in 0..5 {
            let tau = if i < 3 { tau_a[i] } else { 0.0 };
            rhs[i] = tau - h[i];
        }
        rhs[5] = rhs_r[0];
        rhs[6] = rhs_r[1];
        let qdd = solve_dense(&row_major(&kkt), &rhs);
        let force: Vec<f64> = tau_a.iter().zip(&h_a).map(|(t, b)| t - b).collect();
        let qdd_a = solve_spd(&m_a, &force).unwrap();
        assert!(
            rel_diff(&qdd[..3], &qdd_a) < 1e-6,
            "{:?} vs {qdd_a:?}",
            &qdd[..3]
        );
    }
}
