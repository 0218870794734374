//! Feasibility as margins: (limit - value) / limit per constraint and joint, positive when
//! met. Constraints (57)-(65) of the paper plus the settling band of Section V, the joint
//! limits, and the catalog reducers' rated output torque.

use crate::scenario::{JointLimits, Motor, Reducer, Scenario};
use crate::sim::metrics::JointMetrics;
use serde::{Deserialize, Serialize};

/// One kind of constraint, applied per joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Constraint {
    /// T_M,N >= T_m,rms, eq. (57)
    ContinuousTorque,
    /// omega_M,max >= max |n_r qdot_a|, eq. (58)
    MaxSpeed,
    /// T_M,max >= max |T_m|, eq. (59)
    MaxTorque,
    /// I_N >= I_rms, eq. (60)
    ContinuousCurrent,
    /// I_max >= max |i_dq|, eq. (61)
    MaxCurrent,
    /// V_N >= V_rms, eq. (62)
    ContinuousVoltage,
    /// V_max >= max |v_dq|, eq. (63)
    MaxVoltage,
    /// T_G,max >= max |tau_a|, eq. (64)
    ReducerTorque,
    /// omega_G,max >= max |n_r qdot_a|, eq. (65)
    ReducerSpeed,
    /// band >= max |e| over each move's settling window (Section V: within 2 % from t_e on)
    Settling,
    /// lower <= q_a <= upper over the run: the driven joint's position limit (URDF `<limit>`)
    JointPosition,
    /// velocity limit >= max |qdot_a|
    JointSpeed,
    /// effort limit >= max |tau_a|
    JointEffort,
    /// T_G,N >= tau_a,rms: a catalog reducer's rated (continuous) output torque against the
    /// cycle's RMS output torque, the reducer's counterpart of (57)
    ReducerRatedTorque,
}

impl Constraint {
    pub const ALL: [Constraint; 10] = [
        Constraint::ContinuousTorque,
        Constraint::MaxSpeed,
        Constraint::MaxTorque,
        Constraint::ContinuousCurrent,
        Constraint::MaxCurrent,
        Constraint::ContinuousVoltage,
        Constraint::MaxVoltage,
        Constraint::ReducerTorque,
        Constraint::ReducerSpeed,
        Constraint::Settling,
    ];

    /// The joint limits' constraints: a joint has a margin of each only when its joint sets
    /// that limit, after every joint's [`Constraint::ALL`] margins (so a robot without limits,
    /// as the paper's, has the paper's constraint vector).
    pub const JOINT_LIMITS: [Constraint; 3] = [
        Constraint::JointPosition,
        Constraint::JointSpeed,
        Constraint::JointEffort,
    ];

    /// The name used in files and tables.
    pub fn key(self) -> &'static str {
        match self {
            Constraint::ContinuousTorque => "continuous_torque",
            Constraint::MaxSpeed => "max_speed",
            Constraint::MaxTorque => "max_torque",
            Constraint::ContinuousCurrent => "continuous_current",
            Constraint::MaxCurrent => "max_current",
            Constraint::ContinuousVoltage => "continuous_voltage",
            Constraint::MaxVoltage => "max_voltage",
            Constraint::ReducerTorque => "reducer_torque",
            Constraint::ReducerSpeed => "reducer_speed",
            Constraint::Settling => "settling",
            Constraint::JointPosition => "joint_position",
            Constraint::JointSpeed => "joint_speed",
            Constraint::JointEffort => "joint_effort",
            Constraint::ReducerRatedTorque => "reducer_rated_torque",
        }
    }

    /// The paper's equation number.
    pub fn equation(self) -> &'static str {
        match self {
            Constraint::ContinuousTorque => "(57)",
            Constraint::MaxSpeed => "(58)",
            Constraint::MaxTorque => "(59)",
            Constraint::ContinuousCurrent => "(60)",
            Constraint::MaxCurrent => "(61)",
            Constraint::ContinuousVoltage => "(62)",
            Constraint::MaxVoltage => "(63)",
            Constraint::ReducerTorque => "(64)",
            Constraint::ReducerSpeed => "(65)",
            Constraint::Settling => "t_e",
            Constraint::JointPosition | Constraint::JointSpeed | Constraint::JointEffort => "limit",
            Constraint::ReducerRatedTorque => "rated",
        }
    }

    /// Unit of value and limit (display units: rpm for speeds).
    pub fn unit(self) -> &'static str {
        match self {
            Constraint::ContinuousTorque
            | Constraint::MaxTorque
            | Constraint::ReducerTorque
            | Constraint::JointEffort
            | Constraint::ReducerRatedTorque => "N m",
            Constraint::MaxSpeed | Constraint::ReducerSpeed => "rpm",
            Constraint::ContinuousCurrent | Constraint::MaxCurrent => "A",
            Constraint::ContinuousVoltage | Constraint::MaxVoltage => "V",
            Constraint::Settling | Constraint::JointPosition => "rad",
            Constraint::JointSpeed => "rad/s",
        }
    }
}

