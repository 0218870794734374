//! Rank 0: hands out chunks of each batch, evaluates some itself, gathers the answers in
//! order, and watches for ranks that stop answering.

use std::cell::RefCell;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use mpi::point_to_point::MatchedReceiveVec;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, Destination, Source};

use super::wire::{decode_answer, encode_work};
use super::{Cluster, Hello, DONE, HELLO, STOP, WORK};
use crate::moo::{Costed, EvaluateFn, Evaluation, Executor, Local, MooError, Problem};

/// How long a rank sleeps between looks for a message: short against an evaluation, long
/// enough that looking costs the evaluation threads nothing (an MPI blocking receive would
/// spin a core instead).
pub(super) const POLL: Duration = Duration::from_micros(20);

/// For how long after a message rank 0 keeps looking without sleeping: messages come in
/// bursts (each answer is followed by the next chunk), and a sleep lasts tens of
/// microseconds longer than asked on a loaded machine. Short, as rank 0's own evaluation
/// threads may share the core.
const SPIN: Duration = Duration::from_micros(100);

/// The evaluation time a chunk should be worth at least: about 20 round trips of a message
/// on a loaded localhost (0.1 ms each), so that cheap designs travel in few, large chunks
/// (one per rank when a batch is cheaper than this) and the messages cost a few percent.
/// Designs slower than this still go one per thread, for the balance.
const CHUNK_COST: Duration = Duration::from_millis(2);

/// The longest sleep between two looks for a message, reached after 20 ms without one.
const LONGEST_POLL: Duration = Duration::from_millis(1);

/// Spins or sleeps until the next look for a message, by the time since the last one: spins
/// within `spin` of it, then sleeps a twentieth of the time since, from [`POLL`] to
/// [`LONGEST_POLL`]. An answer is then taken at most 5 % (or 1 ms) later than it came,
/// while a rank waiting for seconds wakes a thousand times a second, not fifty thousand: on
/// a rank whose evaluation threads share the core, those wake-ups cost evaluations.
pub(super) fn pause(last: Option<Instant>, spin: Duration) {
    let idle = last.map(|t| t.elapsed());
    match idle {
        Some(idle) if idle < spin => std::hint::spin_loop(),
        Some(idle) => std::thread::sleep((idle / 20).clamp(POLL, LONGEST_POLL)),
        None => std::thread::sleep(POLL),
    }
}

/// The lowest speed a rank is given (see `State::speeds`), so that one badly starved batch
/// does not shut a rank out of the next.
const MIN_SPEED: f64 = 0.1;

/// Bytes MPI adds to each buffered message (`MPI_BSEND_OVERHEAD` is about 100 in OpenMPI
/// and MPICH), rounded up.
const BSEND_OVERHEAD: usize = 1024;

/// Rank 0 of the job, and the engine's executor there.
pub struct Leader {
    /// Borrowed mutably only to grow the buffer of buffered sends, between batches.
    cluster: RefCell<Cluster>,
    world: SimpleCommunicator,
    local: Local,
    /// Evaluation threads of ranks 1, 2, ...
    workers: Vec<usize>,
    timeout: Duration,
    state: RefCell<State>,
}

#[derive(Default)]
struct State {
    next_batch: u64,
    /// What each worker was sent and has not answered yet.
    busy: Vec<Option<Sent>>,
    /// When rank 0 last received an answer, or began the batch (see [`pause`]).
    last_answer: Option<Instant>,
    /// Bytes of MPI's buffer for buffered sends.
    buffer: usize,
    /// A rank stopped answering: the job can only be aborted.
    lost: bool,
    /// Evaluation time of one design on one thread, measured over the last batch.
    cost: Option<Duration>,
    /// Each rank's work so far, rank 0's first.
    loads: Vec<RankLoad>,
    /// Of the batch under way: thread-seconds spent evaluating, and designs evaluated.
    batch_work: (f64, usize),
    /// Of the batch under way, per rank (rank 0's first): when it last answered (or, on rank
    /// 0, ended its last chunk), for the time it then waited for the others.
    finished: Vec<Option<Instant>>,
    /// When the last batch ended, and the time between batches so far: rank 0 breeding,
    /// ranking and writing the run files while the other ranks wait.
    last_end: Option<Instant>,
    between: Duration,
    /// Each rank's speed (rank 0's first): the share of its threads' wall time it spent on
    /// the CPU while evaluating the last batch, 1 when unknown. A rank that shares its cores
    /// with other work (or a node running something else) gets chunks in proportion, so
    /// that it does not end a batch late with a chunk sized for a full core.
    speeds: Vec<f64>,
    /// Of the batch under way, per rank: CPU seconds its designs cost.
    batch_cpu: Vec<f64>,
    /// `SERVOPT_RANK_TRACE`: a file that gets one line per batch, per chunk and per design,
    /// and the chunk lines of the batch under way.
    trace: Option<std::fs::File>,
    chunk_lines: Vec<String>,
    batch_started: Option<Instant>,
}

