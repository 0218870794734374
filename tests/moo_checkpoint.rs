//! Checkpoints: exact resumption, refusal of a different setup, atomic and checked files.

use std::fs;

use servopt::moo::testproblems::{MixedZdt, Tnk};
use servopt::moo::{Checkpoint, Config, MooError, Nsga2, Problem};

fn config(threads: usize) -> Config {
    Config {
        population: 40,
        seed: 11,
        threads,
        ..Config::default()
    }
}

fn steps<P: Problem>(engine: &mut Nsga2<'_, P>, n: usize) {
    for _ in 0..n {
        engine.step().expect("step");
    }
}

#[test]
fn resumed_run_equals_the_uninterrupted_one_bit_for_bit() {
    let problem = MixedZdt::default();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");

    let mut first = Nsga2::new(&problem, config(1)).expect("setup");
    steps(&mut first, 10);
    first.checkpoint().save(&path).expect("save");
    assert!(!dir.path().join("run.json.tmp").exists());
    drop(first);

    // Resumed with another thread count, which must not matter.
    let loaded = Checkpoint::load(&path).expect("load");
    let mut resumed = Nsga2::resume(&problem, config(2), loaded).expect("resume");
    assert_eq!(resumed.generation(), 10);
    steps(&mut resumed, 10);

    let mut straight = Nsga2::new(&problem, config(1)).expect("setup");
    steps(&mut straight, 20);

    let (a, b) = (resumed.checkpoint(), straight.checkpoint());
    assert_eq!(a.generation, 20);
    assert_eq!((a.evaluations, &a.rng), (b.evaluations, &b.rng));
    let bits = |c: &Checkpoint| -> Vec<u64> {
        c.population
            .iter()
            .flat_map(|i| {
                let d = i.design();
                d.x.iter()
                    .chain(&d.objectives)
                    .chain(&d.constraints)
                    .map(|v| v.to_bits())
                    .chain([i.id()])
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(resumed.report().front, straight.report().front);
}

#[test]
fn a_different_setup_is_refused() {
    let problem = Tnk::default();
    let engine = Nsga2::new(&problem, config(1)).expect("setup");
    let saved = engine.checkpoint();

    let other_seed = Config {
        seed: 12,
        ..config(1)
    };
    let err = Nsga2::resume(&problem, other_seed, saved.clone()).err();
    assert!(
        matches!(err, Some(MooError::CheckpointMismatch { .. })),
        "{err:?}"
    );

    let other_problem = MixedZdt::default();
    let err = Nsga2::resume(&other_problem, config(1), saved.clone()).err();
    assert!(
        matches!(err, Some(MooError::CheckpointMismatch { .. })),
        "{err:?}"
    );

    // Settings that do not steer the search may change.
    let relaxed = Config {
        threads: 3,
        generations: 5000,
        ..config(1)
    };
    assert!(Nsga2::resume(&problem, relaxed, saved).is_ok());
}

#[test]
fn damaged_checkpoints_are_errors() {
    let problem = Tnk::default();
    let engine = Nsga2::new(&problem, config(1)).expect("setup");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");

    let tampered = engine.checkpoint();
    let json = serde_json::to_string(&tampered).expect("json");
    let moved = json.replacen("\"x\":[", "\"x\":[0.5,", 1);
    fs::write(&path, moved).expect("write");
    let err =
        Checkpoint::load(&path).and_then(|c| Nsga2::resume(&problem, config(1), c).map(|_| ()));
    assert!(
        matches!(err, Err(MooError::CheckpointCorrupt(_))),
        "{err:?}"
    );

    let mut short = engine.checkpoint();
    short.population.pop();
    let err = Nsga2::resume(&problem, config(1), short).err();
    assert!(
        matches!(err, Some(MooError::CheckpointCorrupt(_))),
        "{err:?}"
    );

    let mut future = engine.checkpoint();
    future.format += 1;
    future.save(&path).expect("save");
    assert!(matches!(
        Checkpoint::load(&path),
        Err(MooError::CheckpointCorrupt(_))
    ));

    fs::write(&path, "{ not json").expect("write");
    assert!(matches!(Checkpoint::load(&path), Err(MooError::Json(_))));
    let missing = dir.path().join("missing.json");
    assert!(matches!(
        Checkpoint::load(&missing),
        Err(MooError::Io { .. })
    ));
    let no_dir = dir.path().join("no/such/dir/run.json");
    assert!(matches!(
        engine.checkpoint().save(&no_dir),
        Err(MooError::Io { .. })
    ));
}

#[test]
fn saving_replaces_the_previous_checkpoint() {
    let problem = Tnk::default();
    let mut engine = Nsga2::new(&problem, config(1)).expect("setup");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");
    engine.checkpoint().save(&path).expect("save");
    engine.step().expect("step");
    engine.checkpoint().save(&path).expect("save again");
    assert_eq!(Checkpoint::load(&path).expect("load").generation, 1);
    let names: Vec<_> = fs::read_dir(dir.path())
        .expect("list")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(names, vec!["run.json"]);
}

/// Rewrites the first infeasible member of a saved checkpoint's JSON to claim feasibility
/// with fake, dominating objectives; returns its 1-based position.
fn claim_feasible(json: &mut serde_json::Value) -> usize {
    let population = json["population"].as_array_mut().expect("population");
    let (k, member) = population
        .iter_mut()
        .enumerate()
        .find(|(_, m)| m["design"]["violation"].as_f64() != Some(0.0))
        .expect("an infeasible member to tamper with");
    let design = &mut member["design"];
    for c in design["constraints"].as_array_mut().expect("constraints") {
        *c = serde_json::json!(1.0);
    }
    for f in design["objectives"].as_array_mut().expect("objectives") {
        *f = serde_json::json!(1e-6);
    }
    design["violation"] = serde_json::json!(0.0);
    k + 1
}

#[test]
fn a_member_edited_to_claim_feasibility_is_refused_with_or_without_its_digest() {
    let problem = Tnk::default();
    let mut engine = Nsga2::new(&problem, config(1)).expect("setup");
    steps(&mut engine, 3);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");
    engine.checkpoint().save(&path).expect("save");
    let honest = Checkpoint::load(&path).expect("an honest checkpoint loads");
    Nsga2::resume(&problem, config(1), honest).expect("and resumes");

    let mut json: serde_json::Value =
        serde_json::from_slice(&fs::read(&path).expect("read")).expect("json");
    let member = claim_feasible(&mut json);

    // Edited in place: the stored digest no longer matches.
    fs::write(&path, serde_json::to_vec(&json).expect("json")).expect("write");
    let err = Checkpoint::load(&path).err().map(|e| e.to_string());
    assert!(
        err.as_deref()
            .is_some_and(|e| e.contains("digest") && e.contains("run.json")),
        "{err:?}"
    );

    // Resealed with a recomputed digest: it loads, and the re-evaluation refuses it.
    let forged: Checkpoint = serde_json::from_value(json).expect("still a checkpoint");
    forged.save(&path).expect("save");
    let forged = Checkpoint::load(&path).expect("a resealed file passes the digest");
    let err = Nsga2::resume(&problem, config(2), forged).err();
    let text = err.as_ref().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        matches!(err, Some(MooError::CheckpointCorrupt(_))),
        "{err:?}"
    );
    assert!(
        text.contains(&format!("population member {member} of 40"))
            && text.contains("re-evaluates"),
        "{text}"
    );
}

#[test]
fn two_writers_of_one_checkpoint_never_collide() {
    // The race: two runs into one directory shared a fixed temporary name, and one
    // died with "No such file or directory" when the other renamed it away.
    let problem = Tnk::default();
    let engine = Nsga2::new(&problem, config(1)).expect("setup");
    let saved = engine.checkpoint();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("checkpoint.json");
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for _ in 0..25 {
                    saved.save(&path).expect("every save succeeds");
                }
            });
        }
    });
    assert_eq!(Checkpoint::load(&path).expect("a whole file"), saved);
    assert_eq!(fs::read_dir(dir.path()).expect("list").count(), 1);
}

