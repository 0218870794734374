//! Work off the UI thread: the optimizer run, re-simulations and exports. Each reports back
//! through the UI's one event channel; this is the only part of the explorer that evaluates
//! designs.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::{self, JoinHandle};
use std::time::Instant;

use crate::design::file::{DesignFile, Provenance};
use crate::design::front::id_label;
use crate::design::front::RunInfo;
use crate::design::problem::DesignProblem;
use crate::design::run_dir::RunDir;
use crate::design::{Design, Evaluator, Outcome};
use crate::moo::{Checkpoint, Config, GenerationReport, Nsga2, Progress};
use crate::scenario::Loaded;
use crate::sim::trace::{JointSeries, Trace};
use crate::sim::Mode;

use super::event::{Event, ExportError, Simulation, Target};

/// Samples per signal kept for drawing: the whole trace of a usual run (8 s at 500 Hz), so
/// that a zoomed time window keeps its detail; the plots decimate to their width.
pub const PLOT_SAMPLES: usize = 8192;

/// Generations between saves of the run directory.
pub const SAVE_EVERY: usize = 10;

/// Where a run starts from and where it is saved.
#[derive(Default)]
pub struct Persist {
    /// Continue this checkpoint instead of starting afresh.
    pub resume: Option<Box<Checkpoint>>,
    /// Save the run here every [`SAVE_EVERY`] generations, at its end and when stopped
    /// (unless discarded).
    pub dir: Option<Arc<RunDir>>,
}

/// The flags through which the UI steers a run.
#[derive(Default)]
struct Flags {
    cancel: AtomicBool,
    paused: AtomicBool,
    /// Cleared by [`Optimizer::discard`]: a stopped run is then not saved.
    discard: AtomicBool,
}

/// The optimizer thread of one run. It owns its engine; the UI talks to it through flags.
pub struct Optimizer {
    flags: Arc<Flags>,
    thread: JoinHandle<()>,
}

impl Optimizer {
    pub fn spawn(
        loaded: Arc<Loaded>,
        config: Config,
        run: u64,
        tx: Sender<Event>,
    ) -> std::io::Result<Self> {
        Self::spawn_with(loaded, config, run, tx, Persist::default())
    }

    pub fn spawn_with(
        loaded: Arc<Loaded>,
        config: Config,
        run: u64,
        tx: Sender<Event>,
        persist: Persist,
    ) -> std::io::Result<Self> {
        let flags = Arc::new(Flags::default());
        let shared = flags.clone();
        let thread = thread::Builder::new()
            .name(format!("optimizer-{run}"))
            .spawn(move || {
                let ended = optimize(&loaded, config, run, &tx, &shared, persist);
                // A cancelled run says nothing more: the UI has already moved on.
                if let Some(error) = ended {
                    let _ = tx.send(Event::RunEnded { run, error });
                }
            })?;
        Ok(Optimizer { flags, thread })
    }

    /// The run, once stopped, is not saved.
    pub fn discard(&self) {
        self.flags.discard.store(true, Ordering::SeqCst);
    }

    /// Takes effect after the generation under way.
    pub fn pause(&self) {
        self.flags.paused.store(true, Ordering::SeqCst);
    }

    pub fn resume(&self) {
        self.flags.paused.store(false, Ordering::SeqCst);
        self.thread.thread().unpark();
    }

    /// Asks the run to end, without waiting for it: the generation under way is abandoned
    /// between two evaluations, and the run saved as its last complete generation left it.
    pub fn cancel(&self) {
        self.flags.cancel.store(true, Ordering::SeqCst);
        self.thread.thread().unpark();
    }

    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }

    /// Cancels the run and waits for its thread.
    pub fn stop(self) {
        self.cancel();
        // A panic in the thread has already been reported by the panic hook.
        let _ = self.thread.join();
    }
}

