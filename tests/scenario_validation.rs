//! One test per validation rule: each breaks the shipped scenario (or catalog) with a string
//! replacement and asserts that the error names the key path and the line of the edit.

use servopt::scenario::{self, Issue, DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS};

const FILE: &str = "broken.toml";

/// 1-based line of byte `offset`.
fn line_at(text: &str, offset: usize) -> usize {
    text[..offset].matches('\n').count() + 1
}

/// Replace the first `from` (which must occur) by `to`; returns the text and the edit's line.
fn edit(text: &str, from: &str, to: &str) -> (String, usize) {
    let at = text
        .find(from)
        .unwrap_or_else(|| panic!("test edit: {from:?} is not in the shipped text"));
    (text.replacen(from, to, 1), line_at(text, at))
}

fn scenario_issues(text: &str) -> Vec<Issue> {
    match scenario::parse_scenario(text, FILE) {
        Ok(_) => panic!("the broken scenario was accepted"),
        Err(e) => e.issues().to_vec(),
    }
}

fn catalog_issues(text: &str) -> Vec<Issue> {
    match scenario::parse_catalog(text, FILE) {
        Ok(_) => panic!("the broken catalog was accepted"),
        Err(e) => e.issues().to_vec(),
    }
}

/// Some issue names `key` at `line`, prints as `file:line:col: key: ...`, and says `says`.
fn assert_reported(issues: &[Issue], key: &str, line: usize, says: &str) {
    let found = issues.iter().find(|i| i.key == key && i.line == line);
    let Some(issue) = found else {
        panic!("no issue at {key} line {line}; got:\n{}", render(issues));
    };
    let text = issue.to_string();
    assert!(
        text.starts_with(&format!("{FILE}:{line}:{}: {key}: ", issue.column)),
        "{text}"
    );
    assert!(issue.message.contains(says), "{text} does not say {says:?}");
}

fn render(issues: &[Issue]) -> String {
    issues.iter().map(|i| format!("  {i}\n")).collect()
}

/// Break the scenario at `from` -> `to`; expect `key` reported on the edited line.
fn refused(from: &str, to: &str, key: &str, says: &str) {
    let (text, line) = edit(DEFAULT_SCENARIO_TOML, from, to);
    assert_reported(&scenario_issues(&text), key, line, says);
}

/// As `refused`, but the problem is reported at the first line containing `at`.
fn refused_at(from: &str, to: &str, key: &str, at: &str, says: &str) {
    let (text, _) = edit(DEFAULT_SCENARIO_TOML, from, to);
    let line = line_at(
        &text,
        text.find(at)
            .unwrap_or_else(|| panic!("{at:?} not in the edited text")),
    );
    assert_reported(&scenario_issues(&text), key, line, says);
}

fn catalog_refused(from: &str, to: &str, key: &str, says: &str) {
    let (_, shipped) = EMBEDDED_CATALOGS[0];
    let (text, line) = edit(shipped, from, to);
    assert_reported(&catalog_issues(&text), key, line, says);
}

// --- parser errors: syntax, unknown keys, types, missing keys ---

#[test]
fn syntax_error() {
    refused(
        "population = 100 ",
        "population = = 100 ",
        "optimizer.population",
        "",
    );
}

#[test]
fn unknown_key() {
    refused(
        "mass_kg = 46.2946",
        "mass_kgs = 46.2946",
        "robot.links[3].mass_kgs",
        "unknown field `mass_kgs`",
    );
}

#[test]
fn wrong_type() {
    refused(
        "mass_kg = 46.2946",
        "mass_kg = \"heavy\"",
        "robot.links[3].mass_kg",
        "expected f64",
    );
}

#[test]
fn missing_key() {
    refused_at(
        "mass_kg = 46.2946\n",
        "",
        "robot.links[3]",
        "[[robot.links]]\nname = \"crank\"",
        "missing field `mass_kg`",
    );
}

#[test]
fn unknown_enum_variant() {
    refused(
        "catalog_current = \"rms\"",
        "catalog_current = \"amps\"",
        "electrical.catalog_current",
        "unknown variant `amps`",
    );
}

// --- links and joints ---

