//! `servopt optimize`: headless NSGA-II with a progress bar, checkpoints and resume; built
//! with the `mpi` feature, also one search over the ranks of `mpirun -n N servopt optimize`.

use std::path::PathBuf;
use std::process::ExitCode;

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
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
use crate::moo::{Executor, GenerationReport, Local, MooError, Nsga2};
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
    /// Under mpirun: seconds rank 0 waits for another rank's answer (or its start-up) before
    /// it names that rank as hung or lost and aborts the job.
    #[cfg(feature = "mpi")]
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    pub rank_timeout: f64,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    #[cfg(feature = "mpi")]
    let cluster = crate::cluster::Cluster::join().map_err(anyhow::Error::msg)?;
    #[cfg(feature = "mpi")]
    if cluster.size() > 1 {
        return on_cluster::run(args, cluster);
    }
    let loaded = args.scenario.preflight(&Request {
        overrides: overrides(args),
    })?;
    let problem = design_problem(&loaded)?;
    let config = engine_config(&loaded.scenario, overrides(args));
    let local = Local::new(config.threads)?;
    search(args, &loaded, &problem, local, false).map(|_| ExitCode::SUCCESS)
}

fn overrides(args: &Args) -> Overrides {
    Overrides {
        seed: args.seed,
        threads: args.threads,
        population: args.population,
        generations: args.generations,
    }
}

fn design_problem(loaded: &crate::scenario::Loaded) -> anyhow::Result<DesignProblem<'_>> {
    let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog)?;
    Ok(DesignProblem::new(evaluator, Mode::Fast))
}

/// The search, its outputs and checkpoints, with the evaluations run by `executor`; whether
/// a signal stopped it. `announce`: say at once, naming the generation, that a signal
/// arrived (under mpirun it usually means the launcher is ending the job).
fn search<'a, E: Executor>(
    args: &Args,
    loaded: &'a crate::scenario::Loaded,
    problem: &'a DesignProblem<'a>,
    executor: E,
    announce: bool,
) -> anyhow::Result<bool> {
    let scenario = &loaded.scenario;
    let config = engine_config(scenario, overrides(args));
    let run_dir = RunDir::open(&args.out, intent(args))?;
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let current = Arc::new(AtomicUsize::new(0));
    let now = current.clone();
    ctrlc::set_handler(move || {
        flag.store(true, Ordering::SeqCst);
        if announce {
            eprintln!(
                "servopt: rank 0 received a termination signal in generation {}: stopping; the \
                 last checkpoint stays intact (if another rank died, the MPI launcher names it)",
                now.load(Ordering::SeqCst)
            );
        }
    })
    .context("installing the Ctrl-C handler")?;
    let mut engine = match &args.resume {
        Some(dir) => {
            let checkpoint = run_dir::load_checkpoint(dir)?;
            Nsga2::resume_on(problem, config.clone(), checkpoint, executor)?
        }
        None => match Nsga2::new_on(problem, config.clone(), &cancel, executor)? {
            Some(engine) => engine,
            None => {
                eprintln!("stopped during the initial population; nothing saved");
                return Ok(true);
            }
        },
    };
    let started = Instant::now();
    let bar = progress_bar(config.generations as u64, engine.generation() as u64);
    let mut report = engine.report();
    while engine.generation() < config.generations {
        current.store(engine.generation() + 1, Ordering::SeqCst);
        // Ctrl-C abandons the generation under way, leaving the last complete one.
        let next = match engine.step_or_cancel(&cancel) {
            Ok(Some(next)) => next,
            Ok(None) => break,
            Err(e @ MooError::Executor(_)) => {
                // a lost worker: keep the last complete generation, which resumes exactly
                bar.finish_and_clear();
                let info = run_info(loaded, &config, &report, started);
                save_run(&run_dir, problem, &engine, info, &report)?;
                return Err(anyhow::Error::new(e).context(format!(
                    "stopped in generation {}; the checkpoint of generation {} is saved in {} \
                     (continue with --resume)",
                    engine.generation() + 1,
                    engine.generation(),
                    args.out.display()
                )));
            }
            Err(e) => return Err(e.into()),
        };
        report = next;
        bar.set_position(report.generation as u64);
        bar.set_message(status(
            &report,
            started.elapsed().as_secs_f64(),
            engine.evaluations(),
        ));
        // the last generation is saved below, once
        if report.generation % CHECKPOINT_EVERY == 0 && report.generation < config.generations {
            let info = run_info(loaded, &config, &report, started);
            save_run(&run_dir, problem, &engine, info, &report)?;
        }
    }
    bar.finish_and_clear();
    let info = run_info(loaded, &config, &report, started);
    save_run(&run_dir, problem, &engine, info, &report)?;
    let cancelled = cancel.load(Ordering::SeqCst);
    say_summary(&args.out, &report, cancelled);
    Ok(cancelled)
}

