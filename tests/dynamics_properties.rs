//! Structural properties of eq. (1) on the Nachi tree at random states, each checked against a
//! computation that does not share code with the recursion it tests.

mod dynamics_common;

use dynamics_common::{congruence, mat_vec, nachi_robot, rel_diff, solve_spd, transpose_mul, Rng};
use nalgebra::{DMatrix, Matrix3, Vector3};
use servopt::model::{ActuatedModel, TreeModel};
use servopt::scenario::{JointKind, Robot};

const STATES: usize = 50;

fn tree() -> (Robot, TreeModel) {
    let robot = nachi_robot();
    let model = TreeModel::new(&robot, &[]).unwrap();
    (robot, model)
}

fn mass_matrix(model: &mut TreeModel, q: &[f64]) -> Vec<f64> {
    let n = model.dof();
    let mut m = vec![0.0; n * n];
    model.mass_matrix(q, &mut m);
    m
}

fn coriolis(model: &mut TreeModel, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; q.len()];
    model.coriolis(q, qd, &mut c);
    c
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let (_, mut model) = tree();
    let mut actuated = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let mut rng = Rng::new(1);
    for _ in 0..STATES {
        let q = rng.vector(5, -3.2, 3.2);
        let m = mass_matrix(&mut model, &q);
        let qa = rng.vector(3, -3.2, 3.2);
        let mut m_a = vec![0.0; 9];
        let mut h_a = vec![0.0; 3];
        actuated.mass_and_bias(&qa, &[0.0; 3], &mut m_a, &mut h_a);
        for (mat, n) in [(&m, 5), (&m_a, 3)] {
            let a = DMatrix::from_row_slice(n, n, mat);
            assert!(
                (&a - a.transpose()).amax() <= 1e-12 * a.amax(),
                "asymmetric {a}"
            );
            let min = a.clone().symmetric_eigenvalues().min();
            assert!(min > 1e-3, "not positive definite at q = {q:?}: {a}");
        }
    }
}

/// Eq. (66) with (67): M = sum_i Jv_ci^T m_i Jv_ci + Jw_i^T R_i I_i R_i^T Jw_i, from the
/// link poses alone, with Jacobian columns z_j x (O_ci - o_j) and z_j.
fn jacobian_mass_matrix(robot: &Robot, model: &mut TreeModel, q: &[f64]) -> Vec<f64> {
    let n = model.dof();
    let coordinate: Vec<Option<usize>> = robot
        .links
        .iter()
        .scan(0, |count, l| {
            let c = (l.joint.kind == JointKind::Revolute).then_some(*count);
            *count += c.is_some() as usize;
            Some(c)
        })
        .collect();
    let world = |model: &mut TreeModel, k: usize| {
        let p = model.link_pose(q, k);
        let r = Matrix3::from_fn(|i, j| p.rotation[i][j]);
        (r, Vector3::from(p.translation))
    };
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (k, link) in robot.links.iter().enumerate() {
        let (rot, pos) = world(model, k);
        let com = pos + rot * Vector3::from(link.inertial.com);
        let inertia = rot * Matrix3::from_fn(|i, j| link.inertial.inertia[i][j]) * rot.transpose();
        let mut jv = DMatrix::<f64>::zeros(3, n);
        let mut jw = DMatrix::<f64>::zeros(3, n);
        let mut ancestor = Some(k);
        while let Some(a) = ancestor {
            if let Some(j) = coordinate[a] {
                let (ra, oa) = world(model, a);
                let z = ra * Vector3::from(robot.links[a].joint.axis);
                jv.set_column(j, &z.cross(&(com - oa)));
                jw.set_column(j, &z);
            }
            ancestor = robot.links[a].parent;
        }
        let i = DMatrix::from_fn(3, 3, |r, c| inertia[(r, c)]);
        m += jv.transpose() * &jv * link.inertial.mass + jw.transpose() * i * &jw;
    }
    m.transpose().as_slice().to_vec()
}

