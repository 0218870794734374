//! `servopt report`: plots and tables of a front (not in this build yet).

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scenario file; the embedded default when omitted.
    pub scenario: Option<PathBuf>,
    /// Directory written by `servopt optimize`.
    #[arg(long, value_name = "DIR")]
    pub front: PathBuf,
    /// A design to report in detail.
    #[arg(long, value_name = "FILE")]
    pub design: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(_args: &Args) -> anyhow::Result<ExitCode> {
    super::not_available("report")
}
