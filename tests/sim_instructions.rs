//! The workload behind the README's instruction counts, for `valgrind --tool=callgrind`:
//! the bench's 32 random designs (`benches/simulate.rs`, seed 3), each evaluated once in fast
//! mode and run to the end. Ignored in the normal suite:
//! `valgrind --tool=callgrind target/release/deps/sim_instructions-* --ignored`.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::Evaluator;
use servopt::sim::Mode;

#[test]
#[ignore = "a workload for callgrind, not a check"]
fn evaluate_the_bench_random_designs_once() {
    let loaded = servopt::scenario::load_default().expect("embedded scenario");
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let steps: usize = (0..32)
        .map(|_| Design::random(ev.scenario, ev.catalog, &mut rng))
        .map(|d| ev.evaluate(&d, Mode::Fast, None).map_or(0, |o| o.steps))
        .sum();
    eprintln!("{steps} steps");
}
