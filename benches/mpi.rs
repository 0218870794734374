//! The MPI executor against evaluation in one process, within one run (feature `mpi`):
//!
//! - `zdt1_pop100`: one batch of 100 ZDT1 designs (about a microsecond each), so that the
//!   MPI batch's time is its overhead: the cost of spreading and gathering a generation;
//! - `nachi_pop40`: one batch of 40 designs of the paper's case, 1 rank x 1 thread against
//!   N ranks x 1 thread: the speedup. It first prints the spread of the evaluation times.
//!
//! Before criterion, each executor evaluates the batch once: the answers are compared bit
//! for bit and the share of the CPU rank 0 had is printed (on a shared machine a wall-time
//! ratio says as much about the other processes as about MPI). At the end it prints each
//! rank's designs, chunks and busy time: the load balance. The end-to-end speedup of a real
//! search is `benches/mpi-speedup.sh`.
//!
//! Run under the launcher, rank 0 running criterion and the others serving it:
//!
//! ```text
//! cargo build --release --features mpi --bench mpi
//! mpirun -n 2 target/release/deps/mpi-<hash> --bench              # ZDT1 overhead
//! SERVOPT_BENCH_PROBLEM=nachi mpirun -n 2 target/release/deps/mpi-<hash> --bench
//! ```

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use criterion::Criterion;
use servopt::cluster::{serve, Cluster, Leader};
use servopt::design::problem::DesignProblem;
use servopt::design::Evaluator;
use servopt::moo::testproblems::{Zdt, ZdtShape};
use servopt::moo::{Config, EvaluateFn, Evaluation, Executor, Local, Nsga2, Problem};
use servopt::sim::Mode;

fn main() {
    let cluster = Cluster::join().expect("MPI starts");
    if cluster.size() < 2 {
        eprintln!("benches/mpi.rs compares ranks: run it under `mpirun -n 2` (see its docs)");
        return;
    }
    match std::env::var("SERVOPT_BENCH_PROBLEM").as_deref() {
        Ok("nachi") => {
            let loaded = servopt::scenario::load(None, None).expect("the paper's scenario");
            let evaluator = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("evaluator");
            let problem = DesignProblem::new(evaluator, Mode::Fast);
            bench(cluster, &problem, 40, "nachi", true);
        }
        _ => bench(cluster, &Zdt::standard(ZdtShape::Zdt1), 100, "zdt1", false),
    }
}

fn bench<P: Problem>(cluster: Cluster, problem: &P, population: usize, name: &str, spread: bool) {
    if cluster.rank() != 0 {
        let _ = serve(cluster, Ok(problem), 1);
        return;
    }
    let leader = Leader::start(cluster, problem, 1, Duration::from_secs(60)).expect("ranks agree");
    let config = Config {
        population,
        threads: 1,
        seed: 1,
        ..Config::default()
    };
    // the initial population: random designs over the whole search space
    let engine = Nsga2::new(problem, config).expect("engine");
    let xs: Vec<&[f64]> = engine
        .population()
        .iter()
        .map(|i| i.design().x.as_slice())
        .collect();
    if spread {
        print_spread(problem, &xs);
    }
    let local = Local::new(1).expect("one thread");
    let evaluate = |x: &[f64]| problem.evaluate(x);
    let never = AtomicBool::new(false);
    check_once(&local, &leader, &xs, &evaluate);
    let mut c = Criterion::default().configure_from_args();
    if spread {
        c = c.sample_size(10);
    }
    let mut group = c.benchmark_group(format!("{name}_pop{population}"));
    group.bench_function("1_rank_x_1_thread", |b| {
        b.iter(|| {
            local
                .evaluate_batch(0, &xs, &evaluate, &never)
                .expect("local")
        })
    });
    let ranks = format!("{}_ranks_x_1_thread", leader.ranks());
    group.bench_function(ranks, |b| {
        b.iter(|| {
            leader
                .evaluate_batch(0, &xs, &evaluate, &never)
                .expect("mpi")
        })
    });
    group.finish();
    c.final_summary();
    print_loads(&leader);
    leader.finish();
}

/// One batch timed on each executor, the answers compared bit for bit: a speedup is only
/// worth quoting for the same evaluations.
fn check_once(local: &Local, leader: &Leader, xs: &[&[f64]], evaluate: EvaluateFn<'_>) {
    let never = AtomicBool::new(false);
    let time = |e: &dyn Executor| {
        let (t, cpu) = (Instant::now(), cpu_seconds());
        let out = e.evaluate_batch(0, xs, evaluate, &never).expect("batch");
        let wall = t.elapsed().as_secs_f64();
        eprintln!(
            "  rank 0 had the CPU {:.0} % of the batch's wall time",
            100.0 * (cpu_seconds() - cpu) / wall
        );
        (wall * 1e3, out.expect("not cancelled"))
    };
    let (t1, one) = time(local);
    let (tn, many) = time(leader);
    let bits = |v: &[Evaluation]| -> Vec<u64> {
        v.iter()
            .flat_map(|e| e.objectives.iter().chain(&e.constraints))
            .map(|f| f.to_bits())
            .collect()
    };
    assert_eq!(bits(&one), bits(&many), "the ranks' evaluations differ");
    eprintln!(
        "one batch of {}: {t1:.2} ms on 1 rank, {tn:.2} ms on {} ranks ({:.2}x), same bits",
        xs.len(),
        leader.ranks(),
        t1 / tn
    );
}

/// User and system CPU seconds of this process, all threads (Linux's /proc; 0 elsewhere).
/// On a shared machine a batch's wall time depends on how much CPU the other processes
/// leave: this says how much this one got.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // the fields after the command name, which is in parentheses and may hold spaces
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name; the clock
    // tick is 100 Hz on Linux
    (ticks(11) + ticks(12)) / 100.0
}

/// Designs, chunks and busy time of each rank over the whole bench.
fn print_loads(leader: &Leader) {
    for (rank, load) in leader.loads().iter().enumerate() {
        eprintln!(
            "rank {rank}: {} designs in {} chunks, {:.3} s evaluating",
            load.designs, load.chunks, load.busy_s
        );
    }
}

/// Minimum, median, 90th percentile and maximum of one evaluation's time over `xs`.
fn print_spread<P: Problem>(problem: &P, xs: &[&[f64]]) {
    let mut ms: Vec<f64> = xs
        .iter()
        .map(|x| {
            let t = Instant::now();
            std::hint::black_box(problem.evaluate(x));
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    eprintln!(
        "evaluation time over {} random designs, ms: min {:.3}, median {:.3}, p90 {:.3}, max {:.3}, mean {:.3}",
        ms.len(),
        at(0.0),
        at(0.5),
        at(0.9),
        at(1.0),
        ms.iter().sum::<f64>() / ms.len() as f64
    );
}
