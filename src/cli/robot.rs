//! `servopt robot`: kinematics and dynamics at given coordinates (not in this build yet).

use std::path::PathBuf;
use std::process::ExitCode;

use super::ScenarioArgs;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Actuated coordinates q_a, rad, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "urdf"
    )]
    pub qa: Vec<f64>,
    /// Actuated velocities, rad/s.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub dqa: Vec<f64>,
    /// Actuated accelerations, rad/s^2.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub ddqa: Vec<f64>,
    /// Catalog ids of the motors to mount, one per actuator.
    #[arg(long, value_delimiter = ',')]
    pub motors: Vec<String>,
    /// Evaluate a URDF robot instead of the scenario's.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// URDF joint positions, rad.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub q: Vec<f64>,
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub dq: Vec<f64>,
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub ddq: Vec<f64>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_args: &Args) -> anyhow::Result<ExitCode> {
    super::not_available("robot")
}
