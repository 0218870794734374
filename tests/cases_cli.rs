//! `simulate` with load cases: a `cases` list in the JSON with per-case margins and energy,
//! each top-level margin naming its worst case, and one CSV per case.

use std::process::Command;

const PAPER: &str = include_str!("../scenarios/nachi-major-axes.toml");

/// Two load cases to append to a scenario (a nominal one, a sagging bus).
const CASES: &str = include_str!("fixtures/two-cases.toml");

fn servopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("runs the binary")
}

fn simulate_json(scenario_text: &str, extra: &[&str]) -> (tempfile::TempDir, serde_json::Value) {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = dir.path().join("s.toml");
    std::fs::write(&scenario, scenario_text).expect("writes");
    let design = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-xstar.design.toml"
    );
    let mut args = vec![
        "simulate",
        scenario.to_str().unwrap(),
        "--design",
        design,
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = servopt(&args);
    let json = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&o.stderr));
    });
    (dir, json)
}

#[test]
fn json_has_one_entry_per_case_with_its_margins() {
    let (_dir, one) = simulate_json(PAPER, &[]);
    let (_dir2, two) = simulate_json(&format!("{PAPER}\n{CASES}"), &[]);
    let cases = two["cases"].as_array().expect("a cases list");
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["name"], "nominal");
    assert_eq!(cases[1]["name"], "sagging bus");
    assert_eq!(cases[0]["weight"], 0.75);
    assert_eq!(cases[1]["weight"], 0.25);
    // the nominal case is the one-case run
    assert_eq!(cases[0]["objectives"], one["objectives"]);
    assert_eq!(cases[0]["energy_j"], one["energy_j"]);
    let n = one["margins"].as_array().unwrap().len();
    for c in cases {
        assert_eq!(c["margins"].as_array().unwrap().len(), n);
        for key in [
            "drawn",
            "regenerated",
            "copper_loss",
            "friction_loss",
            "reducer_loss",
        ] {
            assert!(c["energy_j"][key].is_f64(), "{key}");
        }
    }
    // top level: each margin is the worse of the two and names its case
    for (i, m) in two["margins"].as_array().unwrap().iter().enumerate() {
        let a = cases[0]["margins"][i]["margin"].as_f64().unwrap();
        let b = cases[1]["margins"][i]["margin"].as_f64().unwrap();
        assert_eq!(m["margin"].as_f64().unwrap(), a.min(b));
        let worst = if b < a { "sagging bus" } else { "nominal" };
        assert_eq!(m["case"], worst);
    }
    // the sag halves the voltage limits
    let limit = |c: &serde_json::Value| {
        c["margins"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["constraint"] == "max_voltage")
            .unwrap()["limit"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(limit(&cases[1]), 0.5 * limit(&cases[0]));
    // one case: the list has the one "nominal" entry
    assert_eq!(one["cases"].as_array().unwrap().len(), 1);
    assert_eq!(one["cases"][0]["name"], "nominal");
}

#[test]
fn csv_is_written_per_case() {
    let dir = tempfile::tempdir().expect("temp dir");
    let csv = dir.path().join("out.csv");
    let (_d, _) = simulate_json(
        &format!("{PAPER}\n{CASES}"),
        &["--csv", csv.to_str().unwrap()],
    );
    assert!(!csv.exists(), "several cases: no plain out.csv");
    for name in ["out.nominal.csv", "out.sagging_bus.csv"] {
        let text = std::fs::read_to_string(dir.path().join(name)).expect(name);
        assert!(text.starts_with("t_s,"), "{name}");
    }
}
