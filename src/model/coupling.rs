//! The map from actuated coordinates to all joint coordinates, q = Q(q_a) (eqs. 7-10).

use crate::scenario::Coupling;

use super::error::ModelError;

/// q = Q(q_a) with its Jacobian Psi (eq. 10) and the velocity product Psi_dot qdot_a (eq. 9).
///
/// Matrices are row-major `n_joints x n_actuated`. A configuration-dependent map (a closed
/// chain solved in closed form, say) implements this trait; [`AffineCoupling`] is the constant
/// Psi of the paper's anthropomorphic arms, for which Psi_dot = 0 and C_0 of eq. (16) vanishes.
pub trait CouplingMap {
    fn n_joints(&self) -> usize;
    fn n_actuated(&self) -> usize;
    /// q = Q(q_a), eq. (7).
    fn joint_positions(&self, qa: &[f64], q: &mut [f64]);
    /// Psi(q_a), eq. (10).
    fn jacobian(&self, qa: &[f64], psi: &mut [f64]);
    /// Psi_dot(q_a, qdot_a) qdot_a, the velocity term of eq. (9) behind C_0 of eq. (16).
    fn jacobian_rate(&self, qa: &[f64], dqa: &[f64], out: &mut [f64]);
    /// True when Psi does not depend on q_a (so Psi_dot = 0): the dynamics then take Psi
    /// once instead of at every call.
    fn is_constant(&self) -> bool {
        false
    }
}

/// q = Psi q_a + offset with constant Psi.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineCoupling {
    n: usize,
    na: usize,
    psi: Vec<f64>,
    offset: Vec<f64>,
}

impl AffineCoupling {
    /// Checks the scenario's coupling against the `n` revolute joints of the tree.
    pub fn new(coupling: &Coupling, n: usize) -> Result<Self, ModelError> {
        let na = coupling.actuated.len();
        let shape = |what: &str, got, expected| {
            if got == expected {
                Ok(())
            } else {
                Err(ModelError::CouplingShape {
                    what: what.to_string(),
                    got,
                    expected,
                })
            }
        };
        shape("the number of Psi rows", coupling.psi.len(), n)?;
        shape("the number of offsets", coupling.offset.len(), n)?;
        for (i, row) in coupling.psi.iter().enumerate() {
            shape(&format!("the length of Psi row {i}"), row.len(), na)?;
        }
        let psi: Vec<f64> = coupling.psi.iter().flatten().copied().collect();
        let values = psi.iter().map(|v| ("Psi", *v));
        let offsets = coupling.offset.iter().map(|v| ("offset", *v));
        if let Some((what, value)) = values.chain(offsets).find(|(_, v)| !v.is_finite()) {
            return Err(ModelError::NotFinite {
                what: format!("coupling {what}"),
                value,
            });
        }
        Ok(AffineCoupling {
            n,
            na,
            psi,
            offset: coupling.offset.clone(),
        })
    }
}

impl CouplingMap for AffineCoupling {
    fn n_joints(&self) -> usize {
        self.n
    }

    fn n_actuated(&self) -> usize {
        self.na
    }

    fn joint_positions(&self, qa: &[f64], q: &mut [f64]) {
        for ((qi, row), off) in q
            .iter_mut()
            .zip(self.psi.chunks_exact(self.na))
            .zip(&self.offset)
        {
            *qi = off + row.iter().zip(qa).map(|(p, x)| p * x).sum::<f64>();
        }
    }

    fn jacobian(&self, _qa: &[f64], psi: &mut [f64]) {
        psi.copy_from_slice(&self.psi);
    }

    fn jacobian_rate(&self, _qa: &[f64], _dqa: &[f64], out: &mut [f64]) {
        out.fill(0.0);
    }

    fn is_constant(&self) -> bool {
        true
    }
}
