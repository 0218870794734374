//! Tasks as cycles through the whole pipeline: the paper's task equals its one-move cycle,
//! payload events switch the plant, repeats add up, and bad input is refused at its line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use servopt::design::evaluate::{Evaluator, Outcome};
use servopt::design::file::parse_design;
use servopt::scenario::{self, DEFAULT_SCENARIO_TOML};
use servopt::sim::Mode;

const PICK_PLACE: &str = include_str!("../scenarios/nachi-pick-place.toml");
const FEASIBLE: &str = include_str!("../benches/slowest-feasible.design.toml");
const PICK_DESIGN: &str = include_str!("../scenarios/nachi-pick-place.design.toml");

fn servopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("servopt runs")
}

fn write(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("s.toml");
    std::fs::write(&path, text).expect("temp file written");
    path
}

fn edited(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the scenario");
    text.replacen(from, to, 1)
}

/// 1-based line of the first line that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("needle present");
    text[..at].matches('\n').count() + 1
}

/// `check` on the pick-and-place example edited `from` -> `to` fails at `key`, on the line of
/// `at`, saying `says`.
fn check_refuses(from: &str, to: &str, key: &str, at: &str, says: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = edited(PICK_PLACE, from, to);
    let path = write(dir.path(), &text);
    let out = servopt(&["check", path.to_str().expect("utf-8 path")]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{err}");
    let located = format!("s.toml:{}:", line_of(&text, at));
    let hit = err
        .lines()
        .find(|l| l.contains(&located) && l.contains(&format!(": {key}: ")))
        .unwrap_or_else(|| panic!("no {key} at {located} in:\n{err}"));
    assert!(hit.contains(says), "{hit} does not say {says:?}");
}

/// The example without its load cases (its `[task]` alone, the nominal case).
fn nominal_only() -> String {
    let cases = PICK_PLACE.find("# Load cases:").expect("a load-case block");
    let cases = PICK_PLACE[..cases].rfind("# ----").unwrap();
    let end = PICK_PLACE.find("# Electrical conventions").unwrap();
    let end = PICK_PLACE[..end].rfind("# ----").unwrap();
    format!("{}{}", &PICK_PLACE[..cases], &PICK_PLACE[end..])
}

fn evaluate(text: &str) -> Outcome {
    evaluate_design(text, FEASIBLE)
}

fn evaluate_design(text: &str, design: &str) -> Outcome {
    let s = scenario::parse_scenario(text, "s.toml").expect("scenario loads");
    let catalog = scenario::load_default().unwrap().catalog;
    let (design, _) = parse_design(design, "d.toml", &s, &catalog).expect("design loads");
    let ev = Evaluator::new(&s, &catalog).expect("evaluator");
    ev.evaluate(&design, Mode::Fast, None).expect("evaluates")
}

#[test]
fn the_pick_and_place_example_passes_check() {
    let out = servopt(&[
        "check",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/nachi-pick-place.toml"
        ),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The P1/P2 form and the same task written as a cycle give the same run, bit for bit.
#[test]
fn the_papers_task_is_a_one_move_cycle() {
    let start = DEFAULT_SCENARIO_TOML.find("[task]\n").unwrap();
    let end = start + DEFAULT_SCENARIO_TOML[start..].find("\n# ----").unwrap();
    let cycle = "[task]
settling_band_fraction = 0.02
settling_window_s = 1.0
start = { tcp_m = [0.0, -1.0, 0.5], seed_rad = [-1.57, 1.6, 2.2] }
[[task.segments]]
move = { tcp_m = [1.825, 0.0, 2.17], seed_rad = [0.0, 1.7, 3.4] }
profile = \"step\"
duration_s = 8.0
";
    let general = format!(
        "{}{cycle}{}",
        &DEFAULT_SCENARIO_TOML[..start],
        &DEFAULT_SCENARIO_TOML[end..]
    );
    let (a, b) = (evaluate(DEFAULT_SCENARIO_TOML), evaluate(&general));
    assert_eq!(a.objectives, b.objectives);
    assert_eq!(a.margins, b.margins);
    assert_eq!(a.steps, b.steps);
    assert!(a.feasible());
}

/// Carrying the plate for part of the cycle costs more than never, and less than always:
/// the plant and the controller's model switch at the payload events.
#[test]
fn payload_events_switch_the_plant_at_their_instant() {
    let part = nominal_only();
    let never = edited(
        &part,
        "payload = { link = \"load\", mass_kg = 24.2856,",
        "payload = { link = \"load\", mass_kg = 0.0,",
    );
    let always = part.replace(
        "payload = { link = \"load\", mass_kg = 0.0 }",
        "dwell_s = 0.0",
    );
    let [never, part, always] = [&never, &part, &always].map(|t| evaluate(t));
    for k in [0, 2] {
        let rms = |o: &Outcome| o.metrics.joints[k].rms_torque;
        assert!(
            rms(&never) < rms(&part) && rms(&part) < rms(&always),
            "joint {k}: rms torque {} / {} / {}",
            rms(&never),
            rms(&part),
            rms(&always)
        );
    }
    // the computed torque is told the load: tracking stays as good as without it
    assert!(part.objectives.tracking < 1.5 * never.objectives.tracking);
}

/// A cycle that returns to its start, run twice by a design that settles at the start: twice
/// the energy, the same RMS values.
#[test]
fn a_repeated_cycle_doubles_the_integrals_and_keeps_the_rms() {
    let nominal = nominal_only();
    let once = evaluate_design(&nominal, PICK_DESIGN);
    let twice = evaluate_design(&edited(&nominal, "repeat = 1", "repeat = 2"), PICK_DESIGN);
    assert!(once.feasible() && twice.feasible());
    let ratio = twice.objectives.energy / once.objectives.energy;
    assert!((ratio - 2.0).abs() < 0.005, "energy ratio {ratio}");
    for (a, b) in once.metrics.joints.iter().zip(&twice.metrics.joints) {
        assert!(
            (a.rms_torque / b.rms_torque - 1.0).abs() < 0.005,
            "{} vs {}",
            a.rms_torque,
            b.rms_torque
        );
        // the same first cycle, but its settling windows (integrator breakpoints) end
        // elsewhere: the fast mode's peaks agree to its 0.5 % accuracy, not to the bit
        assert!(
            b.peak_torque >= a.peak_torque * 0.995,
            "peak {} vs {}",
            b.peak_torque,
            a.peak_torque
        );
    }
    assert!((twice.metrics.t_end - 2.0 * once.metrics.t_end).abs() < 1e-9);
}

#[test]
fn a_negative_dwell_is_refused() {
    check_refuses(
        "dwell_s = 0.5",
        "dwell_s = -0.5",
        "task.segments[1].dwell_s",
        "dwell_s = -0.5",
        ">= 0 s",
    );
}

#[test]
fn a_payload_on_a_missing_link_is_refused() {
    check_refuses(
        "payload = { link = \"load\", mass_kg = 0.0 }",
        "payload = { link = \"gripper\", mass_kg = 0.0 }",
        "task.segments[0].payload.link",
        "\"gripper\"",
        "the name of a link",
    );
}

#[test]
fn a_move_that_cannot_meet_its_duration_is_refused() {
    check_refuses(
        "synchronized = true",
        "synchronized = true\nduration_s = 0.8",
        "task.segments[3].duration_s",
        "duration_s = 0.8",
        "limits can meet",
    );
}

#[test]
fn an_unreachable_waypoint_is_refused_at_its_line() {
    check_refuses(
        "move = { tcp_m = [1.825, 0.0, 2.17]",
        "move = { tcp_m = [10.825, 0.0, 2.17]",
        "task.segments[3].move.tcp_m",
        "10.825",
        "a point the robot reaches",
    );
}

#[test]
fn an_orientation_on_a_three_axis_robot_is_refused() {
    check_refuses(
        "start = { tcp_m = [0.0, -1.0, 0.5],",
        "start = { tcp_m = [0.0, -1.0, 0.5], rpy_rad = [0.0, 0.0, 0.0],",
        "task.start.rpy_rad",
        "start = { tcp_m",
        "orientation",
    );
}

#[test]
fn both_task_forms_at_once_are_refused() {
    check_refuses(
        "settling_window_s = 0.5",
        "settling_window_s = 0.5\nfinal_time_s = 8.0",
        "task",
        "[task]\n# Every joint",
        "either the P1/P2 form",
    );
}

#[test]
fn a_segment_of_two_kinds_is_refused() {
    check_refuses(
        "dwell_s = 1.0\n",
        "dwell_s = 1.0\nprofile = \"quintic\"\n",
        "task.segments[4].profile",
        "profile = \"quintic\"",
        "only a move has one",
    );
}

/// A payload event after the cycle's last move or dwell would never act: refused at its line.
#[test]
fn a_segment_after_the_cycles_end_is_refused() {
    check_refuses(
        "# Settled at P1 before the next cycle (1 s).\n[[task.segments]]\ndwell_s = 1.0\n",
        "# Settled at P1 before the next cycle (1 s).\n[[task.segments]]\ndwell_s = 1.0\n[[task.segments]]\npayload = { link = \"load\", mass_kg = 1.0 }\n",
        "task.segments[9].payload",
        "payload = { link = \"load\", mass_kg = 1.0 }",
        "before the cycle's end",
    );
}

/// The legacy form's quintic must arrive before the settling window (and so before t_f).
#[test]
fn a_legacy_move_past_the_tasks_end_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = edited(
        DEFAULT_SCENARIO_TOML,
        "reference = { kind = \"step\" }",
        "reference = { kind = \"quintic\", duration_s = 9.0 }",
    );
    let path = write(dir.path(), &text);
    let out = servopt(&["check", path.to_str().expect("utf-8 path")]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{err}");
    let located = format!("s.toml:{}:", line_of(&text, "duration_s = 9.0"));
    assert!(
        err.lines().any(|l| l.contains(&located)
            && l.contains(
                "task.reference.duration_s: expected a duration in (0, task.settling_time_s"
            )),
        "{err}"
    );
}

/// A move timed by its limits counts in the task's length once the cycle is resolved: the
/// example's first move (1.91 s) and its named task's.
#[test]
fn limit_timed_moves_count_in_the_tasks_duration() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/nachi-pick-place.toml"
    );
    let mut loaded = scenario::load(Some(Path::new(path)), None).expect("loads");
    let s = &mut loaded.scenario;
    let fixed = s.task.duration();
    let ev = Evaluator::new(s, &loaded.catalog).expect("evaluator");
    let resolved = ev.cycle().duration;
    let longest = ev.longest_duration();
    // the file fixes every time but the synchronized s-curve's
    assert!((fixed - 5.5).abs() < 1e-12, "{fixed}");
    assert!(
        resolved > fixed + 1.8 && resolved < fixed + 2.0,
        "{resolved}"
    );
    servopt::design::cases::time_tasks(s);
    assert_eq!(s.task.duration(), resolved);
    assert_eq!(s.tasks[0].1.duration(), longest);
    assert!(s.cases.iter().all(|c| c.task.duration() == resolved));
}

/// With load cases the front and design files name the case of each worst margin.
#[test]
fn design_and_front_files_record_the_cases() {
    use servopt::design::file::DesignFile;
    let s = scenario::parse_scenario(PICK_PLACE, "s.toml").expect("loads");
    let catalog = scenario::load_default().unwrap().catalog;
    let (design, _) = parse_design(PICK_DESIGN, "d.toml", &s, &catalog).expect("design");
    let ev = Evaluator::new(&s, &catalog).expect("evaluator");
    let o = ev.evaluate(&design, Mode::Fast, None).expect("evaluates");
    let file = DesignFile::new(&design, &s, &catalog, Some(&o), &Default::default());
    let names: Vec<&str> = file.cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["max-payload", "nominal"]);
    assert_eq!(file.cases[0].weight, 0.2);
    for (i, (m, &c)) in file.margins.iter().zip(&o.margin_cases).enumerate() {
        assert_eq!(m.case.as_deref(), Some(names[c]));
        assert_eq!(m.margin, o.cases[c].outcome.margins[i].margin);
    }
    let worst = servopt::design::cases::worst_case(&o).expect("a worst case");
    let smallest = |k: &servopt::design::cases::CaseOutcome| k.outcome.worst_margin();
    let by_hand = o
        .cases
        .iter()
        .min_by(|a, b| smallest(a).total_cmp(&smallest(b)))
        .unwrap();
    assert_eq!(worst, by_hand.name);
    // it round-trips through the file's TOML
    let text = file.to_toml();
    assert!(text.contains("[[cases]]") && text.contains("case = \"max-payload\""));
    let (back, _) = parse_design(&text, "d.toml", &s, &catalog).expect("reads back");
    assert_eq!(back.motors, design.motors);
    // a scenario without cases keeps the files as they were
    let bare = scenario::parse_scenario(&nominal_only(), "s.toml").expect("loads");
    let ev = Evaluator::new(&bare, &catalog).expect("evaluator");
    let o = ev.evaluate(&design, Mode::Fast, None).expect("evaluates");
    let file = DesignFile::new(&design, &bare, &catalog, Some(&o), &Default::default());
    assert!(file.cases.is_empty() && file.margins.iter().all(|m| m.case.is_none()));
    assert_eq!(servopt::design::cases::worst_case(&o), Some("nominal"));
}
