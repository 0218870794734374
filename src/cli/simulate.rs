//! `servopt simulate`: one design through the task (not in this build yet).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;

use super::ScenarioArgs;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Design file: motor ids and the 18 gains.
    #[arg(long, value_name = "FILE")]
    pub design: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the time series to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub integrator: Integrator,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum Integrator {
    /// The search's integrator, at `simulation.rtol`.
    #[default]
    Fast,
    /// The tight-tolerance reference, at `simulation.reference_rtol`.
    Reference,
}

pub fn run(_args: &Args) -> anyhow::Result<ExitCode> {
    super::not_available("simulate")
}
