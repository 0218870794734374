//! Ranks 1, 2, ...: say hello, then evaluate what rank 0 sends until it says stop.

use mpi::point_to_point::MatchedReceiveVec;
use mpi::traits::{Communicator, Destination, Source};

use super::wire::{decode_work, encode_done};
use super::{Cluster, Hello, DONE, HELLO, STOP, WORK};
use crate::moo::{Local, Problem};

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
            super::leader::pause(last);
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
        let evaluations = local.evaluate(&xs, &evaluate, &never).unwrap_or_default();
        let answer = encode_done(work.batch, work.start, &evaluations);
        leader.send_with_tag(&answer[..], DONE);
        // the next chunk usually follows at once
        last = Some(std::time::Instant::now());
    }
}
