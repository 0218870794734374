//! `servopt explore`: the live terminal Pareto explorer.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;

use super::ScenarioArgs;
use crate::design::preflight::Request;
use crate::design::problem::{engine_config, Overrides};
use crate::design::run_dir::{self, Intent, RunDir};
use crate::moo::Config;
use crate::scenario::{Loaded, Scenario};
use crate::tui::app::Browse;
use crate::tui::pins::{self, Pin};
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
    /// Run directory to save the run in (checkpoint, front, history, pins); a new
    /// runs/explore-<UTC time> when omitted.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["resume", "front"])]
    pub out: Option<PathBuf>,
    /// Replace the earlier run in --out.
    #[arg(long)]
    pub force: bool,
    /// Continue the run saved in DIR, with its pins.
    #[arg(long, value_name = "DIR", conflicts_with = "front")]
    pub resume: Option<PathBuf>,
    /// Browse the run saved in DIR (by `optimize --out` or the explorer) without searching.
    #[arg(long, value_name = "DIR")]
    pub front: Option<PathBuf>,
    /// With --front: reload the run each time its writer saves it.
    #[arg(long, requires = "front")]
    pub follow: bool,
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
    let mut settings = launch(&loaded, args)?;
    let config = settings.config.clone();
    settings.options = Options {
        marker: args.marker.unwrap_or(Marker::for_term(&term)).symbol(),
        theme: Theme::from_env(),
        seed: config.seed,
        generations: config.generations,
        population: config.population,
        size: ratatui::crossterm::terminal::size().unwrap_or((80, 24)),
        mouse: args.mouse,
    };
    let dir = settings
        .dir
        .as_ref()
        .map(|d| d.path().display().to_string());
    tui::run(loaded, settings)?;
    if let Some(dir) = dir {
        eprintln!("the run is saved in {dir}; `servopt explore --resume {dir}` continues it");
    }
    Ok(ExitCode::SUCCESS)
}

/// What the explorer starts with: a new run, a resumed one or a browsed one. The run
/// directory is taken here, before the terminal is, so that a refusal prints plainly.
fn launch(loaded: &Loaded, args: &Args) -> anyhow::Result<Settings> {
    let mut settings = Settings {
        options: placeholder_options(),
        config: config(&loaded.scenario, args, None),
        dir: None,
        resume: None,
        pins: Vec::new(),
        browse: None,
    };
    if let Some(dir) = &args.front {
        settings.pins = read_pins(dir, loaded)?;
        settings.browse = Some(Browse {
            dir: dir.clone(),
            follow: args.follow,
        });
    } else if let Some(dir) = &args.resume {
        let run_dir = RunDir::open(dir, Intent::Resume)?;
        let cp = run_dir::load_checkpoint(dir)?;
        settings.config = config(&loaded.scenario, args, Some(&cp.config));
        settings.pins = read_pins(dir, loaded)?;
        settings.resume = Some(cp);
        settings.dir = Some(run_dir);
    } else {
        let out = args.out.clone().unwrap_or_else(default_dir);
        let intent = if args.force {
            Intent::Force
        } else {
            Intent::New
        };
        settings.dir = Some(RunDir::open(&out, intent)?);
    }
    Ok(settings)
}

fn placeholder_options() -> Options {
    Options {
        marker: ratatui::symbols::Marker::Braille,
        theme: Theme { color: false },
        seed: 0,
        generations: 0,
        population: 0,
        size: (80, 24),
        mouse: false,
    }
}

/// The pins saved in a run directory; none when it has no pins.toml.
pub fn read_pins(dir: &Path, loaded: &Loaded) -> anyhow::Result<Vec<Pin>> {
    let path = dir.join(run_dir::PINS);
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok(pins::from_toml(&text, &path.display().to_string(), loaded)
            .map_err(anyhow::Error::msg)?),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(anyhow::anyhow!("{}: {e}", path.display())),
    }
}

/// `runs/explore-<UTC date>-<time>` under the working directory.
fn default_dir() -> PathBuf {
    PathBuf::from("runs").join(format!(
        "explore-{}",
        utc_stamp(time::OffsetDateTime::now_utc())
    ))
}

/// `YYYYMMDD-HHMMSS` of a UTC time.
pub fn utc_stamp(t: time::OffsetDateTime) -> String {
    format!(
        "{:04}{:02}{:02}-{:02}{:02}{:02}",
        t.year(),
        u8::from(t.month()),
        t.day(),
        t.hour(),
        t.minute(),
        t.second()
    )
}

/// The run settings: the scenario's `[optimizer]` table, with the command line's seed and
/// thread count over it; a resumed run keeps its own seed and population.
pub fn config(scenario: &Scenario, args: &Args, resumed: Option<&Config>) -> Config {
    let overrides = Overrides {
        seed: resumed.map(|c| c.seed).or(args.seed),
        threads: args.threads,
        population: resumed.map(|c| c.population),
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
    fn utc_stamps_read_as_calendar_time() {
        let at = |secs| utc_stamp(time::OffsetDateTime::from_unix_timestamp(secs).unwrap());
        assert_eq!(at(0), "19700101-000000");
        assert_eq!(at(951_782_400), "20000229-000000");
        assert_eq!(at(1_781_654_399), "20260616-235959");
    }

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
