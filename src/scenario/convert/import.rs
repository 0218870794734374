//! Scenario file -> SI, validating every value on the way.

use std::f64::consts::SQRT_2;

use super::WORLD;
use crate::scenario::checker::Checker;
use crate::scenario::file::*;
use crate::scenario::ranges::{self as r, Plausible};
use crate::scenario::types::*;

use super::robot;

/// Axis stored for fixed joints that give none (it is never used).
const DEFAULT_AXIS: [f64; 3] = [0.0, 0.0, 1.0];

/// Scenario fields that do not come from the file's tables.
pub(crate) struct Provenance {
    pub source: Option<std::path::PathBuf>,
    pub hash: String,
}

pub(crate) fn scenario_from_file(
    f: &ScenarioFile,
    origin: Provenance,
    reducer_catalog: Option<ReducerCatalog>,
    c: &mut Checker,
) -> Scenario {
    c.non_empty("scenario.name", &f.scenario.name);
    c.non_empty("scenario.catalog", &f.scenario.catalog);
    let dir = origin.source.as_deref().and_then(std::path::Path::parent);
    let robot = robot(&f.robot, dir.unwrap_or(std::path::Path::new("")), c);
    let task = super::task_from_file(&f.task, "task", &robot, c);
    let simulation = simulation(&f.simulation, task.duration(), c);
    let mut s = Scenario {
        name: f.scenario.name.clone(),
        description: f.scenario.description.clone(),
        source: origin.source,
        hash: origin.hash,
        catalog: f.scenario.catalog.clone(),
        actuators: actuators(
            &f.actuators,
            f.actuator_defaults.as_ref(),
            &robot,
            reducer_catalog.as_ref(),
            c,
        ),
        motor_body: match f.motor_body.model {
            MotorBodyModel::Box => MotorBody::Box,
            MotorBodyModel::Cylinder => MotorBody::Cylinder,
        },
        task,
        electrical: electrical(&f.electrical, c),
        gains: gains(&f.gains, c),
        optimizer: optimizer(&f.optimizer, c),
        simulation,
        plant: plant(&f.plant, &robot, c),
        robot,
        reducer_catalog,
        efficiency_model: match f.scenario.efficiency_model {
            Some(EfficiencyModelFile::Paper) => EfficiencyModel::Paper,
            None | Some(EfficiencyModelFile::PowerFlow) => EfficiencyModel::PowerFlow,
        },
        tasks: Vec::new(),
        cases: Vec::new(),
    };
    s.tasks = super::cases::tasks_from_file(&f.tasks, &s.robot, c);
    s.cases = super::cases::cases_from_file(&f.cases, &s, c);
    s
}

fn link_names(links: &[Link]) -> Vec<&str> {
    links.iter().map(|l| l.name.as_str()).collect()
}

/// Index of a link named at `key`, reporting an unknown name.
pub(super) fn link_ref(links: &[Link], key: &str, name: &str, c: &mut Checker) -> usize {
    let found = links.iter().position(|l| l.name == name);
    let expected = format!("the name of a link (one of {:?})", link_names(links));
    let known = found.is_some() || robot::urdf_failed(c);
    c.require(known, key, expected, format!("\"{name}\""));
    found.unwrap_or(0)
}

fn robot(f: &RobotFile, dir: &std::path::Path, c: &mut Checker) -> Robot {
    let (links, coupling) = match &f.urdf {
        Some(reference) => robot::urdf_tree(f, reference, dir, c),
        None => {
            let links = links(&f.links, c);
            let none = CouplingFile {
                actuated: Vec::new(),
                rows: Vec::new(),
            };
            c.require(
                f.coupling.is_some(),
                "robot.coupling",
                "a [robot.coupling] table (or robot.urdf)",
                "none",
            );
            let coupling = coupling(f.coupling.as_ref().unwrap_or(&none), &links, c);
            (links, coupling)
        }
    };
    let tcp = Tcp {
        link: link_ref(&links, "robot.tcp.link", &f.tcp.link, c),
        offset: length3(c, "robot.tcp.offset_m", f.tcp.offset_m),
    };
    let loop_closures = f
        .loop_closures
        .iter()
        .enumerate()
        .map(|(i, l)| loop_closure(l, &format!("robot.loop_closures[{i}]"), &links, c))
        .collect();
    Robot {
        gravity: checked3(
            c,
            "robot.gravity_m_s2",
            f.gravity_m_s2.unwrap_or(robot::DEFAULT_GRAVITY),
            &r::GRAVITY,
        ),
        links,
        coupling,
        tcp,
        loop_closures,
    }
}

