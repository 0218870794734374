//! The shipped six-axis example (`scenarios/ur10.toml`, a UR10 from its URDF, n_a = 6):
//! M_A and C_A qdot_a + g_A with the motors mounted, and one budgeted fast evaluation (as the
//! search runs it) of the median of 32 random designs, and of all 32 in a row.
//!
//! `cargo bench --bench six_axis`. Goals (issue #16): `ur10 mass_and_bias` <= 2 us, median
//! evaluation <= 4 ms. Measured numbers are in README.md ("Speed").

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::{Design, Evaluator};
use servopt::model::{motor_inertial, ActuatedModel};
use servopt::sim::Mode;

fn bench(c: &mut Criterion) {
    let loaded = servopt::scenario::load(Some(Path::new("scenarios/ur10.toml")), None)
        .expect("the six-axis example loads");
    let (s, catalog) = (&loaded.scenario, &loaded.catalog);
    let mut ev = Evaluator::new(s, catalog).expect("IK");
    ev.budgeted = true;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let designs: Vec<Design> = (0..32)
        .map(|_| Design::random(s, catalog, &mut rng))
        .collect();

    // the dynamics with the first design's motors mounted, at IK(P1) and a nearby point
    let bodies: Vec<_> = s
        .actuators
        .iter()
        .zip(&designs[0].motors)
        .map(|(a, &m)| motor_inertial(&catalog.motors[m], &a.mount, s.motor_body).expect("mounts"))
        .collect();
    let mut model = ActuatedModel::new(&s.robot, &bodies).expect("model");
    let nearby: Vec<f64> = ev.cycle().start.iter().map(|q| q + 1e-3).collect();
    let positions = [ev.cycle().start.clone(), nearby];
    let dqa = [0.4, -0.3, 0.8, 0.2, -0.5, 0.1];
    let (mut m_a, mut h_a) = ([0.0; 36], [0.0; 6]);
    let mut k = 0;
    c.bench_function("ur10 mass_and_bias", |b| {
        b.iter(|| {
            k ^= 1;
            model.mass_and_bias(
                black_box(&positions[k]),
                black_box(&dqa),
                &mut m_a,
                &mut h_a,
            );
            black_box((&m_a, &h_a));
        })
    });

    let mut by_steps: Vec<(usize, &Design)> = designs
        .iter()
        .map(|d| (ev.evaluate(d, Mode::Fast, None).map_or(0, |o| o.steps), d))
        .collect();
    by_steps.sort_by_key(|&(steps, _)| steps);
    let median = by_steps[by_steps.len() / 2];
    eprintln!(
        "32 random ur10 designs: median {} steps, most {}",
        median.0,
        by_steps[by_steps.len() - 1].0
    );
    c.bench_function("ur10 evaluate_random_median_fast", |b| {
        b.iter(|| ev.evaluate(black_box(median.1), Mode::Fast, None))
    });
    c.bench_function("ur10 evaluate_random_fast_x32", |b| {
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
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
