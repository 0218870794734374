//! `servopt report` on a small run: valid SVG files, a Markdown file that links them, and
//! every linked file present.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_servopt");

fn servopt(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("running servopt")
}

fn small_run(dir: &Path) {
    let out = dir.to_str().unwrap();
    let res = servopt(&[
        "optimize",
        "--seed",
        "3",
        "--population",
        "12",
        "--generations",
        "3",
        "--out",
        out,
    ]);
    assert!(
        res.status.success(),
        "optimize failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
}

/// The targets of `![..](target)` links.
fn image_links(md: &str) -> Vec<String> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .map(str::to_string)
        .collect()
}

fn assert_valid_svg(path: &Path) {
    let text = std::fs::read_to_string(path).expect("reading an SVG");
    let t = text.trim();
    assert!(
        t.starts_with("<svg") || t.starts_with("<?xml"),
        "{} does not start as SVG",
        path.display()
    );
    assert!(t.ends_with("</svg>"), "{} is truncated", path.display());
    assert!(t.contains("<text"), "{} has no text", path.display());
}

#[test]
fn report_writes_linked_valid_svgs() {
    let dir = tempfile::tempdir().unwrap();
    let front = dir.path().join("run");
    let out = dir.path().join("report");
    small_run(&front);
    let res = servopt(&[
        "report",
        "--front",
        front.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        res.status.success(),
        "report failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let links = image_links(&md);
    assert!(links.len() >= 15, "expected the figures, found {links:?}");
    for link in &links {
        assert!(link.ends_with(".svg"), "unexpected link {link}");
        assert_valid_svg(&out.join(link));
    }
    for (file, label) in [
        ("front-f1-f2.svg", "f1 energy (W^2 s, log scale)"),
        ("front-f1-f2.svg", "knee"),
        ("front-3d.svg", "f3 (kg)"),
        ("currents-qd.svg", "current (A)"),
        ("currents-qd.svg", "time (s)"),
        ("tcp-path-xz.svg", "z (m)"),
        ("load-torques.svg", "load torque at the joint (N m)"),
    ] {
        let svg = std::fs::read_to_string(out.join(file)).unwrap();
        assert!(svg.contains(label), "{file} lacks the label {label:?}");
    }
    for section in ["## Run", "## Pareto front", "### Margins", "| seed | 3 |"] {
        assert!(md.contains(section), "report.md lacks {section:?}");
    }
}

#[test]
fn report_with_a_design_file_reports_that_design() {
    let dir = tempfile::tempdir().unwrap();
    let front = dir.path().join("run");
    let out = dir.path().join("report");
    small_run(&front);
    let res = servopt(&[
        "report",
        "--front",
        front.to_str().unwrap(),
        "--design",
        "scenarios/paper-xstar.design.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("paper-xstar.design.toml"));
    assert!(md.contains("abb-bsm100n-1250"));
}

#[test]
fn a_missing_front_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothing-here");
    let res = servopt(&[
        "report",
        "--front",
        missing.to_str().unwrap(),
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert!(!res.status.success());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("front.toml"),
        "error does not name the file: {err}"
    );
}