fn loop_closure(f: &LoopClosureFile, key: &str, links: &[Link], c: &mut Checker) -> LoopClosure {
    let link_a = link_ref(links, &format!("{key}.link_a"), &f.link_a, c);
    let link_b = link_ref(links, &format!("{key}.link_b"), &f.link_b, c);
    c.require(
        f.link_a != f.link_b,
        &format!("{key}.link_b"),
        "a link other than link_a",
        format!("\"{}\"", f.link_b),
    );
    LoopClosure {
        link_a,
        point_a: length3(c, &format!("{key}.point_a_m"), f.point_a_m),
        link_b,
        point_b: length3(c, &format!("{key}.point_b_m"), f.point_b_m),
    }
}

fn links(files: &[LinkFile], c: &mut Checker) -> Vec<Link> {
    c.require(
        !files.is_empty(),
        "robot.links",
        "at least one link",
        "none",
    );
    let mut links: Vec<Link> = Vec::with_capacity(files.len());
    for (i, f) in files.iter().enumerate() {
        let key = format!("robot.links[{i}]");
        c.non_empty(&format!("{key}.name"), &f.name);
        c.require(
            f.name != WORLD,
            &format!("{key}.name"),
            "a name other than \"world\" (reserved for the ground)",
            "\"world\"",
        );
        let parent = parent(files, &links, i, c);
        links.push(Link {
            name: f.name.clone(),
            parent,
            joint: joint(&f.joint, &format!("{key}.joint"), c),
            inertial: inertial(f, &key, c),
        });
    }
    c.unique(
        "robot.links",
        ".name",
        files.iter().map(|f| &f.name),
        "link name",
    );
    c.unique(
        "robot.links",
        ".joint.name",
        files.iter().map(|f| &f.joint.name),
        "joint name",
    );
    links
}

/// Resolve link `i`'s parent among the links before it (the tree is listed parent-before-child,
/// so that `Robot::links` is topologically ordered).
fn parent(files: &[LinkFile], earlier: &[Link], i: usize, c: &mut Checker) -> Option<usize> {
    let name = files[i].parent.as_str();
    if name == WORLD {
        return None;
    }
    let found = earlier.iter().position(|l| l.name == name);
    if found.is_none() {
        let later = files
            .iter()
            .skip(i)
            .position(|f| f.name == name)
            .map(|k| k + i);
        let why = match later {
            Some(k) => format!("\"{name}\", which is listed later (robot.links[{k}]); links must be listed parent-before-child"),
            None => format!("\"{name}\", which is not a link"),
        };
        c.fail(
            &format!("robot.links[{i}].parent"),
            format!(
                "\"world\" or a link listed earlier (one of {:?})",
                link_names(earlier)
            ),
            why,
        );
    }
    found
}