/// The checkpoint, `history.csv`, `front.toml` and `front.csv` of the generation `report`
/// describes, each replaced atomically: a run's directory shows its last checkpoint while it
/// runs (a designer watches a cluster job from the login node), and its end once it ended.
fn save_run<E: Executor>(
    run_dir: &RunDir,
    problem: &DesignProblem<'_>,
    engine: &Nsga2<'_, DesignProblem<'_>, E>,
    info: RunInfo,
    report: &GenerationReport,
) -> anyhow::Result<()> {
    run_dir.save_checkpoint(&engine.checkpoint())?;
    run_dir.save_front(&problem.evaluator, info, report)?;
    Ok(())
}

fn run_info(
    loaded: &crate::scenario::Loaded,
    config: &crate::moo::Config,
    report: &GenerationReport,
    started: Instant,
) -> RunInfo {
    RunInfo {
        scenario: loaded.scenario.name.clone(),
        scenario_hash: loaded.scenario.hash.clone(),
        seed: config.seed,
        population: config.population,
        generations: report.generation,
        evaluations: report.evaluations,
        wall_time_s: started.elapsed().as_secs_f64(),
        hypervolume: report.hypervolume,
        no_feasible: report.no_feasible,
    }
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

/// `mpirun -n N servopt optimize ...`: rank 0 runs the search above with the other ranks as
/// its executor; they evaluate and print nothing (rank 0 reports for them).
#[cfg(feature = "mpi")]
mod on_cluster {
    use std::time::Duration;

    use super::*;
    use crate::cluster::{serve, Cluster, Leader};
    use crate::design::preflight::{preflight, thread_cap};

    pub fn run(args: &Args, cluster: Cluster) -> anyhow::Result<ExitCode> {
        let timeout = Duration::try_from_secs_f64(args.rank_timeout)
            .ok()
            .filter(|t| !t.is_zero());
        let Some(timeout) = timeout else {
            if cluster.rank() == 0 {
                eprintln!(
                    "servopt: error: --rank-timeout: expected a positive number of seconds, found {}",
                    args.rank_timeout
                );
            }
            cluster.abort(2);
        };
        if cluster.rank() != 0 {
            return Ok(follow(args, cluster));
        }
        let loaded = match args.scenario.preflight(&Request {
            overrides: overrides(args),
        }) {
            Ok(loaded) => loaded,
            // the other ranks are waiting to be told what to do: end them with this one
            Err(e) => stop_job(&e, &cluster),
        };
        let problem = match design_problem(&loaded) {
            Ok(p) => p,
            Err(e) => stop_job(&e, &cluster),
        };
        let threads = engine_config(&loaded.scenario, overrides(args)).threads;
        let leader =
            Leader::start(cluster, &problem, threads, timeout).map_err(anyhow::Error::msg)?;
        let result = search(args, &loaded, &problem, &leader, true);
        match result {
            // MPI cannot end cleanly without every rank: say why, then end the job
            Err(e) if leader.lost_a_rank() => {
                crate::cli::print_error(&e);
                leader.abort(1)
            }
            // a signal: the other ranks may be gone or going, so do not wait for them
            Ok(true) => leader.abort(1),
            Ok(false) => {
                say_loads(&leader);
                leader.finish();
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => {
                leader.finish();
                Err(e)
            }
        }
    }

    /// What each rank evaluated: the load balance, for whoever sizes the job.
    fn say_loads(leader: &Leader) {
        let loads: Vec<String> = leader
            .loads()
            .iter()
            .enumerate()
            .map(|(rank, l)| {
                format!(
                    "rank {rank} {} designs in {} chunks, {:.1} s busy, {:.1} s waiting at \
                     batch ends",
                    l.designs, l.chunks, l.busy_s, l.tail_s
                )
            })
            .collect();
        eprintln!(
            "ranks' work: {}; {:.1} s between batches (rank 0's engine and run files)",
            loads.join("; "),
            leader.between_batches_s()
        );
    }

    fn stop_job(e: &anyhow::Error, cluster: &Cluster) -> ! {
        crate::cli::print_error(e);
        cluster.abort(1)
    }

    /// A rank other than 0: builds the same problem, without printing warnings (rank 0 does),
    /// and serves rank 0 until it says stop.
    fn follow(args: &Args, cluster: Cluster) -> ExitCode {
        let loaded = load_quietly(args);
        let problem = match &loaded {
            Ok(loaded) => design_problem(loaded).map_err(|e| format!("{e:#}")),
            Err(e) => Err(e.clone()),
        };
        let threads = args.threads.map_or(0, |t| t.min(thread_cap()));
        match serve(cluster, problem.as_ref().map_err(Clone::clone), threads) {
            Ok(()) => ExitCode::SUCCESS,
            Err(()) => ExitCode::FAILURE,
        }
    }

    fn load_quietly(args: &Args) -> Result<crate::scenario::Loaded, String> {
        let checked = args.scenario.load_checked().map_err(|e| e.to_string())?;
        let request = Request {
            overrides: overrides(args),
        };
        preflight(&checked, &request)
            .map_err(|e| format!("{:#}", crate::cli::preflight_error(e)))?;
        Ok(checked.loaded)
    }
}
