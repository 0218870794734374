//! `servopt explore`: the live terminal Pareto explorer (not in this build yet).

use std::process::ExitCode;

use clap::ValueEnum;

use super::ScenarioArgs;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// How the front's points are drawn.
    #[arg(long, value_enum, default_value_t)]
    pub marker: Marker,
    /// RNG seed; the scenario's `optimizer.seed` when omitted.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads; all cores when omitted.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum Marker {
    #[default]
    Braille,
    Dot,
    Block,
}

pub fn run(_args: &Args) -> anyhow::Result<ExitCode> {
    super::not_available("explore")
}
