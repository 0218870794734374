//! Work off the UI thread: the optimizer run, re-simulations and exports. Each reports back
//! through the UI's one event channel; this is the only part of the explorer that evaluates
//! designs.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::{self, JoinHandle};

use crate::design::file::{DesignFile, Provenance};
use crate::design::front::id_label;
use crate::design::problem::DesignProblem;
use crate::design::{Design, Evaluator, Outcome};
use crate::moo::{Config, Nsga2};
use crate::scenario::Loaded;
use crate::sim::trace::{JointSeries, Trace};
use crate::sim::Mode;

use super::event::{Event, ExportError, Simulation, Target};

/// Samples per signal kept for drawing: the whole trace of a usual run (8 s at 500 Hz), so
/// that a zoomed time window keeps its detail; the plots decimate to their width.
pub const PLOT_SAMPLES: usize = 8192;

/// The optimizer thread of one run. It owns its engine; the UI talks to it through flags.
pub struct Optimizer {
    cancel: Arc<AtomicBool>,
    paused: Arc<AtomicBool>,
    thread: JoinHandle<()>,
}

impl Optimizer {
    pub fn spawn(
        loaded: Arc<Loaded>,
        config: Config,
        run: u64,
        tx: Sender<Event>,
    ) -> std::io::Result<Self> {
        let cancel = Arc::new(AtomicBool::new(false));
        let paused = Arc::new(AtomicBool::new(false));
        let flags = (cancel.clone(), paused.clone());
        let thread = thread::Builder::new()
            .name(format!("optimizer-{run}"))
            .spawn(move || {
                let (cancel, paused) = flags;
                let ended = optimize(&loaded, config, run, &tx, &cancel, &paused);
                // A cancelled run says nothing: the UI has already moved on.
                if let Some(error) = ended {
                    let _ = tx.send(Event::RunEnded { run, error });
                }
            })?;
        Ok(Optimizer {
            cancel,
            paused,
            thread,
        })
    }

    /// Takes effect after the generation under way.
    pub fn pause(&self) {
        self.paused.store(true, Ordering::SeqCst);
    }

    pub fn resume(&self) {
        self.paused.store(false, Ordering::SeqCst);
        self.thread.thread().unpark();
    }

    /// Asks the run to end after the generation under way, without waiting for it.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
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
    cancel: &AtomicBool,
    paused: &AtomicBool,
) -> Option<Option<String>> {
    let evaluator = match Evaluator::new(&loaded.scenario, &loaded.catalog) {
        Ok(e) => e,
        Err(e) => return Some(Some(e.to_string())),
    };
    let problem = DesignProblem::new(evaluator, Mode::Fast);
    let generations = config.generations;
    let mut engine = match Nsga2::new(&problem, config) {
        Ok(e) => e,
        Err(e) => return Some(Some(e.to_string())),
    };
    let mut report = engine.report();
    loop {
        let send = Event::Report {
            run,
            report: Box::new(report),
        };
        if tx.send(send).is_err() || !wait_while_paused(paused, cancel) {
            return None;
        }
        if engine.generation() >= generations {
            return Some(None);
        }
        report = match engine.step() {
            Ok(r) => r,
            Err(e) => return Some(Some(e.to_string())),
        };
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
    let mut trace = Trace::new(
        evaluator.n_joints(),
        loaded.scenario.simulation.output_interval,
    );
    let outcome = evaluator
        .evaluate(design, Mode::Fast, Some(&mut trace))
        .map_err(|e| e.to_string())?;
    Ok(Simulation {
        outcome,
        trace: thin(&trace, PLOT_SAMPLES),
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