#[test]
fn negative_mass() {
    refused(
        "mass_kg = 46.2946",
        "mass_kg = -46.2946",
        "robot.links[3].mass_kg",
        "expected > 0 kg, found -46.2946",
    );
}

#[test]
fn non_finite_centre_of_mass() {
    refused(
        "com_m = [0.199324, 0.0, 0.0]",
        "com_m = [nan, 0.0, 0.0]",
        "robot.links[3].com_m[0]",
        "finite",
    );
}

#[test]
fn link_named_world() {
    refused(
        "name = \"wrist\"",
        "name = \"world\"",
        "robot.links[6].name",
        "reserved",
    );
}

#[test]
fn duplicate_link_name() {
    refused(
        "name = \"wrist\"",
        "name = \"rod\"",
        "robot.links[6].name",
        "unique link name",
    );
}

#[test]
fn duplicate_joint_name() {
    refused(
        "name = \"wrist_mount\"",
        "name = \"waist\"",
        "robot.links[6].joint.name",
        "unique joint name",
    );
}

#[test]
fn parent_listed_later() {
    refused(
        "parent = \"crank\"",
        "parent = \"forearm\"",
        "robot.links[4].parent",
        "parent-before-child",
    );
}

#[test]
fn unknown_parent() {
    refused(
        "parent = \"crank\"",
        "parent = \"cranck\"",
        "robot.links[4].parent",
        "not a link",
    );
}

#[test]
fn revolute_joint_without_axis() {
    refused_at("origin_xyz_m = [0.41, 0.0, 0.0]    # a3: the crank tip\norigin_rpy_rad = [0.0, 0.0, 0.0]\naxis = [0.0, -1.0, 0.0]", "origin_xyz_m = [0.41, 0.0, 0.0]", "robot.links[4].joint.axis", "[robot.links.joint]\nname = \"rod\"", "rotation axis");
}

#[test]
fn zero_joint_axis() {
    refused(
        "axis = [0.0, 0.0, 1.0]\n",
        "axis = [0.0, 0.0, 0.0]\n",
        "robot.links[1].joint.axis",
        "non-zero",
    );
}

#[test]
fn asymmetric_inertia() {
    refused(
        "[[0.1510, 0.0, 0.0], [0.0, 2.9732, 0.0]",
        "[[0.1510, 0.5, 0.0], [0.0, 2.9732, 0.0]",
        "robot.links[3].inertia_kg_m2[0][1]",
        "symmetric",
    );
}

#[test]
fn inertia_not_positive_semi_definite() {
    refused(
        "[[0.1510, 0.0, 0.0], [0.0, 2.9732, 0.0]",
        "[[-0.1510, 0.0, 0.0], [0.0, 2.9732, 0.0]",
        "robot.links[3].inertia_kg_m2",
        "positive semi-definite",
    );
}

#[test]
fn inertia_violates_triangle_inequality() {
    refused(
        "[0.0, 0.0, 2.9976]]",
        "[0.0, 0.0, 3.9976]]",
        "robot.links[3].inertia_kg_m2",
        "triangle inequality",
    );
}

// --- coupling, loop closures, TCP ---

#[test]
fn duplicate_coordinate_name() {
    refused(
        "actuated = [\"q1\", \"theta2\", \"theta3\"]",
        "actuated = [\"q1\", \"theta2\", \"theta2\"]",
        "robot.coupling.actuated[2]",
        "unique coordinate name",
    );
}

#[test]
fn coupling_row_for_unknown_joint() {
    refused(
        "{ joint = \"rod\",",
        "{ joint = \"tool_mount\",",
        "robot.coupling.rows[3].joint",
        "revolute joint",
    );
}

#[test]
fn duplicate_coupling_row() {
    refused(
        "{ joint = \"rod\",",
        "{ joint = \"crank\",",
        "robot.coupling.rows[3].joint",
        "one row per joint",
    );
}

#[test]
fn missing_coupling_row() {
    refused_at(
        "    { joint = \"rod\",      psi = [0.0, 1.0, -1.0], offset_rad = 0.0 },\n",
        "",
        "robot.coupling.rows",
        "rows = [",
        "no row for joint \"rod\"",
    );
}