fn joint(f: &JointFile, key: &str, c: &mut Checker) -> Joint {
    c.non_empty(&format!("{key}.name"), &f.name);
    let kind = match f.kind {
        JointKindFile::Fixed => JointKind::Fixed,
        JointKindFile::Revolute => JointKind::Revolute,
    };
    let axis_key = format!("{key}.axis");
    let axis = match (kind, f.axis) {
        (_, Some(axis)) => c.unit_axis(&axis_key, axis),
        (JointKind::Fixed, None) => DEFAULT_AXIS,
        (JointKind::Revolute, None) => {
            c.fail(&axis_key, "a rotation axis for a revolute joint", "none");
            DEFAULT_AXIS
        }
    };
    Joint {
        name: f.name.clone(),
        kind,
        origin_xyz: length3(c, &format!("{key}.origin_xyz_m"), f.origin_xyz_m),
        origin_rpy: checked3(
            c,
            &format!("{key}.origin_rpy_rad"),
            f.origin_rpy_rad,
            &r::ANGLE,
        ),
        axis,
        limits: f.limits.map(|l| robot::joint_limits(&l, key, c)),
    }
}

fn inertial(f: &LinkFile, key: &str, c: &mut Checker) -> Inertial {
    let inertia_key = format!("{key}.inertia_kg_m2");
    c.inertia(&inertia_key, f.inertia_kg_m2);
    for (i, row) in f.inertia_kg_m2.iter().enumerate() {
        // sign and finiteness are the tensor rules' business; the range bounds the size
        for (j, x) in row.iter().enumerate().filter(|(_, x)| x.is_finite()) {
            c.plausible(
                &format!("{inertia_key}[{i}][{j}]"),
                x.abs(),
                &r::LINK_INERTIA,
            );
        }
    }
    let mass_key = format!("{key}.mass_kg");
    let mass = c.positive(&mass_key, f.mass_kg, "kg");
    Inertial {
        mass: c.plausible(&mass_key, mass, &r::LINK_MASS),
        com: length3(c, &format!("{key}.com_m"), f.com_m),
        inertia: f.inertia_kg_m2,
    }
}

/// Psi and the offsets, with rows put in the order of the revolute joints (eqs. 7-10).
fn coupling(f: &CouplingFile, links: &[Link], c: &mut Checker) -> Coupling {
    let n_a = f.actuated.len();
    c.require(
        n_a > 0,
        "robot.coupling.actuated",
        "at least one actuated coordinate",
        "none",
    );
    for (j, name) in f.actuated.iter().enumerate() {
        c.non_empty(&format!("robot.coupling.actuated[{j}]"), name);
    }
    c.unique(
        "robot.coupling.actuated",
        "",
        &f.actuated,
        "coordinate name",
    );
    let revolute: Vec<&str> = links
        .iter()
        .filter(|l| l.joint.kind == JointKind::Revolute)
        .map(|l| l.joint.name.as_str())
        .collect();
    for (r, row) in f.rows.iter().enumerate() {
        let key = format!("robot.coupling.rows[{r}]");
        let known = revolute.contains(&row.joint.as_str());
        c.require(
            known,
            &format!("{key}.joint"),
            format!("the name of a revolute joint (one of {revolute:?})"),
            format!("\"{}\"", row.joint),
        );
        let len_ok = row.psi.len() == n_a;
        c.require(
            len_ok,
            &format!("{key}.psi"),
            format!("{n_a} entries (one per actuated coordinate)"),
            row.psi.len(),
        );
        for (j, x) in row.psi.iter().enumerate() {
            checked(c, &format!("{key}.psi[{j}]"), *x, &r::COUPLING);
        }
        checked(c, &format!("{key}.offset_rad"), row.offset_rad, &r::ANGLE);
    }
    c.unique(
        "robot.coupling.rows",
        ".joint",
        f.rows.iter().map(|r| &r.joint),
        "joint (one row per joint)",
    );
    let mut psi = Vec::with_capacity(revolute.len());
    let mut offset = Vec::with_capacity(revolute.len());
    for name in &revolute {
        match f.rows.iter().find(|row| row.joint == *name) {
            Some(row) => {
                psi.push(row.psi.clone());
                offset.push(row.offset_rad);
            }
            None => c.fail(
                "robot.coupling.rows",
                "one row per revolute joint",
                format!("no row for joint \"{name}\""),
            ),
        }
    }
    for (j, name) in f.actuated.iter().enumerate() {
        let drives = psi.iter().any(|row| row.get(j).is_some_and(|x| *x != 0.0));
        c.require(
            drives,
            &format!("robot.coupling.actuated[{j}]"),
            "a coordinate that moves some joint (a non-zero Psi column)",
            format!("\"{name}\" with an all-zero column"),
        );
    }
    Coupling {
        actuated: f.actuated.clone(),
        psi,
        offset,
    }
}

