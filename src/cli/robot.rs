//! `servopt robot`: the manipulator's dynamics at given coordinates.
//!
//! With `--urdf FILE --q ...` it prints M(q), g(q) and M qdd + C qd + g of eq. (1) for the
//! movable joints in the file's order, and the file's joint limits; with a scenario and
//! `--qa ...` it prints M_A, g_A and tau_a of eqs. (12)-(15) and the TCP position, optionally
//! with catalog motors mounted by the scenario's actuator mounts (eqs. 69-72). All values SI:
//! rad, rad/s, rad/s^2, kg m^2, N m, m.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde_json::json;

use super::ScenarioArgs;
use crate::model::{motor_inertial, ActuatedModel};
use crate::scenario::urdf::{urdf_from_file, JointLimits, UrdfError};
use crate::scenario::{Actuator, Catalog, Inertial, MotorBody, Robot};
use crate::util::Num;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct RobotArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Actuated coordinates q_a, rad, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "urdf"
    )]
    pub qa: Vec<f64>,
    /// Actuated velocities, rad/s (zero when omitted).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "urdf"
    )]
    pub dqa: Vec<f64>,
    /// Actuated accelerations, rad/s^2 (zero when omitted).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "urdf"
    )]
    pub ddqa: Vec<f64>,
    /// Catalog ids of the motors to mount, one per actuator.
    #[arg(long, value_delimiter = ',', conflicts_with = "urdf")]
    pub motors: Vec<String>,
    /// Evaluate a URDF robot instead of a scenario.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "catalog"])]
    pub urdf: Option<PathBuf>,
    /// URDF joint positions, rad, in the file's order of movable joints.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub q: Vec<f64>,
    /// URDF joint velocities, rad/s (zero when omitted).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub dq: Vec<f64>,
    /// URDF joint accelerations, rad/s^2 (zero when omitted).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    pub ddq: Vec<f64>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &RobotArgs) -> anyhow::Result<()> {
    let text = match &args.urdf {
        Some(path) => urdf_report(path, args)?,
        None => {
            let loaded = args.scenario.load()?;
            let s = &loaded.scenario;
            scenario_report(&s.robot, &s.actuators, s.motor_body, &loaded.catalog, args)?
        }
    };
    print!("{text}");
    Ok(())
}

/// The `--urdf` output: the dynamics, then the file's joint limits.
pub fn urdf_report(path: &Path, args: &RobotArgs) -> anyhow::Result<String> {
    // Only a parse error names the file itself; the others name joints and links.
    let urdf = urdf_from_file(path).map_err(|e| match e {
        UrdfError::Parse { .. } => anyhow::Error::new(e),
        other => anyhow::Error::new(other).context(path.display().to_string()),
    })?;
    let names = &urdf.robot.coupling.actuated;
    let given = [&args.q[..], &args.dq, &args.ddq];
    let state = State::new(["--q", "--dq", "--ddq"], given, names)?;
    let result = evaluate(&urdf.robot, &[], &state)?;
    if args.json {
        let mut value = json_value(&result, false);
        value["joint_limits"] = limits_json(&urdf.limits);
        return Ok(format!("{value}\n"));
    }
    Ok(render(names, &result, false, false) + &limits_table(&urdf.limits))
}

/// One object per joint; null where the file sets no limit.
fn limits_json(limits: &[JointLimits]) -> serde_json::Value {
    let rows: Vec<_> = limits
        .iter()
        .map(|l| {
            json!({
                "joint": l.joint,
                "lower_rad": l.position.map(|p| p[0]),
                "upper_rad": l.position.map(|p| p[1]),
                "velocity_rad_s": l.velocity,
                "effort_nm": l.effort,
            })
        })
        .collect();
    json!(rows)
}

fn limits_table(limits: &[JointLimits]) -> String {
    const HEADER: [&str; 4] = [
        "lower [rad]",
        "upper [rad]",
        "velocity [rad/s]",
        "effort [N m]",
    ];
    let width = limits
        .iter()
        .map(|l| l.joint.len())
        .chain(["joint limits".len()])
        .max()
        .unwrap_or(0);
    let cell = |v: Option<f64>| match v {
        Some(v) => format!(" {v:>16.6}"),
        None => format!(" {:>16}", "none"),
    };
    let mut out = format!("\n{:<width$}", "joint limits");
    out.extend(HEADER.map(|h| format!(" {h:>16}")));
    out.push('\n');
    for l in limits {
        let values = [
            l.position.map(|p| p[0]),
            l.position.map(|p| p[1]),
            l.velocity,
            l.effort,
        ];
        out += &format!("{:<width$}", l.joint);
        out.extend(values.map(cell));
        out.push('\n');
    }
    out
}

/// The scenario output for `robot` with `actuators` (one per actuated coordinate, in order),
/// mounting the `--motors` from `catalog` as `body`.
pub fn scenario_report(
    robot: &Robot,
    actuators: &[Actuator],
    body: MotorBody,
    catalog: &Catalog,
    args: &RobotArgs,
) -> anyhow::Result<String> {
    let names = &robot.coupling.actuated;
    let given = [&args.qa[..], &args.dqa, &args.ddqa];
    let state = State::new(["--qa", "--dqa", "--ddqa"], given, names)?;
    let extra = mounted_motors(actuators, body, catalog, &args.motors)?;
    let result = evaluate(robot, &extra, &state)?;
    Ok(render(names, &result, true, args.json))
}

