//! servopt: concurrent selection and field-oriented-control tuning of AC servomotors for the
//! powertrain of industrial robots, after Padilla-Garcia et al. (the "paper").
//!
//! Layers, each knowing only the ones above it in this list:
//! - [`scenario`]: files, validation and the motor catalog, converted to SI at load;
//! - [`model`]: rigid-body dynamics, powertrain, PMSM and control laws;
//! - [`sim`]: integration of the closed loop, signals and metrics;
//! - [`design`]: the decision vector, objectives, constraints and margins;
//! - [`moo`]: a generic NSGA-II and hypervolume, knowing nothing of motors;
//! - [`tui`] and [`cli`]: the user-facing shells;
//! - `cluster` (feature `mpi`): one search over MPI ranks, for any [`moo::Problem`].
//!
//! [`util`] (atomic output files, number formatting) knows none of them, so any layer may use it.

pub mod cli;
#[cfg(feature = "mpi")]
pub mod cluster;
pub mod design;
pub mod model;
pub mod moo;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod tui;
pub mod util;
