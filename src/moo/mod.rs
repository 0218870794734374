//! A generic multi-objective optimizer: NSGA-II (Deb, Pratap, Agarwal and Meyarivan, "A fast
//! and elitist multiobjective genetic algorithm: NSGA-II", IEEE TEC 6(2), 2002) for
//! mixed-integer problems, with exact hypervolume and resumable checkpoints.
//!
//! It knows nothing of motors or robots: a caller implements [`Problem`], builds an
//! [`Nsga2`] with a [`Config`], and calls [`Nsga2::step`] or [`Nsga2::run`]; a
//! [`Checkpoint`] taken between generations resumes the run bit for bit.
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use servopt::moo::testproblems::{Zdt, ZdtShape};
//! use servopt::moo::{Config, GenerationReport, Nsga2, Stop};
//!
//! let problem = Zdt::standard(ZdtShape::Zdt1);
//! let config = Config { generations: 20, seed: 1, threads: 1, ..Config::default() };
//! let mut nsga2 = Nsga2::new(&problem, config)?;
//! let mut best = 0.0;
//! let mut observer = |r: &GenerationReport| best = r.hypervolume;
//! assert_eq!(nsga2.run(&mut observer, &AtomicBool::new(false))?, Stop::Completed);
//! assert!(best > 0.0);
//! # Ok::<(), servopt::moo::MooError>(())
//! ```

pub mod checkpoint;
pub mod config;
mod encoding;
pub mod engine;
pub mod error;
pub mod executor;
mod fingerprint;
pub mod hypervolume;
mod operators;
pub mod problem;
mod ranking;
mod staircase;
pub mod testproblems;

pub use checkpoint::{setup_hash, Checkpoint, RngState};
pub use config::{Bounds, Config};
pub use engine::{
    Design, GenerationReport, Individual, Nsga2, Observer, Progress, Stop, LEAST_INFEASIBLE_SHOWN,
    NON_FINITE_PENALTY,
};
pub use error::MooError;
pub use executor::{Costed, EvaluateFn, Executor, Local};
pub use hypervolume::{front_bounds, hypervolume, normalized_hypervolume, REFERENCE};
pub use problem::{Evaluation, Problem, VarKind, Variable};
