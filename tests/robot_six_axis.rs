//! The shipped six-axis example through the commands: `check`, `simulate` of its design file
//! (text, JSON, CSV, exit code) and a short `optimize`; and the per-joint motor lists as the
//! decision vector sees them.

use std::path::Path;
mod cli_common;
use cli_common::{servopt, short_search_front};

use servopt::design::decision::Genes;
use servopt::design::problem::DesignProblem;
use servopt::design::{Design, Evaluator};
use servopt::moo::Problem;
use servopt::sim::Mode;

const SCENARIO: &str = "scenarios/ur10.toml";
const DESIGN: &str = "scenarios/ur10.design.toml";

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn loaded() -> servopt::scenario::Loaded {
    servopt::scenario::load(Some(Path::new(SCENARIO)), None).expect("the example loads")
}

#[test]
fn check_reports_the_urdf_joints_lists_and_limits() {
    let o = servopt(&["check", SCENARIO]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = stdout(&o);
    for expected in [
        "actuated coordinates (n_a = 6): shoulder_pan_joint, shoulder_lift_joint",
        "motors (4): kollmorgen-tbm2g-06013c, kollmorgen-tbm2g-06813c",
        "motors (7): kollmorgen-tbm2g-08526c",
        "motors: all 16 of the catalog",
        "cobot-pmsm: 16 motors",
        "joint limits (checked on the run",
        "P1 and P2 reached",
    ] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
}

#[test]
fn simulate_runs_the_shipped_design_with_json_and_csv() {
    let dir = tempfile::tempdir().expect("temp dir");
    let csv = dir.path().join("run.csv");
    let o = servopt(&[
        "simulate",
        SCENARIO,
        "--design",
        DESIGN,
        "--json",
        "--csv",
        csv.to_str().expect("utf-8"),
    ]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    // the shipped design is feasible: exit code 0, every margin non-negative
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(report["feasible"].as_bool(), Some(true));
    assert_eq!(report["motors"].as_array().expect("motors").len(), 6);
    let margins = report["margins"].as_array().expect("margins");
    assert_eq!(margins.len(), 6 * 10 + 6 * 3);
    assert!(margins
        .iter()
        .any(|m| m["constraint"] == "joint_position" && m["joint"] == 6));
    assert!(margins
        .iter()
        .all(|m| m["margin"].as_f64().expect("margin") >= 0.0));
    assert_eq!(report["run"]["end"], "completed");
    let text = std::fs::read_to_string(&csv).expect("the CSV is written");
    let header = text.lines().next().expect("header");
    assert!(header.contains("j6_tau_nm"), "{header}");
    assert!(text.lines().count() > 2000, "a 5 s cycle at 2 ms");
}

#[test]
fn optimize_runs_a_few_generations() {
    let front = short_search_front(SCENARIO);
    assert!(front.starts_with("id,motor_1,motor_2,motor_3,motor_4,motor_5,motor_6,"));
    // every wrist motor of the front is one of the wrists' four
    let wrist = [
        "kollmorgen-tbm2g-06013c",
        "kollmorgen-tbm2g-06813c",
        "kollmorgen-tbm2g-06826c",
        "kollmorgen-tbm2g-07608c",
    ];
    for row in front.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        assert!(cells[4..7].iter().all(|m| wrist.contains(m)), "{row}");
    }
}

#[test]
fn allowed_and_excluded_lists_reach_the_decision_vector() {
    let mut loaded = loaded();
    let catalog = &loaded.catalog;
    let frame115: Vec<usize> = catalog
        .motors
        .iter()
        .enumerate()
        .filter(|(_, m)| m.id.starts_with("kollmorgen-tbm2g-115"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(frame115.len(), 2);
    // J1: its seven allowed motors less the 115 frames, as an excluded list leaves it
    let text = std::fs::read_to_string(SCENARIO).expect("reads");
    let edited = text.replacen(
        "joint = \"shoulder_pan_joint\"",
        "joint = \"shoulder_pan_joint\"\nexcluded_motors = [\"*-115*\"]",
        1,
    );
    let dir = tempfile::tempdir().expect("temp dir");
    let robots = dir.path().join("robots/ur10");
    std::fs::create_dir_all(&robots).expect("folder");
    std::fs::copy("scenarios/robots/ur10/ur10.urdf", robots.join("ur10.urdf")).expect("copy");
    let path = dir.path().join("ur10.toml");
    std::fs::write(&path, edited).expect("writes");
    loaded = servopt::scenario::load(Some(&path), None).expect("loads");
    let (s, catalog) = (&loaded.scenario, &loaded.catalog);
    let j1 = &s.actuators[0].allowed_motors;
    assert_eq!(j1.len(), 7 - frame115.len());
    assert!(j1.iter().all(|m| !frame115.contains(m)));
    let wrist = &s.actuators[3].allowed_motors;
    assert_eq!(wrist.len(), 4);
    let problem = DesignProblem::new(Evaluator::new(s, catalog).expect("IK"), Mode::Fast);
    let vars = problem.variables();
    assert_eq!(vars[0].hi, (j1.len() - 1) as f64);
    assert_eq!(vars[1].hi, 6.0);
    assert_eq!(vars[2].hi, (catalog.motors.len() - 1) as f64);
    assert_eq!((vars[3].lo, vars[3].hi), (0.0, 3.0));
    // every gene value maps into its joint's list, and back
    let genes = Genes::new(s, catalog);
    let mut x = Design::random(s, catalog, &mut rand::rng()).to_vector();
    for z in 0..4 {
        x[..6].iter_mut().for_each(|v| *v = z as f64);
        let d = problem.design(&x);
        assert_eq!(d.motors[0], j1[z]);
        assert_eq!(d.motors[3], wrist[z]);
        assert_eq!(genes.vector(&d).expect("in the lists")[..6], x[..6]);
    }
    // random designs stay inside the lists
    for seed in 0..20 {
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
        let d = Design::random(s, catalog, &mut rng);
        assert!(j1.contains(&d.motors[0]) && wrist.contains(&d.motors[5]));
    }
}

#[test]
fn a_design_file_naming_a_motor_outside_its_joints_list_is_refused() {
    let design = std::fs::read_to_string(DESIGN).expect("the shipped design");
    let ids_line = design
        .lines()
        .find(|l| l.starts_with("motors = "))
        .expect("motors line");
    let mut ids: Vec<String> = ids_line["motors = ".len()..]
        .trim_matches(|c| c == '[' || c == ']')
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    ids[4] = "kollmorgen-tbm2g-11526c".into();
    let quoted: Vec<String> = ids.iter().map(|i| format!("\"{i}\"")).collect();
    let edited = design.replacen(ids_line, &format!("motors = [{}]", quoted.join(", ")), 1);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("d.toml");
    std::fs::write(&path, &edited).expect("writes");
    let o = servopt(&[
        "simulate",
        SCENARIO,
        "--design",
        path.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    let line = edited[..edited.find("motors = ").expect("line")]
        .matches('\n')
        .count()
        + 1;
    assert!(err.contains(&format!("d.toml:{line}:")), "{err}");
    assert!(
        err.contains("design.motors[4]") && err.contains("allows"),
        "{err}"
    );
    assert!(err.contains("kollmorgen-tbm2g-11526c"), "{err}");
}
