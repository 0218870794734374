//! The `servopt` command line: a thin dispatcher, one file per subcommand.
//!
//! With no subcommand, `servopt [SCENARIO]` opens the explorer on the scenario (the embedded
//! default when none is given).

pub mod check;
pub mod explore;
pub mod optimize;
pub mod report;
pub mod robot;
pub mod simulate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::design::preflight::{self, PreflightError, Request};
use crate::scenario::{self, Checked, Loaded, ScenarioError};

#[derive(Debug, Parser)]
#[command(
    name = "servopt",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of the explorer, used when no subcommand is given.
    #[command(flatten)]
    pub explore: explore::Args,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the optimizer live and browse the Pareto front in the terminal (the default).
    Explore(explore::Args),
    /// Run NSGA-II headless and write the front, with checkpoints, to a directory.
    Optimize(optimize::Args),
    /// Simulate one design (motors and gains) through the task.
    Simulate(simulate::Args),
    /// Evaluate the robot's kinematics and dynamics at given coordinates.
    Robot(robot::RobotArgs),
    /// Validate a scenario and its catalog, summarise them and lint the catalog.
    Check(check::Args),
    /// Write plots and tables of a front and a chosen design.
    Report(report::Args),
}

/// The scenario file and catalog override that most subcommands take.
#[derive(Debug, Clone, Default, Args)]
pub struct ScenarioArgs {
    /// Scenario file; the embedded default (scenarios/nachi-major-axes.toml) when omitted.
    pub scenario: Option<PathBuf>,
    /// Catalog file to use instead of the one the scenario names.
    #[arg(long, value_name = "FILE")]
    pub catalog: Option<PathBuf>,
}

impl ScenarioArgs {
    pub fn load(&self) -> Result<Loaded, ScenarioError> {
        scenario::load(self.scenario.as_deref(), self.catalog.as_deref())
    }

    /// Load the files and run the pre-flight that `check` runs ([`preflight`]); its warnings
    /// go to stderr.
    pub fn preflight(&self, request: &Request) -> anyhow::Result<Loaded> {
        let checked = self.load_checked()?;
        let cleared = preflight::preflight(&checked, request).map_err(preflight_error)?;
        for w in &checked.warnings {
            eprintln!("servopt: warning: {w}");
        }
        for w in &cleared.warnings {
            eprintln!("servopt: warning: {w}");
        }
        let mut loaded = checked.loaded;
        // the moves timed by their limits get their time, for what shows a task's length
        crate::design::cases::time_tasks(&mut loaded.scenario);
        Ok(loaded)
    }

    pub fn load_checked(&self) -> Result<Checked, ScenarioError> {
        scenario::load_checked(self.scenario.as_deref(), self.catalog.as_deref())
    }
}

/// A located file problem stays a [`ScenarioError`], so that it prints bare.
pub fn preflight_error(e: PreflightError) -> anyhow::Error {
    match e {
        PreflightError::Scenario(e) => e.into(),
        other => other.into(),
    }
}

/// Parse the command line, run the subcommand and print any error.
pub fn main() -> ExitCode {
    die_quietly_on_closed_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        None => explore::run(&cli.explore),
        Some(command) => run(&command),
    };
    result.unwrap_or_else(|err| {
        print_error(&err);
        ExitCode::FAILURE
    })
}

pub fn run(command: &Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Explore(args) => explore::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Robot(args) => robot::run(args).map(|()| ExitCode::SUCCESS),
        Command::Check(args) => check::run(args),
        Command::Report(args) => report::run(args),
    }
}

/// `servopt check | head -1`: when the reader of stdout goes away, end quietly as `cat` and
/// `grep` do. Rust ignores SIGPIPE, so every `println!` would then panic with "Broken pipe";
/// restoring the default action lets the kernel end the process at the first write to the
/// closed pipe, whatever the command is printing. (Mapping BrokenPipe errors instead would
/// mean threading `io::Result` through every printer.) Files are written atomically, so
/// being ended mid-run never leaves a half-written one.
fn die_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is always a
    // valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Scenario errors are printed bare, one `file:line:col: key: message` per line, so editors
/// can jump to them; anything else as `servopt: error: ...` with its causes.
pub fn print_error(err: &anyhow::Error) {
    match err.downcast_ref::<ScenarioError>() {
        Some(e) => eprintln!("{e}"),
        None => eprintln!("servopt: error: {err:#}"),
    }
}
