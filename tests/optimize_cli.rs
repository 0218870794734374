//! `servopt optimize` end to end on a small run: the same seed gives the same front at any
//! thread count, a resumed run equals an uninterrupted one, and a run does not resume under
//! an edited scenario.

use std::path::Path;
use std::process::{Command, Output};

fn optimize(out: &Path, extra: &[&str]) {
    let o = run_optimize(out, extra);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn run_optimize(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "optimize",
        "--seed",
        "5",
        "--population",
        "12",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(&args)
        .output()
        .expect("runs")
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn same_seed_same_front_at_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    optimize(&a, &["--generations", "4", "--threads", "1"]);
    optimize(&b, &["--generations", "4", "--threads", "2"]);
    assert_eq!(read(&a, "front.csv"), read(&b, "front.csv"));
    assert_eq!(read(&a, "history.csv"), read(&b, "history.csv"));
    let front = read(&a, "front.toml");
    assert!(
        front.contains("[[designs]]") && front.contains("scenario_hash"),
        "{front}"
    );
}

#[test]
fn resumed_run_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (straight, split) = (dir.path().join("straight"), dir.path().join("split"));
    optimize(&straight, &["--generations", "6"]);
    optimize(&split, &["--generations", "3"]);
    optimize(
        &split,
        &[
            "--generations",
            "6",
            "--resume",
            split.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(read(&straight, "front.csv"), read(&split, "front.csv"));
    assert_eq!(read(&straight, "history.csv"), read(&split, "history.csv"));
}

#[test]
fn a_run_does_not_resume_under_an_edited_scenario() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = dir.path().join("run");
    optimize(&run, &["--generations", "2"]);
    let edited = dir.path().join("edited.toml");
    let text = servopt::scenario::DEFAULT_SCENARIO_TOML.replacen(
        "max_steps_infeasible = 1000",
        "max_steps_infeasible = 2000",
        1,
    );
    assert_ne!(
        text,
        servopt::scenario::DEFAULT_SCENARIO_TOML,
        "the edit must apply"
    );
    std::fs::write(&edited, text).expect("writes");
    let resume = [
        "--generations",
        "4",
        "--resume",
        run.to_str().expect("utf-8"),
    ];
    let mut args = vec![edited.to_str().expect("utf-8")];
    args.extend_from_slice(&resume);
    let o = run_optimize(&run, &args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "resumed under another scenario");
    assert!(stderr.contains("another problem"), "{stderr}");
    // the unedited scenario still resumes
    optimize(&run, &resume);
}

/// Makes the first infeasible member of a checkpoint claim feasibility with fake, dominating
/// objectives (the tampering); returns its 1-based position.
fn claim_feasible(json: &mut serde_json::Value) -> usize {
    let population = json["population"].as_array_mut().expect("population");
    let (k, member) = population
        .iter_mut()
        .enumerate()
        .find(|(_, m)| m["design"]["violation"].as_f64() != Some(0.0))
        .expect("an infeasible member");
    let design = &mut member["design"];
    for c in design["constraints"].as_array_mut().expect("constraints") {
        *c = serde_json::json!(0.5);
    }
    design["objectives"] = serde_json::json!([1.0, 1e-9, 10.0]);
    design["violation"] = serde_json::json!(0.0);
    k + 1
}

#[test]
fn a_tampered_checkpoint_is_refused_with_a_stale_or_a_recomputed_digest() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = dir.path().join("run");
    optimize(&run, &["--generations", "2"]);
    let path = run.join("checkpoint.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&read(&run, "checkpoint.json")).expect("json");
    let member = claim_feasible(&mut json);
    let resume = [
        "--generations",
        "3",
        "--resume",
        run.to_str().expect("utf-8"),
    ];

    std::fs::write(&path, serde_json::to_vec(&json).expect("json")).expect("writes");
    let o = run_optimize(&run, &resume);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "resumed from an edited checkpoint");
    assert!(
        stderr.contains("digest") && stderr.contains("checkpoint.json"),
        "{stderr}"
    );

    let forged: servopt::moo::Checkpoint = serde_json::from_value(json).expect("a checkpoint");
    forged.save(&path).expect("reseals");
    let o = run_optimize(&run, &resume);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "resumed from a resealed, edited checkpoint"
    );
    assert!(
        stderr.contains(&format!("population member {member} of 12")),
        "{stderr}"
    );
}

#[test]
fn an_earlier_run_is_refused_unless_forced() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = dir.path().join("run");
    optimize(&run, &["--generations", "1"]);
    let front = read(&run, "front.csv");
    let o = run_optimize(&run, &["--generations", "2"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "an earlier run was replaced");
    assert!(stderr.contains("--force"), "{stderr}");
    assert_eq!(read(&run, "front.csv"), front, "and it is untouched");
    optimize(&run, &["--generations", "2", "--force"]);
    assert_eq!(
        read(&run, "history.csv").lines().count(),
        4,
        "header and 3 generations"
    );
}

#[test]
fn an_unwritable_out_fails_before_any_generation() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("file");
    std::fs::write(&file, "x").expect("writes");
    let started = std::time::Instant::now();
    let o = run_optimize(&file.join("run"), &["--generations", "1000"]);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("cannot write"), "{stderr}");
    assert!(
        started.elapsed().as_secs_f64() < 5.0,
        "it failed only after working"
    );
}

/// `kill -9` after a checkpoint, then `--resume`: history.csv still holds every generation
/// from 0, as an uninterrupted run's does, and the dead run's lock is taken over.
#[test]
fn history_survives_a_kill_and_a_resume() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (straight, killed) = (dir.path().join("straight"), dir.path().join("killed"));
    let gens = ["--generations", "40"];
    optimize(&straight, &gens);
    let mut child = Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args([
            "optimize",
            "--seed",
            "5",
            "--population",
            "12",
            "--generations",
            "400",
        ])
        .arg("--out")
        .arg(&killed)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starts");
    let checkpoint = killed.join("checkpoint.json");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    let at = loop {
        let g = servopt::moo::Checkpoint::load(&checkpoint).map(|c| c.generation);
        if let Ok(g @ 10..) = g {
            break g;
        }
        assert!(std::time::Instant::now() < deadline, "no checkpoint");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    child.kill().expect("kill -9");
    child.wait().expect("reaped");
    assert!(
        killed.join("servopt.lock").exists(),
        "a killed run leaves its lock"
    );
    let resume = [
        "--generations",
        "40",
        "--resume",
        killed.to_str().expect("utf-8"),
    ];
    optimize(&killed, &resume);
    let history = read(&killed, "history.csv");
    assert_eq!(
        history.lines().count(),
        42,
        "header and generations 0..=40 (killed after {at})"
    );
    assert_eq!(history, read(&straight, "history.csv"));
    assert_eq!(read(&killed, "front.csv"), read(&straight, "front.csv"));
}