/// The values of `flag`, one finite number per coordinate; zeros when an optional flag is
/// absent.
fn values(flag: &str, given: &[f64], names: &[String], required: bool) -> anyhow::Result<Vec<f64>> {
    let n = names.len();
    if let Some((name, x)) = names.iter().zip(given).find(|(_, x)| !x.is_finite()) {
        bail!("{flag}: expected finite numbers, found {x} for {name}");
    }
    match given.len() {
        0 if !required => Ok(vec![0.0; n]),
        len if len == n => Ok(given.to_vec()),
        len => bail!(
            "{flag}: expected {n} comma-separated values, one per coordinate ({}), got {len}",
            names.join(", ")
        ),
    }
}

struct State {
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
}

impl State {
    /// `flags` name the position, velocity and acceleration options; only positions are required.
    fn new(flags: [&str; 3], given: [&[f64]; 3], names: &[String]) -> anyhow::Result<State> {
        Ok(State {
            q: values(flags[0], given[0], names, true)?,
            dq: values(flags[1], given[1], names, false)?,
            ddq: values(flags[2], given[2], names, false)?,
        })
    }
}

struct Evaluation {
    mass_matrix: Vec<Vec<f64>>,
    gravity: Vec<f64>,
    inverse_dynamics: Vec<f64>,
    tcp: [f64; 3],
}

fn evaluate(robot: &Robot, extra: &[(usize, Inertial)], s: &State) -> anyhow::Result<Evaluation> {
    let mut model = ActuatedModel::new(robot, extra)?;
    let n = model.n_actuated();
    let mut m = vec![0.0; n * n];
    model.mass_and_bias(&s.q, &s.dq, &mut m, &mut vec![0.0; n]);
    let mut gravity = vec![0.0; n];
    model.gravity(&s.q, &mut gravity);
    let mut tau = vec![0.0; n];
    model.inverse_dynamics(&s.q, &s.dq, &s.ddq, &mut tau);
    Ok(Evaluation {
        mass_matrix: m.chunks(n.max(1)).map(<[f64]>::to_vec).collect(),
        gravity,
        inverse_dynamics: tau,
        tcp: model.tcp_position(&s.q),
    })
}

fn mounted_motors(
    actuators: &[Actuator],
    body: MotorBody,
    catalog: &Catalog,
    ids: &[String],
) -> anyhow::Result<Vec<(usize, Inertial)>> {
    if ids.is_empty() {
        return Ok(Vec::new());
    }
    if ids.len() != actuators.len() {
        bail!(
            "--motors: expected {} catalog ids, one per actuator ({}), got {}",
            actuators.len(),
            actuators
                .iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            ids.len()
        );
    }
    ids.iter()
        .zip(actuators)
        .map(|(id, actuator)| {
            let (_, motor) = catalog.by_id(id).with_context(|| {
                format!("--motors: no motor '{id}' in catalog '{}'", catalog.name)
            })?;
            Ok(motor_inertial(motor, &actuator.mount, body)?)
        })
        .collect()
}

fn json_value(e: &Evaluation, with_tcp: bool) -> serde_json::Value {
    let mut value = json!({
        "mass_matrix": e.mass_matrix,
        "gravity": e.gravity,
        "inverse_dynamics": e.inverse_dynamics,
    });
    if with_tcp {
        value["tcp_position"] = json!(e.tcp);
    }
    value
}

fn render(names: &[String], e: &Evaluation, with_tcp: bool, as_json: bool) -> String {
    if as_json {
        return format!("{}\n", json_value(e, with_tcp));
    }
    const LABELS: [&str; 3] = [
        "mass matrix [kg m^2]",
        "gravity [N m]",
        "inverse dynamics [N m]",
    ];
    let width = names
        .iter()
        .map(String::len)
        .chain(LABELS.map(str::len))
        .max()
        .unwrap_or(0);
    let header: String = names.iter().map(|n| format!(" {n:>14}")).collect();
    let line = |label: &str, values: &[f64]| {
        let cells: String = values
            .iter()
            .map(|&v| format!(" {:>14.6}", Num(v)))
            .collect();
        format!("{label:<width$}{cells}\n")
    };
    let mut out = format!("{:<width$}{header}\n", LABELS[0]);
    for (name, values) in names.iter().zip(&e.mass_matrix) {
        out += &line(name, values);
    }
    out += &format!("\n{:<width$}{header}\n", "");
    out += &line(LABELS[1], &e.gravity);
    out += &line(LABELS[2], &e.inverse_dynamics);
    if with_tcp {
        let p = e.tcp;
        out += &format!(
            "\ntcp position [m]  {:.6} {:.6} {:.6}\n",
            Num(p[0]),
            Num(p[1]),
            Num(p[2])
        );
    }
    out
}