#[test]
fn coupling_row_of_wrong_length() {
    refused(
        "psi = [0.0, 1.0, -1.0]",
        "psi = [0.0, 1.0]",
        "robot.coupling.rows[3].psi",
        "3 entries",
    );
}

#[test]
fn coordinate_that_drives_nothing() {
    let (text, _) = edit(
        DEFAULT_SCENARIO_TOML,
        "psi = [1.0, 0.0, 0.0]",
        "psi = [0.0, 0.0, 0.0]",
    );
    let line = line_at(&text, text.find("actuated = [").unwrap_or(0));
    assert_reported(
        &scenario_issues(&text),
        "robot.coupling.actuated[0]",
        line,
        "non-zero Psi column",
    );
}

#[test]
fn loop_closure_on_unknown_link() {
    refused(
        "link_a = \"rod\"",
        "link_a = \"rood\"",
        "robot.loop_closures[0].link_a",
        "the name of a link",
    );
}

#[test]
fn loop_closure_on_one_link() {
    refused(
        "link_b = \"forearm\"",
        "link_b = \"rod\"",
        "robot.loop_closures[0].link_b",
        "a link other than link_a",
    );
}

#[test]
fn tcp_on_unknown_link() {
    refused(
        "link = \"load\"",
        "link = \"gripper\"",
        "robot.tcp.link",
        "the name of a link",
    );
}

// --- actuators ---

#[test]
fn actuator_for_unknown_coordinate() {
    refused(
        "coordinate = \"q1\"",
        "coordinate = \"q0\"",
        "actuators[0].coordinate",
        "an actuated coordinate",
    );
}

#[test]
fn two_actuators_for_one_coordinate() {
    refused(
        "coordinate = \"theta3\"",
        "coordinate = \"theta2\"",
        "actuators[2].coordinate",
        "one actuator each",
    );
}

#[test]
fn coordinate_without_actuator() {
    refused_at(
        "coordinate = \"theta3\"",
        "coordinate = \"theta2\"",
        "actuators",
        "[[actuators]]",
        "none for \"theta3\"",
    );
}

#[test]
fn duplicate_actuator_name() {
    refused(
        "name = \"J3\"",
        "name = \"J1\"",
        "actuators[2].name",
        "unique actuator name",
    );
}

#[test]
fn non_positive_ratio() {
    refused(
        "ratio = 120.0 ",
        "ratio = 0.0 ",
        "actuators[1].reducer.ratio",
        "> 0",
    );
}

#[test]
fn efficiency_above_one() {
    refused(
        "efficiency = 0.85                            # assumption, see above",
        "efficiency = 1.2",
        "actuators[0].reducer.efficiency",
        "(0, 1]",
    );
}

#[test]
fn negative_reducer_inertia() {
    refused(
        "inertia_kg_m2 = 2.0e-4 ",
        "inertia_kg_m2 = -2.0e-4 ",
        "actuators[0].reducer.inertia_kg_m2",
        ">= 0 kg m^2",
    );
}

#[test]
fn zero_reducer_torque_limit() {
    refused(
        "max_output_torque_nm = 7840.0 ",
        "max_output_torque_nm = 0.0 ",
        "actuators[0].reducer.max_output_torque_nm",
        "> 0 N m",
    );
}

#[test]
fn mount_on_unknown_link() {
    refused(
        "link = \"base\"",
        "link = \"floor\"",
        "actuators[0].mount.link",
        "the name of a link",
    );
}

#[test]
fn zero_mount_axis() {
    refused(
        "axis = [0.0, 0.0, 1.0]            # vertical",
        "axis = [0.0, 0.0, 0.0]            # vertical",
        "actuators[0].mount.axis",
        "non-zero",
    );
}

// --- task ---

#[test]
fn non_positive_final_time() {
    refused(
        "final_time_s = 8.0",
        "final_time_s = -8.0",
        "task.final_time_s",
        "> 0 s",
    );
}

#[test]
fn settling_after_final_time() {
    refused(
        "settling_time_s = 7.0",
        "settling_time_s = 9.0",
        "task.settling_time_s",
        "< task.final_time_s",
    );
}

