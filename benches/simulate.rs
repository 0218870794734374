//! One full evaluation of a design on the paper's scenario in fast mode, one core: what the
//! optimizer pays 130,000 times in the paper's run (issue goal: median <= 1 ms, 5 ms worst).
//! Besides a hand-picked feasible design: the random design of median step count, the one
//! with the most steps, all 32 in a row, and each of the 32 on its own (`random_each/k`, whose
//! median over k is the median random design's time; `target/criterion/random_each/*/new/
//! estimates.json` hold the per-design medians). All as the search evaluates them, with the
//! scenario's step budgets; `evaluate_random_worst_unbudgeted` runs the most-stepping design
//! to the end, as `servopt simulate` does. `evaluate_slowest_feasible_fast` is the slowest
//! feasible design the paper-size run met (`slowest-feasible.design.toml`).

#[path = "../tests/design_common/mod.rs"]
mod design_common;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::file::parse_design;
use servopt::design::Evaluator;
use servopt::sim::Mode;
use std::hint::black_box;

fn feasible() -> Design {
    design_common::tuned(1.5, 3.0)
}

/// Designs drawn log-uniformly in the scenario's bounds: what the first generations look like.
fn random(ev: &Evaluator, count: usize) -> Vec<Design> {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    (0..count)
        .map(|_| Design::random(ev.scenario, ev.catalog, &mut rng))
        .collect()
}

fn bench(c: &mut Criterion) {
    let loaded = servopt::scenario::load_default().expect("embedded scenario");
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    ev.budgeted = true;
    let unbudgeted = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    let d = feasible();
    let o = ev.evaluate(&d, Mode::Fast, None).expect("evaluates");
    eprintln!(
        "feasible design: {} steps, feasible = {}",
        o.steps,
        o.feasible()
    );
    c.bench_function("evaluate_feasible_fast", |b| {
        b.iter(|| ev.evaluate(black_box(&d), Mode::Fast, None))
    });
    let (slow, _) = parse_design(
        include_str!("slowest-feasible.design.toml"),
        "benches/slowest-feasible.design.toml",
        &loaded.scenario,
        &loaded.catalog,
    )
    .expect("design file");
    // no budget stops a feasible design, so this is the search's slowest feasible evaluation
    c.bench_function("evaluate_slowest_feasible_fast", |b| {
        b.iter(|| ev.evaluate(black_box(&slow), Mode::Fast, None))
    });
    let designs = random(&ev, 32);
    let mut by_steps: Vec<(usize, &Design)> = designs
        .iter()
        .map(|d| (ev.evaluate(d, Mode::Fast, None).map_or(0, |o| o.steps), d))
        .collect();
    by_steps.sort_by_key(|&(steps, _)| steps);
    let total: usize = by_steps.iter().map(|&(steps, _)| steps).sum();
    let (median, worst) = (by_steps[by_steps.len() / 2], by_steps[by_steps.len() - 1]);
    eprintln!(
        "32 random designs: {} steps on average, median {}, most {}",
        total / designs.len(),
        median.0,
        worst.0
    );
    c.bench_function("evaluate_random_median_fast", |b| {
        b.iter(|| ev.evaluate(black_box(median.1), Mode::Fast, None))
    });
    c.bench_function("evaluate_random_worst_fast", |b| {
        b.iter(|| ev.evaluate(black_box(worst.1), Mode::Fast, None))
    });
    let full = unbudgeted
        .evaluate(worst.1, Mode::Fast, None)
        .map_or(0, |o| o.steps);
    eprintln!("most-stepping design without the budgets: {full} steps");
    c.bench_function("evaluate_random_worst_unbudgeted", |b| {
        b.iter(|| unbudgeted.evaluate(black_box(worst.1), Mode::Fast, None))
    });
    let mut each = c.benchmark_group("random_each");
    each.warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_secs(1));
    for (k, d) in designs.iter().enumerate() {
        each.bench_function(k.to_string(), |b| {
            b.iter(|| ev.evaluate(black_box(d), Mode::Fast, None))
        });
    }
    each.finish();
    c.bench_function("evaluate_random_fast_x32", |b| {
        b.iter(|| {
            designs
                .iter()
                .map(|d| {
                    ev.evaluate(black_box(d), Mode::Fast, None)
                        .map_or(0, |o| o.steps)
                })
                .sum::<usize>()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
