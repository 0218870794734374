//! The scenario and catalog file formats, exactly as written on disk.
//!
//! Every key carries its unit (`mass_kg`, `rated_speed_rpm`, `inductance_qd_mh`), so a file
//! reads without a manual. Unknown keys are refused (`deny_unknown_fields`) so a typo cannot
//! silently fall back to a default. These structs are only a transport: `scenario::convert`
//! turns them into the SI types of `scenario::types` once, at load, and back for export.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A whole scenario file (`scenarios/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub scenario: Header,
    pub robot: RobotFile,
    pub motor_body: MotorBodyFile,
    pub actuators: Vec<ActuatorFile>,
    pub task: TaskFile,
    pub electrical: ElectricalFile,
    pub gains: GainsFile,
    pub optimizer: OptimizerFile,
    pub simulation: SimulationFile,
    pub plant: PlantFile,
    /// Named tasks for load cases (`[tasks.<name>]`, each of the form of `[task]`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tasks: BTreeMap<String, TaskFile>,
    /// Load cases (`[[cases]]`); absent: one case, "nominal", from `[task]` and `[plant]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<CaseFile>,
    /// Keys every `[[actuators]]` entry inherits unless it gives them itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_defaults: Option<ActuatorDefaultsFile>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// An embedded catalog name (`paper-pmsm`) or a path relative to the scenario file.
    pub catalog: String,
    /// An embedded reducer catalog name (`robot-reducers`) or a path relative to the
    /// scenario file; needed by actuators that list `reducers`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reducer_catalog: Option<String>,
    /// "paper" or "power-flow"; absent: "power-flow".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency_model: Option<EfficiencyModelFile>,
}

/// `scenario.efficiency_model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EfficiencyModelFile {
    Paper,
    PowerFlow,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Absent: [0, 0, -9.80665], URDF's -z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<[f64; 3]>,
    /// The links form; empty when `urdf` gives the robot.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<LinkFile>,
    /// The links form's Psi; a URDF's coupling is the identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingFile>,
    pub tcp: TcpFile,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loop_closures: Vec<LoopClosureFile>,
    /// A URDF file, relative to the scenario file: replaces links, coupling and loop closures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    pub name: String,
    /// A link listed earlier in the file, or `"world"`.
    pub parent: String,
    pub mass_kg: f64,
    pub com_m: [f64; 3],
    /// About the centre of mass, in the link frame (eqs. 81-89).
    pub inertia_kg_m2: [[f64; 3]; 3],
    pub joint: JointFile,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKindFile {
    Fixed,
    Revolute,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: JointKindFile,
    pub origin_xyz_m: [f64; 3],
    #[serde(default)]
    pub origin_rpy_rad: [f64; 3],
    /// Required for revolute joints; fixed joints default to +z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
    /// A revolute joint's limits, as a URDF `<limit>` gives them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<JointLimitsFile>,
}

/// Each limit optional; a position range needs both ends.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_rad_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort_nm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingFile {
    pub actuated: Vec<String>,
    /// One row of Psi (eq. 10) per revolute joint, in any order.
    pub rows: Vec<CouplingRowFile>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingRowFile {
    pub joint: String,
    pub psi: Vec<f64>,
    #[serde(default)]
    pub offset_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TcpFile {
    pub link: String,
    pub offset_m: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopClosureFile {
    pub link_a: String,
    pub point_a_m: [f64; 3],
    pub link_b: String,
    pub point_b_m: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotorBodyModel {
    Box,
    Cylinder,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorBodyFile {
    pub model: MotorBodyModel,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    pub name: String,
    /// Name of the actuated coordinate this powertrain drives (or give `joint`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coordinate: Option<String>,
    /// Merged key by key with `[actuator_defaults]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reducer: Option<ReducerFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<MountFile>,
    /// The revolute joint (of the URDF or the links) this powertrain drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<String>,
    /// Motor ids or globs (`*`, `?`, `[..]`) of the catalog this joint may use; absent: all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allowed_motors: Option<Vec<String>>,
    /// Ids or globs taken out of the allowed ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excluded_motors: Option<Vec<String>>,
    /// Ids or globs (`*`, `?`) in the scenario's reducer catalog: the search picks one.
    /// The catalog then supplies ratio, efficiency, inertia and ratings, and `reducer` gives
    /// only the two friction coefficients.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reducers: Vec<String>,
}

/// `[actuator_defaults]`: any key of `[[actuators]]` but its name and what it drives.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorDefaultsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reducer: Option<ReducerFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<MountFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allowed_motors: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excluded_motors: Option<Vec<String>>,
}

/// Every key optional in the file: an entry and `[actuator_defaults]` together must give each
/// of a fixed reducer; the keys the catalog supplies are refused when the actuator lists
/// `reducers`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReducerFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_friction_nm_s_per_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_viscous_friction_nm_s_per_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_output_torque_nm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_input_speed_rpm: Option<f64>,
}

/// Absent `link`: the child link of the joint the actuator drives.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
}

/// `[task]`: either the legacy one-move form (`p1_m`, `p2_m`, `final_time_s`,
/// `settling_time_s`, `reference`, `ik_seed_*`) or a cycle (`start`, `segments`, `repeat`,
/// `settling_window_s`), not both (`scenario::convert::task`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p1_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p2_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_time_s: Option<f64>,
    pub settling_band_fraction: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ik_seed_p1_rad: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ik_seed_p2_rad: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<WaypointFile>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<SegmentFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_band_min_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_window_s: Option<f64>,
}

/// `{ q_rad = [...] }` or `{ tcp_m = [x, y, z], rpy_rad = [r, p, y], seed_rad = [...] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_rad: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tcp_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy_rad: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed_rad: Option<Vec<f64>>,
}

