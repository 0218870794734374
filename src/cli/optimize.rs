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
use crate::design::front::RunInfo;
use crate::design::preflight::Request;
use crate::design::problem::{engine_config, DesignProblem, Overrides};
use crate::design::run_dir::{self, Intent, RunDir};
use crate::design::Evaluator;
use crate::moo::{GenerationReport, Nsga2};
use crate::sim::Mode;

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
    /// Run directory for the checkpoint, the front and the history; refused when it holds
    /// an earlier run, unless resuming it or with --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Continue from the checkpoint in this directory (usually the --out directory).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Replace the earlier run in --out.
    #[arg(long)]
    pub force: bool,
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
    let run_dir = RunDir::open(&args.out, intent(args))?;
    let mut engine = match &args.resume {
        Some(dir) => Nsga2::resume(&problem, config.clone(), run_dir::load_checkpoint(dir)?)?,
        None => Nsga2::new(&problem, config.clone())?,
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;
    let started = Instant::now();
    let bar = progress_bar(config.generations as u64, engine.generation() as u64);
    let mut report = engine.report();
    while engine.generation() < config.generations {
        // Ctrl-C abandons the generation under way, leaving the last complete one.
        let Some(next) = engine.step_or_cancel(&cancel)? else {
            break;
        };
        report = next;
        bar.set_position(report.generation as u64);
        bar.set_message(status(
            &report,
            started.elapsed().as_secs_f64(),
            engine.evaluations(),
        ));
        if report.generation % CHECKPOINT_EVERY == 0 {
            run_dir.save_checkpoint(&engine.checkpoint())?;
        }
    }
    bar.finish_and_clear();
    run_dir.save_checkpoint(&engine.checkpoint())?;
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
    run_dir.save_front(&problem.evaluator, info, &report)?;
    say_summary(&args.out, &report, cancel.load(Ordering::SeqCst));
    Ok(ExitCode::SUCCESS)
}

/// Generations between checkpoints: a few seconds of work at the paper's population.
const CHECKPOINT_EVERY: usize = 10;

fn intent(args: &Args) -> Intent {
    match &args.resume {
        Some(dir) if same_dir(dir, &args.out) => Intent::Resume,
        _ if args.force => Intent::Force,
        _ => Intent::New,
    }
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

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
