//! A scenario whose robot is a URDF: the same dynamics as the URDF itself, the defaults merged
//! into each actuator, the joint limits on the run, and bad input refused at its file, key and
//! line.

use std::path::PathBuf;
use std::process::Command;

use servopt::design::{Constraint, Design, Evaluator};
use servopt::scenario::{self, Issue, ScenarioError};
use servopt::sim::Mode;

const UR10_TOML: &str = include_str!("../scenarios/ur10.toml");
const UR10_URDF: &str = "scenarios/robots/ur10/ur10.urdf";

fn servopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("runs the binary")
}

/// `text` as `ur10.toml` in a fresh folder that holds the URDF where the file names it.
fn scenario_dir(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let robots = dir.path().join("robots/ur10");
    std::fs::create_dir_all(&robots).expect("folder");
    std::fs::copy(UR10_URDF, robots.join("ur10.urdf")).expect("copies the URDF");
    let path = dir.path().join("ur10.toml");
    std::fs::write(&path, text).expect("writes the scenario");
    (dir, path)
}

fn edited(from: &str, to: &str) -> String {
    assert!(UR10_TOML.contains(from), "{from:?} not in ur10.toml");
    UR10_TOML.replacen(from, to, 1)
}

/// The issues loading `text` reports (it must be refused).
fn issues(text: &str) -> Vec<Issue> {
    let (_dir, path) = scenario_dir(text);
    match scenario::load_checked(Some(&path), None) {
        Err(ScenarioError::Invalid(issues)) => issues,
        Err(other) => panic!("expected located issues, got {other}"),
        Ok(_) => panic!("the scenario was accepted"),
    }
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in text"));
    text[..at].matches('\n').count() + 1
}

fn assert_reported(issues: &[Issue], key: &str, line: usize, says: &str) {
    let found = issues
        .iter()
        .find(|i| i.key == key)
        .unwrap_or_else(|| panic!("no issue at {key}: {issues:#?}"));
    assert_eq!(found.line, line, "{found}");
    assert!(found.message.contains(says), "{found}");
    assert!(found.file.ends_with("ur10.toml"), "{found}");
}

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON")
}

#[test]
fn robot_qa_of_the_scenario_equals_robot_urdf_of_its_file() {
    // The URDF path takes URDF's -9.81; the scenario must state it to compare like with like.
    let text = edited(
        "# gravity_m_s2 omitted",
        "gravity_m_s2 = [0.0, 0.0, -9.81]\n#",
    );
    let (_dir, path) = scenario_dir(&text);
    let scenario = path.to_str().expect("utf-8");
    for q in ["0.3,-1.2,1.4,-0.7,0.9,0.2", "-2.0,0.4,-2.5,1.1,-0.3,2.9"] {
        let dq = "0.5,-0.2,0.7,1.0,-1.5,0.3";
        let ddq = "1.0,2.0,-1.0,0.5,3.0,-2.0";
        let from_scenario = json(&servopt(&[
            "robot", scenario, "--qa", q, "--dqa", dq, "--ddqa", ddq, "--json",
        ]));
        let from_urdf = json(&servopt(&[
            "robot", "--urdf", UR10_URDF, "--q", q, "--dq", dq, "--ddq", ddq, "--json",
        ]));
        for key in ["mass_matrix", "gravity", "inverse_dynamics"] {
            assert_eq!(from_scenario[key], from_urdf[key], "{key} at q = {q}");
        }
    }
}

