//! The shipped scenario and catalog load into the SI types with the values of Section V.

use servopt::scenario::{self, JointKind, Reference};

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
    assert_eq!(s.task.reference, Reference::Step);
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
fn paper_catalog_loads_in_si() -> Result<(), scenario::ScenarioError> {
    let catalog = scenario::load_default()?.catalog;
    assert_eq!(catalog.name, "paper-pmsm");
    assert_eq!(catalog.motors.len(), 30);
    let (i, m) = catalog
        .by_id("abb-bsm100n-1250")
        .ok_or_else(|| scenario::ScenarioError::Invalid(vec![]))?;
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
