//! In-memory scenario and catalog, in SI units.
//!
//! These are what the physics sees. The file formats (with unit-suffixed keys such as
//! `mass_kg` or `inductance_mh`) live in `scenario::file`; conversion to the types here
//! happens exactly once, at load, and nowhere else.

use std::path::PathBuf;

/// A fully validated scenario: the robot, its powertrains, the task and the search settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// File it came from; `None` for the embedded default.
    pub source: Option<PathBuf>,
    /// Hex SHA-256 of the scenario file's bytes, used to tie exports and checkpoints to it.
    pub hash: String,
    /// Catalog reference as written: an embedded catalog name or a path relative to the file.
    pub catalog: String,
    pub robot: Robot,
    /// One per actuated coordinate, in the order of `robot.coupling.actuated`.
    pub actuators: Vec<Actuator>,
    pub motor_body: MotorBody,
    pub task: Task,
    pub electrical: ElectricalLimits,
    pub gains: GainBounds,
    pub optimizer: OptimizerSettings,
    pub simulation: SimulationSettings,
    pub plant: PlantMismatch,
    /// `scenario.reducer_catalog`, loaded: the reducers actuators may choose from
    /// (`Actuator::reducer_choices`). `None` when the scenario names none.
    pub reducer_catalog: Option<ReducerCatalog>,
    /// How the reducers lose power (`scenario.efficiency_model`).
    pub efficiency_model: EfficiencyModel,
    /// The named tasks of `[tasks.<name>]`, in name order (cases refer to them).
    pub tasks: Vec<(String, Task)>,
    /// The load cases as the file gives them; empty: the one case "nominal" from `task` and
    /// `plant` (`crate::design::cases`).
    pub cases: Vec<Case>,
}

/// The mechanism as a kinematic tree plus the linear coupling Psi of eqs. (7)-(10).
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Gravity acceleration in the world frame, m/s^2 (g_0 of eq. 68).
    pub gravity: [f64; 3],
    /// Topologically ordered: a link's parent always has a smaller index. Link 0's parent is the world.
    pub links: Vec<Link>,
    pub coupling: Coupling,
    pub tcp: Tcp,
    /// Points that the mechanism's closed loops keep together. The dynamics use Psi; these
    /// let `check` and the tests verify that Psi really keeps every loop closed.
    pub loop_closures: Vec<LoopClosure>,
}

/// Two points, on two links, that coincide for every q_a (a cut joint of a closed chain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopClosure {
    pub link_a: usize,
    /// m, in link_a's frame.
    pub point_a: [f64; 3],
    pub link_b: usize,
    /// m, in link_b's frame.
    pub point_b: [f64; 3],
}

#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// Index into `Robot::links`; `None` means the link is attached to the world.
    pub parent: Option<usize>,
    /// The joint that connects this link to its parent.
    pub joint: Joint,
    pub inertial: Inertial,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    Revolute,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Joint frame origin in the parent link frame, m.
    pub origin_xyz: [f64; 3],
    /// Joint frame orientation in the parent frame, roll-pitch-yaw (URDF convention: R = Rz(y) Ry(p) Rx(r)), rad.
    pub origin_rpy: [f64; 3],
    /// Unit rotation axis in the joint frame (ignored for fixed joints).
    pub axis: [f64; 3],
    /// A revolute joint's limits (URDF `<limit>`); `None` for fixed joints or when none given.
    pub limits: Option<JointLimits>,
}

/// A joint's limits, SI; each `None` where none is set. A position range has both ends.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointLimits {
    /// rad
    pub lower: Option<f64>,
    /// rad
    pub upper: Option<f64>,
    /// rad/s
    pub velocity: Option<f64>,
    /// N m
    pub effort: Option<f64>,
}

impl JointLimits {
    /// `[lower, upper]` when both are set.
    pub fn range(&self) -> Option<[f64; 2]> {
        Some([self.lower?, self.upper?])
    }
}

/// Inertial parameters of a rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// kg
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in the link frame's axes, kg m^2 (I_i^i of eq. 67).
    pub inertia: [[f64; 3]; 3],
}

/// q = Psi q_a + offset (eqs. 7-10). Rows follow the order of the revolute joints in `Robot::links`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// Names of the actuated coordinates q_a.
    pub actuated: Vec<String>,
    /// n x n_a, row-major: `psi[i][j]` = dQ_i/dq_a,j.
    pub psi: Vec<Vec<f64>>,
    /// rad, one per revolute joint.
    pub offset: Vec<f64>,
}