#[test]
fn defaults_merge_key_by_key_and_gravity_defaults_to_minus_z() {
    let (_dir, path) = scenario_dir(UR10_TOML);
    let loaded = scenario::load(Some(&path), None).expect("loads");
    let s = &loaded.scenario;
    assert_eq!(s.robot.gravity, [0.0, 0.0, -9.80665]);
    assert_eq!(s.actuators.len(), 6);
    let names: Vec<&str> = s
        .robot
        .coupling
        .actuated
        .iter()
        .map(String::as_str)
        .collect();
    assert_eq!(names[0], "shoulder_pan_joint");
    // J3 overrides the torque only; J4 the torque and the inertia; all share the ratio.
    let [j1, _, j3, j4, ..] = &s.actuators[..] else {
        panic!("six actuators")
    };
    assert_eq!(j1.reducer.max_output_torque, 330.0);
    assert_eq!(j3.reducer.max_output_torque, 150.0);
    assert_eq!(j3.reducer.inertia, j1.reducer.inertia);
    assert_eq!(
        (j4.reducer.max_output_torque, j4.reducer.inertia),
        (54.0, 1e-5)
    );
    assert!(s.actuators.iter().all(|a| a.reducer.ratio == 100.0));
    // The mount link defaults to the child link of the joint; the axis is overridden.
    let link = |a: &servopt::scenario::Actuator| s.robot.links[a.mount.link].name.clone();
    assert_eq!(link(j1), "shoulder_link");
    assert_eq!(link(j3), "forearm_link");
    assert_eq!(j1.mount.axis, [0.0, 0.0, 1.0]);
    assert_eq!(j3.mount.axis, [0.0, 1.0, 0.0]);
    // The URDF's limits are on its joints.
    let elbow = s
        .robot
        .links
        .iter()
        .find(|l| l.joint.name == "elbow_joint")
        .expect("elbow");
    let limits = elbow.joint.limits.expect("limits");
    assert_eq!(limits.range(), Some([-3.14159265359, 3.14159265359]));
    assert_eq!((limits.velocity, limits.effort), (Some(3.15), Some(150.0)));
}

#[test]
fn a_position_limit_crossed_is_a_violated_margin_of_the_run() {
    // Narrow the elbow's range so that the move's elbow angles leave it.
    let (_dir, path) = scenario_dir(UR10_TOML);
    let mut loaded = scenario::load(Some(&path), None).expect("loads");
    let s = &mut loaded.scenario;
    let elbow = s
        .robot
        .links
        .iter_mut()
        .find(|l| l.joint.name == "elbow_joint")
        .expect("elbow");
    let limits = elbow.joint.limits.as_mut().expect("limits");
    let (lower, upper) = (1.60, 1.65);
    (limits.lower, limits.upper) = (Some(lower), Some(upper));
    let design = Design::random(
        &loaded.scenario,
        &loaded.catalog,
        &mut <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7),
    );
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("evaluator");
    let o = ev.evaluate(&design, Mode::Fast, None).expect("runs");
    let m = |c: Constraint, k: usize| {
        o.margins
            .iter()
            .find(|m| m.constraint == c && m.joint == k)
            .copied()
            .unwrap_or_else(|| panic!("no {c:?} margin on joint {k}"))
    };
    let position = m(Constraint::JointPosition, 2);
    let j = &o.metrics.joints[2];
    let nearer = (j.min_position - lower).min(upper - j.max_position);
    assert!(
        nearer < 0.0,
        "the elbow must leave [{lower}, {upper}]: {j:?}"
    );
    assert!((position.margin - nearer / (0.5 * (upper - lower))).abs() < 1e-12);
    assert!(position.margin < 0.0 && !o.feasible());
    // Speed and effort compare the run's joint-side peaks with the URDF's limits.
    let speed = m(Constraint::JointSpeed, 2);
    let ratio = loaded.scenario.actuators[2].reducer.ratio;
    assert_eq!(speed.value, j.peak_motor_speed / ratio);
    assert_eq!(speed.limit, 3.15);
    assert_eq!(
        m(Constraint::JointEffort, 0).value,
        o.metrics.joints[0].peak_load_torque
    );
    // Each joint of the UR10 has all three limits, after the paper's ten constraints.
    let paper = 6 * Constraint::ALL.len();
    assert_eq!(o.margins.len(), paper + 6 * 3);
    assert!(o.margins[..paper]
        .iter()
        .all(|m| Constraint::ALL.contains(&m.constraint)));
}