/// What one rank evaluated over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RankLoad {
    pub designs: usize,
    pub chunks: usize,
    /// Seconds spent evaluating (on all of the rank's threads at once).
    pub busy_s: f64,
    /// Seconds from the rank's last answer in a batch to the batch's end, summed: the time
    /// it waited for the others to finish (the tail of each batch).
    pub tail_s: f64,
}

impl RankLoad {
    fn add(&mut self, designs: usize, busy: Duration) {
        self.designs += designs;
        self.chunks += 1;
        self.busy_s += busy.as_secs_f64();
    }
}

/// A worker's evaluations of the designs `range` of a batch (in its dispatch order), with
/// what each cost.
struct Answer {
    range: (usize, usize),
    evaluations: Vec<Evaluation>,
    costs: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Sent {
    batch: u64,
    range: (usize, usize),
    generation: usize,
    at: Instant,
}

impl Leader {
    /// Waits for every other rank's [`Hello`] and refuses the job, naming the ranks, when one
    /// could not start or runs another binary or problem (the other ranks are then told to
    /// stop). `threads` are rank 0's own evaluation threads; `timeout` bounds every wait for
    /// another rank.
    pub fn start<P: Problem + ?Sized>(
        cluster: Cluster,
        problem: &P,
        threads: usize,
        timeout: Duration,
    ) -> Result<Self, String> {
        let world = cluster.universe.world();
        let n = cluster.size();
        if n < 2 {
            return Err("a leader needs at least one other rank".into());
        }
        let local = Local::new(threads).map_err(|e| e.to_string())?;
        let mut leader = Self {
            cluster: RefCell::new(cluster),
            world,
            workers: vec![0; n - 1],
            timeout,
            state: RefCell::new(State {
                busy: vec![None; n - 1],
                loads: vec![RankLoad::default(); n],
                finished: vec![None; n],
                speeds: vec![1.0; n],
                batch_cpu: vec![0.0; n],
                trace: open_trace(),
                ..State::default()
            }),
            local,
        };
        leader.reserve_buffer(&mut leader.state.borrow_mut(), 0, 0);
        let mine = Hello::new(problem, leader.local.threads());
        match leader.greet(&mine) {
            Ok(()) => Ok(leader),
            Err(why) => {
                leader.stop_all(1);
                Err(why)
            }
        }
    }

    fn greet(&mut self, mine: &Hello) -> Result<(), String> {
        let deadline = Instant::now() + self.timeout;
        let mut heard = vec![false; self.workers.len()];
        let mut refusals = Vec::new();
        while heard.iter().any(|h| !h) {
            let Some(probed) = self
                .world
                .any_process()
                .immediate_matched_probe_with_tag(HELLO)
            else {
                if Instant::now() > deadline {
                    let silent: Vec<String> = (1..=heard.len())
                        .filter(|r| !heard[r - 1])
                        .map(|r| r.to_string())
                        .collect();
                    return Err(format!(
                        "rank(s) {} did not report within {} s of start-up; raise --rank-timeout \
                         if loading the scenario takes longer",
                        silent.join(", "),
                        self.timeout.as_secs_f64()
                    ));
                }
                std::thread::sleep(POLL);
                continue;
            };
            let (bytes, status) = probed.matched_receive_vec::<u8>();
            let rank = status.source_rank() as usize;
            let hello: Hello = serde_json::from_slice(&bytes)
                .map_err(|e| format!("rank {rank} sent an unreadable hello: {e}"))?;
            heard[rank - 1] = true;
            self.workers[rank - 1] = hello.threads.max(1);
            refusals.extend(hello.refusal(rank, mine));
        }
        if refusals.is_empty() {
            Ok(())
        } else {
            Err(refusals.join("\n"))
        }
    }

    /// Each rank's work so far, rank 0's first: designs, chunks and time spent evaluating.
    pub fn loads(&self) -> Vec<RankLoad> {
        self.state.borrow().loads.clone()
    }

    /// Seconds so far between batches (and since the last one): the time rank 0 spent in
    /// the engine and on the run files, while the other ranks had nothing to do.
    pub fn between_batches_s(&self) -> f64 {
        let state = self.state.borrow();
        let since = state.last_end.map_or(Duration::ZERO, |t| t.elapsed());
        (state.between + since).as_secs_f64()
    }

