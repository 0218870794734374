//! `servopt optimize`: headless NSGA-II with a progress bar, checkpoints and resume.

use std::path::PathBuf;
use std::process::ExitCode;

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::ScenarioArgs;
use crate::design::front::{front_csv, front_file, history_csv, members, HistoryRow, RunInfo};
use crate::design::preflight::Request;
use crate::design::problem::{engine_config, DesignProblem, Overrides};
use crate::design::Evaluator;
use crate::moo::{Checkpoint, GenerationReport, Nsga2};
use crate::sim::Mode;
use crate::util::write_atomic;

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

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let overrides = Overrides {
        seed: args.seed,
        threads: args.threads,
        population: args.population,
        generations: args.generations,
    };
    let loaded = args.scenario.preflight(&Request { overrides })?;
    let (scenario, catalog) = (&loaded.scenario, &loaded.catalog);
    let evaluator = Evaluator::new(scenario, catalog)?;
    let problem = DesignProblem::new(evaluator, Mode::Fast);
    let config = engine_config(scenario, overrides);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut history = Vec::new();
    let mut engine = match &args.resume {
        Some(dir) => {
            let cp = Checkpoint::load(&dir.join(CHECKPOINT))
                .with_context(|| format!("resuming from {}", dir.display()))?;
            history = read_history(&dir.join(HISTORY));
            Nsga2::resume(&problem, config.clone(), cp)?
        }
        None => Nsga2::new(&problem, config.clone())?,
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;
    let started = Instant::now();
    let bar = progress_bar(config.generations as u64, engine.generation() as u64);
    let mut report = engine.report();
    if history.is_empty() {
        history.push(HistoryRow::of(&report));
    }
    while engine.generation() < config.generations && !cancel.load(Ordering::SeqCst) {
        report = engine.step()?;
        history.push(HistoryRow::of(&report));
        bar.set_position(report.generation as u64);
        bar.set_message(status(
            &report,
            started.elapsed().as_secs_f64(),
            engine.evaluations(),
        ));
        if report.generation % CHECKPOINT_EVERY == 0 {
            engine.checkpoint().save(&args.out.join(CHECKPOINT))?;
        }
    }
    bar.finish_and_clear();
    engine.checkpoint().save(&args.out.join(CHECKPOINT))?;
    let info = RunInfo {
        scenario: scenario.name.clone(),
        scenario_hash: scenario.hash.clone(),
        seed: config.seed,
        population: config.population,
        generations: report.generation,
        evaluations: report.evaluations,
        wall_time_s: started.elapsed().as_secs_f64(),
        hypervolume: report.hypervolume,
        no_feasible: report.no_feasible,
    };
    write_results(&args.out, &problem.evaluator, info, &report, &history)?;
    say_summary(&args.out, &report, cancel.load(Ordering::SeqCst));
    Ok(ExitCode::SUCCESS)
}

const CHECKPOINT: &str = "checkpoint.json";
const HISTORY: &str = "history.csv";
/// Generations between checkpoints: a few seconds of work at the paper's population.
const CHECKPOINT_EVERY: usize = 10;

fn progress_bar(len: u64, pos: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] gen {pos}/{len}  {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style.progress_chars("=> "));
    bar.set_position(pos);
    bar
}

fn status(r: &GenerationReport, elapsed: f64, evaluations: usize) -> String {
    let rate = evaluations as f64 / elapsed.max(1e-9);
    let feasible = if r.no_feasible {
        "no feasible design yet".to_string()
    } else {
        format!("{} feasible", r.feasible)
    };
    format!("{rate:.0} eval/s  {feasible}  HV {:.4}", r.hypervolume)
}

fn write_results(
    dir: &Path,
    ev: &Evaluator,
    info: RunInfo,
    report: &GenerationReport,
    history: &[HistoryRow],
) -> anyhow::Result<()> {
    let members = members(ev, report);
    let front = front_file(ev, info, &members);
    write_atomic(&dir.join("front.toml"), toml::to_string(&front)?.as_bytes())?;
    write_atomic(&dir.join("front.csv"), front_csv(ev, &members)?.as_bytes())?;
    write_atomic(&dir.join(HISTORY), history_csv(history)?.as_bytes())?;
    Ok(())
}

/// The history so far, when resuming (a missing or unreadable file starts a new one).
fn read_history(path: &Path) -> Vec<HistoryRow> {
    let Ok(mut r) = csv::Reader::from_path(path) else {
        return Vec::new();
    };
    r.deserialize().filter_map(Result::ok).collect()
}

fn say_summary(dir: &Path, r: &GenerationReport, cancelled: bool) {
    let how = if cancelled {
        "stopped by Ctrl-C after"
    } else {
        "finished"
    };
    eprintln!(
        "{how} generation {} ({} evaluations); checkpoint kept in {}",
        r.generation,
        r.evaluations,
        dir.display()
    );
    if r.no_feasible {
        eprintln!(
            "no feasible design was found: front.toml holds the {} least-infeasible designs",
            r.front.len()
        );
    } else {
        eprintln!(
            "{} non-dominated feasible designs written to {}",
            r.front.len(),
            dir.join("front.toml").display()
        );
    }
}
