//! Behaviour of the NSGA-II driver: determinism, robustness, duplicates, reporting, control.

use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use servopt::moo::testproblems::{MixedZdt, Tnk, Zdt, ZdtShape};
use servopt::moo::{
    Config, Evaluation, GenerationReport, MooError, Nsga2, Problem, Stop, Variable,
    LEAST_INFEASIBLE_SHOWN,
};

fn config(seed: u64, threads: usize) -> Config {
    Config {
        population: 40,
        generations: 30,
        seed,
        threads,
        ..Config::default()
    }
}

/// Bit patterns of every member's decision vector and objectives, in population order.
fn fingerprint<P: Problem>(engine: &Nsga2<'_, P>) -> Vec<Vec<u64>> {
    engine
        .population()
        .iter()
        .map(|i| {
            let d = i.design();
            d.x.iter()
                .chain(&d.objectives)
                .map(|v| v.to_bits())
                .chain([i.id()])
                .collect()
        })
        .collect()
}

fn run_steps<'a, P: Problem>(problem: &'a P, config: Config, steps: usize) -> Nsga2<'a, P> {
    let mut engine = Nsga2::new(problem, config).expect("valid setup");
    for _ in 0..steps {
        engine.step().expect("step");
    }
    engine
}

#[test]
fn same_seed_gives_the_same_run_at_any_thread_count() {
    let problem = MixedZdt::default();
    let single = fingerprint(&run_steps(&problem, config(7, 1), 30));
    for threads in [2, 4] {
        let parallel = fingerprint(&run_steps(&problem, config(7, threads), 30));
        assert_eq!(single, parallel, "{threads} threads");
    }
    let other_seed = fingerprint(&run_steps(&problem, config(8, 1), 30));
    assert_ne!(single, other_seed);
}

#[test]
fn ids_number_the_evaluations_once_each() {
    let problem = MixedZdt::default();
    let mut engine = Nsga2::new(&problem, config(3, 2)).expect("valid setup");
    let ids: Vec<u64> = engine.population().iter().map(|i| i.id()).collect();
    assert_eq!(
        ids,
        (1..=40).collect::<Vec<u64>>(),
        "the initial population, in order"
    );
    let mut seen: HashSet<u64> = ids.into_iter().collect();
    for _ in 0..10 {
        let report = engine.step().expect("step");
        for d in &report.front {
            assert!(d.id >= 1 && d.id <= report.evaluations as u64);
        }
        for i in engine.population() {
            seen.insert(i.id());
        }
        let distinct: HashSet<u64> = engine.population().iter().map(|i| i.id()).collect();
        assert_eq!(distinct.len(), 40, "no two members share an id");
    }
    assert!(seen.iter().max() <= Some(&(engine.evaluations() as u64)));
    assert!(
        seen.len() > 40,
        "survivors among the offspring bring new ids"
    );
}

/// Counts evaluations and fails in the ways a simulation can: NaN, infinity, blow-ups.
struct Fragile {
    inner: Tnk,
    calls: AtomicUsize,
}

impl Problem for Fragile {
    fn variables(&self) -> &[Variable] {
        self.inner.variables()
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let mut e = self.inner.evaluate(x);
        if x[0] > 2.5 {
            e.objectives[1] = f64::NAN;
        } else if x[1] > 2.5 {
            e.constraints[0] = f64::NEG_INFINITY;
        } else if x[0] + x[1] > 4.0 {
            e.objectives[0] = f64::INFINITY;
            e.constraints[1] = f64::NAN;
        }
        e
    }
}

#[test]
fn non_finite_results_are_penalized_and_parents_never_reevaluated() {
    let problem = Fragile {
        inner: Tnk::default(),
        calls: AtomicUsize::new(0),
    };
    let engine = run_steps(&problem, config(3, 2), 25);
    assert_eq!(problem.calls.load(Ordering::Relaxed), 40 * 26);
    assert_eq!(engine.evaluations(), 40 * 26);
    let report = engine.report();
    assert!(!report.no_feasible);
    for d in &report.front {
        assert!(
            d.is_feasible() && d.objectives.iter().all(|f| f.is_finite()),
            "{d:?}"
        );
        assert!(d.x[0] <= 2.5 && d.x[1] <= 2.5);
    }
    assert!(report.hypervolume > 0.0);
}

