//! The parts of a scenario that let it describe any serial robot: a URDF as the robot,
//! `[actuator_defaults]` merged key by key into each `[[actuators]]` entry, the joint an
//! actuator drives, joint limits, and the catalog motors each joint may use.

use std::path::Path;

use crate::scenario::checker::Checker;
use crate::scenario::file::*;
use crate::scenario::locate::Pending;
use crate::scenario::types::*;
use crate::scenario::urdf::urdf_from_file;

/// Gravity when `robot.gravity_m_s2` is absent: standard gravity along -z, URDF's convention.
pub(crate) const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.80665];

/// The links and coupling of `robot.urdf` (a path relative to `dir`, the scenario's folder).
/// The coupling is the identity: each movable joint is one actuated coordinate, named by it.
/// A file that cannot be read or converted is reported at `robot.urdf`, and an empty tree is
/// returned: what refers to its links then stays silent ([`urdf_failed`]).
pub(super) fn urdf_tree(
    f: &RobotFile,
    reference: &str,
    dir: &Path,
    c: &mut Checker,
) -> (Vec<Link>, Coupling) {
    let links_form = [
        ("robot.links", !f.links.is_empty()),
        ("robot.coupling", f.coupling.is_some()),
        ("robot.loop_closures", !f.loop_closures.is_empty()),
    ];
    for (key, given) in links_form {
        c.require(
            !given,
            key,
            "no links-form table when robot.urdf gives the robot",
            "one",
        );
    }
    let path = dir.join(reference);
    match urdf_from_file(&path) {
        Ok(urdf) => (urdf.robot.links, urdf.robot.coupling),
        Err(e) => {
            c.fail(
                "robot.urdf",
                "a URDF file (relative to the scenario) of revolute, continuous and fixed joints",
                format!("\"{reference}\": {e}"),
            );
            let none = Coupling {
                actuated: Vec::new(),
                psi: Vec::new(),
                offset: Vec::new(),
            };
            (Vec::new(), none)
        }
    }
}

/// Whether the URDF failed to load: names that refer into it are then not checked.
pub(super) fn urdf_failed(c: &Checker) -> bool {
    c.failed("robot.urdf")
}

/// A links-form joint's `limits` table, SI. A position range needs both ends, lower < upper;
/// speeds and torques are > 0.
pub(super) fn joint_limits(f: &JointLimitsFile, key: &str, c: &mut Checker) -> JointLimits {
    let k = |name: &str| format!("{key}.limits.{name}");
    match (f.lower_rad, f.upper_rad) {
        (Some(lo), Some(hi)) => {
            c.require(
                lo.is_finite() && hi.is_finite() && lo < hi,
                &k("upper_rad"),
                format!("> lower_rad = {lo}, both finite"),
                hi,
            );
        }
        (None, None) => {}
        (Some(_), None) => c.fail(&k("upper_rad"), "an upper end with lower_rad", "none"),
        (None, Some(_)) => c.fail(&k("lower_rad"), "a lower end with upper_rad", "none"),
    }
    let positive = |name: &str, v: Option<f64>, unit: &str, c: &mut Checker| {
        v.map(|x| c.positive(&k(name), x, unit))
    };
    JointLimits {
        lower: f.lower_rad,
        upper: f.upper_rad,
        velocity: positive("velocity_rad_s", f.velocity_rad_s, "rad/s", c),
        effort: positive("effort_nm", f.effort_nm, "N m", c),
    }
}