/// Tnk with each evaluation labelled by which side of the diagonal x1 = x2 it lies on:
/// a label the engine must keep with the design without reading it.
struct Labelled(Tnk);

impl Problem for Labelled {
    fn variables(&self) -> &[servopt::moo::Variable] {
        self.0.variables()
    }
    fn n_objectives(&self) -> usize {
        self.0.n_objectives()
    }
    fn n_constraints(&self) -> usize {
        self.0.n_constraints()
    }
    fn evaluate(&self, x: &[f64]) -> servopt::moo::Evaluation {
        servopt::moo::Evaluation {
            label: 1 + u32::from(x[0] > x[1]),
            ..self.0.evaluate(x)
        }
    }
}

fn labels(c: &Checkpoint) -> Vec<u32> {
    c.population.iter().map(|i| i.design().label).collect()
}

/// Labels travel with the designs into the checkpoint and the report; a checkpoint written
/// before labels existed (none in its JSON, sealed without them) still loads and resumes, its
/// members' labels taken from the re-evaluation, and the run goes on as the uninterrupted one.
#[test]
fn labels_are_kept_and_a_checkpoint_without_them_resumes() {
    let problem = Labelled(Tnk::default());
    let mut engine = Nsga2::new(&problem, config(1)).expect("setup");
    steps(&mut engine, 5);
    let saved = engine.checkpoint();
    let expected = labels(&saved);
    assert!(
        expected.contains(&1) && expected.contains(&2),
        "{expected:?}"
    );
    for (i, l) in saved.population.iter().zip(&expected) {
        assert_eq!(problem.evaluate(&i.design().x).label, *l);
    }
    assert!(engine.report().front.iter().all(|d| d.label > 0));

    let mut json = serde_json::to_value(&saved).expect("json");
    for member in json["population"].as_array_mut().expect("population") {
        member["design"]
            .as_object_mut()
            .expect("a design")
            .remove("label")
            .expect("a label");
    }
    let old: Checkpoint = serde_json::from_value(json).expect("an older checkpoint");
    assert!(labels(&old).iter().all(|&l| l == 0));
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.json");
    old.save(&path).expect("save");
    assert!(!fs::read_to_string(&path).unwrap().contains("label"));
    let old = Checkpoint::load(&path).expect("an older checkpoint loads");
    let mut resumed = Nsga2::resume(&problem, config(2), old).expect("and resumes");
    assert_eq!(labels(&resumed.checkpoint()), expected);
    steps(&mut resumed, 5);
    steps(&mut engine, 5);
    assert_eq!(
        resumed.checkpoint().population,
        engine.checkpoint().population
    );
}
