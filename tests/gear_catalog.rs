//! Reducer catalogs (`catalog/reducers-*.toml`), `reducers = [...]` per actuator, the reducer
//! genes and the files that carry the choice. The catalog is a test fixture
//! (tests/fixtures/reducers-test.toml: invented values).

use servopt::design::decision::Genes;
use servopt::design::file::{parse_design, DesignFile};
use servopt::design::problem::DesignProblem;
use servopt::design::Evaluator;
use servopt::moo::Problem;
use servopt::scenario::{self, parse_reducer_catalog, ScenarioError, DEFAULT_SCENARIO_TOML};
use servopt::sim::Mode;
use std::path::PathBuf;

const FIXTURE: &str = include_str!("fixtures/reducers-test.toml");

fn errors(e: ScenarioError) -> Vec<scenario::Issue> {
    match e {
        ScenarioError::Invalid(issues) => issues,
        other => panic!("expected located issues, got {other}"),
    }
}

#[test]
fn the_fixture_loads_in_si() {
    let (cat, warnings) = parse_reducer_catalog(FIXTURE, "fixture.toml").expect("loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(cat.reducers.len(), 4);
    let r = &cat.reducers[0];
    assert_eq!(r.id, "test-rv-81");
    assert!((r.max_input_speed - 4000.0 * std::f64::consts::TAU / 60.0).abs() < 1e-9);
    assert!((r.lost_motion.unwrap() - std::f64::consts::PI / 180.0 / 60.0).abs() < 1e-15);
    assert_eq!(r.backdrive_efficiency, 0.7);
    // no back-driving efficiency given: the forward one
    assert_eq!(cat.reducers[1].backdrive_efficiency, 0.8);
}

#[test]
fn an_efficiency_outside_0_1_is_an_error_at_its_key_and_line() {
    let text = FIXTURE.replacen("efficiency = 0.75", "efficiency = 1.2", 1);
    let issues = errors(parse_reducer_catalog(&text, "bad.toml").unwrap_err());
    let i = &issues[0];
    assert_eq!(i.file, "bad.toml");
    assert_eq!(i.key, "reducers[3].efficiency");
    let line = text
        .lines()
        .position(|l| l.starts_with("efficiency = 1.2"))
        .unwrap()
        + 1;
    assert_eq!(i.line, line);
    assert!(i.message.contains("(0, 1]"), "{}", i.message);
    let zero = FIXTURE.replacen("efficiency = 0.75", "efficiency = 0.0", 1);
    assert_eq!(
        errors(parse_reducer_catalog(&zero, "z.toml").unwrap_err())[0].key,
        "reducers[3].efficiency"
    );
}

#[test]
fn other_catalog_errors_name_their_keys() {
    let cases = [
        (
            FIXTURE.replacen(
                "peak_output_torque_nm = 2000.0",
                "peak_output_torque_nm = 500.0",
                1,
            ),
            "reducers[0].peak_output_torque_nm",
        ),
        (
            FIXTURE.replacen("id = \"test-rv-101\"", "id = \"test-rv-81\"", 1),
            "reducers[1].id",
        ),
        (
            FIXTURE.replacen("mass_kg = 10.0", "mass_kg = -1.0", 1),
            "reducers[0].mass_kg",
        ),
        (
            FIXTURE.replacen("ratio = 81.0", "ratio = 81.0\nratio_typo = 1.0", 1),
            "reducers[0]",
        ),
    ];
    for (text, key) in cases {
        let issues = errors(parse_reducer_catalog(&text, "c.toml").unwrap_err());
        assert!(
            issues.iter().any(|i| i.key.starts_with(key) && i.line > 0),
            "{key}: {issues:?}"
        );
    }
}

#[test]
fn a_torque_density_far_from_its_peers_is_a_warning() {
    // 800 N m in 100 kg: 8 N m/kg against a median of 80
    let text = FIXTURE.replacen("mass_kg = 10.0", "mass_kg = 100.0", 1);
    let (_, warnings) = parse_reducer_catalog(&text, "w.toml").expect("still valid");
    let w: Vec<_> = warnings
        .iter()
        .filter(|w| w.message.contains("torque density"))
        .collect();
    assert_eq!(w.len(), 1, "{warnings:?}");
    assert_eq!(w[0].key, "reducers[0].mass_kg");
}

/// The paper's scenario with `reducers` on every joint (`patterns[k]`) and the fixture as its
/// reducer catalog, in a temporary directory.
fn choosing_scenario(patterns: [&str; 3]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("reducers-test.toml"), FIXTURE).unwrap();
    let mut out = String::new();
    let mut in_actuators = false;
    let mut k = 0;
    for line in DEFAULT_SCENARIO_TOML.lines() {
        if line.starts_with("catalog = ") {
            out += line;
            out += "\nreducer_catalog = \"reducers-test.toml\"\nefficiency_model = \"paper\"\n";
            continue;
        }
        if line.starts_with("efficiency_model") {
            continue;
        }
        if line.starts_with("[[actuators]]") {
            in_actuators = true;
        }
        if line.starts_with("[task]") {
            in_actuators = false;
        }
        let supplied = [
            "ratio =",
            "efficiency =",
            "inertia_kg_m2 =",
            "max_output_torque_nm",
            "max_input_speed_rpm",
        ];
        if in_actuators && supplied.iter().any(|s| line.starts_with(s)) {
            continue;
        }
        out += line;
        out += "\n";
        if in_actuators && line.starts_with("coordinate =") {
            out += &format!("reducers = [\"{}\"]\n", patterns[k]);
            k += 1;
        }
    }
    let path = dir.path().join("choosing.toml");
    std::fs::write(&path, out).unwrap();
    (dir, path)
}

