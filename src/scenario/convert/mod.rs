//! File types -> SI types (with validation), and back (for export and round trips).
//!
//! This is the only place where units change: rpm -> rad/s, mH -> H, kW -> W,
//! V/krpm -> V s/rad, poles -> pole pairs, and the catalog's current convention -> the
//! factor that turns I_N and I_max into dq amplitudes (eqs. 23, 60-61).
//! Import validates as it converts; export is its inverse up to rounding.

mod cases;
mod catalog;
mod export;
mod import;
mod reducers;
mod robot;
mod task;

pub(crate) use catalog::catalog_from_file;
pub use catalog::catalog_to_file;
pub use export::scenario_to_file;
pub(crate) use import::{scenario_from_file, Provenance};
pub(crate) use reducers::reducer_catalog_from_file;
pub use reducers::{chosen as chosen_reducer, glob_matches};
pub(crate) use robot::resolve_motor_lists;
pub(crate) use task::task_from_file;

/// rad/s per rpm.
const RAD_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;
/// rad/s per krpm, the speed unit of the catalog's K_e.
const RAD_S_PER_KRPM: f64 = 1000.0 * RAD_S_PER_RPM;
const H_PER_MH: f64 = 1e-3;
const W_PER_KW: f64 = 1e3;
/// Parent name of a link attached to the ground.
pub const WORLD: &str = "world";
