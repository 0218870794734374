//! The problem side of the engine: what a caller implements, kept apart from the solver
//! (as in argmin) so that the same problem can be run with other settings or solvers.

use serde::{Deserialize, Serialize};

/// Whether a decision variable is continuous or takes whole values only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum VarKind {
    Real,
    Integer,
}

/// One decision variable with its bounds in the problem's own units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    pub name: String,
    pub kind: VarKind,
    pub lo: f64,
    pub hi: f64,
    /// Search in log10 space: for quantities spanning decades (gains, inertias), so that
    /// the operators' step sizes are relative rather than absolute. Needs `lo > 0`.
    pub log_scale: bool,
}

impl Variable {
    /// A continuous variable searched on a linear scale.
    pub fn real(name: &str, lo: f64, hi: f64) -> Self {
        Self::new(name, VarKind::Real, lo, hi)
    }

    /// A whole-valued variable searched on a linear scale.
    pub fn integer(name: &str, lo: f64, hi: f64) -> Self {
        Self::new(name, VarKind::Integer, lo, hi)
    }

    /// The same variable, searched in log10 space.
    pub fn log(mut self) -> Self {
        self.log_scale = true;
        self
    }

    fn new(name: &str, kind: VarKind, lo: f64, hi: f64) -> Self {
        Self {
            name: name.to_string(),
            kind,
            lo,
            hi,
            log_scale: false,
        }
    }
}

/// What a problem returns for one decision vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Values to minimize.
    pub objectives: Vec<f64>,
    /// Margins: `c >= 0` is satisfied, `c < 0` violated by `-c`.
    pub constraints: Vec<f64>,
}

/// A multi-objective minimization problem.
///
/// `Sync` because offspring are evaluated in parallel; `evaluate` must be a pure function
/// of `x` for runs to be reproducible.
pub trait Problem: Sync {
    fn variables(&self) -> &[Variable];
    fn n_objectives(&self) -> usize;
    fn n_constraints(&self) -> usize;
    /// `x` is in the problem's own units: integers already rounded, log-scale already decoded.
    /// Non-finite objectives or constraints are tolerated: the engine counts them as a large
    /// violation, so such designs lose to every finite one.
    fn evaluate(&self, x: &[f64]) -> Evaluation;
    /// What `evaluate` depends on beyond `x`, as an opaque fingerprint (the hash of the data
    /// it reads, say): a checkpoint resumes only under the same one. Empty by default.
    fn identity(&self) -> String {
        String::new()
    }
}