/// One constraint on one joint, in display units (see [`Constraint::unit`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Margin {
    pub constraint: Constraint,
    /// 0-based joint index.
    pub joint: usize,
    pub value: f64,
    pub limit: f64,
    /// (limit - value) / limit: positive when met, negative when violated.
    pub margin: f64,
}

/// The worst margin a constraint may report: keeps violations finite when a run blew up.
pub const MARGIN_FLOOR: f64 = -1e6;

/// Builds all margins of one run. The settling band is the run's (its worst window's,
/// `crate::sim::metrics::Peaks`): fraction x that move's travel per joint. `reducers` are the
/// design's reducers, one per joint (the fixed one or the chosen catalog reducer, whose peak
/// output torque (64) and maximum input speed (65) they carry).
/// Joint-limit margins follow, joint by joint ([`Constraint::JOINT_LIMITS`]), then the rated
/// output torque of each joint whose reducer has a rating (a catalog reducer), so scenarios
/// of fixed reducers keep the paper's constraint vector.
pub fn margins(
    joints: &[JointMetrics],
    motors: &[&Motor],
    reducers: &[Reducer],
    scenario: &Scenario,
) -> Vec<Margin> {
    let el = &scenario.electrical;
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    let mut out = Vec::with_capacity(joints.len() * Constraint::ALL.len());
    for (k, (m, motor)) in joints.iter().zip(motors).enumerate() {
        let red = &reducers[k];
        for c in Constraint::ALL {
            let (value, limit) = match c {
                Constraint::ContinuousTorque => (m.rms_torque, motor.rated_torque),
                Constraint::MaxSpeed => (m.peak_motor_speed * rpm, motor.max_speed * rpm),
                Constraint::MaxTorque => (m.peak_torque, motor.max_torque),
                Constraint::ContinuousCurrent => {
                    (m.rms_current, el.current_to_amplitude * motor.rated_current)
                }
                Constraint::MaxCurrent => {
                    (m.peak_current, el.current_to_amplitude * motor.max_current)
                }
                Constraint::ContinuousVoltage => (
                    m.rms_voltage,
                    el.continuous_voltage_per_bus * motor.bus_voltage,
                ),
                Constraint::MaxVoltage => {
                    (m.peak_voltage, el.max_voltage_per_bus * motor.bus_voltage)
                }
                Constraint::ReducerTorque => (m.peak_load_torque, red.max_output_torque),
                Constraint::ReducerSpeed => (m.peak_motor_speed * rpm, red.max_input_speed * rpm),
                Constraint::Settling => (m.settling_error, m.settling_band),
                // not in ALL: see limit_margins and rated_margins
                Constraint::JointPosition
                | Constraint::JointSpeed
                | Constraint::JointEffort
                | Constraint::ReducerRatedTorque => continue,
            };
            out.push(Margin {
                constraint: c,
                joint: k,
                value,
                limit,
                margin: margin(value, limit),
            });
        }
    }
    for (k, m) in joints.iter().enumerate() {
        out.extend(limit_margins(k, m, reducers[k].ratio, scenario));
    }
    for (k, (m, red)) in joints.iter().zip(reducers).enumerate() {
        if let Some(rated) = red.rated_output_torque {
            // a run without the quadrature fails the row rather than passing it unseen
            let value = m.rms_load_torque.unwrap_or(f64::NAN);
            out.push(Margin {
                constraint: Constraint::ReducerRatedTorque,
                joint: k,
                value,
                limit: rated,
                margin: margin(value, rated),
            });
        }
    }
    out
}

