//! `servopt explore`: the live terminal Pareto explorer.

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::ValueEnum;

use super::ScenarioArgs;
use crate::design::preflight::Request;
use crate::design::problem::{engine_config, Overrides};
use crate::moo::Config;
use crate::scenario::Scenario;
use crate::tui::{self, Options, Settings, Theme};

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

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    if !std::io::stdout().is_terminal() {
        anyhow::bail!("the explorer needs a terminal; use `servopt optimize` for headless runs");
    }
    let overrides = Overrides {
        threads: args.threads,
        ..Overrides::default()
    };
    let loaded = args.scenario.preflight(&Request { overrides })?;
    let config = config(&loaded.scenario, args);
    let options = Options {
        marker: args.marker.symbol(),
        theme: Theme::from_env(),
        seed: config.seed,
        generations: config.generations,
        population: config.population,
        size: ratatui::crossterm::terminal::size().unwrap_or((80, 24)),
        mouse: true,
    };
    tui::run(loaded, Settings { options, config })?;
    Ok(ExitCode::SUCCESS)
}

/// The run settings: the scenario's `[optimizer]` table, with the command line's seed and
/// thread count over it.
pub fn config(scenario: &Scenario, args: &Args) -> Config {
    let overrides = Overrides {
        seed: args.seed,
        threads: args.threads,
        ..Overrides::default()
    };
    engine_config(scenario, overrides)
}

impl Marker {
    pub fn symbol(self) -> ratatui::symbols::Marker {
        match self {
            Marker::Braille => ratatui::symbols::Marker::Braille,
            Marker::Dot => ratatui::symbols::Marker::Dot,
            Marker::Block => ratatui::symbols::Marker::Block,
        }
    }
}