/// One actuator per actuated coordinate, returned in the coordinates' order. Each entry is
/// merged key by key with `[actuator_defaults]` first.
fn actuators(
    files: &[ActuatorFile],
    defaults: Option<&ActuatorDefaultsFile>,
    robot: &Robot,
    reducer_catalog: Option<&ReducerCatalog>,
    c: &mut Checker,
) -> Vec<Actuator> {
    let actuated = &robot.coupling.actuated;
    let mut out: Vec<Actuator> = Vec::with_capacity(files.len());
    for (i, f) in files.iter().enumerate() {
        let key = format!("actuators[{i}]");
        c.non_empty(&format!("{key}.name"), &f.name);
        let coordinate = robot::coordinate(f, &key, robot, c);
        let (reducer_file, mount) = robot::merged(f, defaults);
        let mount_key = format!("{key}.mount");
        let link = mount
            .link
            .or_else(|| robot::default_mount_link(robot, coordinate));
        let link = robot::given(link, &format!("{mount_key}.link"), String::new(), c);
        let position = robot::given(
            mount.position_m,
            &format!("{mount_key}.position_m"),
            [0.0; 3],
            c,
        );
        let axis = robot::given(mount.axis, &format!("{mount_key}.axis"), [0.0, 0.0, 1.0], c);
        let choices =
            super::reducers::choices(&f.reducers, reducer_catalog, &format!("{key}.reducers"), c);
        out.push(Actuator {
            name: f.name.clone(),
            coordinate,
            reducer: super::reducers::actuator_reducer(
                &reducer_file,
                &format!("{key}.reducer"),
                &choices,
                reducer_catalog,
                c,
            ),
            mount: Mount {
                link: link_ref(&robot.links, &format!("{mount_key}.link"), &link, c),
                position: length3(c, &format!("{mount_key}.position_m"), position),
                axis: c.unit_axis(&format!("{mount_key}.axis"), axis),
            },
            reducer_choices: choices,
            allowed_motors: Vec::new(),
            motor_filter: robot::motor_filter(f, defaults, i, c),
        });
    }
    c.unique(
        "actuators",
        ".name",
        files.iter().map(|f| &f.name),
        "actuator name",
    );
    for (i, a) in out.iter().enumerate() {
        let key = robot::drive_key(&files[i], &format!("actuators[{i}]"));
        let unknown = c.failed(&key) || robot::urdf_failed(c);
        if !unknown && out[..i].iter().any(|b| b.coordinate == a.coordinate) {
            let name = actuated.get(a.coordinate).map_or("?", String::as_str);
            c.fail(
                &key,
                "a unique coordinate (one actuator each)",
                format!("a second actuator for \"{name}\""),
            );
        }
    }
    for (j, name) in actuated.iter().enumerate() {
        if !out.iter().any(|a| a.coordinate == j) {
            c.fail(
                "actuators",
                "one actuator per actuated coordinate",
                format!("none for \"{name}\""),
            );
        }
    }
    out.sort_by_key(|a| a.coordinate);
    out
}

fn electrical(f: &ElectricalFile, c: &mut Checker) -> ElectricalLimits {
    let max = c.between(
        "electrical.max_voltage_per_bus",
        f.max_voltage_per_bus,
        0.0,
        1.0,
        true,
    );
    let cont = c.positive(
        "electrical.continuous_voltage_per_bus",
        f.continuous_voltage_per_bus,
        "",
    );
    c.require(
        cont <= max,
        "electrical.continuous_voltage_per_bus",
        format!("<= electrical.max_voltage_per_bus = {max}"),
        cont,
    );
    let current_to_amplitude = match f.catalog_current {
        CurrentConvention::Rms => SQRT_2,
        CurrentConvention::Peak => 1.0,
    };
    ElectricalLimits {
        current_to_amplitude,
        max_voltage_per_bus: max,
        continuous_voltage_per_bus: cont,
    }
}