#[test]
fn settling_band_out_of_range() {
    refused(
        "settling_band_fraction = 0.02",
        "settling_band_fraction = 2.0",
        "task.settling_band_fraction",
        "(0, 1)",
    );
}

#[test]
fn quintic_without_duration() {
    refused(
        "reference = { kind = \"step\" }",
        "reference = { kind = \"quintic\" }",
        "task.reference.duration_s",
        "a duration",
    );
}

#[test]
fn quintic_ending_after_settling() {
    refused(
        "reference = { kind = \"step\" }",
        "reference = { kind = \"quintic\", duration_s = 7.5 }",
        "task.reference.duration_s",
        "(0, task.settling_time_s = 7]",
    );
}

#[test]
fn step_with_duration() {
    refused(
        "reference = { kind = \"step\" }",
        "reference = { kind = \"step\", duration_s = 1.0 }",
        "task.reference.duration_s",
        "no duration",
    );
}

#[test]
fn ik_seed_of_wrong_length() {
    refused(
        "ik_seed_p1_rad = [-1.57, 1.6, 2.2]",
        "ik_seed_p1_rad = [-1.57, 1.6]",
        "task.ik_seed_p1_rad",
        "3 angles",
    );
}

// --- electrical, gains, optimizer, simulation, plant, header ---

#[test]
fn voltage_ratio_above_one() {
    refused(
        "max_voltage_per_bus = 0.57735",
        "max_voltage_per_bus = 1.5",
        "electrical.max_voltage_per_bus",
        "(0, 1]",
    );
}

#[test]
fn continuous_voltage_above_maximum() {
    refused(
        "continuous_voltage_per_bus = 0.57735",
        "continuous_voltage_per_bus = 0.6",
        "electrical.continuous_voltage_per_bus",
        "<= electrical.max_voltage_per_bus",
    );
}

#[test]
fn gain_bounds_inverted() {
    refused(
        "k1_per_s2 = { lo = 1e-2, hi = 1e3 }",
        "k1_per_s2 = { lo = 1e3, hi = 1e-2 }",
        "gains.k1_per_s2.hi",
        "> lo",
    );
}

#[test]
fn log_scale_gain_bound_at_zero() {
    refused(
        "kp_q_v_per_a = { lo = 1e-4,",
        "kp_q_v_per_a = { lo = 0.0,",
        "gains.kp_q_v_per_a.lo",
        "log_scale needs lo > 0",
    );
}

#[test]
fn linear_gain_bound_negative() {
    let (text, _) = edit(
        DEFAULT_SCENARIO_TOML,
        "\nlog_scale = true",
        "\nlog_scale = false",
    );
    let (text, line) = edit(
        &text,
        "kp_q_v_per_a = { lo = 1e-4,",
        "kp_q_v_per_a = { lo = -1.0,",
    );
    assert_reported(
        &scenario_issues(&text),
        "gains.kp_q_v_per_a.lo",
        line,
        ">= 0 V/A",
    );
}

#[test]
fn population_too_small() {
    refused(
        "population = 100 ",
        "population = 1 ",
        "optimizer.population",
        "at least 2",
    );
}

#[test]
fn crossover_probability_above_one() {
    refused(
        "crossover_probability = 0.7",
        "crossover_probability = 1.7",
        "optimizer.crossover_probability",
        "[0, 1]",
    );
}

#[test]
fn mutation_probability_above_one() {
    refused(
        "# mutation_probability = 0.047619",
        "mutation_probability = 2.0",
        "optimizer.mutation_probability",
        "[0, 1]",
    );
}

#[test]
fn reference_tolerance_not_tighter() {
    refused(
        "reference_rtol = 1e-9",
        "reference_rtol = 1e-3",
        "simulation.reference_rtol",
        "< simulation.rtol",
    );
}

#[test]
fn divergence_factor_at_most_one() {
    refused(
        "divergence_factor = 100.0",
        "divergence_factor = 0.5",
        "simulation.divergence_factor",
        "> 1",
    );
}

