//! Inverse kinematics of the tool centre point position in actuated coordinates.

use super::actuated::ActuatedModel;
use super::coupling::CouplingMap;
use super::error::ModelError;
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
    if seed.len() != na {
        return Err(ModelError::Length {
            what: "inverse kinematics seed".to_string(),
            expected: na,
            got: seed.len(),
        });
    }
    if let Some(&value) = target.iter().chain(seed).find(|x| !x.is_finite()) {
        return Err(ModelError::NotFinite {
            what: "inverse kinematics target or seed".to_string(),
            value,
        });
    }
    if !(tol.is_finite() && tol > 0.0) {
        return Err(ModelError::IkTolerance { tol });
    }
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
    let residual = error.norm();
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
