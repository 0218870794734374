//! The six-axis workload behind the README's UR10 instruction counts, for
//! `valgrind --tool=callgrind`: the `six_axis` bench's 32 random designs of
//! `scenarios/ur10.toml` (seed 3), each evaluated once in fast mode with the search's budgets.
//! `SIX_AXIS_DESIGNS=k` takes the first k only (callgrind is some 50x slower than a native
//! run). Ignored in the normal suite:
//! `valgrind --tool=callgrind target/release/deps/six_axis_instructions-* --ignored`.
//! Prints each design's steps and end, to compare two builds' step sequences.
//! `SIM_METHOD=rodasp` runs them with that fast method.

mod sim_common;

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use servopt::design::decision::Design;
use servopt::design::Evaluator;
use servopt::sim::Mode;

#[test]
#[ignore = "a workload for callgrind, not a check"]
fn evaluate_the_six_axis_bench_designs_budgeted() {
    let loaded = servopt::scenario::load(Some(Path::new("scenarios/ur10.toml")), None)
        .expect("the six-axis example loads");
    let loaded = sim_common::with_method(loaded);
    let mut ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    ev.budgeted = true;
    let count = std::env::var("SIX_AXIS_DESIGNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(32);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let designs: Vec<Design> = (0..32)
        .map(|_| Design::random(ev.scenario, ev.catalog, &mut rng))
        .collect();
    let mut total = 0;
    for (i, d) in designs.iter().take(count).enumerate() {
        let start = std::time::Instant::now();
        let o = ev.evaluate(d, Mode::Fast, None).expect("evaluates");
        eprintln!(
            "design {i}: {} steps, {:?}, feasible {}, {:.1} ms",
            o.steps,
            o.end,
            o.feasible(),
            start.elapsed().as_secs_f64() * 1e3
        );
        total += o.steps;
    }
    eprintln!("{total} steps");
}

/// Writes the same 32 designs as design files into `SIX_AXIS_DESIGN_DIR` (`d00.design.toml`
/// ...), so that two builds can `servopt simulate --json` them and their results be compared
/// number by number (how a change that moves the last bits is judged). Ignored like the rest.
#[test]
#[ignore = "writes the bench designs for a comparison, not a check"]
fn write_the_six_axis_bench_designs() {
    let Some(dir) = std::env::var_os("SIX_AXIS_DESIGN_DIR") else {
        return;
    };
    let loaded = servopt::scenario::load(Some(Path::new("scenarios/ur10.toml")), None)
        .expect("the six-axis example loads");
    let (s, catalog) = (&loaded.scenario, &loaded.catalog);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let prov = servopt::design::file::Provenance::default();
    for i in 0..32 {
        let d = Design::random(s, catalog, &mut rng);
        let file = servopt::design::file::DesignFile::new(&d, s, catalog, None, &prov);
        let path = Path::new(&dir).join(format!("d{i:02}.design.toml"));
        std::fs::write(path, file.to_toml()).expect("writes");
    }
}
