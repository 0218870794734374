//! The shipped scenario and catalog load into the SI types with the values of Section V,
//! from the embedded texts or from files, and survive a round trip through the file format.

use std::fmt::Debug;
use std::fs;
use std::path::Path;

use servopt::scenario::{self, JointKind, Profile, ScenarioError, Segment};

type TestResult = Result<(), Box<dyn std::error::Error>>;

#[test]
fn default_scenario_loads_with_section_v_values() -> Result<(), scenario::ScenarioError> {
    let loaded = scenario::load_default()?;
    let s = &loaded.scenario;
    assert_eq!(s.name, "nachi-major-axes");
    assert_eq!(s.robot.links.len(), 8);
    assert_eq!(s.robot.dof(), 5);
    assert_eq!(s.robot.actuated_dof(), 3);
    assert_eq!(s.robot.links[5].name, "forearm");
    assert_eq!(s.robot.links[5].parent, Some(2));
    assert_eq!(s.robot.links[6].joint.kind, JointKind::Fixed);
    assert_eq!(s.robot.coupling.psi[4], vec![0.0, -1.0, 1.0]);
    assert_eq!(s.robot.coupling.offset[4], -std::f64::consts::PI);
    let ratios: Vec<f64> = s.actuators.iter().map(|a| a.reducer.ratio).collect();
    assert_eq!(ratios, [100.0, 120.0, 120.0]);
    assert!(
        (s.actuators[0].reducer.max_input_speed - 4500.0 * std::f64::consts::TAU / 60.0).abs()
            < 1e-9
    );
    assert_eq!(s.electrical.current_to_amplitude, std::f64::consts::SQRT_2);
    let [Segment::Move(one)] = s.task.segments.as_slice() else {
        panic!("the paper's task is one move, got {:?}", s.task.segments);
    };
    assert_eq!((one.profile, one.duration), (Profile::Step, Some(8.0)));
    assert_eq!(s.optimizer.mutation_probability, None);
    assert_eq!(s.plant.payload_link, Some(7));
    assert_eq!(
        s.hash,
        scenario::sha256_hex(scenario::DEFAULT_SCENARIO_TOML)
    );
    assert_eq!(s.source, None);
    Ok(())
}

#[test]
fn paper_catalog_loads_in_si() -> TestResult {
    let catalog = scenario::load_default()?.catalog;
    assert_eq!(catalog.name, "paper-pmsm");
    assert_eq!(catalog.motors.len(), 30);
    let (i, m) = catalog
        .by_id("abb-bsm100n-1250")
        .ok_or("motor 17 missing")?;
    assert_eq!((i, m.index), (16, 17));
    assert_eq!(m.pole_pairs, 4);
    assert!((m.inductance_q - m.inductance_d).abs() == 0.0);
    // K_e printed in V/krpm -> V s/rad: 225.3 / (1000 * 2 pi / 60).
    assert!((m.back_emf_constant - 225.3 / (1000.0 * std::f64::consts::TAU / 60.0)).abs() < 1e-12);
    assert!(
        catalog.motors.iter().all(|m| m.rated_power > 100.0),
        "kW -> W"
    );
    Ok(())
}

/// Numbers in two `Debug` renderings agree to `rtol`; everything else is identical.
fn assert_close<T: Debug>(a: &T, b: &T, rtol: f64) {
    let (ta, tb) = (tokens(&format!("{a:?}")), tokens(&format!("{b:?}")));
    assert_eq!(ta.len(), tb.len(), "different shapes:\n{a:?}\n{b:?}");
    for (x, y) in ta.iter().zip(&tb) {
        // identical text is equal, even where it parses as a number it is not ("8e999" in a hash)
        if x == y {
            continue;
        }
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) => assert!((x - y).abs() <= rtol * x.abs().max(y.abs()), "{x} != {y}"),
            _ => assert_eq!(x, y),
        }
    }
}

/// Split text into runs of number characters and runs of everything else.
fn tokens(text: &str) -> Vec<String> {
    let numeric = |c: char| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e');
    let mut out: Vec<String> = Vec::new();
    let mut last = None;
    for c in text.chars() {
        let kind = numeric(c);
        match out.last_mut() {
            Some(t) if last == Some(kind) => t.push(c),
            _ => out.push(c.to_string()),
        }
        last = Some(kind);
    }
    out
}