/// A problem given by a plain function.
struct Plain {
    variables: Vec<Variable>,
    objectives: usize,
    constraints: usize,
    f: fn(&[f64]) -> Evaluation,
}

impl Problem for Plain {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        self.objectives
    }
    fn n_constraints(&self) -> usize {
        self.constraints
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        (self.f)(x)
    }
}

fn distinct<P: Problem>(engine: &Nsga2<'_, P>) -> usize {
    let xs: HashSet<Vec<u64>> = fingerprint(engine).into_iter().collect();
    xs.len()
}

#[test]
fn population_holds_no_duplicates_when_avoidable() {
    // Continuous: crossover-free copies are frequent, and must be pushed apart.
    let zdt = Zdt::new(ZdtShape::Zdt1, 5);
    let engine = run_steps(&zdt, config(1, 1), 30);
    assert_eq!(distinct(&engine), 40);
    // 100 integer points for 40 members: duplicates are avoidable but drawn often.
    let grid = Plain {
        variables: vec![
            Variable::integer("a", 0.0, 9.0),
            Variable::integer("b", 0.0, 9.0),
        ],
        objectives: 2,
        constraints: 1,
        f: |x| Evaluation {
            objectives: vec![x[0], 9.0 - x[0] + x[1]],
            constraints: vec![1.0],
            label: 0,
        },
    };
    let engine = run_steps(&grid, config(1, 1), 30);
    assert_eq!(distinct(&engine), 40);
}

#[test]
fn without_feasible_designs_the_report_shows_the_least_infeasible() {
    // Violation 1 + x: no design is feasible.
    let problem = Plain {
        variables: vec![Variable::real("x", 0.0, 10.0)],
        objectives: 1,
        constraints: 1,
        f: |x| Evaluation {
            objectives: vec![-x[0]],
            constraints: vec![-1.0 - x[0]],
            label: 0,
        },
    };
    let report = run_steps(&problem, config(5, 1), 20).report();
    assert!(report.no_feasible);
    assert_eq!(report.feasible, 0);
    assert_eq!(report.hypervolume, 0.0);
    assert_eq!(report.front.len(), LEAST_INFEASIBLE_SHOWN);
    let violations: Vec<f64> = report.front.iter().map(|d| d.violation).collect();
    assert!(
        violations.windows(2).all(|w| w[0] <= w[1]),
        "{violations:?}"
    );
    // Selection drives towards x = 0, where the violation is least.
    assert!(violations[0] < 1.01, "{violations:?}");
}