/// The tool centre point, rigidly attached to a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tcp {
    pub link: usize,
    /// m, in that link's frame.
    pub offset: [f64; 3],
}

/// The powertrain of one actuated coordinate (Fig. 2, eqs. 2-6) and where its motor sits.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    pub name: String,
    /// Index into `Coupling::actuated`.
    pub coordinate: usize,
    pub reducer: Reducer,
    pub mount: Mount,
    /// Positions in `Scenario::reducer_catalog` the search chooses from, ascending; empty
    /// for a fixed reducer (`reducer` then is the whole story). With choices, `reducer`
    /// holds the scenario's friction coefficients and the first choice's ratings.
    pub reducer_choices: Vec<usize>,
    /// Catalog positions the motor gene spans, ascending, resolved when the catalog is
    /// loaded; empty when the file sets no list: every motor.
    pub allowed_motors: Vec<usize>,
    /// `allowed_motors` / `excluded_motors` as written, resolved once the catalog is known.
    pub motor_filter: MotorFilter,
}

/// Ids or globs of catalog motors, as an `[[actuators]]` entry writes them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MotorFilter {
    /// `None`: every motor.
    pub allowed: Option<Vec<String>>,
    pub excluded: Vec<String>,
    /// The `[[actuators]]` entry (0-based, file order) that gave it, for error locations.
    pub entry: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reducer {
    /// n_r, motor turns per output turn (dimensionless, > 0).
    pub ratio: f64,
    /// eta in (0, 1].
    pub efficiency: f64,
    /// J_reducer at the motor side, kg m^2 (eq. 3).
    pub inertia: f64,
    /// b_reducer at the motor side, N m s/rad (eq. 4).
    pub viscous_friction: f64,
    /// b_motor, N m s/rad (eq. 4). Not a catalog value, hence here.
    pub motor_viscous_friction: f64,
    /// T_G,max, N m at the output (eq. 64).
    pub max_output_torque: f64,
    /// omega_G,max, rad/s at the input (eq. 65).
    pub max_input_speed: f64,
    /// T_G,N, N m at the output: the continuous (rated) output torque, which the cycle's RMS
    /// output torque must not exceed; `None` when unknown (a fixed reducer).
    pub rated_output_torque: Option<f64>,
}

/// How a reducer's efficiency enters the motor-side dynamics (eqs. 2, 6, 18-19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EfficiencyModel {
    /// The paper's: the load torque is divided by n_r eta in both power directions, so a
    /// back-driven reducer returns more power than the load gives it.
    Paper,
    /// Losses in both directions: motoring T_in = tau / (eta n_r), back-driving
    /// T_in = eta_b tau / n_r, switched smoothly (`crate::model::powertrain`).
    #[default]
    PowerFlow,
}

/// A reducer catalog (`catalog/reducers-<name>.toml`), in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducerCatalog {
    /// `scenario.reducer_catalog` as written: an embedded name or a path.
    pub reference: String,
    pub name: String,
    pub source: String,
    /// Hex SHA-256 of the catalog file's bytes.
    pub hash: String,
    pub reducers: Vec<CatalogReducer>,
}

/// One catalog reducer, in SI. Torques at the output, speeds and inertia at the input.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogReducer {
    pub id: String,
    pub brand: String,
    pub model: String,
    /// n_r
    pub ratio: f64,
    /// eta, forward (motoring), in (0, 1].
    pub efficiency: f64,
    /// eta_b, back-driving, in (0, 1]; eta when the catalog gives none.
    pub backdrive_efficiency: f64,
    /// kg m^2 at the input (motor) side, eq. (3).
    pub input_inertia: f64,
    /// N m: the continuous (rated) output torque.
    pub rated_output_torque: f64,
    /// N m: the momentary (peak) output torque, eq. (64).
    pub peak_output_torque: f64,
    /// rad/s at the input: the rated (continuous) input speed.
    pub rated_input_speed: f64,
    /// rad/s at the input, eq. (65).
    pub max_input_speed: f64,
    /// kg
    pub mass: f64,
    /// N m/rad; stored only.
    pub torsional_stiffness: Option<f64>,
    /// rad; stored only.
    pub lost_motion: Option<f64>,
}