    /// Ranks in the job, rank 0 included.
    pub fn ranks(&self) -> usize {
        self.workers.len() + 1
    }

    /// Whether a rank stopped answering; the job must then be [`abort`](Leader::abort)ed,
    /// as MPI cannot end cleanly with a rank that does not take part.
    pub fn lost_a_rank(&self) -> bool {
        self.state.borrow().lost
    }

    /// Ends the job at once with `code`: the MPI launcher stops every rank.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }

    /// Waits for the answers still due (to batches abandoned by a cancel), then tells every
    /// rank to stop. Aborts the job, after saying why, if a rank does not answer in time.
    pub fn finish(self) {
        let mut state = self.state.borrow_mut();
        while state.busy.iter().any(Option::is_some) {
            if let Err(e) = self.receive(&mut state, None) {
                eprintln!("servopt: error: {e}");
                self.abort(1);
            }
        }
        drop(state);
        self.stop_all(0);
    }

    fn stop_all(&self, code: u64) {
        for rank in 1..self.ranks() {
            self.world
                .process_at_rank(rank as i32)
                .buffered_send_with_tag(&[code][..], STOP);
        }
    }

    /// Hands out the first chunks, then takes answers and hands out the rest until every
    /// chunk is answered: `Ok(true)`. `Ok(false)` as soon as `cancel` is seen; the chunks
    /// still out are then answered into a later batch's gather, which drops them.
    #[allow(clippy::too_many_arguments)]
    fn gather(
        &self,
        state: &mut State,
        batch: (u64, usize),
        xs: &[&[f64]],
        queue: &Mutex<Queue>,
        results: &mut [Option<Evaluation>],
        costs: &mut [f64],
        cancel: &AtomicBool,
    ) -> Result<bool, MooError> {
        self.send_first(state, batch, xs, queue);
        loop {
            if cancel.load(Ordering::Relaxed) {
                return Ok(false);
            }
            let due = state.busy.iter().flatten().any(|s| s.batch == batch.0);
            if !due && lock(queue).is_empty() {
                return Ok(true);
            }
            if let Some((w, answer)) = self.receive(state, Some(batch.0))? {
                let (start, end) = answer.range;
                for (slot, e) in results[start..end].iter_mut().zip(answer.evaluations) {
                    *slot = Some(e);
                }
                costs[start..end].copy_from_slice(&answer.costs);
                self.send_next(state, w, batch, xs, queue);
            }
        }
    }

    /// A chunk to every worker that is free (one still on an abandoned batch gets work once
    /// it answers).
    fn send_first(
        &self,
        state: &mut State,
        batch: (u64, usize),
        xs: &[&[f64]],
        queue: &Mutex<Queue>,
    ) {
        for w in 0..self.workers.len() {
            if state.busy[w].is_none() {
                self.send_next(state, w, batch, xs, queue);
            }
        }
    }

    /// Whether a batch of `len` designs is so cheap that each thread's fair share of it
    /// takes less than [`CHUNK_COST`] (measured on the last batch).
    fn is_cheap(&self, state: &State, len: usize, all_threads: usize) -> bool {
        let share = len.div_ceil(all_threads.max(1)) as u32;
        state.cost.is_some_and(|c| c * share <= CHUNK_COST)
    }

    /// One answer, if one arrived within [`POLL`]: the worker it came from, and the answered
    /// range with its evaluations (empty when it is not of batch `current`). Refuses a rank
    /// that is overdue.
    fn receive(
        &self,
        state: &mut State,
        current: Option<u64>,
    ) -> Result<Option<(usize, Answer)>, MooError> {
        let Some(probed) = self
            .world
            .any_process()
            .immediate_matched_probe_with_tag(DONE)
        else {
            self.check_deadlines(state)?;
            pause(state.last_answer, SPIN);
            return Ok(None);
        };
        state.last_answer = Some(Instant::now());
        let (words, status) = probed.matched_receive_vec::<u64>();
        let rank = status.source_rank() as usize;
        let fault = |what: String| MooError::Executor(format!("rank {rank}: {what}"));
        let sent = rank
            .checked_sub(1)
            .and_then(|w| state.busy.get_mut(w))
            .and_then(Option::take)
            .ok_or_else(|| fault("answered work it was not given".into()))?;
        let (costs, done) = decode_answer(&words).map_err(|e| fault(e.to_string()))?;
        let (start, end) = sent.range;
        if done.batch != sent.batch || done.start != start || done.evaluations.len() != end - start
        {
            return Err(fault("answered other designs than it was sent".into()));
        }
        let busy = Duration::from_nanos(done.busy_ns);
        state.loads[rank].add(end - start, busy);
        if let (Some(_), Some(t0)) = (&state.trace, state.batch_started) {
            let line = format!(
                "chunk rank {rank} {start}-{end} sent {:.4} answered {:.4} busy {:.4}",
                (sent.at - t0).as_secs_f64(),
                t0.elapsed().as_secs_f64(),
                busy.as_secs_f64()
            );
            state.chunk_lines.push(line);
        }
        if current != Some(done.batch) {
            // the answer to an abandoned batch: the rank is free again, its answer not needed
            let nothing = Answer {
                range: (start, start),
                evaluations: Vec::new(),
                costs: Vec::new(),
            };
            return Ok(Some((rank - 1, nothing)));
        }
        let threads = self.workers[rank - 1] as f64;
        state.batch_work.0 += busy.as_secs_f64() * threads;
        state.batch_work.1 += end - start;
        state.finished[rank] = state.last_answer;
        state.batch_cpu[rank] += costs.iter().filter(|c| c.is_finite()).sum::<f64>();
        let answer = Answer {
            range: sent.range,
            evaluations: done.evaluations,
            costs,
        };
        Ok(Some((rank - 1, answer)))
    }

