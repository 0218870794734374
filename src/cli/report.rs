//! `servopt report`: a Markdown report with SVG figures of a front and a chosen design.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::report::{write_report, Request};
use crate::scenario;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scenario file; the embedded default when omitted.
    pub scenario: Option<PathBuf>,
    /// Directory written by `servopt optimize`.
    #[arg(long, value_name = "DIR")]
    pub front: PathBuf,
    /// A design to report in detail (a design file, or a front file with --member); the
    /// knee of the front when omitted.
    #[arg(long, value_name = "FILE")]
    pub design: Option<PathBuf>,
    /// The front member to report in detail (of --design, else of --front): its id (e.g.
    /// e4821) or 1-based position (3 or #3).
    #[arg(long, value_name = "ID")]
    pub member: Option<String>,
    /// Output directory: report.md and its SVG figures.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Refuse a design whose recorded scenario or catalog hash differs from the files in
    /// use, or is not recorded (a warning otherwise).
    #[arg(long)]
    pub strict: bool,
    /// Replace report files that already exist in --out.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let mut loaded = scenario::load(args.scenario.as_deref(), None)?;
    // the moves timed by their limits get their time, as in the other commands
    crate::design::cases::time_tasks(&mut loaded.scenario);
    let request = Request {
        front: &args.front,
        design: args.design.as_deref(),
        member: args.member.as_deref(),
        out: &args.out,
        strict: args.strict,
        force: args.force,
    };
    let path = write_report(&loaded.scenario, &loaded.catalog, &request)?;
    println!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}
