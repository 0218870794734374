//! The `simulation.initial_state` key (the holding start itself: tests/sim_analytic.rs).

use servopt::scenario::{self, InitialState, DEFAULT_SCENARIO_TOML};

const KEY_LINE: &str = "initial_state = \"unpowered\"";

#[test]
fn a_bad_initial_state_is_refused_at_its_line() {
    let at = DEFAULT_SCENARIO_TOML
        .find(KEY_LINE)
        .expect("the key is shipped");
    let line = DEFAULT_SCENARIO_TOML[..at].matches('\n').count() + 1;
    let text = DEFAULT_SCENARIO_TOML.replacen(KEY_LINE, "initial_state = \"floating\"", 1);
    let err = scenario::parse_scenario(&text, "broken.toml").expect_err("refused");
    let issue = err
        .issues()
        .iter()
        .find(|i| i.key == "simulation.initial_state")
        .unwrap_or_else(|| panic!("{:?}", err.issues()));
    assert_eq!(issue.line, line, "{issue}");
    assert!(
        issue.message.contains("unknown variant `floating`"),
        "{issue}"
    );
    assert!(
        issue.message.contains("holding") && issue.message.contains("unpowered"),
        "{issue}"
    );
}

#[test]
fn the_initial_state_defaults_to_holding_and_reads_both_values_the_paper_unpowered() {
    let parse = |text: &str| {
        scenario::parse_scenario(text, "s.toml")
            .expect("valid")
            .simulation
            .initial_state
    };
    assert_eq!(parse(DEFAULT_SCENARIO_TOML), InitialState::Unpowered);
    let absent = DEFAULT_SCENARIO_TOML.replacen(KEY_LINE, "", 1);
    assert_eq!(parse(&absent), InitialState::Holding);
    let holding = DEFAULT_SCENARIO_TOML.replacen(KEY_LINE, "initial_state = \"holding\"", 1);
    assert_eq!(parse(&holding), InitialState::Holding);
}
