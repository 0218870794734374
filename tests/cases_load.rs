//! `[[cases]]`, `[tasks.<name>]` and `optimizer.energy_objective` load, and bad ones are
//! refused with the file, key and line.

use servopt::scenario::{self, EnergyObjective, ScenarioError};

const PAPER: &str = include_str!("../scenarios/nachi-major-axes.toml");

/// A named task: the paper's, slower.
const SLOW_TASK: &str = r#"
[tasks.slow]
p1_m = [0.0, -1.0, 0.5]
p2_m = [1.825, 0.0, 2.17]
final_time_s = 10.0
settling_time_s = 9.0
settling_band_fraction = 0.02
reference = { kind = "quintic", duration_s = 5.0 }
ik_seed_p1_rad = [-1.57, 1.6, 2.2]
ik_seed_p2_rad = [0.0, 1.7, 3.4]
"#;

const CASES: &str = r#"
[[cases]]
name = "nominal"
weight = 0.7

[[cases]]
name = "max-payload"
weight = 0.3
task = "slow"
payload_scale = 1.5
bus_voltage_scale = 0.9
"#;

fn with(extra: &str) -> String {
    format!("{PAPER}\n{extra}")
}

fn refused(text: &str) -> Vec<scenario::Issue> {
    match scenario::parse_scenario(text, "s.toml") {
        Err(ScenarioError::Invalid(issues)) => issues,
        other => panic!("expected the scenario refused, got {other:?}"),
    }
}

/// The 1-based line of the `nth` (0-based) occurrence of `needle`.
fn line_of(text: &str, needle: &str, nth: usize) -> usize {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .expect("needle in text")
        .0;
    text[..at].matches('\n').count() + 1
}

#[test]
fn cases_and_named_tasks_load() {
    let s =
        scenario::parse_scenario(&with(&format!("{SLOW_TASK}{CASES}")), "s.toml").expect("loads");
    assert_eq!(s.tasks.len(), 1);
    assert_eq!(s.tasks[0].0, "slow");
    assert_eq!(s.tasks[0].1.duration(), 10.0);
    assert_eq!(s.cases.len(), 2);
    let (a, b) = (&s.cases[0], &s.cases[1]);
    assert_eq!(
        (a.name.as_str(), a.weight, a.task_name.as_deref()),
        ("nominal", 0.7, None)
    );
    assert_eq!(a.task, s.task);
    assert_eq!(a.plant, s.plant);
    assert_eq!(a.bus_voltage_scale, 1.0);
    assert_eq!(b.task_name.as_deref(), Some("slow"));
    assert_eq!(b.task, s.tasks[0].1);
    assert_eq!(b.plant.payload_scale, 1.5);
    assert_eq!(
        b.plant.friction_scale, s.plant.friction_scale,
        "absent: [plant]'s"
    );
    assert_eq!(b.plant.payload_link, s.plant.payload_link);
    assert_eq!(b.bus_voltage_scale, 0.9);
    assert_eq!(s.optimizer.energy_objective, EnergyObjective::Paper);
}

#[test]
fn the_paper_scenario_has_no_cases_and_keeps_the_paper_objective() {
    let s = scenario::parse_scenario(PAPER, "s.toml").expect("loads");
    assert!(s.cases.is_empty() && s.tasks.is_empty());
    assert_eq!(s.optimizer.energy_objective, EnergyObjective::Paper);
    // and exports without the new keys
    let toml = scenario::scenario_to_toml(&s).expect("exports");
    assert!(
        !toml.contains("cases") && !toml.contains("energy_objective"),
        "{toml}"
    );
}

#[test]
fn cases_round_trip_through_export() {
    let text = with(&format!("{SLOW_TASK}{CASES}"));
    let s = scenario::parse_scenario(&text, "s.toml").expect("loads");
    let back = scenario::scenario_to_toml(&s).expect("exports");
    let again = scenario::parse_scenario(&back, "back.toml").expect("reloads");
    assert_eq!(again.cases, s.cases);
    assert_eq!(again.tasks, s.tasks);
}

#[test]
fn energy_objective_joules_loads() {
    let text = PAPER.replace(
        "[optimizer]\n",
        "[optimizer]\nenergy_objective = \"joules\"\n",
    );
    assert_ne!(text, PAPER);
    let s = scenario::parse_scenario(&text, "s.toml").expect("loads");
    assert_eq!(s.optimizer.energy_objective, EnergyObjective::Joules);
    let bad = PAPER.replace("[optimizer]\n", "[optimizer]\nenergy_objective = \"kwh\"\n");
    let issues = refused(&bad);
    assert!(issues[0].key.contains("energy_objective"), "{issues:?}");
}

#[test]
fn a_case_naming_a_missing_task_is_refused_at_its_line() {
    let text = with(&CASES.replace("task = \"slow\"", "task = \"pick\""));
    let issues = refused(&text);
    assert_eq!(issues.len(), 1, "{issues:?}");
    let i = &issues[0];
    assert_eq!(
        (i.file.as_str(), i.key.as_str()),
        ("s.toml", "cases[1].task")
    );
    assert_eq!(i.line, line_of(&text, "task = \"pick\"", 0));
    assert!(i.message.contains("\"pick\""), "{}", i.message);
}

#[test]
fn weights_that_are_not_positive_are_refused() {
    for w in ["0.0", "-0.3", "nan"] {
        let text = with(&format!(
            "{SLOW_TASK}{}",
            CASES.replace("weight = 0.3", &format!("weight = {w}"))
        ));
        let issues = refused(&text);
        assert_eq!(issues.len(), 1, "{w}: {issues:?}");
        assert_eq!(issues[0].key, "cases[1].weight");
        assert_eq!(issues[0].line, line_of(&text, "weight = ", 1));
        assert!(issues[0].message.contains("> 0"), "{}", issues[0].message);
    }
}

#[test]
fn duplicate_case_names_are_refused() {
    let text = with(&format!(
        "{SLOW_TASK}{}",
        CASES.replace("\"max-payload\"", "\"nominal\"")
    ));
    let issues = refused(&text);
    assert_eq!(issues.len(), 1, "{issues:?}");
    assert_eq!(issues[0].key, "cases[1].name");
    assert_eq!(issues[0].line, line_of(&text, "name = \"nominal\"", 1));
}

#[test]
fn a_named_task_is_checked_like_task_and_reported_at_its_own_keys() {
    let bad = SLOW_TASK.replace("settling_time_s = 9.0", "settling_time_s = 12.0");
    let text = with(&format!("{bad}{CASES}"));
    let issues = refused(&text);
    assert_eq!(issues.len(), 1, "{issues:?}");
    assert_eq!(issues[0].key, "tasks.slow.settling_time_s");
    assert_eq!(issues[0].line, line_of(&text, "settling_time_s = 12.0", 0));
}

#[test]
fn unknown_case_keys_and_a_bad_bus_are_refused() {
    let typo = with(&format!(
        "{SLOW_TASK}{}",
        CASES.replace("payload_scale", "payload_scael")
    ));
    assert!(refused(&typo)[0].message.contains("payload_scael"));
    let bus = with(&format!("{SLOW_TASK}{}", CASES.replace("0.9", "0.0")));
    let issues = refused(&bus);
    assert_eq!(issues[0].key, "cases[1].bus_voltage_scale");
}
