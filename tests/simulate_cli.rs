//! `servopt simulate`: design files in, objectives and margins out; bad files refused with
//! the file, key and line.

use std::path::Path;
use std::process::Command;

const XSTAR: &str = include_str!("../scenarios/paper-xstar.design.toml");

fn servopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("runs the binary")
}

/// Writes `text` to a file in `dir` and simulates it.
fn simulate_text(dir: &Path, text: &str, extra: &[&str]) -> std::process::Output {
    let path = dir.join("design.toml");
    std::fs::write(&path, text).expect("writes the design");
    let p = path.to_str().expect("utf-8 path");
    let mut args = vec!["simulate", "--design", p];
    args.extend_from_slice(extra);
    servopt(&args)
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Simulates `text`, which must be refused, and returns the error after checking that it
/// names the file and the line of `key`'s first occurrence.
fn refused_at(text: &str, key: &str) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let o = simulate_text(dir.path(), text, &[]);
    assert!(!o.status.success());
    let err = stderr(&o);
    let line = line_of(text, key);
    assert!(err.contains(&format!("design.toml:{line}:")), "{err}");
    err
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).expect("needle in text")]
        .matches('\n')
        .count()
        + 1
}

#[test]
fn unknown_motor_is_refused_with_key_and_line() {
    let text = XSTAR.replace("abb-bsm100c-5250", "abb-bsm999");
    let err = refused_at(&text, "motors =");
    assert!(
        err.contains("design.motors[1]") && err.contains("abb-bsm999"),
        "{err}"
    );
}

#[test]
fn missing_gain_is_refused_with_key_and_line() {
    let text = XSTAR.replace(
        "k2_per_s = [785.81, 998.33, 850.88]",
        "k2_per_s = [785.81, 998.33]",
    );
    let err = refused_at(&text, "k2_per_s");
    assert!(err.contains("gains.k2_per_s"), "{err}");
    assert!(err.contains("expected 3 gains"), "{err}");
}

#[test]
fn negative_gain_is_refused_with_key_and_line() {
    let text = XSTAR.replace("kp_d_v_per_a = [3.88,", "kp_d_v_per_a = [-3.88,");
    let err = refused_at(&text, "kp_d_v_per_a");
    assert!(err.contains("gains.kp_d_v_per_a[0]"), "{err}");
    assert!(err.contains("positive") && err.contains("-3.88"), "{err}");
}

#[test]
fn unknown_key_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = XSTAR.replace("[gains]", "[gains]\nkp_x = [1.0, 1.0, 1.0]");
    let o = simulate_text(dir.path(), &text, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("kp_x"), "{}", stderr(&o));
}

#[test]
fn json_and_csv_report_the_same_run() {
    let dir = tempfile::tempdir().expect("temp dir");
    let csv = dir.path().join("trace.csv");
    let o = simulate_text(
        dir.path(),
        XSTAR,
        &["--json", "--csv", csv.to_str().expect("utf-8")],
    );
    // X* is infeasible under this model: exit status 3, but a complete report
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(v["feasible"], false);
    assert_eq!(v["margins"].as_array().map(Vec::len), Some(30));
    let weight = v["objectives"]["weight_kg"].as_f64().expect("weight");
    assert!(
        (weight - (19.978 + 35.778 + 30.778)).abs() < 1e-9,
        "f3 = the three catalog masses"
    );
    let text = std::fs::read_to_string(&csv).expect("CSV written");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header.len(), 1 + 3 * 15);
    assert!(header.contains(&"j2_va_v") && header.contains(&"j3_tau_nm"));
    // 8 s at the scenario's 2 ms output interval
    assert_eq!(lines.count(), 4001);
}