#[test]
fn crba_matches_jacobian_form_of_eq_66() {
    let (robot, mut model) = tree();
    let mut rng = Rng::new(2);
    for _ in 0..STATES {
        let q = rng.vector(5, -3.2, 3.2);
        let crba = mass_matrix(&mut model, &q);
        let reference = jacobian_mass_matrix(&robot, &mut model, &q);
        assert!(
            rel_diff(&crba, &reference) < 1e-12,
            "{crba:?}\n{reference:?}"
        );
    }
}

/// dM/dq_i by central differences, row-major n x n per i.
fn mass_matrix_partials(model: &mut TreeModel, q: &[f64], eps: f64) -> Vec<Vec<f64>> {
    (0..q.len())
        .map(|i| {
            let mut up = q.to_vec();
            let mut down = q.to_vec();
            up[i] += eps;
            down[i] -= eps;
            let a = mass_matrix(model, &up);
            let b = mass_matrix(model, &down);
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y) / (2.0 * eps))
                .collect()
        })
        .collect()
}

/// Columns of C(q, qd) from the RNEA: C qd is a quadratic form in qd, so polarisation gives
/// C(q, qd) e_j = (b(qd + e_j) - b(qd - e_j)) / 4 exactly, b(v) = C(q, v) v.
fn coriolis_matrix(model: &mut TreeModel, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let n = q.len();
    let mut c = vec![0.0; n * n];
    for j in 0..n {
        let mut up = qd.to_vec();
        let mut down = qd.to_vec();
        up[j] += 1.0;
        down[j] -= 1.0;
        let a = coriolis(model, q, &up);
        let b = coriolis(model, q, &down);
        for k in 0..n {
            c[k * n + j] = (a[k] - b[k]) / 4.0;
        }
    }
    c
}

#[test]
fn coriolis_matrix_is_christoffel_and_mdot_minus_2c_is_skew() {
    let (_, mut model) = tree();
    let mut rng = Rng::new(3);
    let eps = 1e-5;
    let n = 5;
    for _ in 0..STATES {
        let q = rng.vector(n, -3.2, 3.2);
        let qd = rng.vector(n, -2.0, 2.0);
        let c = coriolis_matrix(&mut model, &q, &qd);
        let dm = mass_matrix_partials(&mut model, &q, eps);
        // Christoffel symbols of the first kind (Spong et al.), from dM/dq alone.
        let mut christoffel = vec![0.0; n * n];
        let mut mdot = vec![0.0; n * n];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let gamma = 0.5 * (dm[i][k * n + j] + dm[j][k * n + i] - dm[k][i * n + j]);
                    christoffel[k * n + j] += gamma * qd[i];
                    mdot[k * n + j] += dm[i][k * n + j] * qd[i];
                }
            }
        }
        assert!(rel_diff(&c, &christoffel) < 1e-7, "{c:?}\n{christoffel:?}");
        let scale = 1.0 + mdot.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for k in 0..n {
            for j in 0..n {
                let nkj = mdot[k * n + j] - 2.0 * c[k * n + j];
                let njk = mdot[j * n + k] - 2.0 * c[j * n + k];
                assert!((nkj + njk).abs() < 1e-7 * scale, "N not skew at ({k},{j})");
            }
        }
    }
}

#[test]
fn gravity_is_gradient_of_potential_energy() {
    let (_, mut model) = tree();
    let mut actuated = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let mut rng = Rng::new(4);
    let eps = 1e-6;
    for _ in 0..STATES {
        for (n, tree_side) in [(5, true), (3, false)] {
            let q = rng.vector(n, -3.2, 3.2);
            let mut g = vec![0.0; n];
            let mut potential = |x: &[f64]| {
                if tree_side {
                    model.potential_energy(x)
                } else {
                    actuated.potential_energy(x)
                }
            };
            let numeric: Vec<f64> = (0..n)
                .map(|i| {
                    let mut up = q.clone();
                    let mut down = q.clone();
                    up[i] += eps;
                    down[i] -= eps;
                    (potential(&up) - potential(&down)) / (2.0 * eps)
                })
                .collect();
            if tree_side {
                model.gravity(&q, &mut g);
            } else {
                actuated.gravity(&q, &mut g);
            }
            assert!(rel_diff(&g, &numeric) < 1e-8, "{g:?}\n{numeric:?}");
        }
    }
}

