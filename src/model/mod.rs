//! Physics: the mechanism, the powertrain, the PMSM and the control laws.

pub mod control;
pub mod pmsm;
pub mod powertrain;
