//! `servopt report`: a Markdown report with SVG figures of a front and a chosen design.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::report::write_report;
use crate::scenario;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scenario file; the embedded default when omitted.
    pub scenario: Option<PathBuf>,
    /// Directory written by `servopt optimize`.
    #[arg(long, value_name = "DIR")]
    pub front: PathBuf,
    /// A design to report in detail; the knee of the front when omitted.
    #[arg(long, value_name = "FILE")]
    pub design: Option<PathBuf>,
    /// Output directory: report.md and its SVG figures.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let loaded = scenario::load(args.scenario.as_deref(), None)?;
    let path = write_report(
        &loaded.scenario,
        &loaded.catalog,
        &args.front,
        args.design.as_deref(),
        &args.out,
    )?;
    println!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}
