//! The `simulation.method` key (the method itself: src/sim/rodasp.rs's unit tests,
//! tests/sim_accuracy.rs with `SIM_METHOD=rodasp`).

use servopt::scenario::types::FastMethod;
use servopt::scenario::{self, DEFAULT_SCENARIO_TOML};

const KEY_LINE: &str = "initial_state = \"unpowered\"";

fn with_method(value: &str) -> (String, usize) {
    let at = DEFAULT_SCENARIO_TOML
        .find(KEY_LINE)
        .expect("the [simulation] key is shipped");
    let line = DEFAULT_SCENARIO_TOML[..at].matches('\n').count() + 2;
    let text =
        DEFAULT_SCENARIO_TOML.replacen(KEY_LINE, &format!("{KEY_LINE}\nmethod = \"{value}\""), 1);
    (text, line)
}

#[test]
fn a_bad_method_is_refused_at_its_line() {
    let (text, line) = with_method("rodas9");
    let err = scenario::parse_scenario(&text, "broken.toml").expect_err("refused");
    let issue = err
        .issues()
        .iter()
        .find(|i| i.key == "simulation.method")
        .unwrap_or_else(|| panic!("{:?}", err.issues()));
    assert_eq!(issue.line, line, "{issue}");
    assert!(
        issue.message.contains("unknown variant `rodas9`"),
        "{issue}"
    );
    assert!(
        issue.message.contains("ros34pw2") && issue.message.contains("rodasp"),
        "{issue}"
    );
}

#[test]
fn the_method_defaults_to_ros34pw2_and_reads_both_values() {
    let parse = |text: &str| {
        scenario::parse_scenario(text, "s.toml")
            .expect("valid")
            .simulation
            .method
    };
    assert_eq!(parse(DEFAULT_SCENARIO_TOML), FastMethod::Ros34pw2);
    assert_eq!(parse(&with_method("ros34pw2").0), FastMethod::Ros34pw2);
    assert_eq!(parse(&with_method("rodasp").0), FastMethod::Rodasp);
}