#[test]
fn early_stop_beyond_the_step_budget() {
    refused(
        "max_steps_infeasible = 1000",
        "max_steps_infeasible = 30000",
        "simulation.max_steps_infeasible",
        "<= simulation.max_steps = 20000 steps",
    );
}

#[test]
fn output_interval_zero() {
    refused(
        "output_interval_s = 0.002",
        "output_interval_s = 0.0",
        "simulation.output_interval_s",
        "> 0 s",
    );
}

#[test]
fn payload_on_unknown_link() {
    refused(
        "payload_link = \"load\"",
        "payload_link = \"plate\"",
        "plant.payload_link",
        "the name of a link",
    );
}

#[test]
fn negative_payload_scale() {
    refused(
        "payload_scale = 1.0",
        "payload_scale = -1.0",
        "plant.payload_scale",
        ">= 0",
    );
}

#[test]
fn empty_scenario_name() {
    refused(
        "name = \"nachi-major-axes\"",
        "name = \"\"",
        "scenario.name",
        "non-empty",
    );
}

#[test]
fn several_problems_reported_at_once() {
    let (text, _) = edit(DEFAULT_SCENARIO_TOML, "mass_kg = 46.2946", "mass_kg = -1.0");
    let (text, _) = edit(&text, "final_time_s = 8.0", "final_time_s = 0.0");
    let keys: Vec<String> = scenario_issues(&text).into_iter().map(|i| i.key).collect();
    assert!(
        keys.contains(&"robot.links[3].mass_kg".to_string()),
        "{keys:?}"
    );
    assert!(keys.contains(&"task.final_time_s".to_string()), "{keys:?}");
}

// --- catalog ---

#[test]
fn catalog_unknown_key() {
    catalog_refused(
        "rated_torque_nm = 6.0 ",
        "rated_torque_n = 6.0 ",
        "motors[0].rated_torque_n",
        "unknown field",
    );
}

#[test]
fn catalog_negative_torque() {
    catalog_refused(
        "rated_torque_nm = 6.0 ",
        "rated_torque_nm = -6.0 ",
        "motors[0].rated_torque_nm",
        "> 0 N m",
    );
}

#[test]
fn catalog_maximum_below_rated() {
    catalog_refused(
        "max_torque_nm = 18.0 ",
        "max_torque_nm = 5.0 ",
        "motors[0].max_torque_nm",
        ">= the rated value 6 N m",
    );
}

#[test]
fn catalog_odd_poles() {
    catalog_refused(
        "poles = 8",
        "poles = 7",
        "motors[0].poles",
        "even number of poles",
    );
}

#[test]
fn catalog_duplicate_id() {
    catalog_refused(
        "id = \"hnc-s130-2-077m20\"",
        "id = \"hnc-130-060m25\"",
        "motors[1].id",
        "unique motor id",
    );
}

#[test]
fn catalog_duplicate_index() {
    catalog_refused(
        "index = 2",
        "index = 1",
        "motors[1].index",
        "unique motor index",
    );
}

#[test]
fn catalog_bad_id() {
    catalog_refused(
        "id = \"hnc-s130-2-077m20\"",
        "id = \"HNC S130\"",
        "motors[1].id",
        "[a-z0-9-]",
    );
}

#[test]
fn catalog_two_inductance_forms() {
    catalog_refused(
        "inductance_qd_mh = 1.12 ",
        "inductance_qd_mh = 1.12 \ninductance_q_mh = 1.0",
        "motors[0].inductance_qd_mh",
        "either inductance_qd_mh",
    );
}

#[test]
fn catalog_without_motors() {
    let (_, shipped) = EMBEDDED_CATALOGS[0];
    let header_end = shipped.find("[[motors]]").unwrap_or(shipped.len());
    let text = format!("motors = []\n{}", &shipped[..header_end]);
    let line = line_at(&text, text.find("motors = []").unwrap_or(0));
    assert_reported(&catalog_issues(&text), "motors", line, "at least one motor");
}

