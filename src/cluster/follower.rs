//! Ranks 1, 2, ...: say hello, then evaluate what rank 0 sends until it says stop.

use std::time::{Duration, Instant};

use mpi::point_to_point::MatchedReceiveVec;
use mpi::traits::{Communicator, Destination, Source};

use super::wire::{decode_work, encode_answer, encode_done};
use super::{Cluster, Hello, DONE, HELLO, STOP, WORK};
use crate::moo::{Local, Problem};

/// For how long after its answer a rank keeps looking for the next message without sleeping:
/// long enough to cover rank 0's engine between two generations (about 0.2 ms at population
/// 100), so that the next generation's chunk is taken at once rather than after a sleep,
/// which lasts tens of microseconds longer than asked on a loaded machine. The rank has no
/// work then, so the spin takes no time from its own evaluations.
const IDLE_SPIN: Duration = Duration::from_millis(2);

/// Serves rank 0 with `problem` (or, when this rank could not build it, tells rank 0 why
/// and waits to be stopped), evaluating each chunk on `threads` threads (0: one per core).
/// `Ok` when rank 0 ended the job normally, `Err` when it refused or abandoned it; rank 0
/// reports why, so this rank prints nothing.
pub fn serve<P: Problem + ?Sized>(
    cluster: Cluster,
    problem: Result<&P, String>,
    threads: usize,
) -> Result<(), ()> {
    let world = cluster.universe.world();
    let leader = world.process_at_rank(0);
    let local = problem.and_then(|p| Ok((p, Local::new(threads).map_err(|e| e.to_string())?)));
    let hello = match &local {
        Ok((p, local)) => Hello::new(*p, local.threads()),
        Err(e) => Hello::failed(e.clone()),
    };
    let bytes = serde_json::to_vec(&hello).unwrap_or_default();
    leader.send_with_tag(&bytes[..], HELLO);
    let mut last = None;
    loop {
        let Some((message, status)) = leader.immediate_matched_probe() else {
            super::leader::pause(last, IDLE_SPIN);
            continue;
        };
        if status.tag() == STOP {
            let (code, _) = (message, status).matched_receive_vec::<u64>();
            return if code.first() == Some(&0) {
                Ok(())
            } else {
                Err(())
            };
        }
        let (words, _) = (message, status).matched_receive_vec::<u64>();
        // rank 0 sends work only to a rank that said a clean hello
        let (Ok((problem, local)), WORK) = (&local, status.tag()) else {
            return Err(());
        };
        let Ok(work) = decode_work(&words) else {
            return Err(());
        };
        let xs: Vec<&[f64]> = work.xs.iter().map(Vec::as_slice).collect();
        let evaluate = |x: &[f64]| problem.evaluate(x);
        let never = std::sync::atomic::AtomicBool::new(false);
        let started = Instant::now();
        let timed = local
            .evaluate_timed(&xs, &evaluate, &never)
            .unwrap_or_default();
        let busy_ns = started.elapsed().as_nanos() as u64;
        let (evaluations, costs): (Vec<_>, Vec<_>) = timed.into_iter().unzip();
        let done = encode_done(work.batch, work.start, busy_ns, &evaluations);
        let answer = encode_answer(&costs, &done);
        leader.send_with_tag(&answer[..], DONE);
        // the next chunk usually follows at once
        last = Some(Instant::now());
    }
}
