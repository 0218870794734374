//! One search spread over MPI ranks (`mpirun -n N servopt optimize ...`), for any
//! [`Problem`]: like the optimizer, this layer knows nothing of motors.
//!
//! Rank 0, the [`Leader`], runs NSGA-II and is the engine's [`Executor`](crate::moo::Executor):
//! each generation's batch of decision vectors is cut into chunks that ranks take as they
//! become free (a work queue, rank 0's own threads included), and the answers are put back
//! in the batch's order. Evaluation is a pure function of the decision vector and every value
//! travels bit for bit, so the front is the one a single process finds, whatever the number
//! of ranks or threads. The other ranks [`serve`]: they build the same problem from the same
//! files, say hello, and evaluate what they are sent until told to stop.
//!
//! At start-up rank 0 refuses to run with a rank whose binary or problem differs from its own
//! (see [`Hello`]). During the run a rank that has not answered within the timeout is named
//! with its generation, and the job is aborted; a rank that dies is caught by the MPI
//! launcher, which ends the whole job (docs/cluster.md says what each covers).

mod follower;
mod leader;
pub mod wire;

use std::io::Read;

use mpi::environment::Universe;
use mpi::Threading;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::moo::Problem;

pub use follower::serve;
pub use leader::{Leader, RankLoad};

/// Message tags.
const HELLO: i32 = 1;
const WORK: i32 = 2;
const DONE: i32 = 3;
const STOP: i32 = 4;

/// The MPI job this process is part of.
pub struct Cluster {
    universe: Universe,
}

impl Cluster {
    /// Initializes MPI. Outside an MPI launcher this is a job of one rank.
    pub fn join() -> Result<Self, String> {
        // Only the main thread calls MPI; rank 0's evaluation threads never do.
        let (universe, _) = mpi::initialize_with_threading(Threading::Funneled)
            .ok_or("MPI was already initialized")?;
        Ok(Self { universe })
    }

    pub fn rank(&self) -> usize {
        use mpi::traits::Communicator;
        self.universe.world().rank() as usize
    }

    pub fn size(&self) -> usize {
        use mpi::traits::Communicator;
        self.universe.world().size() as usize
    }

    /// Ends the whole job at once with `code` (the MPI launcher stops every rank).
    pub fn abort(&self, code: i32) -> ! {
        use mpi::traits::Communicator;
        self.universe.world().abort(code)
    }
}

/// What each rank tells rank 0 at start-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// The program's version and the SHA-256 of its executable file: ranks built from
    /// different sources, or with different compilers or flags, may round differently.
    pub binary: String,
    /// [`problem_fingerprint`] of the problem the rank built.
    pub problem: String,
    /// Evaluation threads the rank runs.
    pub threads: usize,
    /// Why the rank could not build its problem or its threads, if it could not.
    pub error: Option<String>,
}

impl Hello {
    pub fn new<P: Problem + ?Sized>(problem: &P, threads: usize) -> Self {
        Self {
            binary: binary_identity(),
            problem: problem_fingerprint(problem),
            threads,
            error: None,
        }
    }

    pub fn failed(error: String) -> Self {
        Self {
            binary: binary_identity(),
            problem: String::new(),
            threads: 0,
            error: Some(error),
        }
    }

    /// Why rank `rank`, saying `self`, cannot join rank 0 saying `leader`; `None` when it can.
    pub fn refusal(&self, rank: usize, leader: &Hello) -> Option<String> {
        if let Some(e) = &self.error {
            return Some(format!("rank {rank} could not start: {e}"));
        }
        if self.binary != leader.binary {
            return Some(format!(
                "rank {rank} runs another servopt binary ({}) than rank 0 ({}); \
                 build once and run the same file on every node",
                self.binary, leader.binary
            ));
        }
        if self.problem != leader.problem {
            return Some(format!(
                "rank {rank} built another problem than rank 0 (fingerprint {}, rank 0 has {}): \
                 a different scenario, catalog or option; every rank must read the same files",
                short(&self.problem),
                short(&leader.problem)
            ));
        }
        None
    }
}

/// SHA-256 of everything a rank's evaluations depend on besides the decision vector: the
/// problem's [`identity`](Problem::identity) (for servopt's design problem, the hashes of the
/// scenario and catalog and the integrator) and its shape.
pub fn problem_fingerprint<P: Problem + ?Sized>(problem: &P) -> String {
    let variables = serde_json::to_string(problem.variables()).unwrap_or_default();
    let text = format!(
        "{}\n{variables}\n{} objectives, {} constraints",
        problem.identity(),
        problem.n_objectives(),
        problem.n_constraints()
    );
    hex(&Sha256::digest(text.as_bytes()))
}

/// `servopt VERSION sha256 HASH` of the running executable (the version alone when it cannot
/// be read).
fn binary_identity() -> String {
    let version = env!("CARGO_PKG_VERSION");
    match executable_digest() {
        Some(d) => format!("servopt {version}, executable sha256 {}", short(&d)),
        None => format!("servopt {version}"),
    }
}

fn executable_digest() -> Option<String> {
    let mut file = std::fs::File::open(std::env::current_exe().ok()?).ok()?;
    let mut hasher = Sha256::new();
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut chunk).ok()?;
        if n == 0 {
            return Some(hex(&hasher.finalize()));
        }
        hasher.update(&chunk[..n]);
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(16)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::moo::testproblems::{Zdt, ZdtShape};

    #[test]
    fn a_rank_with_another_problem_or_binary_is_refused_and_named() {
        let leader = Hello::new(&Zdt::standard(ZdtShape::Zdt1), 2);
        let same = Hello::new(&Zdt::standard(ZdtShape::Zdt1), 4);
        assert_eq!(same.refusal(1, &leader), None, "thread counts may differ");
        let other = Hello::new(&Zdt::new(ZdtShape::Zdt1, 5), 2);
        let why = other.refusal(2, &leader).unwrap();
        assert!(
            why.contains("rank 2") && why.contains("another problem"),
            "{why}"
        );
        let rebuilt = Hello {
            binary: "servopt 0.0.0".into(),
            ..leader.clone()
        };
        assert!(rebuilt.refusal(3, &leader).unwrap().contains("binary"));
        let broken = Hello::failed("scenario.toml: not found".into());
        assert!(broken.refusal(1, &leader).unwrap().contains("not found"));
    }
}