#[test]
fn globs_select_choices_and_the_search_gets_one_gene_per_choosing_joint() {
    let (_dir, path) = choosing_scenario(["test-rv-*", "test-rv-1??", "test-rv-81"]);
    let loaded = scenario::load(Some(&path), None).expect("loads");
    let s = &loaded.scenario;
    let choices: Vec<&Vec<usize>> = s.actuators.iter().map(|a| &a.reducer_choices).collect();
    assert_eq!(choices, [&vec![0, 1, 2, 3], &vec![1, 2, 3], &vec![0]]);
    let genes = Genes::new(s, &loaded.catalog);
    let joints: Vec<usize> = genes.reducer_genes().iter().map(|(k, _)| *k).collect();
    assert_eq!(joints, [0, 1, 2]);
    let ev = Evaluator::new(s, &loaded.catalog).unwrap();
    let problem = DesignProblem::new(ev, Mode::Fast);
    let vars = problem.variables();
    assert_eq!(vars.len(), 3 + 3 + 18);
    assert_eq!(vars[3].name, "reducer_1");
    // decode and encode are inverse; the genes index each joint's choices
    let mut x = vec![21.0, 21.0, 21.0, 3.0, 0.0, 0.0];
    x.extend(design_gains());
    let d = genes.design(&x);
    assert_eq!(d.reducers, [Some(3), Some(1), Some(0)]);
    assert_eq!(genes.vector(&d), Some(x));
}

fn design_gains() -> Vec<f64> {
    [5.0, 5.0, 500.0, 500.0, 1.5, 3.0]
        .iter()
        .flat_map(|g| [*g; 3])
        .collect()
}