fn gains(f: &GainsFile, c: &mut Checker) -> GainBounds {
    let b = |name: &str, unit: &'static str, x: BoundsFile, c: &mut Checker| {
        bounds(x, &format!("gains.{name}"), unit, f.log_scale, c)
    };
    GainBounds {
        log_scale: f.log_scale,
        kp_q: b("kp_q_v_per_a", "V/A", f.kp_q_v_per_a, c),
        kp_d: b("kp_d_v_per_a", "V/A", f.kp_d_v_per_a, c),
        ki_q: b("ki_q_v_per_a_s", "V/(A s)", f.ki_q_v_per_a_s, c),
        ki_d: b("ki_d_v_per_a_s", "V/(A s)", f.ki_d_v_per_a_s, c),
        k1: b("k1_per_s2", "1/s^2", f.k1_per_s2, c),
        k2: b("k2_per_s", "1/s", f.k2_per_s, c),
    }
}

/// Gains are non-negative in the control laws (41)-(45); a log encoding needs lo > 0.
fn bounds(
    f: BoundsFile,
    key: &str,
    unit: &'static str,
    log_scale: bool,
    c: &mut Checker,
) -> Bounds {
    let lo_key = format!("{key}.lo");
    if log_scale {
        c.positive(
            &lo_key,
            f.lo,
            &format!("{unit} (gains.log_scale needs lo > 0)"),
        );
    } else {
        c.non_negative(&lo_key, f.lo, unit);
    }
    let hi_key = format!("{key}.hi");
    c.require(
        f.hi.is_finite() && f.hi > f.lo,
        &hi_key,
        format!("> lo = {} {unit}", f.lo),
        f.hi,
    );
    c.plausible(&hi_key, f.hi, &Plausible { unit, ..r::GAIN });
    Bounds { lo: f.lo, hi: f.hi }
}

fn optimizer(f: &OptimizerFile, c: &mut Checker) -> OptimizerSettings {
    c.require(
        f.population >= 2,
        "optimizer.population",
        "at least 2 individuals",
        f.population,
    );
    c.require(
        f.generations >= 1,
        "optimizer.generations",
        "at least 1 generation",
        f.generations,
    );
    OptimizerSettings {
        population: f.population,
        generations: f.generations,
        crossover_probability: c
            .probability("optimizer.crossover_probability", f.crossover_probability),
        crossover_eta: index(c, "optimizer.crossover_eta", f.crossover_eta),
        mutation_probability: f
            .mutation_probability
            .map(|p| c.probability("optimizer.mutation_probability", p)),
        mutation_eta: index(c, "optimizer.mutation_eta", f.mutation_eta),
        seed: f.seed,
        hypervolume_bounds: f.hypervolume_bounds.map(|b| hypervolume_bounds(&b, c)),
        energy_objective: super::cases::energy_objective(f.energy_objective),
        motor_encoding: f.motor_encoding.unwrap_or_default(),
    }
}

fn hypervolume_bounds(b: &HypervolumeBoundsFile, c: &mut Checker) -> [[f64; 2]; 3] {
    let spans = [
        ("energy_w2_s", b.energy_w2_s, "W^2 s"),
        ("tracking_rad2_s", b.tracking_rad2_s, "rad^2 s"),
        ("weight_kg", b.weight_kg, "kg"),
    ];
    spans.map(|(name, [lo, hi], unit)| {
        let key = format!("optimizer.hypervolume_bounds.{name}");
        let ok = lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo;
        c.require(
            ok,
            &key,
            format!("[lower, upper] in {unit}, finite, with 0 <= lower < upper"),
            format!("[{lo}, {hi}]"),
        );
        [lo, hi]
    })
}

