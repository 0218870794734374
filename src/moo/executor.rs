//! Where a generation's evaluations run: the engine hands each generation's decision vectors
//! to an [`Executor`] as one batch and takes the evaluations back in order.
//!
//! [`Local`] runs them on a rayon pool in this process (the default). Another executor may
//! spread them over processes or machines; the engine's results do not depend on which one
//! runs the batch, as long as it returns every evaluation of `xs` in the order of `xs`
//! (evaluation being a pure function of `x`).

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::error::MooError;
use super::problem::Evaluation;

/// The problem's evaluation of one decision vector, as the engine lends it to an executor.
pub type EvaluateFn<'f> = &'f (dyn Fn(&[f64]) -> Evaluation + Sync);

/// Evaluates a batch of decision vectors.
pub trait Executor {
    /// The evaluations of `xs`, in the order of `xs`; `Ok(None)` when `cancel` was raised
    /// before every design was evaluated. `generation` is the generation the batch belongs to
    /// (0 for the initial population), for error messages. An `Err` is a failure of the
    /// executor itself (a lost worker, say), never of a design.
    fn evaluate_batch(
        &self,
        generation: usize,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Vec<Evaluation>>, MooError>;

    /// [`evaluate_batch`](Executor::evaluate_batch) told what each design is predicted to
    /// cost (`predicted[i]` for `xs[i]`, in seconds of one thread; NaN when unknown), so that
    /// an executor spreading the batch over workers can start the costly designs first and
    /// end the batch with cheap ones. It also returns what each design cost (NaN where it
    /// did not measure), from which the engine predicts the next batch. Predictions may
    /// change who evaluates what and when, never the evaluations or their order. The
    /// default ignores them and measures nothing.
    fn evaluate_costed(
        &self,
        generation: usize,
        xs: &[&[f64]],
        predicted: &[f64],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Costed>, MooError> {
        let _ = predicted;
        let evaluations = self.evaluate_batch(generation, xs, evaluate, cancel)?;
        Ok(evaluations.map(|evaluations| Costed {
            costs: vec![f64::NAN; evaluations.len()],
            evaluations,
        }))
    }
}

/// A batch's evaluations with what each one cost (seconds of one thread; NaN when not
/// measured). The costs steer only the scheduling of later batches: they are kept in
/// neither the results nor the checkpoint, so a resumed run finds the same front.
#[derive(Debug, Clone, PartialEq)]
pub struct Costed {
    pub evaluations: Vec<Evaluation>,
    pub costs: Vec<f64>,
}

/// An executor lent to the engine, so that its owner keeps it for after the search (the MPI
/// leader stops its ranks then).
impl<E: Executor + ?Sized> Executor for &E {
    fn evaluate_batch(
        &self,
        generation: usize,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Vec<Evaluation>>, MooError> {
        (**self).evaluate_batch(generation, xs, evaluate, cancel)
    }

    fn evaluate_costed(
        &self,
        generation: usize,
        xs: &[&[f64]],
        predicted: &[f64],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Costed>, MooError> {
        (**self).evaluate_costed(generation, xs, predicted, evaluate, cancel)
    }
}

/// Evaluation in this process: in parallel on a rayon pool, or on the caller's thread.
pub struct Local {
    /// `None` for one thread, which evaluates on the caller's thread and so spares the
    /// hand-off to a pool worker each generation.
    pool: Option<rayon::ThreadPool>,
}

impl Local {
    /// `threads`: 0 lets rayon choose (one per core), 1 evaluates on the caller's thread.
    pub fn new(threads: usize) -> Result<Self, MooError> {
        let pool = if threads == 1 {
            None
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| MooError::ThreadPool(e.to_string()))?;
            Some(pool)
        };
        Ok(Self { pool })
    }

    /// Threads evaluating at once.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// The evaluations of `xs` in order; `None` once `cancel` is seen set before an
    /// evaluation (checked before each one).
    pub fn evaluate(
        &self,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Option<Vec<Evaluation>> {
        let one = |x: &&[f64]| (!cancel.load(Ordering::Relaxed)).then(|| evaluate(x));
        match &self.pool {
            Some(pool) => pool.install(|| xs.par_iter().map(one).collect()),
            None => xs.iter().map(one).collect(),
        }
    }

    /// [`Local::evaluate`], with what each evaluation cost in seconds (an executor that
    /// spreads batches over processes reports it; plain local runs do not need it): see
    /// [`timed`].
    pub fn evaluate_timed(
        &self,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Option<Vec<(Evaluation, f64)>> {
        let one = |x: &&[f64]| (!cancel.load(Ordering::Relaxed)).then(|| timed(evaluate, x));
        match &self.pool {
            Some(pool) => pool.install(|| xs.par_iter().map(one).collect()),
            None => xs.iter().map(one).collect(),
        }
    }
}

impl Executor for Local {
    fn evaluate_batch(
        &self,
        _generation: usize,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Vec<Evaluation>>, MooError> {
        Ok(self.evaluate(xs, evaluate, cancel))
    }
}

/// Designs at least this long (wall time) are timed in CPU time: reading the thread's CPU
/// clock is a system call (about 3 µs on a virtual machine), too dear for designs of
/// microseconds, which travel in large chunks anyway.
const CPU_CLOCK_FROM: Duration = Duration::from_millis(1);

thread_local! {
    /// Whether the last design this thread evaluated lasted [`CPU_CLOCK_FROM`] or more.
    static DEAR: Cell<bool> = const { Cell::new(false) };
}

/// `evaluate(x)` and its cost in seconds: the thread's CPU time when the thread's last
/// design was dear (see [`CPU_CLOCK_FROM`]), so that a rank sharing its core with other
/// work measures the same cost for the same design; wall time otherwise.
fn timed(evaluate: EvaluateFn<'_>, x: &[f64]) -> (Evaluation, f64) {
    let cpu = DEAR.get().then(thread_seconds);
    let started = Instant::now();
    let e = evaluate(x);
    let wall = started.elapsed();
    DEAR.set(wall >= CPU_CLOCK_FROM);
    let cost = match cpu {
        Some(before) => thread_seconds() - before,
        None => wall.as_secs_f64(),
    };
    (e, cost)
}

/// CPU seconds the calling thread has used.
#[cfg(unix)]
fn thread_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec to write to; the clock exists on every Unix servopt
    // builds on (POSIX.1-2008).
    let failed = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) } != 0;
    if failed {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// Wall seconds since the first call, where there is no thread CPU clock.
#[cfg(not(unix))]
fn thread_seconds() -> f64 {
    use std::sync::OnceLock;
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed().as_secs_f64()
}
