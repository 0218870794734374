//! `servopt optimize`: headless NSGA-II (not in this build yet).

use std::path::PathBuf;
use std::process::ExitCode;

use super::ScenarioArgs;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// RNG seed; the scenario's `optimizer.seed` when omitted.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads; all cores when omitted.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Population size; the scenario's `optimizer.population` when omitted.
    #[arg(long)]
    pub population: Option<usize>,
    /// Generations; the scenario's `optimizer.generations` when omitted.
    #[arg(long)]
    pub generations: Option<usize>,
    /// Directory for the front and checkpoints.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Continue from the checkpoint in this directory.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
}

pub fn run(_args: &Args) -> anyhow::Result<ExitCode> {
    super::not_available("optimize")
}
