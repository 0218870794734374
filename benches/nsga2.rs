//! Engine overhead of one NSGA-II generation: population 100, DTLZ2 with 3 objectives (whose
//! evaluation is negligible), one thread, after 100 warm-up generations so that the whole
//! population sits on the first front (the costliest case for crowding and hypervolume).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use servopt::moo::testproblems::Dtlz2;
use servopt::moo::{Config, Nsga2};

fn generation(c: &mut Criterion) {
    let problem = Dtlz2::standard();
    let config = Config {
        threads: 1,
        seed: 1,
        ..Config::default()
    };
    let Ok(mut engine) = Nsga2::new(&problem, config) else {
        panic!("DTLZ2 setup is valid");
    };
    for _ in 0..100 {
        if engine.step().is_err() {
            panic!("DTLZ2 evaluations have the declared shape");
        }
    }
    c.bench_function("nsga2_generation_dtlz2_pop100", |b| {
        b.iter(|| black_box(engine.step().map(|r| r.hypervolume)))
    });
}

criterion_group!(benches, generation);
criterion_main!(benches);