#[test]
fn rnea_equals_mass_matrix_times_qdd_plus_bias() {
    let (_, mut model) = tree();
    let mut rng = Rng::new(5);
    for _ in 0..STATES {
        let q = rng.vector(5, -3.2, 3.2);
        let qd = rng.vector(5, -2.0, 2.0);
        let qdd = rng.vector(5, -5.0, 5.0);
        let m = mass_matrix(&mut model, &q);
        let (mut g, mut h, mut tau) = (vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]);
        model.gravity(&q, &mut g);
        model.bias(&q, &qd, &mut h);
        let c = coriolis(&mut model, &q, &qd);
        model.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        let expected: Vec<f64> = mat_vec(&m, &qdd)
            .iter()
            .zip(&h)
            .map(|(a, b)| a + b)
            .collect();
        assert!(rel_diff(&tau, &expected) < 1e-12);
        let c_plus_g: Vec<f64> = c.iter().zip(&g).map(|(a, b)| a + b).collect();
        assert!(rel_diff(&h, &c_plus_g) < 1e-12);
        // The kinetic energy, summed body by body, agrees with 1/2 qd^T M qd.
        let quadratic = 0.5
            * qd.iter()
                .zip(mat_vec(&m, &qd))
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let kinetic = model.kinetic_energy(&q, &qd);
        assert!((kinetic - quadratic).abs() < 1e-12 * quadratic);
    }
}

/// The paper's coupling and a dense random one with n_a = 4 (no zeros to skip).
fn couplings() -> Vec<Robot> {
    let mut rng = Rng::new(7);
    let mut dense = nachi_robot();
    dense.coupling.actuated = (0..4).map(|k| format!("a{k}")).collect();
    dense.coupling.psi = (0..5).map(|_| rng.vector(4, -1.5, 1.5)).collect();
    dense.coupling.offset = rng.vector(5, -1.0, 1.0);
    vec![nachi_robot(), dense]
}

#[test]
fn actuated_model_is_the_psi_projection_of_the_tree() {
    let (_, mut model) = tree();
    let mut rng = Rng::new(6);
    for robot in couplings() {
        let mut actuated = ActuatedModel::new(&robot, &[]).unwrap();
        let na = actuated.n_actuated();
        let psi: Vec<f64> = robot.coupling.psi.iter().flatten().copied().collect();
        for _ in 0..STATES {
            let qa = rng.vector(na, -3.2, 3.2);
            let dqa = rng.vector(na, -2.0, 2.0);
            let ddqa = rng.vector(na, -5.0, 5.0);
            let q: Vec<f64> = mat_vec(&psi, &qa)
                .iter()
                .zip(&robot.coupling.offset)
                .map(|(a, b)| a + b)
                .collect();
            let qd = mat_vec(&psi, &dqa);
            let qdd = mat_vec(&psi, &ddqa);
            let m = mass_matrix(&mut model, &q);
            let mut h = vec![0.0; 5];
            model.bias(&q, &qd, &mut h);
            let mut tau = vec![0.0; 5];
            model.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            let (mut m_a, mut h_a, mut tau_a) = (vec![0.0; na * na], vec![0.0; na], vec![0.0; na]);
            actuated.mass_and_bias(&qa, &dqa, &mut m_a, &mut h_a);
            actuated.inverse_dynamics(&qa, &dqa, &ddqa, &mut tau_a);
            assert!(rel_diff(&m_a, &congruence(&m, &psi, 5)) < 1e-12);
            assert!(rel_diff(&h_a, &transpose_mul(&psi, &h)) < 1e-12);
            assert!(rel_diff(&tau_a, &transpose_mul(&psi, &tau)) < 1e-12);
            // Eq. (12) closes: tau_a = M_A qdd_a + h_A, and M_A is invertible through it.
            let lhs: Vec<f64> = mat_vec(&m_a, &ddqa)
                .iter()
                .zip(&h_a)
                .map(|(a, b)| a + b)
                .collect();
            assert!(rel_diff(&tau_a, &lhs) < 1e-12);
            let rhs: Vec<f64> = tau_a.iter().zip(&h_a).map(|(a, b)| a - b).collect();
            assert!(rel_diff(&solve_spd(&m_a, &rhs).unwrap(), &ddqa) < 1e-8);
        }
    }
}

