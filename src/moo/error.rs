//! Errors of the multi-objective engine.

use std::path::PathBuf;

/// Everything that can go wrong in `moo`: bad settings or problem definitions, a problem that
/// answers with the wrong shape, and checkpoint I/O.
#[derive(Debug, thiserror::Error)]
pub enum MooError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("invalid variable `{name}`: {reason}")]
    Variable { name: String, reason: String },
    #[error("invalid problem: {0}")]
    Problem(String),
    #[error(
        "the problem returned {objectives} objectives and {constraints} constraints, \
         expected {expected_objectives} and {expected_constraints}"
    )]
    EvaluationShape {
        objectives: usize,
        constraints: usize,
        expected_objectives: usize,
        expected_constraints: usize,
    },
    #[error("points must have {expected} coordinates, one has {found}")]
    Dimension { expected: usize, found: usize },
    #[error("cannot build the evaluation thread pool: {0}")]
    ThreadPool(String),
    // `reason`, not `source`: the message already carries it, and a `source` would make
    // error chains print it twice.
    #[error("checkpoint {path}: {reason}")]
    Io {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("checkpoint is not valid JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error(
        "checkpoint was written for another problem or configuration \
         (checkpoint hash {found}, this run {expected}); start a new run or restore the original settings"
    )]
    CheckpointMismatch { expected: String, found: String },
    #[error("checkpoint is inconsistent: {0}")]
    CheckpointCorrupt(String),
    /// The executor running the evaluations failed (a lost worker process, say).
    #[error("{0}")]
    Executor(String),
}
