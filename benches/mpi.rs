//! The MPI executor against evaluation in one process, within one run (feature `mpi`):
//!
//! - `zdt1_pop100`: one batch of 100 ZDT1 designs (about a microsecond each), so that the
//!   MPI batch's time is its overhead: the cost of spreading and gathering a generation;
//! - `nachi_pop40`: one batch of 40 designs of the paper's case, 1 rank x 1 thread against
//!   N ranks x 1 thread: the speedup. It first prints the spread of the evaluation times.
//!
//! Run under the launcher, rank 0 running criterion and the others serving it:
//!
//! ```text
//! cargo bench --features mpi --bench mpi --no-run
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
use servopt::moo::{Config, Executor, Local, Nsga2, Problem};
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
    leader.finish();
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
