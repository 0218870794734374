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
    /// How plots are drawn; Braille unless TERM names a terminal without it (the Linux
    /// console, vt100-style and BSD consoles), which get dots.
    #[arg(long, value_enum)]
    pub marker: Option<Marker>,
    /// Capture the mouse from the start (click to select; `m` toggles). Off by default, so
    /// that the terminal selects and copies text.
    #[arg(long)]
    pub mouse: bool,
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
    let term = std::env::var("TERM").unwrap_or_default();
    // Checked before anything touches the terminal: a dumb terminal cannot move the cursor.
    if term == "dumb" {
        anyhow::bail!(
            "TERM=dumb: this terminal cannot draw the explorer; run the search headless with \
             `servopt optimize [SCENARIO] --out DIR` and read its front.csv or `servopt report`"
        );
    }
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
        marker: args.marker.unwrap_or(Marker::for_term(&term)).symbol(),
        theme: Theme::from_env(),
        seed: config.seed,
        generations: config.generations,
        population: config.population,
        size: ratatui::crossterm::terminal::size().unwrap_or((80, 24)),
        mouse: args.mouse,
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
    /// Braille, unless `term` names a terminal whose fonts lack it: the Linux console
    /// (`linux`), vt100-style terminals (`vt100`, `vt220`, ...) and the BSD consoles (`cons25`,
    /// `wsvt25`). Their 16 colours are all the explorer uses anyway.
    pub fn for_term(term: &str) -> Self {
        let no_braille = ["linux", "vt", "cons", "wsvt"];
        if no_braille.iter().any(|t| term.starts_with(t)) {
            Marker::Dot
        } else {
            Marker::Braille
        }
    }

    pub fn symbol(self) -> ratatui::symbols::Marker {
        match self {
            Marker::Braille => ratatui::symbols::Marker::Braille,
            Marker::Dot => ratatui::symbols::Marker::Dot,
            Marker::Block => ratatui::symbols::Marker::Block,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consoles_without_braille_get_dots() {
        for term in ["linux", "vt100", "vt220", "cons25", "wsvt25"] {
            assert_eq!(Marker::for_term(term), Marker::Dot, "{term}");
        }
        for term in ["xterm-256color", "screen", "tmux-256color", "alacritty", ""] {
            assert_eq!(Marker::for_term(term), Marker::Braille, "{term}");
        }
    }
}