    fn check_deadlines(&self, state: &mut State) -> Result<(), MooError> {
        let late = state
            .busy
            .iter()
            .enumerate()
            .find_map(|(w, s)| s.filter(|s| s.at.elapsed() > self.timeout).map(|s| (w, s)));
        let Some((w, sent)) = late else {
            return Ok(());
        };
        state.lost = true;
        Err(MooError::Executor(format!(
            "rank {} has not answered for {} s in generation {} (it was evaluating designs \
             {}-{} of the batch): it has hung, or its node is lost (see --rank-timeout)",
            w + 1,
            self.timeout.as_secs_f64(),
            sent.generation,
            sent.range.0 + 1,
            sent.range.1
        )))
    }

    fn send_next(
        &self,
        state: &mut State,
        w: usize,
        batch: (u64, usize),
        xs: &[&[f64]],
        queue: &Mutex<Queue>,
    ) {
        let Some(range) = lock(queue).take(self.workers[w], state.speeds[w + 1]) else {
            return;
        };
        let words = encode_work(batch.0, range.start, &xs[range.clone()]);
        self.world
            .process_at_rank(w as i32 + 1)
            .buffered_send_with_tag(&words[..], WORK);
        state.busy[w] = Some(Sent {
            batch: batch.0,
            range: (range.start, range.end),
            generation: batch.1,
            at: Instant::now(),
        });
    }

