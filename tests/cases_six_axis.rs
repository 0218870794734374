//! The six-axis duty-cycle example through the commands: `check`, `simulate --strict` of its
//! design file (per-case JSON, feasible in both cases) and a short
//! `optimize` whose front names the worst case of each design.

mod cli_common;
use cli_common::{servopt, short_search_front};

const SCENARIO: &str = "scenarios/ur10-pick-place.toml";
const DESIGN: &str = "scenarios/ur10-pick-place.design.toml";

#[test]
fn check_passes_and_resolves_every_move() {
    let o = servopt(&["check", SCENARIO]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The shipped design is feasible in both cases: the file matches the scenario (`--strict`),
/// both cases run to the end, and every margin of both is held.
#[test]
fn the_shipped_design_is_feasible_in_both_cases() {
    let o = servopt(&[
        "simulate", SCENARIO, "--design", DESIGN, "--strict", "--json",
    ]);
    // 0: simulated, feasible (3 would be infeasible, 1 a hash mismatch under --strict)
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let cases = json["cases"].as_array().expect("a cases list");
    let names: Vec<&str> = cases.iter().filter_map(|c| c["name"].as_str()).collect();
    assert_eq!(names, ["max-payload", "nominal"]);
    assert_eq!(cases[0]["weight"], 0.2);
    for c in cases {
        let margins = c["margins"].as_array().expect("margins");
        assert!(margins.len() >= 6 * 10, "{}", margins.len());
        for m in margins {
            let margin = m["margin"].as_f64().expect("a margin");
            assert!(margin >= 0.0, "{}: {m}", c["name"]);
        }
    }
    // carrying the rated payload draws more energy than the nominal part
    let drawn = |i: usize| cases[i]["energy_j"]["drawn"].as_f64().expect("drawn J");
    assert!(drawn(0) > drawn(1), "{} vs {}", drawn(0), drawn(1));
}

#[test]
fn optimize_runs_two_generations_and_names_worst_cases() {
    let front = short_search_front(SCENARIO);
    let header = front.lines().next().expect("a header");
    assert!(
        header.ends_with(",worst_margin,feasible,worst_case"),
        "{header}"
    );
    for row in front.lines().skip(1) {
        let last = row.rsplit(',').next().expect("cells");
        assert!(["max-payload", "nominal"].contains(&last), "{row}");
    }
}
