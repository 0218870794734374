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

/// One evaluation of the profiled search: how it ended, its CPU seconds, its steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Feasible,
    CompletedInfeasible,
    /// Stopped by `simulation.max_steps_infeasible`: a margin was already broken.
    StoppedAtBudget,
    /// Stopped by `simulation.max_steps` with its margins so far intact (a ringing design).
    StepLimit,
    Diverged,
}

/// [`servopt::design::problem::DesignProblem`] with each evaluation timed in the thread's CPU
/// time and sorted by how it ended. Its evaluations are the adapter's own, so the search is
/// the one `servopt optimize` runs (the front and history are compared in the test's use).
struct Profiled<'a> {
    inner: servopt::design::problem::DesignProblem<'a>,
    log: std::sync::Mutex<Vec<(Kind, f64, usize)>>,
}

fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to write to; the clock is POSIX.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

impl servopt::moo::Problem for Profiled<'_> {
    fn variables(&self) -> &[servopt::moo::Variable] {
        self.inner.variables()
    }
    fn n_objectives(&self) -> usize {
        self.inner.n_objectives()
    }
    fn n_constraints(&self) -> usize {
        self.inner.n_constraints()
    }
    fn identity(&self) -> String {
        self.inner.identity()
    }
    /// [`servopt::design::problem::DesignProblem`]'s evaluation, written out to keep the
    /// outcome: the same objectives, constraints and label.
    fn evaluate(&self, x: &[f64]) -> servopt::moo::Evaluation {
        use servopt::design::problem::{case_label, constraint_vector};
        use servopt::sim::RunEnd;
        let start = thread_cpu_seconds();
        let outcome = self
            .inner
            .evaluator
            .evaluate(&self.inner.design(x), Mode::Fast, None);
        let cpu = thread_cpu_seconds() - start;
        let Ok(o) = outcome else {
            let floor = servopt::design::constraints::MARGIN_FLOOR;
            return servopt::moo::Evaluation::new(
                vec![f64::MAX; 3],
                vec![floor; self.n_constraints()],
            );
        };
        let broken = o.margins.iter().any(|m| m.margin < 0.0);
        let kind = match o.end {
            RunEnd::Completed if broken => Kind::CompletedInfeasible,
            RunEnd::Completed => Kind::Feasible,
            RunEnd::StepLimit { .. } if broken => Kind::StoppedAtBudget,
            RunEnd::StepLimit { .. } => Kind::StepLimit,
            RunEnd::Diverged { .. } => Kind::Diverged,
        };
        self.log.lock().unwrap().push((kind, cpu, o.steps));
        let sortable = |v: f64| if v.is_finite() { v } else { 1e30 };
        servopt::moo::Evaluation {
            objectives: o.objectives.as_array().map(sortable).to_vec(),
            constraints: constraint_vector(&o),
            label: case_label(&o),
        }
    }
}

/// The hypervolume of a front's feasible members over fixed bounds, the same for every run
/// compared (f1 3e3-8e3 W^2 s, f2 0-5e-4 rad^2 s, f3 1.5-4.0 kg, reference point 1.1 in each
/// normalized objective): the engine's own hypervolume is normalized by each run's first
/// feasible front, so it does not compare across runs.
fn fixed_hypervolume(front: &[servopt::moo::Design]) -> f64 {
    let (lo, hi) = ([3.0e3, 0.0, 1.5], [8.0e3, 5.0e-4, 4.0]);
    let points: Vec<Vec<f64>> = front
        .iter()
        .filter(|d| d.is_feasible())
        .map(|d| {
            (0..3)
                .map(|k| (d.objectives[k] - lo[k]) / (hi[k] - lo[k]))
                .collect()
        })
        .collect();
    servopt::moo::hypervolume(&points, &[1.1; 3]).expect("three objectives")
}