    /// Makes MPI's buffer for buffered sends large enough for a batch of `len` designs of
    /// `dim` variables. Rank 0 sends with `MPI_Bsend`, which never waits for the receiver,
    /// so that a hung rank cannot block it past its timeout. A worker holds at most one
    /// unanswered chunk, and has received it once it answers, so the buffer needs one chunk
    /// per worker (the chunks out at once sum to at most half the batch plus one design per
    /// worker thread) and a stop message each. It only grows when the batch does (once, at
    /// the initial population): growing waits until the buffer's messages are delivered.
    fn reserve_buffer(&self, state: &mut State, len: usize, dim: usize) {
        let threads: usize = self.workers.iter().sum();
        let designs = len / 2 + threads + self.workers.len();
        let words = designs * dim + self.workers.len() * 8;
        let needed = words * 8 + self.workers.len() * 2 * BSEND_OVERHEAD + 4096;
        if needed > state.buffer {
            self.cluster.borrow_mut().universe.set_buffer_size(needed);
            state.buffer = needed;
        }
    }
}

impl Executor for Leader {
    fn evaluate_batch(
        &self,
        generation: usize,
        xs: &[&[f64]],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Vec<Evaluation>>, MooError> {
        let unknown = vec![f64::NAN; xs.len()];
        let costed = self.evaluate_costed(generation, xs, &unknown, evaluate, cancel)?;
        Ok(costed.map(|c| c.evaluations))
    }

    /// The batch dealt costliest first by `predicted` (see [`dispatch_order`]), and put back
    /// in the order of `xs`.
    fn evaluate_costed(
        &self,
        generation: usize,
        xs: &[&[f64]],
        predicted: &[f64],
        evaluate: EvaluateFn<'_>,
        cancel: &AtomicBool,
    ) -> Result<Option<Costed>, MooError> {
        let mut state = self.state.borrow_mut();
        if state.lost {
            return Err(MooError::Executor("a rank was lost earlier".into()));
        }
        let started = Instant::now();
        let batch = state.next_batch;
        state.next_batch += 1;
        self.reserve_buffer(&mut state, xs.len(), xs.first().map_or(0, |x| x.len()));
        let (order, weights) = dispatch_order(predicted, xs.len());
        let xs: Vec<&[f64]> = order.iter().map(|&i| xs[i]).collect();
        let xs = xs.as_slice();
        let all_threads = self.local.threads() + self.workers.iter().sum::<usize>();
        let threads = std::iter::once(self.local.threads()).chain(self.workers.iter().copied());
        let capacity = threads.zip(&state.speeds).map(|(t, s)| t as f64 * s).sum();
        let queue = Queue::new(xs.len(), capacity, state.cost, weights);
        let queue = Mutex::new(queue);
        let speed = state.speeds[0];
        state.batch_cpu.iter_mut().for_each(|c| *c = 0.0);
        state.batch_work = (0.0, 0);
        let before = state.loads.clone();
        state.batch_started = Some(started);
        state.finished.iter_mut().for_each(|f| *f = None);
        // the first answers come within a chunk's time of the sends: look often at first
        state.last_answer = Some(started);
        let mut results: Vec<Option<Evaluation>> = vec![None; xs.len()];
        let mut costs = vec![f64::NAN; xs.len()];
        let abandon = AtomicBool::new(false);
        let local = &self.local;
        let gen = (batch, generation);
        let here = || {
            let mine = evaluate_here(local, (&queue, speed), xs, evaluate, &abandon);
            (mine, Instant::now())
        };
        let (remote, mine) = if self.is_cheap(&state, xs.len(), all_threads) {
            // rank 0's share takes less than a chunk's worth: evaluated on this thread after
            // the sends, it spares the start of a thread, longer than the share itself
            self.send_first(&mut state, gen, xs, &queue);
            let mine = match evaluate_here(local, (&queue, speed), xs, evaluate, cancel) {
                Some(mine) => (Some(mine), Instant::now()),
                None => return Ok(None),
            };
            let gathered = &mut results;
            let remote = self.gather(&mut state, gen, xs, &queue, gathered, &mut costs, cancel);
            (remote, mine)
        } else {
            std::thread::scope(|s| {
                let mine = s.spawn(here);
                let gathered = &mut results;
                let remote = self.gather(&mut state, gen, xs, &queue, gathered, &mut costs, cancel);
                if !matches!(remote, Ok(true)) {
                    abandon.store(true, Ordering::Relaxed);
                }
                let mine = mine.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
                (remote, mine)
            })
        };
        if !remote? {
            return Ok(None);
        }
        let (Some(mine), finished) = mine else {
            return Ok(None);
        };
        state.finished[0] = Some(finished);
        self.account(&mut state, &mine);
        for (start, timed, _) in mine {
            for (k, (e, cost)) in timed.into_iter().enumerate() {
                results[start + k] = Some(e);
                costs[start + k] = cost;
            }
        }
        let mut evaluations: Vec<Option<Evaluation>> = vec![None; xs.len()];
        let mut measured = vec![f64::NAN; xs.len()];
        for (k, &i) in order.iter().enumerate() {
            evaluations[i] = results[k].take();
            measured[i] = costs[k];
        }
        self.end_batch(
            &mut state,
            (generation, started),
            &before,
            &order,
            (predicted, &measured),
        );
        let evaluations: Option<Vec<Evaluation>> = evaluations.into_iter().collect();
        Ok(evaluations.map(|evaluations| Costed {
            evaluations,
            costs: measured,
        }))
    }
}

impl Leader {
    /// Ends the accounting of a batch: each rank's tail, the time since the last batch and,
    /// with `SERVOPT_RANK_TRACE`, the batch's line and its designs' predicted and measured
    /// costs (in the batch's order).
    fn end_batch(
        &self,
        state: &mut State,
        (generation, started): (usize, Instant),
        before: &[RankLoad],
        order: &[usize],
        (predicted, measured): (&[f64], &[f64]),
    ) {
        use std::io::Write;
        let end = Instant::now();
        let gap = state.last_end.map_or(Duration::ZERO, |t| started - t);
        state.between += gap;
        state.last_end = Some(end);
        let mut line = format!(
            "batch {generation} designs {} wall {:.4} gap {:.4}",
            measured.len(),
            (end - started).as_secs_f64(),
            gap.as_secs_f64()
        );
        for rank in 0..state.loads.len() {
            let threads = if rank == 0 {
                self.local.threads()
            } else {
                self.workers[rank - 1]
            };
            let busy = state.loads[rank].busy_s - before[rank].busy_s;
            if busy > 0.0 && state.batch_cpu[rank] > 0.0 {
                let speed = state.batch_cpu[rank] / (busy * threads as f64);
                state.speeds[rank] = speed.clamp(MIN_SPEED, 1.0);
            }
            let tail = state.finished[rank].map_or(end - started, |f| end - f);
            state.loads[rank].tail_s += tail.as_secs_f64();
            let (now, then) = (&state.loads[rank], &before[rank]);
            line += &format!(
                " | rank {rank} designs {} chunks {} busy {:.4} tail {:.4} speed {:.2}",
                now.designs - then.designs,
                now.chunks - then.chunks,
                now.busy_s - then.busy_s,
                tail.as_secs_f64(),
                state.speeds[rank]
            );
        }
        let Some(trace) = state.trace.as_mut() else {
            return;
        };
        let _ = writeln!(trace, "{line}");
        for chunk in state.chunk_lines.drain(..) {
            let _ = writeln!(trace, "{chunk}");
        }
        for (k, &i) in order.iter().enumerate() {
            let p = predicted.get(i).copied().unwrap_or(f64::NAN);
            let m = measured[i];
            let _ = writeln!(trace, "design {generation} {k} {i} {p:.6} {m:.6}");
        }
    }

