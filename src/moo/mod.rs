//! A generic multi-objective optimizer: NSGA-II (Deb, Pratap, Agarwal and Meyarivan, "A fast
//! and elitist multiobjective genetic algorithm: NSGA-II", IEEE TEC 6(2), 2002) for
//! mixed-integer problems, with exact hypervolume and resumable checkpoints.
//!
//! It knows nothing of motors or robots: a caller implements [`Problem`], builds an
//! [`Nsga2`] with a [`Config`], and calls [`Nsga2::step`] or [`Nsga2::run`].

pub mod checkpoint;
pub mod config;
mod encoding;
pub mod engine;
pub mod error;
pub mod hypervolume;
mod operators;
pub mod problem;
mod ranking;
mod staircase;
pub mod testproblems;

pub use checkpoint::{setup_hash, Checkpoint, RngState};
pub use config::{Bounds, Config};
pub use engine::{
    Design, GenerationReport, Individual, Nsga2, Observer, Stop, LEAST_INFEASIBLE_SHOWN,
    NON_FINITE_PENALTY,
};
pub use error::MooError;
pub use hypervolume::{front_bounds, hypervolume, normalized_hypervolume, REFERENCE};
pub use problem::{Evaluation, Problem, VarKind, Variable};