/// A search on a six-axis scenario with every evaluation's CPU time sorted by how it ended,
/// for docs/ur10.md "Speed": `PROFILE_SCENARIO` (scenarios/ur10.toml), `PROFILE_SEED` (1),
/// `PROFILE_POPULATION` (100), `PROFILE_GENERATIONS` (30), `PROFILE_THREADS` (2), and
/// `PROFILE_BUDGET` to override `simulation.max_steps_infeasible`. Prints the first
/// generation with a feasible member, the final front's feasible count and its hypervolume
/// over fixed bounds ([`fixed_hypervolume`]), and CPU seconds per kind of evaluation.
#[test]
#[ignore = "a measurement of the search, minutes long"]
fn profile_the_six_axis_search() {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let num = |k: &str, d: &str| var(k, d).parse::<usize>().expect("a whole number");
    let scenario = var("PROFILE_SCENARIO", "scenarios/ur10.toml");
    let mut loaded = servopt::scenario::load(Some(Path::new(&scenario)), None).expect("loads");
    if let Ok(b) = std::env::var("PROFILE_BUDGET") {
        loaded.scenario.simulation.max_steps_infeasible = b.parse().expect("a whole number");
    }
    let loaded = sim_common::with_method(loaded);
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK");
    let problem = Profiled {
        inner: servopt::design::problem::DesignProblem::new(ev, Mode::Fast),
        log: std::sync::Mutex::new(Vec::new()),
    };
    let overrides = servopt::design::problem::Overrides {
        seed: Some(num("PROFILE_SEED", "1") as u64),
        threads: Some(num("PROFILE_THREADS", "2")),
        population: Some(num("PROFILE_POPULATION", "100")),
        generations: Some(num("PROFILE_GENERATIONS", "30")),
    };
    let config = servopt::design::problem::engine_config(&loaded.scenario, overrides);
    let wall = std::time::Instant::now();
    let mut engine = servopt::moo::Nsga2::new(&problem, config).expect("starts");
    let mut first_feasible = (engine.report().feasible > 0).then_some(0);
    let mut observe = |r: &servopt::moo::GenerationReport| {
        if first_feasible.is_none() && r.feasible > 0 {
            first_feasible = Some(r.generation);
        }
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    engine.run(&mut observe, &never).expect("runs");
    let report = engine.report();
    let feasible = report.front.iter().filter(|d| d.is_feasible()).count();
    eprintln!(
        "{scenario} budget {} seed {}: first feasible generation {first_feasible:?}; final \
         front {} members, {feasible} feasible, fixed-bounds hypervolume {:.6}; wall {:.1} s",
        loaded.scenario.simulation.max_steps_infeasible,
        overrides.seed.unwrap(),
        report.front.len(),
        fixed_hypervolume(&report.front),
        wall.elapsed().as_secs_f64(),
    );
    let mut ids: Vec<u64> = report.front.iter().map(|d| d.id).collect();
    ids.sort_unstable();
    eprintln!("front ids {ids:?}");
    let log = problem.log.lock().unwrap();
    let total: f64 = log.iter().map(|e| e.1).sum();
    eprintln!("{} evaluations, {total:.1} s of CPU", log.len());
    for kind in [
        Kind::StoppedAtBudget,
        Kind::CompletedInfeasible,
        Kind::Feasible,
        Kind::StepLimit,
        Kind::Diverged,
    ] {
        let of_kind: Vec<_> = log.iter().filter(|e| e.0 == kind).collect();
        let sum: f64 = of_kind.iter().map(|e| e.1).sum();
        let steps: usize = of_kind.iter().map(|e| e.2).sum();
        let count = of_kind.len().max(1) as f64;
        eprintln!(
            "  {kind:?}: {} evaluations, {sum:.1} s of CPU ({:.0} %), {:.1} ms and {:.0} steps each",
            of_kind.len(),
            100.0 * sum / total,
            1e3 * sum / count,
            steps as f64 / count
        );
    }
}
