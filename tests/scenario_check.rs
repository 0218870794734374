//! `servopt check` on the shipped files and on a broken one, through the real binary.

use std::process::{Command, Output};

use servopt::scenario;

fn check(args: &[&str]) -> std::io::Result<Output> {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .arg("check")
        .args(args)
        .output()
}

/// Motor ids with a warning of this kind in `check`'s output.
fn flagged(stdout: &str, label: &str) -> Vec<String> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("warning: motor "))
        .filter(|l| l.contains(&format!("): {label}: ")))
        .filter_map(|l| Some(l.split_once('(')?.1.split_once(')')?.0.to_string()))
        .collect()
}

#[test]
fn shipped_scenario_passes_and_summarises() -> Result<(), Box<dyn std::error::Error>> {
    let out = check(&[])?;
    let stdout = String::from_utf8(out.stdout)?;
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let hash = scenario::sha256_hex(scenario::DEFAULT_SCENARIO_TOML);
    for expected in [
        "links     8,",
        "revolute joints (n = 5): waist, shoulder, crank, rod, elbow",
        "q1, theta2, theta3",
        "J2   theta2   ratio 120",
        "paper-pmsm: 30 motors",
        hash.as_str(),
    ] {
        assert!(
            stdout.contains(expected),
            "missing {expected:?} in\n{stdout}"
        );
    }
    Ok(())
}

#[test]
fn lints_flag_every_hnc_inertia_and_no_abb_inertia() -> Result<(), Box<dyn std::error::Error>> {
    let stdout = String::from_utf8(check(&[])?.stdout)?;
    let inertia = flagged(&stdout, "rotor inertia");
    let catalog = scenario::load_default()?.catalog;
    let hnc: Vec<String> = catalog
        .motors
        .iter()
        .filter(|m| m.brand.starts_with("HNC"))
        .map(|m| m.id.clone())
        .collect();
    assert_eq!(hnc.len(), 15);
    assert_eq!(inertia, hnc, "{stdout}");
    Ok(())
}

#[test]
fn lints_flag_the_back_emf_and_size_slips() -> Result<(), Box<dyn std::error::Error>> {
    let stdout = String::from_utf8(check(&[])?.stdout)?;
    assert_eq!(
        flagged(&stdout, "back-EMF constant"),
        ["hnc-s180-2-350m10"],
        "{stdout}"
    );
    assert_eq!(
        flagged(&stdout, "density"),
        ["abb-bsm100n-1250"],
        "{stdout}"
    );
    assert!(
        flagged(&stdout, "torque constant")
            .iter()
            .all(|id| id.starts_with("hnc-")),
        "{stdout}"
    );
    Ok(())
}

#[test]
fn broken_scenario_fails_with_located_errors() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("broken.toml");
    std::fs::write(
        &path,
        scenario::DEFAULT_SCENARIO_TOML.replace("mass_kg = 46.2946", "mass_kg = -46.2946"),
    )?;
    let out = check(&[path.to_str().ok_or("path")?])?;
    let stderr = String::from_utf8(out.stderr)?;
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let text = scenario::DEFAULT_SCENARIO_TOML;
    let line = text[..text.find("mass_kg = 46.2946").ok_or("edit missing")?]
        .matches('\n')
        .count()
        + 1;
    let expected = format!(
        "{}:{line}:11: robot.links[3].mass_kg: expected > 0 kg, found -46.2946",
        path.display()
    );
    assert_eq!(stderr.trim_end(), expected);
    assert!(out.stdout.is_empty());
    Ok(())
}
