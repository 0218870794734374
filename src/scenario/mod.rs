//! Scenario and catalog files: parsing, validation and conversion to SI.

pub mod types;
pub use types::*;
