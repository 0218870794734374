//! The problem side of the engine: what a caller implements, kept apart from the solver
//! (as in argmin) so that the same problem can be run with other settings or solvers.

use serde::{Deserialize, Serialize};

/// Whether a decision variable is continuous, takes whole values only, or names one of a
/// list of choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum VarKind {
    Real,
    /// A whole number searched as a relaxed real: SBX between 5 and 20 may give 12, so use
    /// it where 12 lies between 5 and 20 in meaning.
    Integer,
    /// One of `hi + 1` choices `0..=hi` (`lo` is 0), with operators of its own: crossover
    /// gives each child one parent's value, mutation picks another choice. Never rounded
    /// from a relaxed real, so a child is never a choice that neither parent made.
    Categorical,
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
    /// For a categorical variable: the index order is a physical order (neighbours are
    /// similar choices), so mutation steps to a neighbour instead of resampling. Left out of
    /// the serialization when false, so that setup hashes of earlier runs do not change.
    #[serde(default, skip_serializing_if = "is_false")]
    pub ordered: bool,
    /// For an ordered categorical variable: the value each index decodes to, when the
    /// physical order is not the order of the values (choice `order[i]` sits at index `i`).
    /// Empty: index `i` is value `i`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub order: Vec<usize>,
}

fn is_false(b: &bool) -> bool {
    !*b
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

    /// A choice among `count` options, named by the indexes `0..count`. Unordered: mutation
    /// resamples uniformly; see [`Variable::ordered`].
    pub fn categorical(name: &str, count: usize) -> Self {
        Self::new(name, VarKind::Categorical, 0.0, count as f64 - 1.0)
    }

    /// The same categorical variable, its index order declared physical (say, motors sorted
    /// by rated torque): mutation then moves to an adjacent index.
    pub fn ordered(mut self) -> Self {
        self.ordered = true;
        self
    }

    /// The same categorical variable, ordered by a physical key the problem knows: `order`
    /// lists the choices `0..count` from one end of that order to the other (say, motor
    /// catalog positions by rated torque). The operators walk the order; the problem still
    /// receives the choice itself.
    pub fn ordered_by(mut self, order: Vec<usize>) -> Self {
        self.ordered = true;
        self.order = order;
        self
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
            ordered: false,
            order: Vec::new(),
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
    /// An opaque tag the problem may attach (say, which of its scenarios governs the
    /// result): the engine stores it with the design, checkpoints and ships it, and never
    /// reads it, so it cannot steer the search. 0 when the problem has nothing to say; left
    /// out of the serialization then, so that files written before it existed read the same.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub label: u32,
}

/// Serde's test for leaving a [`Evaluation::label`] (or a design's) out.
pub(crate) fn is_zero(v: &u32) -> bool {
    *v == 0
}

impl Evaluation {
    /// An evaluation without a label.
    pub fn new(objectives: Vec<f64>, constraints: Vec<f64>) -> Self {
        Self {
            objectives,
            constraints,
            label: 0,
        }
    }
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