/// An entry's reducer and mount tables with `[actuator_defaults]` filled in, key by key.
pub(super) fn merged(
    f: &ActuatorFile,
    defaults: Option<&ActuatorDefaultsFile>,
) -> (ReducerFile, MountFile) {
    let empty = ActuatorDefaultsFile::default();
    let d = defaults.unwrap_or(&empty);
    let (r, dr) = (f.reducer.clone().unwrap_or_default(), d.reducer.clone());
    let dr = dr.unwrap_or_default();
    let reducer = ReducerFile {
        ratio: r.ratio.or(dr.ratio),
        efficiency: r.efficiency.or(dr.efficiency),
        inertia_kg_m2: r.inertia_kg_m2.or(dr.inertia_kg_m2),
        viscous_friction_nm_s_per_rad: r
            .viscous_friction_nm_s_per_rad
            .or(dr.viscous_friction_nm_s_per_rad),
        motor_viscous_friction_nm_s_per_rad: r
            .motor_viscous_friction_nm_s_per_rad
            .or(dr.motor_viscous_friction_nm_s_per_rad),
        max_output_torque_nm: r.max_output_torque_nm.or(dr.max_output_torque_nm),
        max_input_speed_rpm: r.max_input_speed_rpm.or(dr.max_input_speed_rpm),
    };
    let (m, dm) = (f.mount.clone().unwrap_or_default(), d.mount.clone());
    let dm = dm.unwrap_or_default();
    let mount = MountFile {
        link: m.link.or(dm.link),
        position_m: m.position_m.or(dm.position_m),
        axis: m.axis.or(dm.axis),
    };
    (reducer, mount)
}

/// A merged key's value, or an error at `key` saying it is in neither place. The fallback
/// `instead` keeps the conversion going (the scenario is refused anyway).
pub(super) fn given<T>(value: Option<T>, key: &str, instead: T, c: &mut Checker) -> T {
    value.unwrap_or_else(|| {
        if !urdf_failed(c) {
            c.fail(
                key,
                "a value here or in [actuator_defaults]",
                "none (missing)",
            );
        }
        instead
    })
}

/// The actuated coordinate an entry drives: named by `coordinate`, or by `joint`, a revolute
/// joint that one coordinate alone drives (every joint of a URDF). Exactly one must be given.
pub(super) fn coordinate(f: &ActuatorFile, key: &str, robot: &Robot, c: &mut Checker) -> usize {
    let actuated = &robot.coupling.actuated;
    match (&f.coordinate, &f.joint) {
        (Some(_), Some(_)) => {
            c.fail(
                &format!("{key}.joint"),
                "either `joint` or `coordinate`, not both",
                "both",
            );
            0
        }
        (None, None) => {
            c.fail(
                key,
                "a `joint` (the revolute joint it drives) or a `coordinate`",
                "neither",
            );
            0
        }
        (Some(name), None) => {
            let found = actuated.iter().position(|n| n == name);
            let expected = format!("an actuated coordinate (one of {actuated:?})");
            c.require(
                found.is_some(),
                &format!("{key}.coordinate"),
                expected,
                format!("\"{name}\""),
            );
            found.unwrap_or(0)
        }
        (None, Some(name)) => {
            let driven: Vec<(usize, &str)> = (0..actuated.len())
                .filter_map(|k| robot.driven_joint(k).map(|(l, _)| (k, l)))
                .map(|(k, l)| (k, robot.links[l].joint.name.as_str()))
                .collect();
            let found = driven.iter().find(|(_, j)| j == name).map(|(k, _)| *k);
            let names: Vec<&str> = driven.iter().map(|(_, j)| *j).collect();
            c.require(
                found.is_some() || urdf_failed(c),
                &format!("{key}.joint"),
                format!("a revolute joint that one coordinate drives (one of {names:?})"),
                format!("\"{name}\""),
            );
            found.unwrap_or(0)
        }
    }
}

/// Where the entry's key for what it drives is, for duplicate and missing reports.
pub(super) fn drive_key(f: &ActuatorFile, key: &str) -> String {
    match f.joint {
        Some(_) => format!("{key}.joint"),
        None => format!("{key}.coordinate"),
    }
}

/// The mount link: as given, or the link the coordinate's joint moves (its child link).
pub(super) fn default_mount_link(robot: &Robot, coordinate: usize) -> Option<String> {
    robot
        .driven_joint(coordinate)
        .map(|(l, _)| robot.links[l].name.clone())
}

