//! `servopt report` beyond the paper's three joints: the six-axis example gets a per-joint
//! figure for each of its six joints, and a scenario that chooses reducers lists each joint's
//! reducer beside its motor.

use std::path::Path;
use std::process::Command;

fn servopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("running servopt")
}

fn ok(args: &[&str]) {
    let res = servopt(args);
    assert!(
        res.status.success(),
        "servopt {args:?} failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
}

/// A tiny run of `scenario` into `dir`, then its report into `dir/report`; the report's text.
fn run_and_report(scenario: &str, dir: &Path, extra: &[&str]) -> String {
    let front = dir.join("run");
    let out = dir.join("report");
    let (front, out) = (front.to_str().unwrap(), out.to_str().unwrap());
    ok(&[
        "optimize",
        scenario,
        "--seed",
        "2",
        "--population",
        "8",
        "--generations",
        "1",
        "--out",
        front,
    ]);
    let mut args = vec!["report", scenario, "--front", front, "--out", out];
    args.extend_from_slice(extra);
    ok(&args);
    std::fs::read_to_string(dir.join("report/report.md")).expect("report.md")
}

fn assert_valid_svg(path: &Path) {
    let text = std::fs::read_to_string(path).expect("reading an SVG");
    let t = text.trim();
    assert!(
        t.starts_with("<svg") || t.starts_with("<?xml"),
        "{}",
        path.display()
    );
    assert!(t.ends_with("</svg>"), "{} is truncated", path.display());
    assert!(
        t.contains("<polyline") || t.contains("<path"),
        "{} draws nothing",
        path.display()
    );
}

#[test]
fn six_axis_report_has_a_figure_per_joint_and_every_motor() {
    let dir = tempfile::tempdir().unwrap();
    let md = run_and_report(
        "scenarios/ur10.toml",
        dir.path(),
        &["--design", "scenarios/ur10.design.toml"],
    );
    for k in 1..=6 {
        let file = format!("voltage-abc-{k}.svg");
        assert!(
            md.contains(&format!("]({file})")),
            "figure {file} linked:\n{md}"
        );
        assert_valid_svg(&dir.path().join("report").join(&file));
    }
    assert!(!dir.path().join("report/voltage-abc-7.svg").exists());
    for k in 1..=6 {
        assert!(
            md.contains(&format!("\n| {k} | kollmorgen-")),
            "motor of J{k}:\n{md}"
        );
    }
    // The joint signals carry a series per joint.
    let torques = std::fs::read_to_string(dir.path().join("report/motor-torques.svg")).unwrap();
    assert!(torques.contains("joint 6"), "six joints in the legend");
}

#[test]
fn reducer_choice_report_lists_each_joints_reducer() {
    let dir = tempfile::tempdir().unwrap();
    let md = run_and_report("scenarios/nachi-reducers.toml", dir.path(), &[]);
    assert!(
        md.contains("| reducer | ratio | reducer mass (kg) |"),
        "{md}"
    );
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| 1 |") || l.starts_with("| 2 |") || l.starts_with("| 3 |"))
        .filter(|l| l.split('|').count() == 10)
        .collect();
    assert_eq!(rows.len(), 3, "a motor-and-reducer row per joint:\n{md}");
}