/// Where a mounted motor's body rides (eqs. 69-72).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Index into `Robot::links`.
    pub link: usize,
    /// Motor body centre in that link's frame, m.
    pub position: [f64; 3],
    /// Unit vector along the motor's length, in that link's frame.
    pub axis: [f64; 3],
}

/// How a catalog motor's mass and size become an inertia tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotorBody {
    /// Uniform box of the catalog size (length along the mount axis).
    Box,
    /// Uniform solid cylinder: length along the axis, diameter = mean of base and height.
    Cylinder,
}

/// The robot's work: a cycle of segments from a start waypoint, run `repeat` times back to
/// back (`scenario::convert::task`). The paper's task is a one-move cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub start: Waypoint,
    pub segments: Vec<Segment>,
    /// How many times the cycle runs back to back (>= 1).
    pub repeat: usize,
    /// Band half-width as a fraction of each joint's travel in the move being settled (0.02 = 2 %).
    pub settling_band: f64,
    /// Floor of the band, rad. `None`: fraction x max(travel, 1e-9 rad), the paper case's rule.
    pub settling_band_min: Option<f64>,
    /// s: the band is checked over this long before the next move starts (or the run ends).
    pub settling_window: f64,
    /// Whether the file gave the legacy P1/P2 form (export writes it back so; errors name its keys).
    pub legacy: bool,
    /// The file's table this task came from (`task`, or `tasks.<name>`), for error locations.
    pub key: String,
    /// t_f of the resolved cycle, s (moves timed by their limits included); set by
    /// `crate::design::cases::time_tasks` once the waypoints are solved, `None` before.
    pub resolved_duration: Option<f64>,
}

/// A configuration to move to.
#[derive(Debug, Clone, PartialEq)]
pub enum Waypoint {
    /// Actuated coordinates, rad.
    Joints(Vec<f64>),
    /// A TCP position (m, world frame), optionally an orientation (roll-pitch-yaw of the TCP
    /// link's frame, URDF convention R = Rz(y) Ry(p) Rx(r)), solved by inverse kinematics from
    /// `seed` (actuated coordinates; `None`: the previous waypoint's solution).
    Pose {
        tcp: [f64; 3],
        rpy: Option<[f64; 3]>,
        seed: Option<Vec<f64>>,
    },
}

/// One step of a cycle.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    Move(Move),
    /// Hold the last waypoint for this long, s.
    Dwell(f64),
    /// From this instant `link` carries this payload (mass, centre of mass and inertia).
    Payload {
        link: usize,
        inertial: Inertial,
    },
}

/// A move from where the reference is to `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct Move {
    pub to: Waypoint,
    pub profile: Profile,
    /// s; `None` when the limits set the time.
    pub duration: Option<f64>,
    pub limits: Option<Limits>,
}

/// Per-joint limits of a profiled move (actuated coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// rad/s
    pub velocity: Vec<f64>,
    /// rad/s^2
    pub acceleration: Vec<f64>,
    /// rad/s^3 (s-curve, and optionally quintic)
    pub jerk: Option<Vec<f64>>,
    /// All joints finish together (the slowest joint's time), rather than each as early as it can.
    pub synchronized: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// The paper's set-point: the reference jumps to the waypoint with zero desired velocity.
    Step,
    /// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: rest to rest, continuous acceleration.
    Quintic,
    /// Constant acceleration, cruise, constant deceleration: continuous velocity.
    Trapezoidal,
    /// Seven phases with bounded jerk: continuous acceleration.
    SCurve,
}

/// The legacy `task.reference` of the P1/P2 form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Start at rest at IK(P1) and regulate to IK(P2) with zero desired velocity (docs/model.md section 4).
    Step,
    /// Quintic point-to-point from IK(P1) to IK(P2) over `duration` seconds, then hold.
    Quintic { duration: f64 },
}

impl Task {
    /// The run's length t_f, s: the cycle's time x `repeat`. A move given by limits alone
    /// takes its time from the joint travel, known once the waypoints are solved: the
    /// resolved cycle's time when `resolved_duration` holds it, else such a move counts 0.
    pub fn duration(&self) -> f64 {
        if let Some(t) = self.resolved_duration {
            return t;
        }
        let cycle: f64 = self
            .segments
            .iter()
            .map(|s| match s {
                Segment::Move(m) => m.duration.unwrap_or(0.0),
                Segment::Dwell(d) => *d,
                Segment::Payload { .. } => 0.0,
            })
            .sum();
        cycle * self.repeat as f64
    }