#[test]
fn run_observes_each_generation_and_honours_cancel() {
    let problem = Zdt::new(ZdtShape::Zdt2, 6);
    let mut engine = Nsga2::new(
        &problem,
        Config {
            generations: 5,
            ..config(2, 1)
        },
    )
    .expect("setup");
    let mut seen = Vec::new();
    let stop = engine.run(
        &mut |r: &GenerationReport| seen.push(r.generation),
        &AtomicBool::new(false),
    );
    assert_eq!(stop.expect("run"), Stop::Completed);
    assert_eq!(seen, vec![1, 2, 3, 4, 5]);

    let mut engine = Nsga2::new(&problem, config(2, 1)).expect("setup");
    let cancel = AtomicBool::new(false);
    let mut observer = |r: &GenerationReport| {
        assert!(r.eval_seconds >= 0.0 && r.engine_seconds >= 0.0);
        assert_eq!(r.evaluations, 40 * (r.generation + 1));
        if r.generation == 3 {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    assert_eq!(
        engine.run(&mut observer, &cancel).expect("run"),
        Stop::Cancelled
    );
    assert_eq!(engine.generation(), 3);
}

#[test]
fn bad_settings_and_problems_are_errors() {
    let zdt = Zdt::new(ZdtShape::Zdt1, 3);
    let bad_configs = [
        Config {
            population: 1,
            ..Config::default()
        },
        Config {
            crossover_probability: 1.5,
            ..Config::default()
        },
        Config {
            mutation_probability: Some(-0.1),
            ..Config::default()
        },
        Config {
            eta_m: f64::NAN,
            ..Config::default()
        },
    ];
    for c in bad_configs {
        assert!(matches!(Nsga2::new(&zdt, c), Err(MooError::Config(_))));
    }
    // One objective declared, two returned; and a log scale that reaches 0.
    let misshapen = Plain {
        variables: vec![Variable::real("x", 0.0, 1.0)],
        objectives: 1,
        constraints: 0,
        f: |x| Evaluation {
            objectives: vec![x[0], x[0]],
            constraints: vec![],
            label: 0,
        },
    };
    assert!(matches!(
        Nsga2::new(&misshapen, Config::default()),
        Err(MooError::EvaluationShape {
            objectives: 2,
            expected_objectives: 1,
            ..
        })
    ));
    let log_of_zero = Plain {
        variables: vec![Variable::real("x", 0.0, 1.0).log()],
        ..misshapen
    };
    assert!(matches!(
        Nsga2::new(&log_of_zero, Config::default()),
        Err(MooError::Variable { .. })
    ));
}

#[test]
fn defaults_follow_the_papers_table() {
    let c = Config::default();
    assert_eq!((c.population, c.generations), (100, 1300));
    assert_eq!(
        (c.crossover_probability, c.eta_c, c.eta_m),
        (0.7, 20.0, 20.0)
    );
    assert_eq!(c.mutation_rate(12), 1.0 / 12.0);
    let json = serde_json::to_string(&c).expect("serializable");
    assert_eq!(
        serde_json::from_str::<Config>(&json).expect("round trip"),
        c
    );
}

#[test]
fn the_engine_can_move_to_a_worker_thread() {
    fn assert_send<T: Send>(_: &T) {}
    let problem = Zdt::new(ZdtShape::Zdt1, 4);
    let engine = Nsga2::new(&problem, config(1, 1)).expect("setup");
    assert_send(&engine);
    let generation = std::thread::scope(|s| {
        s.spawn(move || {
            let mut engine = engine;
            engine.step().map(|r| r.generation)
        })
        .join()
    });
    assert!(matches!(generation, Ok(Ok(1))));
}

/// The hypervolume is normalized by bounds frozen at the first feasible front, so every
/// generation's value is measured on the same scale, and a resumed run keeps them.
#[test]
fn hypervolume_bounds_are_fixed_for_the_run() {
    use servopt::moo::{normalized_hypervolume, Checkpoint};
    let problem = Zdt::standard(ZdtShape::Zdt1);
    let mut engine = Nsga2::new(&problem, config(5, 1)).expect("valid setup");
    let first = engine.report();
    let bounds = engine
        .hv_bounds()
        .cloned()
        .expect("ZDT1 is feasible from the start");
    let points: Vec<&[f64]> = first
        .front
        .iter()
        .map(|d| d.objectives.as_slice())
        .collect();
    assert_eq!(bounds, servopt::moo::front_bounds(&points, 2));
    let mut values = vec![first.hypervolume];
    for _ in 0..30 {
        let r = engine.step().expect("step");
        assert_eq!(engine.hv_bounds(), Some(&bounds), "frozen");
        let points: Vec<&[f64]> = r.front.iter().map(|d| d.objectives.as_slice()).collect();
        let expected = normalized_hypervolume(&points, Some(&bounds)).expect("volume");
        assert_eq!(r.hypervolume, expected);
        values.push(r.hypervolume);
    }
    // On one scale, progress shows: the last front covers far more than the first.
    assert!(values[30] > 1.5 * values[0], "{values:?}");
    let json = serde_json::to_string(&engine.checkpoint()).expect("serializes");
    let cp: Checkpoint = serde_json::from_str(&json).expect("parses");
    let resumed = Nsga2::resume(&problem, config(5, 1), cp).expect("resumes");
    assert_eq!(resumed.hv_bounds(), Some(&bounds));
    assert_eq!(resumed.report().hypervolume, values[30]);
}