/// `allowed_motors` and `excluded_motors` of an entry (or its defaults), checked as patterns.
pub(super) fn motor_filter(
    f: &ActuatorFile,
    defaults: Option<&ActuatorDefaultsFile>,
    entry: usize,
    c: &mut Checker,
) -> MotorFilter {
    let key = format!("actuators[{entry}]");
    let from_defaults = |pick: fn(&ActuatorDefaultsFile) -> &Option<Vec<String>>| {
        defaults.and_then(|d| pick(d).clone())
    };
    let allowed = f
        .allowed_motors
        .clone()
        .or_else(|| from_defaults(|d| &d.allowed_motors));
    let excluded = f
        .excluded_motors
        .clone()
        .or_else(|| from_defaults(|d| &d.excluded_motors))
        .unwrap_or_default();
    if let Some(list) = &allowed {
        c.require(
            !list.is_empty(),
            &format!("{key}.allowed_motors"),
            "at least one motor id or glob (omit the key to allow every motor)",
            "[]",
        );
    }
    let lists = [
        ("allowed_motors", allowed.as_deref()),
        ("excluded_motors", Some(&excluded)),
    ];
    for (name, list) in lists {
        for (j, p) in list.unwrap_or_default().iter().enumerate() {
            if let Err(e) = glob::Pattern::new(p) {
                c.fail(
                    &format!("{key}.{name}[{j}]"),
                    "a motor id or a glob of * ? [..]",
                    format!("\"{p}\" ({e})"),
                );
            }
        }
    }
    MotorFilter {
        allowed,
        excluded,
        entry,
    }
}

/// Each actuator's `allowed_motors`: the catalog positions its filter keeps, ascending. An
/// allowed pattern that matches no motor, and a list that keeps none, are errors at the entry;
/// an excluded pattern that matches none is a warning. Returns (errors, warnings).
pub(crate) fn resolve_motor_lists(
    s: &mut Scenario,
    catalog: &Catalog,
) -> (Vec<Pending>, Vec<Pending>) {
    let (mut errors, mut warnings) = (Vec::new(), Vec::new());
    for a in &mut s.actuators {
        let f = &a.motor_filter;
        let key = format!("actuators[{}]", f.entry);
        let pattern = |p: &str| glob::Pattern::new(p).ok();
        let matches = |p: &str, id: &str| pattern(p).is_some_and(|g| g.matches(id));
        let unmatched = |p: &&String| !catalog.motors.iter().any(|m| matches(p, &m.id));
        for p in f.allowed.iter().flatten().filter(unmatched) {
            errors.push(Pending {
                key: format!("{key}.allowed_motors"),
                message: format!(
                    "expected ids or globs of catalog '{}', found \"{p}\", which matches no motor",
                    catalog.name
                ),
            });
        }
        for p in f.excluded.iter().filter(unmatched) {
            warnings.push(Pending {
                key: format!("{key}.excluded_motors"),
                message: format!("\"{p}\" matches no motor of catalog '{}'", catalog.name),
            });
        }
        if f.allowed.is_none() && f.excluded.is_empty() {
            // no list: no restriction, as before the catalog is known (`Genes` reads it so)
            continue;
        }
        a.allowed_motors = catalog
            .motors
            .iter()
            .enumerate()
            .filter(|(_, m)| match &f.allowed {
                Some(list) => list.iter().any(|p| matches(p, &m.id)),
                None => true,
            })
            .filter(|(_, m)| !f.excluded.iter().any(|p| matches(p, &m.id)))
            .map(|(i, _)| i)
            .collect();
        if a.allowed_motors.is_empty() {
            errors.push(Pending {
                key,
                message: format!(
                    "expected at least one motor of catalog '{}' for actuator {}, found none \
                     (allowed_motors {:?}, excluded_motors {:?})",
                    catalog.name,
                    a.name,
                    f.allowed.as_deref().unwrap_or(&["*".to_string()]),
                    f.excluded
                ),
            });
        }
    }
    (errors, warnings)
}
