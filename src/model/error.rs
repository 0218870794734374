//! Errors of model construction and inverse kinematics.

use thiserror::Error;

use crate::scenario::Inertial;

/// Why a model could not be built or solved. Every variant carries the values that failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error(
        "link {index} ('{name}') has parent {parent}, but parents must come before their children"
    )]
    LinkOrder {
        index: usize,
        name: String,
        parent: usize,
    },
    #[error("{what} refers to link {index}, but the robot has {links} links")]
    LinkIndex {
        what: String,
        index: usize,
        links: usize,
    },
    #[error("joint '{joint}' has axis {axis:?} of length {norm}, expected a unit vector")]
    Axis {
        joint: String,
        axis: [f64; 3],
        norm: f64,
    },
    #[error(
        "link '{link}': {reason} (mass {} kg, com {:?} m, inertia {:?} kg m^2)",
        .inertial.mass, .inertial.com, .inertial.inertia
    )]
    Inertial {
        link: String,
        reason: &'static str,
        inertial: Box<Inertial>,
    },
    #[error("coupling: {what} is {got}, expected {expected}")]
    CouplingShape {
        what: String,
        got: usize,
        expected: usize,
    },
    #[error("{what} = {value} is not finite")]
    NotFinite { what: String, value: f64 },
    #[error("motor '{motor}': {reason} (mass {mass} kg, size {size:?} m)")]
    Motor {
        motor: String,
        reason: &'static str,
        mass: f64,
        size: [f64; 3],
    },
    #[error("motor '{motor}': mount axis {axis:?} has length {norm}, expected a unit vector")]
    MountAxis {
        motor: String,
        axis: [f64; 3],
        norm: f64,
    },
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        what: String,
        expected: usize,
        got: usize,
    },
    #[error(
        "inverse kinematics did not reach {target:?} m within tolerance {tol} m: residual {residual} m \
         after {iterations} iterations, at q_a = {qa:?} rad"
    )]
    IkNotConverged {
        target: [f64; 3],
        tol: f64,
        residual: f64,
        iterations: usize,
        qa: Vec<f64>,
    },
    #[error("inverse kinematics tolerance {tol} m must be finite and positive")]
    IkTolerance { tol: f64 },
}