#[test]
fn a_chosen_reducer_sets_ratio_ratings_and_weight() {
    let (_dir, path) = choosing_scenario(["test-rv-*", "test-rv-*", "test-rv-*"]);
    let loaded = scenario::load(Some(&path), None).expect("loads");
    let s = &loaded.scenario;
    let ev = Evaluator::new(s, &loaded.catalog).unwrap();
    let mut x = vec![21.0, 21.0, 21.0, 0.0, 2.0, 3.0];
    x.extend(design_gains());
    let d = Genes::new(s, &loaded.catalog).design(&x);
    let reducers = ev.reducers(&d).unwrap();
    let ratios: Vec<f64> = reducers.iter().map(|r| r.ratio).collect();
    assert_eq!(ratios, [81.0, 121.0, 153.0]);
    assert_eq!(
        reducers[1].max_output_torque, 4000.0,
        "(64) uses the peak rating"
    );
    // the scenario's friction coefficients stay
    assert_eq!(reducers[0].viscous_friction, 1.0e-3);
    let o = ev.evaluate(&d, Mode::Fast, None).expect("runs");
    let motors = 3.0 * loaded.catalog.motors[21].mass;
    assert!((o.objectives.weight - (motors + 10.0 + 20.0 + 20.0)).abs() < 1e-9);
    let torque = o
        .margins
        .iter()
        .find(|m| m.joint == 2 && m.constraint.key() == "reducer_torque")
        .unwrap();
    assert_eq!(torque.limit, 4000.0);
    // heavier reducers on the arm load the shoulder more than massless ones
    let mut fixed = d.clone();
    fixed.reducers = vec![Some(0), Some(0), Some(0)];
    let light = ev.evaluate(&fixed, Mode::Fast, None).unwrap();
    assert!(light.objectives.weight < o.objectives.weight);
}

#[test]
fn design_files_carry_reducer_ids_and_refuse_unknown_ones() {
    let (_dir, path) = choosing_scenario(["test-rv-*", "test-rv-1*", "test-rv-*"]);
    let loaded = scenario::load(Some(&path), None).expect("loads");
    let s = &loaded.scenario;
    let mut x = vec![21.0, 21.0, 21.0, 1.0, 0.0, 2.0];
    x.extend(design_gains());
    let d = Genes::new(s, &loaded.catalog).design(&x);
    let text = DesignFile::new(&d, s, &loaded.catalog, None, &Default::default()).to_toml();
    assert!(
        text.contains("reducers = [\"test-rv-101\", \"test-rv-101\", \"test-rv-121\"]"),
        "{text}"
    );
    let (back, _) = parse_design(&text, "d.toml", s, &loaded.catalog).expect("parses");
    assert_eq!(back, d);
    let unknown = text.replacen("\"test-rv-121\"", "\"test-rv-999\"", 1);
    let issues = errors(parse_design(&unknown, "d.toml", s, &loaded.catalog).unwrap_err());
    assert_eq!(issues[0].key, "design.reducers[2]");
    assert!(issues[0].message.contains("unknown id 'test-rv-999'"));
    // joint 2 may choose only among the 1xx reducers
    let outside = text.replacen(
        "\"test-rv-101\", \"test-rv-101\"",
        "\"test-rv-101\", \"test-rv-81\"",
        1,
    );
    let issues = errors(parse_design(&outside, "d.toml", s, &loaded.catalog).unwrap_err());
    assert_eq!(issues[0].key, "design.reducers[1]");
}

#[test]
fn scenario_errors_for_reducer_choices() {
    let (dir, path) = choosing_scenario(["test-rv-*", "nothing-*", "test-rv-*"]);
    let issues = errors(scenario::load(Some(&path), None).unwrap_err());
    assert!(
        issues
            .iter()
            .any(|i| i.key == "actuators[1].reducers[0]" && i.line > 0),
        "{issues:?}"
    );
    // a catalog-supplied key next to `reducers` is refused
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replacen("nothing-*", "test-rv-*", 1)
        .replacen(
            "viscous_friction_nm_s_per_rad = 1.0e-3",
            "ratio = 50.0\nviscous_friction_nm_s_per_rad = 1.0e-3",
            1,
        );
    let again = dir.path().join("again.toml");
    std::fs::write(&again, text).unwrap();
    let issues = errors(scenario::load(Some(&again), None).unwrap_err());
    assert!(
        issues.iter().any(|i| i.key == "actuators[0].reducer.ratio"),
        "{issues:?}"
    );
    // a fixed reducer without its ratio is refused
    let fixed = DEFAULT_SCENARIO_TOML.replacen("ratio = 100.0", "", 1);
    let issues = errors(scenario::parse_scenario(&fixed, "f.toml").unwrap_err());
    assert!(
        issues.iter().any(|i| i.key == "actuators[0].reducer.ratio"),
        "{issues:?}"
    );
}