#[test]
fn scenario_and_catalog_round_trip_through_the_file_format() -> TestResult {
    let scenario::Loaded {
        scenario: s0,
        catalog: c0,
    } = scenario::load_default()?;
    let mut s1 = scenario::parse_scenario(&scenario::scenario_to_toml(&s0)?, "round-trip.toml")?;
    let mut c1 = scenario::parse_catalog(&scenario::catalog_to_toml(&c0)?, "round-trip.toml")?;
    s1.hash.clone_from(&s0.hash);
    c1.hash.clone_from(&c0.hash);
    assert_close(&s0, &s1, 1e-14);
    assert_close(&c0, &c1, 1e-14);
    Ok(())
}

#[test]
#[should_panic(expected = "!=")]
fn round_trip_comparison_sees_a_changed_number() {
    assert_close(&[1.0, 2.0], &[1.0, 2.000001], 1e-14);
}

#[test]
fn salient_inductances_round_trip() -> TestResult {
    let mut catalog = scenario::load_default()?.catalog;
    catalog.motors[0].inductance_d = 0.5e-3;
    let text = scenario::catalog_to_toml(&catalog)?;
    assert!(text.contains("inductance_d_mh = 0.5"), "{text}");
    let again = scenario::parse_catalog(&text, "salient.toml")?;
    assert_eq!(again.motors[0].inductance_d, 0.5e-3);
    Ok(())
}

/// Write the shipped scenario into `dir`, naming `catalog`.
fn write_scenario(dir: &Path, catalog: &str) -> Result<std::path::PathBuf, std::io::Error> {
    let text = scenario::DEFAULT_SCENARIO_TOML.replace(
        "catalog = \"paper-pmsm\"",
        &format!("catalog = \"{catalog}\""),
    );
    let path = dir.join("scenario.toml");
    fs::write(&path, text)?;
    Ok(path)
}

#[test]
fn file_scenario_records_source_and_hash_of_its_bytes() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = write_scenario(dir.path(), "paper-pmsm")?;
    let loaded = scenario::load(Some(&path), None)?;
    assert_eq!(loaded.scenario.source.as_deref(), Some(path.as_path()));
    assert_eq!(
        loaded.scenario.hash,
        scenario::sha256_hex(&fs::read_to_string(&path)?)
    );
    assert_eq!(loaded.scenario.hash.len(), 64);
    Ok(())
}

#[test]
fn catalog_path_resolves_relative_to_the_scenario() -> TestResult {
    let dir = tempfile::tempdir()?;
    fs::create_dir(dir.path().join("motors"))?;
    let (_, shipped) = scenario::EMBEDDED_CATALOGS[0];
    let one_motor = shipped
        .split("\n[[motors]]")
        .take(2)
        .collect::<Vec<_>>()
        .join("\n[[motors]]");
    fs::write(dir.path().join("motors/one.toml"), one_motor)?;
    let path = write_scenario(dir.path(), "motors/one.toml")?;
    let loaded = scenario::load(Some(&path), None)?;
    assert_eq!(loaded.catalog.motors.len(), 1);
    assert_eq!(loaded.scenario.catalog, "motors/one.toml");
    Ok(())
}

#[test]
fn catalog_override_replaces_the_reference() -> TestResult {
    let dir = tempfile::tempdir()?;
    let (_, shipped) = scenario::EMBEDDED_CATALOGS[0];
    let renamed = shipped.replace("name = \"paper-pmsm\"", "name = \"mine\"");
    let catalog = dir.path().join("mine.toml");
    fs::write(&catalog, renamed)?;
    let loaded = scenario::load(None, Some(&catalog))?;
    assert_eq!(loaded.catalog.name, "mine");
    Ok(())
}

#[test]
fn unreadable_catalog_is_reported_at_the_scenario_key() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = write_scenario(dir.path(), "missing.toml")?;
    let err = scenario::load(Some(&path), None)
        .err()
        .ok_or("a missing catalog was accepted")?;
    let issue = err.issues().first().ok_or("no issue")?;
    let text = fs::read_to_string(&path)?;
    let line = text[..text.find("catalog = \"missing").ok_or("edit missing")?]
        .matches('\n')
        .count()
        + 1;
    assert_eq!((issue.key.as_str(), issue.line), ("scenario.catalog", line));
    assert!(issue.message.contains("missing.toml"), "{issue}");
    Ok(())
}

#[test]
fn missing_scenario_file_is_a_read_error() {
    let err = scenario::load(Some(Path::new("/nonexistent/servopt.toml")), None);
    assert!(matches!(err, Err(ScenarioError::Read { .. })), "{err:?}");
}
