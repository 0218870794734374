//! One evaluation of M_A, C_A qdot_a + g_A for the Nachi arm (five moving bodies, n_a = 3) at
//! IK(P1): what the closed-loop simulator pays per right-hand side.
//!
//! `cargo bench --bench dynamics`: median 456 ns on this machine (473 ns for the previous
//! version, which also kept M for calls at a repeated q, in the same session). Alternating
//! between two positions, as a right-hand side sees them.

#[path = "../tests/dynamics_common/mod.rs"]
mod dynamics_common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use dynamics_common::{nachi_robot, P1, SEED_P1};
use servopt::model::{solve_ik, ActuatedModel};

fn mass_and_bias(c: &mut Criterion) {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let qa = solve_ik(&mut model, P1, &SEED_P1, 1e-10).unwrap().qa;
    // two positions in turn, as the integrator's stages give them
    let nearby: Vec<f64> = qa.iter().map(|q| q + 1e-3).collect();
    let positions = [qa, nearby];
    let dqa = [0.4, -0.3, 0.8];
    let (mut m_a, mut h_a) = ([0.0; 9], [0.0; 3]);
    let mut k = 0;
    c.bench_function("nachi mass_and_bias", |b| {
        b.iter(|| {
            k ^= 1;
            let qa = &positions[k];
            model.mass_and_bias(black_box(qa), black_box(&dqa), &mut m_a, &mut h_a);
            black_box((&m_a, &h_a));
        })
    });
}

criterion_group!(benches, mass_and_bias);
criterion_main!(benches);
