//! Categorical variables in the engine: values stay valid choices, runs are deterministic at
//! any thread count, checkpoints resume them exactly, and earlier setups keep their hashes.

use proptest::prelude::*;
use servopt::moo::{setup_hash, Checkpoint, Config, Evaluation, Nsga2, Problem, Variable};

/// Picking one part per slot from a small catalog (capacity, cost), plus a continuous scale:
/// maximize capacity, minimize cost. The catalog's positions are deliberately not in order of
/// capacity, so the ordered slot needs its permutation.
struct Parts {
    variables: Vec<Variable>,
    catalog: Vec<(f64, f64)>,
}

impl Parts {
    fn new(count: usize) -> Self {
        // Capacity rises with (7 i mod count): a shuffle of 0..count when count is not a
        // multiple of 7.
        let catalog: Vec<(f64, f64)> = (0..count)
            .map(|i| {
                let rank = ((7 * i) % count) as f64;
                (1.0 + rank, (1.0 + rank).powf(1.3) + 0.1 * i as f64)
            })
            .collect();
        let mut by_capacity: Vec<usize> = (0..count).collect();
        by_capacity.sort_by(|&a, &b| catalog[a].0.total_cmp(&catalog[b].0));
        let variables = vec![
            Variable::categorical("unordered", count),
            Variable::categorical("ordered", count).ordered(),
            Variable::categorical("by_capacity", count).ordered_by(by_capacity),
            Variable::real("scale", 0.5, 2.0),
        ];
        Self { variables, catalog }
    }
}

impl Problem for Parts {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        1
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        // Every categorical value the problem receives must be a whole catalog position.
        for &v in &x[..3] {
            assert!(
                v.fract() == 0.0 && v >= 0.0 && (v as usize) < self.catalog.len(),
                "{x:?}"
            );
        }
        let parts = x[..3].iter().map(|&v| self.catalog[v as usize]);
        let (capacity, cost) = parts.fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
        let scale = x[3];
        Evaluation {
            objectives: vec![-capacity * scale, cost * scale * scale],
            constraints: vec![capacity - 3.0],
            label: 0,
        }
    }
}

fn config(threads: usize, seed: u64) -> Config {
    Config {
        population: 24,
        seed,
        threads,
        ..Config::default()
    }
}

fn run(problem: &Parts, threads: usize, seed: u64, generations: usize) -> Checkpoint {
    let mut engine = Nsga2::new(problem, config(threads, seed)).expect("setup");
    for _ in 0..generations {
        engine.step().expect("step");
    }
    engine.checkpoint()
}

#[test]
fn same_seed_same_population_at_any_thread_count() {
    let problem = Parts::new(9);
    let one = run(&problem, 1, 3, 12);
    let two = run(&problem, 2, 3, 12);
    assert_eq!(one.population, two.population);
    assert_eq!(one.rng, two.rng);
}

#[test]
fn the_search_reaches_the_best_parts() {
    // Capacity is maximized at scale 2 with the part of highest capacity in every slot; the
    // cost objective keeps cheaper trades on the front, but the search must come within 10 %
    // of that extreme (54).
    let problem = Parts::new(9);
    let c = run(&problem, 1, 5, 40);
    let best = c
        .population
        .iter()
        .map(|i| i.design().objectives[0])
        .fold(f64::INFINITY, f64::min);
    assert!(best < -0.9 * 54.0, "best capacity objective {best}");
}

#[test]
fn a_checkpoint_resumes_a_categorical_run_exactly() {
    let problem = Parts::new(11);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");
    let mut first = Nsga2::new(&problem, config(1, 8)).expect("setup");
    for _ in 0..6 {
        first.step().expect("step");
    }
    first.checkpoint().save(&path).expect("save");
    let loaded = Checkpoint::load(&path).expect("load");
    let mut resumed = Nsga2::resume(&problem, config(2, 8), loaded).expect("resume");
    for _ in 0..6 {
        resumed.step().expect("step");
    }
    let straight = run(&problem, 1, 8, 12);
    assert_eq!(resumed.checkpoint().population, straight.population);
    assert_eq!(resumed.checkpoint().rng, straight.rng);
}

#[test]
fn the_kind_and_order_are_part_of_the_setup() {
    let problem = Parts::new(5);
    let mut unordered = Parts::new(5);
    unordered.variables[1] = Variable::categorical("ordered", 5);
    let mut reordered = Parts::new(5);
    reordered.variables[2] =
        Variable::categorical("by_capacity", 5).ordered_by(vec![0, 1, 2, 3, 4]);
    let hash = |p: &Parts| setup_hash(p, &config(1, 1)).expect("hash");
    assert_ne!(hash(&problem), hash(&unordered));
    assert_ne!(hash(&problem), hash(&reordered));
    // A checkpoint of one does not resume the other.
    let saved = Nsga2::new(&problem, config(1, 1))
        .expect("setup")
        .checkpoint();
    assert!(Nsga2::resume(&unordered, config(1, 1), saved).is_err());
}

#[test]
fn variables_without_the_new_fields_serialize_as_before() {
    // Setup hashes cover the variables' JSON: integer and real variables must not gain keys,
    // or every earlier checkpoint would be refused.
    let json = serde_json::to_string(&[
        Variable::integer("m", 0.0, 3.0),
        Variable::real("k", 1.0, 2.0).log(),
    ])
    .expect("json");
    assert_eq!(
        json,
        r#"[{"name":"m","kind":"Integer","lo":0.0,"hi":3.0,"log_scale":false},{"name":"k","kind":"Real","lo":1.0,"hi":2.0,"log_scale":true}]"#
    );
}

#[test]
fn bad_orders_are_refused() {
    for order in [vec![0, 1], vec![0, 1, 1], vec![0, 1, 3]] {
        let mut p = Parts::new(3);
        p.variables[2] = Variable::categorical("by_capacity", 3).ordered_by(order.clone());
        assert!(Nsga2::new(&p, config(1, 1)).is_err(), "{order:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Any catalog size, any seed: every design evaluated holds valid choices (the problem
    /// asserts it) and the stored genomes decode to them.
    #[test]
    fn choices_stay_valid(count in 1usize..30, seed in 0u64..1000) {
        let problem = Parts::new(count);
        let c = run(&problem, 1, seed, 4);
        for i in &c.population {
            for &v in &i.design().x[..3] {
                prop_assert!(v.fract() == 0.0 && (v as usize) < count);
            }
        }
    }
}