    /// Where the last settling window begins, s (t_e of the paper's task).
    pub fn last_settling_start(&self) -> f64 {
        let end = self.duration();
        (end - self.settling_window).max(0.0)
    }
}

/// Catalog rating conventions and the limits the catalog does not print (eqs. 60-63).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElectricalLimits {
    /// Factor turning catalog I_N and I_max into dq-amplitude limits: sqrt(2) when the catalog is RMS.
    pub current_to_amplitude: f64,
    /// V_max = this * V_bus (phase amplitude).
    pub max_voltage_per_bus: f64,
    /// V_N = this * V_bus.
    pub continuous_voltage_per_bus: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub lo: f64,
    pub hi: f64,
}

/// Search bounds of the 6 gain families (same for every joint), in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainBounds {
    /// Search in log10 of the gain.
    pub log_scale: bool,
    /// V/A
    pub kp_q: Bounds,
    pub kp_d: Bounds,
    /// V/(A s)
    pub ki_q: Bounds,
    pub ki_d: Bounds,
    /// 1/s^2
    pub k1: Bounds,
    /// 1/s
    pub k2: Bounds,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimizerSettings {
    pub population: usize,
    pub generations: usize,
    pub crossover_probability: f64,
    pub crossover_eta: f64,
    /// `None` means 1/n with n the number of decision variables.
    pub mutation_probability: Option<f64>,
    pub mutation_eta: f64,
    pub seed: u64,
    /// `[lower, upper]` of f1 (W^2 s), f2 (rad^2 s) and f3 (kg) for the hypervolume, when set.
    pub hypervolume_bounds: Option<[[f64; 2]; 3]>,
    /// What the search minimises as f1.
    pub energy_objective: EnergyObjective,
    /// How the search represents a motor choice (`optimizer.motor_encoding`).
    pub motor_encoding: MotorEncoding,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationSettings {
    /// Relative tolerance of the fast integrator's step control.
    pub rtol: f64,
    /// Relative tolerance of the reference integrator.
    pub reference_rtol: f64,
    /// A run stops as diverged once any |i_dq| exceeds this many times I_max (amplitude),
    /// or any motor speed exceeds this many times omega_max.
    pub divergence_factor: f64,
    /// Step budget of one fast-mode run; a run that needs more counts as infeasible.
    pub max_steps: usize,
    /// During the search, a run that has taken this many steps stops as soon as its margins
    /// so far show the design infeasible (`crate::sim::EarlyStop`); at most `max_steps`.
    pub max_steps_infeasible: usize,
    /// Sample interval for exported time series, s.
    pub output_interval: f64,
    /// How the drives stand at t = 0.
    pub initial_state: InitialState,
    /// The fast integrator (`simulation.method`).
    pub method: FastMethod,
}

/// The fast mode's integrator (`simulation.method`): see `crate::sim::rodasp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FastMethod {
    /// ROS34PW2, order 3(2), a W-method (`crate::sim::rosenbrock`).
    #[default]
    Ros34pw2,
    /// RODASP, order 4(3) (`crate::sim::rodasp`).
    Rodasp,
}

/// The drives' state at t = 0 (`simulation.initial_state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InitialState {
    /// Enabled and holding the arm at rest against gravity, in the steady state of the
    /// design's own loops (`crate::sim::closed_loop::ClosedLoop::holding_state`).
    #[default]
    Holding,
    /// Currents and PI integrators zero: the arm falls until the loops catch it.
    Unpowered,
}

/// The simulated plant may differ from the controller's nominal model (robustness studies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantMismatch {
    /// The link that carries the payload (index into `Robot::links`).
    pub payload_link: Option<usize>,
    /// Multiplies the payload link's mass and inertia in the plant only.
    pub payload_scale: f64,
    /// Multiplies every viscous friction coefficient in the plant only.
    pub friction_scale: f64,
}

/// A motor catalog, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Catalog {
    pub name: String,
    pub source: String,
    pub hash: String,
    pub motors: Vec<Motor>,
}