/// The model keeps work buffers between calls; whatever came before (the same q again, or a
/// call that skipped the inertias), every call must equal a fresh model's, bit for bit.
#[test]
fn calls_at_a_repeated_position_equal_a_fresh_models() {
    let robot = nachi_robot();
    let mut warm = ActuatedModel::new(&robot, &[]).unwrap();
    let mut rng = Rng::new(11);
    let (q1, q2) = (rng.vector(3, -1.0, 1.0), rng.vector(3, -1.0, 1.0));
    let (w1, w2) = ([0.3, -0.2, 0.5], [-0.7, 0.1, 0.4]);
    let eval = |model: &mut ActuatedModel, q: &[f64], w: &[f64]| {
        let (mut m, mut h) = (vec![0.0; 9], vec![0.0; 3]);
        model.mass_and_bias(q, w, &mut m, &mut h);
        (m, h)
    };
    let fresh = |q: &[f64], w: &[f64]| eval(&mut ActuatedModel::new(&robot, &[]).unwrap(), q, w);
    warm.potential_energy(&q1); // poses without inertias at q1
    for (q, w) in [(&q1, &w1), (&q1, &w2), (&q2, &w2), (&q1, &w1), (&q1, &w1)] {
        assert_eq!(eval(&mut warm, q, w), fresh(q, w), "at q {q:?}, qdot {w:?}");
    }
    let mut g_warm = vec![0.0; 3];
    warm.gravity(&q1, &mut g_warm);
    let mut g_fresh = vec![0.0; 3];
    ActuatedModel::new(&robot, &[])
        .unwrap()
        .gravity(&q1, &mut g_fresh);
    assert_eq!(g_warm, g_fresh);
}

/// The waist turns the whole arm about the vertical: M_A and h_A do not depend on q_1, and
/// the model says so. With gravity tilted off its axis the waist is no longer cyclic.
#[test]
fn waist_is_a_cyclic_coordinate_only_under_vertical_gravity() {
    let robot = nachi_robot();
    let mut actuated = ActuatedModel::new(&robot, &[]).unwrap();
    assert_eq!(actuated.cyclic_coordinates(), vec![0]);
    let mut rng = Rng::new(7);
    let at = |model: &mut ActuatedModel, q: &[f64], w: &[f64]| {
        let (mut m, mut h) = (vec![0.0; 9], vec![0.0; 3]);
        model.mass_and_bias(q, w, &mut m, &mut h);
        (m, h)
    };
    for _ in 0..STATES {
        let (q, w) = (rng.vector(3, -3.2, 3.2), rng.vector(3, -2.0, 2.0));
        let mut turned = q.clone();
        turned[0] += rng.vector(1, -3.0, 3.0)[0];
        let (m0, h0) = at(&mut actuated, &q, &w);
        let (m1, h1) = at(&mut actuated, &turned, &w);
        assert!(rel_diff(&m0, &m1) < 1e-12, "M_A moved with the waist");
        assert!(rel_diff(&h0, &h1) < 1e-12, "h_A moved with the waist");
    }
    let mut tilted = robot.clone();
    tilted.gravity = [1.0, 0.0, -9.81];
    let mut actuated = ActuatedModel::new(&tilted, &[]).unwrap();
    assert!(actuated.cyclic_coordinates().is_empty());
    let q = [0.2, 0.4, -0.3];
    let (_, h0) = at(&mut actuated, &q, &[0.0; 3]);
    let (_, h1) = at(&mut actuated, &[1.2, 0.4, -0.3], &[0.0; 3]);
    assert!(rel_diff(&h0, &h1) > 1e-3, "tilted gravity pulls the waist");
}
