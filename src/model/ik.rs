//! Inverse kinematics of the tool centre point, position-only or with orientation, in
//! actuated coordinates.

use super::actuated::ActuatedModel;
use super::coupling::CouplingMap;
use super::error::ModelError;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion};

use super::spatial::{vec3, Mat3};

/// Iteration budget; Newton steps converge in well under ten from a seed on the right branch.
const MAX_ITERATIONS: usize = 200;
/// Damping beyond which a step is too short to matter: the target is out of reach from here.
const MAX_DAMPING: f64 = 1e6;

#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Actuated coordinates, rad.
    pub qa: Vec<f64>,
    /// |tcp(qa) - target|, m.
    pub residual: f64,
    pub iterations: usize,
}

/// Solves tcp(q_a) = `target` from `seed` by damped least squares (Levenberg-Marquardt on the
/// analytic Jacobian J Psi), which is Newton's method near a regular solution and still makes
/// progress near singularities or when n_a != 3. The seed picks the branch: the result is the
/// solution the iteration reaches from it, not a choice among branches.
pub fn solve_ik<C: CouplingMap>(
    model: &mut ActuatedModel<C>,
    target: [f64; 3],
    seed: &[f64],
    tol: f64,
) -> Result<IkSolution, ModelError> {
    let na = model.n_actuated();
    check_inputs(na, target.iter().chain(seed), seed.len(), tol)?;
    let goal = vec3(target);
    let mut qa = seed.to_vec();
    let mut trial = qa.clone();
    let mut jac = vec![0.0; 3 * na];
    let mut error = goal - vec3(model.tcp_position(&qa));
    let mut damping = 1e-9;
    let mut iterations = 0;
    while error.norm() > tol && iterations < MAX_ITERATIONS && damping < MAX_DAMPING {
        iterations += 1;
        model.tcp_jacobian(&qa, &mut jac);
        let j = |r: usize, c: usize| jac[r * na + c];
        let jjt = Mat3::from_fn(|r, s| (0..na).map(|c| j(r, c) * j(s, c)).sum());
        let Some(y) = (jjt + Mat3::identity() * damping)
            .cholesky()
            .map(|c| c.solve(&error))
        else {
            damping *= 10.0;
            continue;
        };
        for (c, t) in trial.iter_mut().enumerate() {
            *t = qa[c] + (0..3).map(|r| j(r, c) * y[r]).sum::<f64>();
        }
        let trial_error = goal - vec3(model.tcp_position(&trial));
        if trial_error.norm() < error.norm() {
            qa.copy_from_slice(&trial);
            error = trial_error;
            damping = (damping * 0.1).max(1e-12);
        } else {
            damping *= 10.0;
        }
    }
    finish(qa, error.norm(), tol, target, iterations)
}

/// Solves for a TCP pose: position `target` and, when given, the orientation `rotation`
/// (row-major, TCP link frame to world) from `seed`, by the same damped least squares as
/// [`solve_ik`] on the stacked 6-row error (position, m; rotation vector of
/// R_target R(q_a)^T, rad) and Jacobian (linear rows J Psi, angular rows J_w Psi). Without a
/// rotation this is [`solve_ik`] itself. Converged when both errors are within `tol`; the
/// residual reported is the larger of the two.
pub fn solve_pose_ik<C: CouplingMap>(
    model: &mut ActuatedModel<C>,
    target: [f64; 3],
    rotation: Option<[[f64; 3]; 3]>,
    seed: &[f64],
    tol: f64,
) -> Result<IkSolution, ModelError> {
    let Some(rotation) = rotation else {
        return solve_ik(model, target, seed, tol);
    };
    let na = model.n_actuated();
    let numbers = target.iter().chain(seed).chain(rotation.iter().flatten());
    check_inputs(na, numbers, seed.len(), tol)?;
    let goal = Matrix3::from_fn(|r, c| rotation[r][c]);
    let mut qa = seed.to_vec();
    let mut trial = qa.clone();
    let mut lin = vec![0.0; 3 * na];
    let mut ang = vec![0.0; 3 * na];
    let mut error = pose_error(model, target, &goal, &qa);
    let mut damping = 1e-9;
    let mut iterations = 0;
    while size(&error) > tol && iterations < MAX_ITERATIONS && damping < MAX_DAMPING {
        iterations += 1;
        model.tcp_jacobian(&qa, &mut lin);
        model.tcp_angular_jacobian(&qa, &mut ang);
        let j = DMatrix::from_fn(6, na, |r, c| {
            if r < 3 {
                lin[r * na + c]
            } else {
                ang[(r - 3) * na + c]
            }
        });
        let jjt = &j * j.transpose() + DMatrix::identity(6, 6) * damping;
        let Some(y) = jjt.cholesky().map(|c| c.solve(&error)) else {
            damping *= 10.0;
            continue;
        };
        let step = j.transpose() * y;
        for (c, t) in trial.iter_mut().enumerate() {
            *t = qa[c] + step[c];
        }
        let trial_error = pose_error(model, target, &goal, &trial);
        if trial_error.norm() < error.norm() {
            qa.copy_from_slice(&trial);
            error = trial_error;
            damping = (damping * 0.1).max(1e-12);
        } else {
            damping *= 10.0;
        }
    }
    finish(qa, size(&error), tol, target, iterations)
}

/// (target - tcp(q_a), log(R_target R(q_a)^T)) as one 6-vector.
fn pose_error<C: CouplingMap>(
    model: &mut ActuatedModel<C>,
    target: [f64; 3],
    goal: &Matrix3<f64>,
    qa: &[f64],
) -> DVector<f64> {
    let p = model.tcp_position(qa);
    let r = model.tcp_rotation(qa);
    let now = Matrix3::from_fn(|i, j| r[i][j]);
    let turn = Rotation3::from_matrix_unchecked(goal * now.transpose());
    let w = UnitQuaternion::from_rotation_matrix(&turn).scaled_axis();
    DVector::from_iterator(6, (0..3).map(|i| target[i] - p[i]).chain(w.iter().copied()))
}

/// The larger of the position (m) and orientation (rad) errors.
fn size(e: &DVector<f64>) -> f64 {
    let p = e.rows(0, 3).norm();
    let w = e.rows(3, 3).norm();
    p.max(w)
}

/// The solution when the residual is within `tol`, else the error naming how near it came.
fn finish(
    qa: Vec<f64>,
    residual: f64,
    tol: f64,
    target: [f64; 3],
    iterations: usize,
) -> Result<IkSolution, ModelError> {
    if residual <= tol {
        return Ok(IkSolution {
            qa,
            residual,
            iterations,
        });
    }
    Err(ModelError::IkNotConverged {
        target,
        tol,
        residual,
        iterations,
        qa,
    })
}

/// What both solvers refuse before iterating: a seed of the wrong length, a number of the
/// target or seed that is not finite, a tolerance that is not positive.
fn check_inputs<'a>(
    na: usize,
    mut numbers: impl Iterator<Item = &'a f64>,
    seed_len: usize,
    tol: f64,
) -> Result<(), ModelError> {
    if seed_len != na {
        return Err(ModelError::Length {
            what: "inverse kinematics seed".to_string(),
            expected: na,
            got: seed_len,
        });
    }
    if let Some(&value) = numbers.find(|x| !x.is_finite()) {
        return Err(ModelError::NotFinite {
            what: "inverse kinematics target or seed".to_string(),
            value,
        });
    }
    if !(tol.is_finite() && tol > 0.0) {
        return Err(ModelError::IkTolerance { tol });
    }
    Ok(())
}
