//! The design layer: decision vector, objectives, constraints and margins.

pub mod cases;
pub mod constraints;
pub mod decision;
pub mod evaluate;
pub mod file;
pub mod front;
pub mod preflight;
pub mod problem;
pub mod run_dir;

pub use constraints::{Constraint, Margin};
pub use decision::Design;
pub use evaluate::{DesignError, Evaluator, Objectives, Outcome};