/// One catalog PMSM (Tables 4-7), in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    /// Stable identifier, e.g. `abb-bsm100n-1250`.
    pub id: String,
    /// The paper's index (1-based).
    pub index: usize,
    pub brand: String,
    pub model: String,
    /// T_M,N, N m
    pub rated_torque: f64,
    /// T_M,max, N m
    pub max_torque: f64,
    /// omega_M,N, rad/s
    pub rated_speed: f64,
    /// omega_M,max, rad/s
    pub max_speed: f64,
    /// P_N, W
    pub rated_power: f64,
    /// V_bus, V
    pub bus_voltage: f64,
    /// I_N, A as printed (see `ElectricalLimits::current_to_amplitude`)
    pub rated_current: f64,
    /// I_max, A as printed
    pub max_current: f64,
    /// J_motor, kg m^2
    pub rotor_inertia: f64,
    /// Length, base, height, m.
    pub size: [f64; 3],
    /// The d_m column of Table 6, m (shaft diameter).
    pub shaft_diameter: f64,
    /// m_m, kg
    pub mass: f64,
    /// L_q, H
    pub inductance_q: f64,
    /// L_d, H
    pub inductance_d: f64,
    /// lambda_af, Wb (peak flux linkage per phase)
    pub flux_linkage: f64,
    /// R_s, ohm
    pub resistance: f64,
    /// n_P = poles / 2
    pub pole_pairs: u32,
    /// K_e, V s/rad (line-line peak per mechanical rad/s)
    pub back_emf_constant: f64,
}

impl Catalog {
    pub fn by_id(&self, id: &str) -> Option<(usize, &Motor)> {
        self.motors.iter().enumerate().find(|(_, m)| m.id == id)
    }
}

impl Robot {
    /// Number of revolute joints, n.
    pub fn dof(&self) -> usize {
        self.links
            .iter()
            .filter(|l| l.joint.kind == JointKind::Revolute)
            .count()
    }
    /// Number of actuated coordinates, n_a.
    pub fn actuated_dof(&self) -> usize {
        self.coupling.actuated.len()
    }

    /// The link whose revolute joint coordinate `k` alone drives, one to one (its Psi row is
    /// the unit vector e_k), with that joint's offset: q_joint = q_a,k + offset.
    pub fn driven_joint(&self, k: usize) -> Option<(usize, f64)> {
        let revolute = self
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| l.joint.kind == JointKind::Revolute);
        let mut found = revolute
            .zip(self.coupling.psi.iter().zip(&self.coupling.offset))
            .filter(|(_, (row, _))| {
                row.iter()
                    .enumerate()
                    .all(|(j, x)| *x == if j == k { 1.0 } else { 0.0 })
            })
            .map(|((i, _), (_, offset))| (i, *offset));
        let first = found.next();
        // a coordinate that drives two joints one to one drives neither alone
        match found.next() {
            None => first,
            Some(_) => None,
        }
    }
}

/// `optimizer.energy_objective`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnergyObjective {
    /// f1 = int P_M^T P_M dt, W^2 s, eq. (76).
    #[default]
    Paper,
    /// f1 = the electrical energy drawn from the DC bus per cycle, J (regeneration not
    /// credited: see docs/load-cases.md).
    Joules,
}

/// One load case (`[[cases]]`): a task, plant changes, and its share of the duty.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub name: String,
    /// Duty weight as written (> 0); `crate::design::cases` normalises the weights to sum 1.
    pub weight: f64,
    /// The `[tasks.<name>]` it runs; `None` for `[task]`.
    pub task_name: Option<String>,
    pub task: Task,
    /// `[plant]` with this case's payload and friction scales.
    pub plant: PlantMismatch,
    /// Multiplies every motor's bus voltage (a sagging bus): V_N and V_max of (62)-(63).
    pub bus_voltage_scale: f64,
}

/// How the search represents each joint's motor choice; docs/encoding.md compares them.
/// The default is the one that measured best there (a higher median hypervolume on the
/// paper's case); "integer" reproduces fronts published before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotorEncoding {
    /// A whole number crossed and mutated as a relaxed real (the paper's encoding).
    Integer,
    /// A categorical choice: uniform crossover, uniform resampling.
    #[default]
    Categorical,
    /// A categorical choice ordered by rated torque: uniform crossover, a step to the motor
    /// of next lower or higher torque.
    CategoricalByTorque,
}