/// Runs the optimizer to its last generation. `None` when cancelled, else how it ended.
fn optimize(
    loaded: &Loaded,
    config: Config,
    run: u64,
    tx: &Sender<Event>,
    flags: &Flags,
    persist: Persist,
) -> Option<Option<String>> {
    let evaluator = match Evaluator::new(&loaded.scenario, &loaded.catalog) {
        Ok(e) => e,
        Err(e) => return Some(Some(e.to_string())),
    };
    let problem = DesignProblem::new(evaluator, Mode::Fast);
    let generations = config.generations;
    let started = Instant::now();
    let engine = match persist.resume {
        Some(cp) => Nsga2::resume(&problem, config, *cp).map(Some),
        None => Nsga2::new_or_cancel(&problem, config, &flags.cancel),
    };
    let mut engine = match engine {
        Ok(Some(e)) => e,
        // Stopped during the initial population: nothing to save yet.
        Ok(None) => return None,
        Err(e) => return Some(Some(e.to_string())),
    };
    let saver = Saver {
        loaded,
        problem: &problem,
        dir: persist.dir.as_deref(),
        run,
        tx,
        started,
    };
    if engine.generation() > 0 {
        let _ = tx.send(history_event(run, engine.history()));
    }
    let mut report = engine.report();
    let (cancel, paused) = (&flags.cancel, &flags.paused);
    loop {
        let send = Event::Report {
            run,
            report: Box::new(report.clone()),
        };
        if tx.send(send).is_err() || !wait_while_paused(paused, cancel) {
            break;
        }
        if engine.generation() >= generations {
            saver.save(&engine, &report);
            return Some(None);
        }
        report = match engine.step_or_cancel(cancel) {
            Ok(Some(r)) => r,
            Ok(None) => break,
            Err(e) => return Some(Some(e.to_string())),
        };
        if report.generation % SAVE_EVERY == 0 {
            saver.save(&engine, &report);
        }
    }
    if !flags.discard.load(Ordering::SeqCst) {
        saver.save(&engine, &report);
    }
    None
}

/// The run's hypervolume history, for the status line's trend after a resume.
pub fn history_event(run: u64, history: &[Progress]) -> Event {
    Event::History {
        run,
        hypervolume: history.iter().map(|p| p.hypervolume).collect(),
    }
}

/// Writes a run's directory and tells the UI how that went.
struct Saver<'a> {
    loaded: &'a Loaded,
    problem: &'a DesignProblem<'a>,
    dir: Option<&'a RunDir>,
    run: u64,
    tx: &'a Sender<Event>,
    started: Instant,
}

impl Saver<'_> {
    fn save(&self, engine: &Nsga2<'_, DesignProblem<'_>>, report: &GenerationReport) {
        let Some(dir) = self.dir else { return };
        let config = engine.config();
        let info = RunInfo {
            scenario: self.loaded.scenario.name.clone(),
            scenario_hash: self.loaded.scenario.hash.clone(),
            seed: config.seed,
            population: config.population,
            generations: report.generation,
            evaluations: report.evaluations,
            wall_time_s: self.started.elapsed().as_secs_f64(),
            hypervolume: report.hypervolume,
            no_feasible: report.no_feasible,
        };
        let result = dir
            .save_checkpoint(&engine.checkpoint())
            .and_then(|()| dir.save_front(&self.problem.evaluator, info, report))
            .map_err(|e| e.to_string());
        let _ = self.tx.send(Event::Saved {
            run: self.run,
            generation: report.generation,
            result,
        });
    }
}

/// Blocks while paused; false once cancelled.
fn wait_while_paused(paused: &AtomicBool, cancel: &AtomicBool) -> bool {
    while paused.load(Ordering::SeqCst) && !cancel.load(Ordering::SeqCst) {
        // Woken by resume or stop; a spurious wake-up just loops.
        thread::park();
    }
    !cancel.load(Ordering::SeqCst)
}

