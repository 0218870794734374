//! Rigid-body mechanics of the manipulator: the joint-space model of eq. (1), its reduction
//! to the actuated coordinates (eqs. 7-16), mounted motor bodies (eqs. 69-72), inverse
//! kinematics of the tool centre point; the powertrain (eqs. 2-6, 17-21),
//! the PMSM (eqs. 22-37) and the field-oriented control laws (eqs. 38-45).
//!
//! The hot path is [`ActuatedModel::mass_and_bias`], which the closed-loop simulator calls at
//! every right-hand-side evaluation.

pub mod actuated;
pub mod control;
pub mod coupling;
pub mod error;
pub mod ik;
pub mod mounting;
pub mod pmsm;
pub mod powertrain;
pub mod spatial;
pub mod tree;

pub use actuated::ActuatedModel;
pub use coupling::{AffineCoupling, CouplingMap};
pub use error::ModelError;
pub use ik::{solve_ik, solve_pose_ik, IkSolution};
pub use mounting::{combine_inertials, motor_inertial};
pub use tree::{Pose, TreeModel};