/// How many rated-torque margins a run of `scenario` has: one per joint that chooses its
/// reducer from the catalog, whose every entry has a rated output torque.
pub fn rated_margin_count(scenario: &Scenario) -> usize {
    scenario
        .actuators
        .iter()
        .filter(|a| !a.reducer_choices.is_empty())
        .count()
}

/// The limits of the joint that coordinate `k` drives one to one, shifted to q_a (q_joint =
/// q_a + offset); `None` when it drives no single joint or that joint has no limits.
pub fn coordinate_limits(scenario: &Scenario, k: usize) -> Option<JointLimits> {
    let robot = &scenario.robot;
    let (link, offset) = robot.driven_joint(k)?;
    let l = robot.links[link].joint.limits?;
    Some(JointLimits {
        lower: l.lower.map(|x| x - offset),
        upper: l.upper.map(|x| x - offset),
        ..l
    })
}

/// How many joint-limit margins a run of `scenario` has (see [`Constraint::JOINT_LIMITS`]).
pub fn limit_margin_count(scenario: &Scenario) -> usize {
    (0..scenario.actuators.len())
        .filter_map(|k| coordinate_limits(scenario, k))
        .map(|l| {
            usize::from(l.range().is_some())
                + usize::from(l.velocity.is_some())
                + usize::from(l.effort.is_some())
        })
        .sum()
}

/// Joint `k`'s margins on its joint's limits, in [`Constraint::JOINT_LIMITS`] order. The
/// position margin is the distance of the run's q_a range to the nearer end over half the
/// allowed range: 1 at the centre, 0 on a limit, negative past it.
fn limit_margins(k: usize, m: &JointMetrics, ratio: f64, scenario: &Scenario) -> Vec<Margin> {
    let Some(limits) = coordinate_limits(scenario, k) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if let Some([lower, upper]) = limits.range() {
        let below = m.min_position - lower;
        let above = upper - m.max_position;
        let (value, limit) = if below <= above {
            (m.min_position, lower)
        } else {
            (m.max_position, upper)
        };
        let half = 0.5 * (upper - lower);
        let room = below.min(above) / half;
        out.push(Margin {
            constraint: Constraint::JointPosition,
            joint: k,
            value,
            limit,
            margin: if room.is_nan() {
                MARGIN_FLOOR
            } else {
                room.max(MARGIN_FLOOR)
            },
        });
    }
    let peaks = [
        (
            Constraint::JointSpeed,
            limits.velocity,
            m.peak_motor_speed / ratio,
        ),
        (Constraint::JointEffort, limits.effort, m.peak_load_torque),
    ];
    for (constraint, limit, value) in peaks {
        if let Some(limit) = limit {
            out.push(Margin {
                constraint,
                joint: k,
                value,
                limit,
                margin: margin(value, limit),
            });
        }
    }
    out
}

fn margin(value: f64, limit: f64) -> f64 {
    let m = (limit - value) / limit;
    if m.is_nan() {
        MARGIN_FLOOR
    } else {
        m.max(MARGIN_FLOOR)
    }
}

/// Sum of the violations, the quantity constrained domination compares.
pub fn total_violation(margins: &[Margin]) -> f64 {
    margins.iter().map(|m| (-m.margin).max(0.0)).sum()
}