fn simulation(f: &SimulationFile, final_time: f64, c: &mut Checker) -> SimulationSettings {
    let rtol = c.between("simulation.rtol", f.rtol, 0.0, 1.0, false);
    checked(c, "simulation.rtol", rtol, &r::RTOL);
    let reference_rtol = c.positive("simulation.reference_rtol", f.reference_rtol, "");
    checked(c, "simulation.reference_rtol", reference_rtol, &r::RTOL);
    c.require(
        reference_rtol < rtol,
        "simulation.reference_rtol",
        format!("< simulation.rtol = {rtol} (the reference must be tighter)"),
        reference_rtol,
    );
    let factor = f.divergence_factor;
    c.require(
        factor.is_finite() && factor > 1.0,
        "simulation.divergence_factor",
        "> 1",
        factor,
    );
    checked(
        c,
        "simulation.divergence_factor",
        factor,
        &r::DIVERGENCE_FACTOR,
    );
    c.require(
        f.max_steps >= 100,
        "simulation.max_steps",
        ">= 100 steps",
        f.max_steps,
    );
    checked(
        c,
        "simulation.max_steps",
        f.max_steps as f64,
        &r::STEP_BUDGET,
    );
    let max_steps_infeasible = f.max_steps_infeasible.unwrap_or(f.max_steps);
    c.require(
        (100..=f.max_steps).contains(&max_steps_infeasible),
        "simulation.max_steps_infeasible",
        format!(">= 100 and <= simulation.max_steps = {} steps", f.max_steps),
        max_steps_infeasible,
    );
    let dt = c.positive("simulation.output_interval_s", f.output_interval_s, "s");
    checked(c, "simulation.output_interval_s", dt, &r::OUTPUT_INTERVAL);
    c.require(
        dt <= final_time,
        "simulation.output_interval_s",
        format!("<= task.final_time_s = {final_time} s"),
        dt,
    );
    SimulationSettings {
        rtol,
        reference_rtol,
        divergence_factor: factor,
        max_steps: f.max_steps,
        max_steps_infeasible,
        output_interval: dt,
        initial_state: match f.initial_state {
            None | Some(InitialStateFile::Holding) => InitialState::Holding,
            Some(InitialStateFile::Unpowered) => InitialState::Unpowered,
        },
        method: f.method.unwrap_or_default(),
    }
}

fn plant(f: &PlantFile, robot: &Robot, c: &mut Checker) -> PlantMismatch {
    PlantMismatch {
        payload_link: f
            .payload_link
            .as_ref()
            .map(|name| link_ref(&robot.links, "plant.payload_link", name, c)),
        payload_scale: scale(c, "plant.payload_scale", f.payload_scale),
        friction_scale: scale(c, "plant.friction_scale", f.friction_scale),
    }
}

fn index(c: &mut Checker, key: &str, x: f64) -> f64 {
    let x = c.non_negative(key, x, "");
    checked(c, key, x, &r::DISTRIBUTION_INDEX)
}

pub(super) fn scale(c: &mut Checker, key: &str, x: f64) -> f64 {
    let x = c.non_negative(key, x, "");
    checked(c, key, x, &r::PLANT_SCALE)
}

/// A finite value inside its plausible range ([`crate::scenario::ranges`]).
pub(super) fn checked(c: &mut Checker, key: &str, x: f64, range: &Plausible) -> f64 {
    if !c.failed(key) {
        c.finite(key, x);
    }
    c.plausible(key, x, range)
}

fn checked3(c: &mut Checker, key: &str, v: [f64; 3], range: &Plausible) -> [f64; 3] {
    c.finite3(key, v);
    c.plausible3(key, v, range)
}

/// A position in m, finite and within a robot cell.
pub(super) fn length3(c: &mut Checker, key: &str, v: [f64; 3]) -> [f64; 3] {
    checked3(c, key, v, &r::LENGTH)
}