#[test]
fn issue_display_is_file_line_col_key() {
    let (text, line) = edit(
        DEFAULT_SCENARIO_TOML,
        "mass_kg = 46.2946",
        "mass_kg = -46.2946",
    );
    let issue = &scenario_issues(&text)[0];
    assert_eq!(
        issue.to_string(),
        format!("{FILE}:{line}:11: robot.links[3].mass_kg: expected > 0 kg, found -46.2946")
    );
}

// --- plausible ranges (scenario::ranges): finite values no machine has ---

#[test]
fn task_time_beyond_its_range() {
    refused(
        "final_time_s = 8.0",
        "final_time_s = 1e308",
        "task.final_time_s",
        "expected a value in [0.001, 10000] s (a task time), found 1e308",
    );
}

#[test]
fn link_mass_beyond_its_range() {
    refused(
        "mass_kg = 46.2946",
        "mass_kg = 2e4",
        "robot.links[3].mass_kg",
        "expected a value in [1e-6, 10000] kg (a robot link's mass), found 20000",
    );
}

#[test]
fn reducer_ratio_beyond_its_range() {
    refused(
        "ratio = 100.0",
        "ratio = 1e6",
        "actuators[0].reducer.ratio",
        "expected a value in [0.01, 10000] (a reducer ratio)",
    );
}

#[test]
fn p1_beyond_any_robot_cell() {
    refused(
        "p1_m = [0.0, -1.0, 0.5]",
        "p1_m = [0.0, -1.0, 5e3]",
        "task.p1_m[2]",
        "(a position in a robot cell), found 5000",
    );
}

#[test]
fn catalog_inductance_beyond_its_range() {
    catalog_refused(
        "inductance_qd_mh = 1.12 ",
        "inductance_qd_mh = 1e-6 ",
        "motors[0].inductance_qd_mh",
        "expected a value in [0.001, 10000] mH (a phase inductance), found 1e-6",
    );
}

#[test]
fn a_value_outside_its_usual_band_is_a_located_warning_not_an_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (text, line) = edit(DEFAULT_SCENARIO_TOML, "ratio = 100.0", "ratio = 0.5");
    let path = dir.path().join("s.toml");
    std::fs::write(&path, &text).expect("written");
    let checked = scenario::load_checked(Some(&path), None).expect("accepted");
    let w = &checked.warnings;
    assert_eq!(w.len(), 1, "{}", render(w));
    assert_eq!(
        (w[0].key.as_str(), w[0].line),
        ("actuators[0].reducer.ratio", line)
    );
    assert!(
        w[0].message.contains("outside the usual 1..500"),
        "{}",
        w[0]
    );
}

#[test]
fn the_shipped_files_raise_no_range_warning() {
    let checked = scenario::load_checked(None, None).expect("shipped files load");
    assert!(checked.warnings.is_empty(), "{}", render(&checked.warnings));
}

#[test]
fn hypervolume_bounds_upside_down() {
    refused_at(
        "seed = 1                       # RNG seed",
        "hypervolume_bounds = { energy_w2_s = [1e5, 1e8], tracking_rad2_s = [2.0, 1.0], weight_kg = [60.0, 140.0] }\nseed = 1  # RNG seed",
        "optimizer.hypervolume_bounds.tracking_rad2_s",
        "hypervolume_bounds",
        "0 <= lower < upper",
    );
}

/// Bounds set in the scenario reach the engine as its fixed hypervolume box, in the
/// objectives' order (f1, f2, f3), lower bounds as the ideal and upper ones as the nadir.
#[test]
fn hypervolume_bounds_reach_the_engine() {
    let (text, _) = edit(
        DEFAULT_SCENARIO_TOML,
        "seed = 1                       # RNG seed",
        "hypervolume_bounds = { energy_w2_s = [1e5, 1e8], tracking_rad2_s = [1.0, 6.0], weight_kg = [60.0, 140.0] }\nseed = 1  # RNG seed",
    );
    let scenario = scenario::parse_scenario(&text, FILE).expect("valid");
    let config = servopt::design::problem::engine_config(&scenario, Default::default());
    let bounds = config.hv_bounds.expect("the scenario's bounds");
    assert_eq!(bounds.ideal, [1e5, 1.0, 60.0]);
    assert_eq!(bounds.nadir, [1e8, 6.0, 140.0]);
}