    /// Adds rank 0's chunks of a completed batch to its load, and measures the cost of one
    /// design from the whole batch, for the next one's chunks.
    fn account(&self, state: &mut State, mine: &[Chunk]) {
        let threads = self.local.threads() as f64;
        for (_, evaluations, busy) in mine {
            state.loads[0].add(evaluations.len(), *busy);
            let cpu = evaluations.iter().map(|(_, c)| c).filter(|c| c.is_finite());
            state.batch_cpu[0] += cpu.sum::<f64>();
            state.batch_work.0 += busy.as_secs_f64() * threads;
            state.batch_work.1 += evaluations.len();
        }
        let (thread_s, designs) = state.batch_work;
        if designs > 0 {
            state.cost = Some(Duration::from_secs_f64(thread_s / designs as f64));
        }
    }
}

/// A chunk rank 0 evaluated: where it starts in the batch, each design's evaluation and
/// cost, and how long the chunk took.
type Chunk = (usize, Vec<(Evaluation, f64)>, Duration);

/// Rank 0's own share: chunks taken from the queue and evaluated on its threads. `None` once
/// `abandon` is set.
fn evaluate_here(
    local: &Local,
    (queue, speed): (&Mutex<Queue>, f64),
    xs: &[&[f64]],
    evaluate: EvaluateFn<'_>,
    abandon: &AtomicBool,
) -> Option<Vec<Chunk>> {
    let mut done = Vec::new();
    loop {
        // the lock is released before the evaluations (a `while let` would hold it through
        // them, and keep rank 0's main thread from dealing chunks to the other ranks)
        let next = lock(queue).take(local.threads(), speed);
        let Some(range) = next else {
            return Some(done);
        };
        let started = Instant::now();
        let timed = local.evaluate_timed(&xs[range.clone()], evaluate, abandon)?;
        done.push((range.start, timed, started.elapsed()));
    }
}

/// The order in which a batch is dealt, costliest first by `predicted` (ties, and a batch
/// with no prediction, in the batch's order), and each design's predicted cost in that
/// order (`None` when nothing is predicted). A design without a prediction counts as an
/// average one. A synchronous generation ends with its last evaluation: started first, the
/// long ones overlap the rest, and the batch ends with short ones on every rank, instead
/// of one rank finishing a long design alone while the others wait.
fn dispatch_order(predicted: &[f64], len: usize) -> (Vec<usize>, Option<Vec<f64>>) {
    let known: Vec<f64> = predicted
        .iter()
        .copied()
        .filter(|c| c.is_finite())
        .collect();
    let mut order: Vec<usize> = (0..len).collect();
    if known.is_empty() || predicted.len() != len || plain_dispatch() {
        return (order, None);
    }
    let mean = known.iter().sum::<f64>() / known.len() as f64;
    let cost = |i: usize| {
        let c = predicted[i];
        if c.is_finite() {
            c.max(0.0)
        } else {
            mean
        }
    };
    // stable: equal predictions keep the batch's order
    order.sort_by(|&a, &b| cost(b).total_cmp(&cost(a)));
    let weights = order.iter().map(|&i| cost(i)).collect();
    (order, Some(weights))
}

/// `SERVOPT_DISPATCH=plain`: deal in the batch's order, ignoring predictions (to measure
/// what the cost-aware order gains).
fn plain_dispatch() -> bool {
    std::env::var("SERVOPT_DISPATCH").is_ok_and(|v| v == "plain")
}

/// The file `SERVOPT_RANK_TRACE` names, if any: see [`Leader::end_batch`].
fn open_trace() -> Option<std::fs::File> {
    let path = std::env::var_os("SERVOPT_RANK_TRACE")?;
    std::fs::File::create(path).ok()
}

fn lock(queue: &Mutex<Queue>) -> std::sync::MutexGuard<'_, Queue> {
    queue.lock().unwrap_or_else(|p| p.into_inner())
}

/// The designs of a batch not yet handed out, dealt in guided chunks: a rank with `t`
/// threads takes `t / T` of half of what remains (`T` all ranks' threads), and never less
/// than one design per thread. Threads are counted at their rank's speed (a rank getting
/// half of its cores counts half). Early chunks are large (few messages), late ones small, so
/// that ranks finish together however evaluation times vary.
///
/// When one design's cost is known (measured on the last batch), a chunk also holds at
/// least [`CHUNK_COST`] of work per thread, but never more than the rank's fair share
/// `t / T` of the batch: cheap batches go out in one chunk per rank. When it is not known
/// (the first batch of a run), every chunk holds one design per thread: a large first chunk
/// of costly designs would end the batch alone.
///
/// When each design's cost is predicted (the queue then holds the costliest first), "what
/// remains" and the shares are counted in predicted seconds rather than in designs: a
/// design predicted to cost a quarter of the batch goes out alone, and a run of cheap ones
/// together.
#[derive(Debug)]
pub struct Queue {
    next: usize,
    len: usize,
    /// All ranks' threads, each counted at its rank's speed.
    capacity: f64,
    /// Designs per thread that make a chunk worth [`CHUNK_COST`]; `None` when the cost of
    /// a design is not known yet.
    per_thread: Option<usize>,
    /// Predicted seconds of each design, in the queue's order, and their sum from `next` on.
    weights: Option<(Vec<f64>, f64)>,
}

impl Queue {
    pub fn new(
        len: usize,
        capacity: f64,
        cost: Option<Duration>,
        weights: Option<Vec<f64>>,
    ) -> Self {
        let per_thread = cost.map(|c| {
            let n = CHUNK_COST.as_secs_f64() / c.as_secs_f64().max(1e-9);
            n.ceil().clamp(1.0, len.max(1) as f64) as usize
        });
        let weights = weights.filter(|w| w.len() == len).map(|w| {
            let sum = w.iter().sum();
            (w, sum)
        });
        Self {
            next: 0,
            len,
            capacity: capacity.max(MIN_SPEED),
            per_thread,
            weights,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.next == self.len
    }

    /// The next chunk for a rank of `threads` threads at `speed` (1 for a rank that has its
    /// cores to itself).
    pub fn take(&mut self, threads: usize, speed: f64) -> Option<Range<usize>> {
        let remaining = self.len - self.next;
        if remaining == 0 {
            return None;
        }
        let share = (threads as f64 * speed / self.capacity).min(1.0);
        let size = match (&self.weights, self.per_thread) {
            (None, None) => threads,
            (None, Some(per_thread)) => {
                let guided = (0.5 * remaining as f64 * share).ceil() as usize;
                let fair = (self.len as f64 * share).ceil() as usize;
                let worth = (threads * per_thread).min(fair);
                guided.max(worth).max(threads)
            }
            (Some((weights, left)), _) => {
                let total: f64 = weights.iter().sum();
                let guided = 0.5 * left * share;
                let worth = (threads as f64 * CHUNK_COST.as_secs_f64()).min(total * share);
                let target = guided.max(worth);
                let mut size = 0;
                let mut sum = 0.0;
                for &w in &weights[self.next..] {
                    if size >= threads && sum + w > target {
                        break;
                    }
                    sum += w;
                    size += 1;
                }
                size
            }
        };
        let size = size.clamp(1, remaining);
        let start = self.next;
        self.next += size;
        if let Some((weights, left)) = &mut self.weights {
            *left -= weights[start..self.next].iter().sum::<f64>();
        }
        Some(start..self.next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guided_chunks_cover_the_batch_once_and_shrink() {
        let mut queue = Queue::new(100, 2.0, Some(Duration::from_millis(20)), None);
        let mut sizes = Vec::new();
        let mut next = 0;
        while let Some(r) = queue.take(1, 1.0) {
            assert_eq!(r.start, next);
            next = r.end;
            sizes.push(r.len());
        }
        assert_eq!(next, 100);
        assert_eq!(sizes[0], 25);
        assert!(sizes.windows(2).all(|w| w[1] <= w[0]), "{sizes:?}");
        assert_eq!(*sizes.last().unwrap(), 1);
    }

    #[test]
    fn a_rank_gets_at_least_one_design_per_thread() {
        let mut queue = Queue::new(10, 16.0, Some(Duration::from_secs(1)), None);
        assert_eq!(queue.take(8, 1.0), Some(0..8));
        assert_eq!(queue.take(8, 1.0), Some(8..10));
        assert_eq!(queue.take(8, 1.0), None);
    }

    #[test]
    fn cheap_designs_go_in_one_chunk_per_rank_and_dear_ones_one_per_thread() {
        // 1 µs a design: the batch is worth less than a chunk, so each rank gets its share
        let mut cheap = Queue::new(100, 3.0, Some(Duration::from_micros(1)), None);
        assert_eq!(cheap.take(1, 1.0), Some(0..34));
        assert_eq!(cheap.take(2, 1.0), Some(34..100));
        // 1 ms a design: two designs a thread make a chunk worth 2 ms
        let mut middling = Queue::new(100, 4.0, Some(Duration::from_millis(1)), None);
        let mut sizes = Vec::new();
        while let Some(r) = middling.take(2, 1.0) {
            sizes.push(r.len());
        }
        assert_eq!(sizes[0], 25);
        assert_eq!(sizes.iter().sum::<usize>(), 100);
        assert!(sizes.iter().rev().skip(1).all(|&s| s >= 4), "{sizes:?}");
        assert!(sizes.len() < 20, "{sizes:?}");
        // 20 ms a design: the guided chunks down to one design per thread
        let mut dear = Queue::new(100, 2.0, Some(Duration::from_millis(20)), None);
        let mut sizes = Vec::new();
        while let Some(r) = dear.take(1, 1.0) {
            sizes.push(r.len());
        }
        assert_eq!(sizes[..4], [25, 19, 14, 11]);
        assert_eq!(*sizes.last().unwrap(), 1);
        // unknown: one design per thread
        let mut unknown = Queue::new(10, 4.0, None, None);
        assert_eq!(unknown.take(3, 1.0), Some(0..3));
        assert_eq!(unknown.take(1, 1.0), Some(3..4));
    }

    #[test]
    fn predicted_costs_cut_the_chunks_costliest_first() {
        let (order, weights) = dispatch_order(&[1.0, f64::NAN, 5.0, 1.0, 3.0], 5);
        // the unknown design counts as an average one (2.5); ties keep the batch's order
        assert_eq!(order, [2, 4, 1, 0, 3]);
        let weights = weights.unwrap();
        assert_eq!(weights, [5.0, 3.0, 2.5, 1.0, 1.0]);
        // two ranks of one thread: the first chunk is the costliest design alone (a quarter
        // of the predicted 12.5 s is less than it), the last ones one design each
        let mut queue = Queue::new(5, 2.0, Some(Duration::from_secs(2)), Some(weights));
        assert_eq!(queue.take(1, 1.0), Some(0..1));
        assert_eq!(queue.take(1, 1.0), Some(1..2));
        assert_eq!(queue.take(1, 1.0), Some(2..3));
        assert_eq!(queue.take(1, 1.0), Some(3..4));
        assert_eq!(queue.take(1, 1.0), Some(4..5));
        assert_eq!(queue.take(1, 1.0), None);
        // many cheap designs, predicted: a chunk is worth about CHUNK_COST a thread
        let cheap = vec![1e-4; 1000];
        let mut queue = Queue::new(1000, 2.0, Some(Duration::from_micros(100)), Some(cheap));
        let first = queue.take(1, 1.0).unwrap();
        assert_eq!(first.len(), 250);
        let (order, none) = dispatch_order(&[f64::NAN; 3], 3);
        assert_eq!((order, none), (vec![0, 1, 2], None));
    }

    #[test]
    fn a_slow_rank_gets_chunks_in_proportion_to_its_speed() {
        // rank 0 at full speed, rank 1 at a quarter: 1.25 threads' worth in all
        let mut queue = Queue::new(100, 1.25, Some(Duration::from_millis(20)), None);
        assert_eq!(queue.take(1, 0.25).map(|r| r.len()), Some(10));
        assert_eq!(queue.take(1, 1.0).map(|r| r.len()), Some(36));
        let mut weighted = Queue::new(4, 1.25, None, Some(vec![1.0; 4]));
        assert_eq!(weighted.take(1, 0.25), Some(0..1));
        assert_eq!(weighted.take(1, 1.0), Some(1..2));
    }
}