/// One `[[task.segments]]`: exactly one of `move`, `dwell_s`, `payload`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentFile {
    #[serde(rename = "move", default, skip_serializing_if = "Option::is_none")]
    pub to: Option<WaypointFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_max_rad_s: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_max_rad_s2: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub j_max_rad_s3: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub synchronized: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadFile>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileFile {
    Step,
    Quintic,
    Trapezoidal,
    SCurve,
}

/// The payload a link carries from a segment's instant on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadFile {
    pub link: String,
    pub mass_kg: f64,
    #[serde(default)]
    pub com_m: [f64; 3],
    #[serde(default)]
    pub inertia_kg_m2: [[f64; 3]; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    Step,
    Quintic,
}

/// `{ kind = "step" }` or `{ kind = "quintic", duration_s = 4.0 }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceFile {
    pub kind: ReferenceKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurrentConvention {
    Rms,
    Peak,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElectricalFile {
    pub catalog_current: CurrentConvention,
    pub max_voltage_per_bus: f64,
    pub continuous_voltage_per_bus: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsFile {
    pub lo: f64,
    pub hi: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    pub log_scale: bool,
    pub kp_q_v_per_a: BoundsFile,
    pub kp_d_v_per_a: BoundsFile,
    pub ki_q_v_per_a_s: BoundsFile,
    pub ki_d_v_per_a_s: BoundsFile,
    pub k1_per_s2: BoundsFile,
    pub k2_per_s: BoundsFile,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerFile {
    pub population: usize,
    pub generations: usize,
    pub crossover_probability: f64,
    pub crossover_eta: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mutation_probability: Option<f64>,
    pub mutation_eta: f64,
    pub seed: u64,
    /// Absent: the first feasible front's ideal and nadir, frozen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hypervolume_bounds: Option<HypervolumeBoundsFile>,
    /// What the search minimises as f1; absent: "paper".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_objective: Option<EnergyObjectiveFile>,
    /// "integer" | "categorical" | "categorical-by-torque"; absent: see `MotorEncoding`'s default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_encoding: Option<crate::scenario::types::MotorEncoding>,
}

/// `[lower, upper]` of each objective for the run's hypervolume; the reference point lies
/// 10 % of each span past `upper`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HypervolumeBoundsFile {
    pub energy_w2_s: [f64; 2],
    pub tracking_rad2_s: [f64; 2],
    pub weight_kg: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationFile {
    pub rtol: f64,
    pub reference_rtol: f64,
    pub divergence_factor: f64,
    pub max_steps: usize,
    /// Absent: `max_steps`, i.e. no earlier stop.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps_infeasible: Option<usize>,
    pub output_interval_s: f64,
    /// Absent: "holding".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<InitialStateFile>,
    /// The fast integrator, "ros34pw2" | "rodasp"; absent: "ros34pw2".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<crate::scenario::types::FastMethod>,
}

/// `simulation.initial_state`: "holding" or "unpowered".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialStateFile {
    Holding,
    Unpowered,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_link: Option<String>,
    pub payload_scale: f64,
    pub friction_scale: f64,
}

/// A whole catalog file (`catalog/*.toml`, Tables 4-7 of the Appendix).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogFile {
    pub catalog: CatalogHeader,
    pub motors: Vec<MotorFile>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogHeader {
    pub name: String,
    #[serde(default)]
    pub source: String,
}

/// One motor as printed in the catalog's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorFile {
    pub id: String,
    pub index: usize,
    pub brand: String,
    pub model: String,
    pub rated_torque_nm: f64,
    pub max_torque_nm: f64,
    pub rated_speed_rpm: f64,
    pub max_speed_rpm: f64,
    pub rated_power_kw: f64,
    pub bus_voltage_v: f64,
    pub rated_current_a: f64,
    pub max_current_a: f64,
    pub rotor_inertia_kg_m2: f64,
    /// Length, base, height.
    pub size_m: [f64; 3],
    pub d_m_m: f64,
    pub mass_kg: f64,
    /// L_q = L_d (the single L_q,d column of Table 7). Give this, or both of the next two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inductance_qd_mh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inductance_q_mh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inductance_d_mh: Option<f64>,
    pub flux_linkage_wb: f64,
    pub resistance_ohm: f64,
    pub poles: u32,
    pub back_emf_v_per_krpm: f64,
}

/// A reducer catalog file (`catalog/reducers-<name>.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReducerCatalogFile {
    pub catalog: CatalogHeader,
    pub reducers: Vec<ReducerEntryFile>,
}

/// One reducer as its datasheet prints it: torques at the output, speeds and inertia at the
/// input (motor) side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReducerEntryFile {
    pub id: String,
    pub brand: String,
    pub model: String,
    pub ratio: f64,
    pub efficiency: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backdrive_efficiency: Option<f64>,
    pub input_inertia_kg_m2: f64,
    pub rated_output_torque_nm: f64,
    pub peak_output_torque_nm: f64,
    pub rated_input_speed_rpm: f64,
    pub max_input_speed_rpm: f64,
    pub mass_kg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsional_stiffness_nm_per_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lost_motion_arcmin: Option<f64>,
}

/// `optimizer.energy_objective`: the paper's int P^2 dt, or the electrical energy drawn, J.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EnergyObjectiveFile {
    Paper,
    Joules,
}

/// One `[[cases]]` entry: a duty-weighted load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    /// Duty weight, > 0; the weights are normalised to sum 1.
    pub weight: f64,
    /// A `[tasks.<name>]` table; absent: `[task]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<String>,
    /// Absent: `plant.payload_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_scale: Option<f64>,
    /// Absent: `plant.friction_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_scale: Option<f64>,
    /// The DC bus as a fraction of each motor's rated bus voltage; absent: 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bus_voltage_scale: Option<f64>,
}