/// Re-simulates a design with the optimizer's integrator, recording its signals.
pub fn simulate(loaded: &Loaded, design: &Design) -> Result<Simulation, String> {
    let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog).map_err(|e| e.to_string())?;
    let mut traces: Vec<Trace> = evaluator
        .cases()
        .map(|_| {
            Trace::new(
                evaluator.n_joints(),
                loaded.scenario.simulation.output_interval,
            )
        })
        .collect();
    let outcome = evaluator
        .evaluate_traced(design, Mode::Fast, &mut traces)
        .map_err(|e| e.to_string())?;
    let cases = if traces.len() > 1 {
        outcome
            .cases
            .iter()
            .zip(&traces)
            .map(|(c, t)| Simulation {
                outcome: c.outcome.clone(),
                trace: thin(t, PLOT_SAMPLES),
                cases: Vec::new(),
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(Simulation {
        outcome,
        trace: thin(&traces[0], PLOT_SAMPLES),
        cases,
    })
}

/// Every k-th sample, at most about `max` of them, always keeping the last. The signals are
/// averaged-model (no PWM ripple), so plain decimation loses nothing visible.
pub fn thin(trace: &Trace, max: usize) -> Trace {
    let n = trace.t.len();
    let step = n.div_ceil(max.max(1)).max(1);
    let mut keep: Vec<usize> = (0..n).step_by(step).collect();
    if n > 0 && keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    let pick = |v: &Vec<f64>| {
        keep.iter()
            .filter_map(|&i| v.get(i).copied())
            .collect::<Vec<f64>>()
    };
    Trace {
        interval: trace.interval * step as f64,
        t: pick(&trace.t),
        joints: trace
            .joints
            .iter()
            .map(|j| JointSeries {
                q: pick(&j.q),
                e: pick(&j.e),
                qd: pick(&j.qd),
                iq: pick(&j.iq),
                id: pick(&j.id),
                vq: pick(&j.vq),
                vd: pick(&j.vd),
                v_abc: [pick(&j.v_abc[0]), pick(&j.v_abc[1]), pick(&j.v_abc[2])],
                i_abc: [pick(&j.i_abc[0]), pick(&j.i_abc[1]), pick(&j.i_abc[2])],
                tm: pick(&j.tm),
                tau: pick(&j.tau),
            })
            .collect(),
    }
}

/// Evaluates the design (for its margins) and writes its design file atomically. An
/// existing file is refused unless `overwrite`, handing the target back so that the UI can
/// ask.
pub fn export(
    loaded: &Loaded,
    path: &Path,
    target: Target,
    seed: u64,
    overwrite: bool,
) -> Result<Outcome, ExportError> {
    if !overwrite && path.exists() {
        return Err(ExportError::Exists(target));
    }
    let failed = |e: String| ExportError::Failed(e);
    let evaluator =
        Evaluator::new(&loaded.scenario, &loaded.catalog).map_err(|e| failed(e.to_string()))?;
    let outcome = evaluator
        .evaluate(&target.design, Mode::Fast, None)
        .map_err(|e| failed(e.to_string()))?;
    let provenance = Provenance {
        seed: Some(seed),
        generation: Some(target.generation),
    };
    let mut file = DesignFile::new(
        &target.design,
        &loaded.scenario,
        &loaded.catalog,
        Some(&outcome),
        &provenance,
    );
    file.id = Some(id_label(target.id));
    crate::util::write_atomic(path, file.to_toml().as_bytes())
        .map_err(|e| failed(e.to_string()))?;
    Ok(outcome)
}

/// How often a followed run directory is looked at.
const FOLLOW_POLL: std::time::Duration = std::time::Duration::from_millis(500);

/// Shows the run saved in `dir` as run 0: its history and last front, then, when
/// following, again each time its checkpoint changes, until `stop`.
pub fn watch(
    loaded: Arc<Loaded>,
    dir: PathBuf,
    follow: bool,
    tx: Sender<Event>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    thread::Builder::new().name("watch".into()).spawn(move || {
        let checkpoint = dir.join(crate::design::run_dir::CHECKPOINT);
        let mut seen = None;
        while !stop.load(Ordering::SeqCst) {
            let stamp = std::fs::metadata(&checkpoint)
                .and_then(|m| m.modified())
                .ok();
            if stamp.is_some() && stamp != seen {
                seen = stamp;
                let events = match load_saved(&loaded, &dir) {
                    Ok(events) => events,
                    Err(e) => vec![Event::RunEnded {
                        run: 0,
                        error: Some(format!("{e:#}")),
                    }],
                };
                for event in events {
                    if tx.send(event).is_err() {
                        return;
                    }
                }
            } else if stamp.is_none() && seen.is_none() && !follow {
                let error = format!("{} has no saved run", dir.display());
                let _ = tx.send(Event::RunEnded {
                    run: 0,
                    error: Some(error),
                });
                return;
            }
            if !follow && seen.is_some() {
                return;
            }
            thread::sleep(FOLLOW_POLL);
        }
    })
}

/// The events that show a saved run: its history, its front, and whether it has ended.
fn load_saved(loaded: &Loaded, dir: &Path) -> anyhow::Result<Vec<Event>> {
    let cp = crate::design::run_dir::load_checkpoint(dir)?;
    let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog)?;
    let problem = DesignProblem::new(evaluator, Mode::Fast);
    // One thread: nothing is evaluated, and a pool would be wasted.
    let config = Config {
        threads: 1,
        ..cp.config.clone()
    };
    let finished = cp.generation >= cp.config.generations;
    let engine = Nsga2::resume(&problem, config, cp)?;
    let mut events = vec![
        history_event(0, engine.history()),
        Event::Report {
            run: 0,
            report: Box::new(engine.report()),
        },
    ];
    if finished {
        events.push(Event::RunEnded {
            run: 0,
            error: None,
        });
    }
    Ok(events)
}
