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

/// `report` on a run of the pick-and-place example names each load case with its weight and
/// its task, the moves timed by their limits counted in the cycle's time (as every other
/// command counts them), and shows each case's figures.
#[test]
fn report_names_each_case_and_its_resolved_cycle() {
    use servopt::report::markdown::num;
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/nachi-pick-place.toml"
    );
    let dir = tempfile::tempdir().expect("temp dir");
    let run = dir.path().join("run");
    let out = dir.path().join("report");
    let (run_s, out_s) = (run.to_str().unwrap(), out.to_str().unwrap());
    let o = servopt(&[
        "optimize",
        scenario,
        "--seed",
        "1",
        "--population",
        "4",
        "--generations",
        "1",
        "--out",
        run_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = servopt(&["report", scenario, "--front", run_s, "--out", out_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");

    let loaded = servopt::scenario::load(Some(std::path::Path::new(scenario)), None).unwrap();
    let s = &loaded.scenario;
    let fixed = s.task.duration();
    let ev = servopt::design::Evaluator::new(s, &loaded.catalog).expect("evaluator");
    // both cases' cycles have the same moves, and the same limits
    let resolved = ev.cycle().duration;
    assert_eq!(ev.longest_duration(), resolved);
    assert!(resolved > fixed + 1.8, "{resolved} vs {fixed}");
    for (name, weight) in [("max-payload", 0.2), ("nominal", 0.8)] {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| case {name} |")))
            .unwrap_or_else(|| panic!("no row for case {name}:\n{md}"));
        let cycle = num(resolved);
        assert!(
            row.contains(&format!("weight {}", num(weight)))
                && row.contains("2 moves, 4 dwells, 3 payload events")
                && row.contains(&format!("a {cycle} s cycle run once ({cycle} s)")),
            "{row}"
        );
        assert!(
            md.contains(&format!("| {name} | {} |", num(weight))),
            "the load-case table's row of {name}"
        );
    }
    // the first case's figures are the chosen design's; the second's have their own
    assert!(md.contains("(case-nominal-joint-errors.svg)"), "{md}");
    assert!(out.join("case-nominal-joint-errors.svg").exists());
}