#[test]
fn the_paper_scenario_has_no_joint_limit_margins() {
    let loaded = scenario::load_default().expect("loads");
    let design = Design::random(
        &loaded.scenario,
        &loaded.catalog,
        &mut <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3),
    );
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("evaluator");
    let o = ev.evaluate(&design, Mode::Fast, None).expect("runs");
    assert_eq!(o.margins.len(), 3 * Constraint::ALL.len());
}

#[test]
fn a_missing_reducer_key_is_reported_at_the_entry() {
    let text = edited("ratio = 100.0 ", "# ratio = 100.0 ");
    let found = issues(&text);
    for k in 0..6 {
        let key = format!("actuators[{k}].reducer.ratio");
        let entry = text
            .match_indices("[[actuators]]")
            .nth(k)
            .map(|(at, _)| text[..at].matches('\n').count() + 1)
            .expect("entry");
        // an entry without a reducer table is located at the entry itself
        let i = found.iter().find(|i| i.key == key).expect("reported");
        assert!(i.line >= entry, "{i}");
        assert!(i.message.contains("[actuator_defaults]"), "{i}");
    }
}

#[test]
fn urdf_errors_are_located() {
    let text = edited("robots/ur10/ur10.urdf", "robots/ur10/missing.urdf");
    assert_reported(
        &issues(&text),
        "robot.urdf",
        line_of(&text, "urdf ="),
        "missing.urdf",
    );
    // only the URDF is reported, not every name that refers into it
    assert_eq!(issues(&text).len(), 1, "{:#?}", issues(&text));
    let text = edited(
        "[robot.tcp]",
        "[robot.coupling]\nactuated = []\nrows = []\n\n[robot.tcp]",
    );
    assert_reported(
        &issues(&text),
        "robot.coupling",
        line_of(&text, "[robot.coupling]"),
        "no links-form table",
    );
}

#[test]
fn actuator_joints_are_checked() {
    let text = edited("joint = \"elbow_joint\"", "joint = \"elbow\"");
    assert_reported(
        &issues(&text),
        "actuators[2].joint",
        line_of(&text, "joint = \"elbow\""),
        "a revolute joint",
    );
    let text = edited("joint = \"elbow_joint\"", "joint = \"shoulder_lift_joint\"");
    let found = issues(&text);
    assert_reported(
        &found,
        "actuators[2].joint",
        line_of(&text, "name = \"J3\"") + 1,
        "one actuator each",
    );
    assert!(found
        .iter()
        .any(|i| i.message.contains("none for \"elbow_joint\"")));
    let text = edited(
        "joint = \"wrist_1_joint\"",
        "joint = \"wrist_1_joint\"\ncoordinate = \"wrist_1_joint\"",
    );
    assert_reported(
        &issues(&text),
        "actuators[3].joint",
        line_of(&text, "joint = \"wrist_1_joint\""),
        "not both",
    );
}

#[test]
fn motor_lists_are_checked_against_the_catalog() {
    let entry = "name = \"J3\"\n";
    let text = edited(entry, &format!("{entry}allowed_motors = []\n"));
    assert_reported(
        &issues(&text),
        "actuators[2].allowed_motors",
        line_of(&text, "allowed_motors = []"),
        "at least one",
    );
    let text = edited(entry, &format!("{entry}allowed_motors = [\"nope-*\"]\n"));
    assert_reported(
        &issues(&text),
        "actuators[2].allowed_motors",
        line_of(&text, "allowed_motors = [\"nope-*\"]"),
        "matches no motor",
    );
    let text = edited(
        entry,
        &format!("{entry}allowed_motors = [\"kollmorgen-*\"]\nexcluded_motors = [\"kollmorgen-tbm2g*\"]\n"),
    );
    assert_reported(
        &issues(&text),
        "actuators[2]",
        line_of(&text, "[[actuators]]\nname = \"J3\""),
        "found none",
    );
    let text = edited(
        entry,
        &format!("{entry}allowed_motors = [\"kollmorgen-[\"]\n"),
    );
    assert_reported(
        &issues(&text),
        "actuators[2].allowed_motors[0]",
        line_of(&text, "allowed_motors = [\"kollmorgen-[\"]"),
        "glob",
    );
}
