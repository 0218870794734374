//! `[task]` (and named tasks) -> [`Task`]: the legacy P1/P2 form becomes a one-move cycle, the
//! general form a cycle of moves, dwells and payload events. Validates everything that does
//! not need the robot's kinematics; reachability and whether a move's limits meet its
//! duration need the joint travel, and are checked when the cycle is resolved
//! (`crate::sim::motion::Cycle`, run by `check`'s pre-flight).

use super::import::{checked, length3, link_ref};
use crate::scenario::checker::Checker;
use crate::scenario::file::*;
use crate::scenario::ranges as r;
use crate::scenario::types::*;

/// Converts the task table at `key` (`task` or `tasks.<name>`).
pub(crate) fn task_from_file(f: &TaskFile, key: &str, robot: &Robot, c: &mut Checker) -> Task {
    let legacy = f.p1_m.is_some()
        || f.p2_m.is_some()
        || f.final_time_s.is_some()
        || f.settling_time_s.is_some()
        || f.reference.is_some()
        || f.ik_seed_p1_rad.is_some()
        || f.ik_seed_p2_rad.is_some();
    let general = f.start.is_some()
        || !f.segments.is_empty()
        || f.repeat.is_some()
        || f.settling_window_s.is_some()
        || f.settling_band_min_rad.is_some();
    if legacy && general {
        c.fail(
            key,
            "either the P1/P2 form (p1_m, p2_m, final_time_s, ...) or a cycle (start, segments, ...)",
            "keys of both",
        );
    }
    let band = c.between(
        &format!("{key}.settling_band_fraction"),
        f.settling_band_fraction,
        0.0,
        1.0,
        false,
    );
    // with both, the cycle is read (the error above says why the rest is not)
    if !general {
        legacy_task(f, key, band, robot.actuated_dof(), c)
    } else {
        cycle_task(f, key, band, robot, c)
    }
}

/// The paper's task: start at P1, one move to P2 that lasts until t_f, settled over [t_e, t_f].
fn legacy_task(f: &TaskFile, key: &str, band: f64, n_a: usize, c: &mut Checker) -> Task {
    let k = |name: &str| format!("{key}.{name}");
    let final_time = required(c, &k("final_time_s"), f.final_time_s, 1.0);
    let final_time = c.positive(&k("final_time_s"), final_time, "s");
    checked(c, &k("final_time_s"), final_time, &r::TASK_TIME);
    let settling_time = required(
        c,
        &k("settling_time_s"),
        f.settling_time_s,
        0.5 * final_time,
    );
    let settling_time = c.positive(&k("settling_time_s"), settling_time, "s");
    checked(c, &k("settling_time_s"), settling_time, &r::TASK_TIME);
    c.require(
        settling_time < final_time,
        &k("settling_time_s"),
        format!("< {key}.final_time_s = {final_time} s"),
        settling_time,
    );
    let seed = |name: &str, v: &Option<Vec<f64>>, c: &mut Checker| {
        let v = required(c, &k(name), v.clone(), vec![0.0; n_a]);
        angles(c, &k(name), &v, n_a);
        v
    };
    let point = |name: &str, v: Option<[f64; 3]>, c: &mut Checker| {
        let v = required(c, &k(name), v, [0.0; 3]);
        length3(c, &k(name), v)
    };
    let p1 = point("p1_m", f.p1_m, c);
    let p2 = point("p2_m", f.p2_m, c);
    let seed1 = seed("ik_seed_p1_rad", &f.ik_seed_p1_rad, c);
    let seed2 = seed("ik_seed_p2_rad", &f.ik_seed_p2_rad, c);
    let reference = match &f.reference {
        Some(reference) => legacy_reference(reference, key, settling_time, c),
        None => {
            c.fail(
                &k("reference"),
                "{ kind = \"step\" } or { kind = \"quintic\", duration_s = .. }",
                "none",
            );
            Reference::Step
        }
    };
    let to = Waypoint::Pose {
        tcp: p2,
        rpy: None,
        seed: Some(seed2),
    };
    let one_move = |profile, duration| {
        Segment::Move(Move {
            to: to.clone(),
            profile,
            duration: Some(duration),
            limits: None,
        })
    };
    let segments = match reference {
        Reference::Step => vec![one_move(Profile::Step, final_time)],
        // the quintic arrives, then the arm holds P2 until t_f
        Reference::Quintic { duration } => vec![
            one_move(Profile::Quintic, duration),
            Segment::Dwell(final_time - duration),
        ],
    };
    Task {
        start: Waypoint::Pose {
            tcp: p1,
            rpy: None,
            seed: Some(seed1),
        },
        segments,
        repeat: 1,
        settling_band: band,
        settling_band_min: None,
        settling_window: final_time - settling_time,
        legacy: true,
        key: key.to_string(),
        resolved_duration: None,
    }
}

/// A quintic must arrive by the settling time, or the settling constraint could never hold.
fn legacy_reference(
    f: &ReferenceFile,
    key: &str,
    settling_time: f64,
    c: &mut Checker,
) -> Reference {
    let key = format!("{key}.reference.duration_s");
    match (f.kind, f.duration_s) {
        (ReferenceKind::Step, None) => Reference::Step,
        (ReferenceKind::Step, Some(d)) => {
            c.fail(&key, "no duration for a step reference", d);
            Reference::Step
        }
        (ReferenceKind::Quintic, Some(d)) => {
            let ok = d > 0.0 && d <= settling_time;
            c.require(
                ok,
                &key,
                format!("a duration in (0, task.settling_time_s = {settling_time}] s"),
                d,
            );
            Reference::Quintic { duration: d }
        }
        (ReferenceKind::Quintic, None) => {
            c.fail(&key, "a duration in s for a quintic reference", "none");
            Reference::Quintic {
                duration: settling_time,
            }
        }
    }
}

fn cycle_task(f: &TaskFile, key: &str, band: f64, robot: &Robot, c: &mut Checker) -> Task {
    let k = |name: &str| format!("{key}.{name}");
    let n_a = robot.actuated_dof();
    let start = match &f.start {
        Some(w) => waypoint(w, &k("start"), n_a, true, c),
        None => {
            c.fail(
                &k("start"),
                "a start waypoint ({ q_rad = [...] } or { tcp_m = [...], seed_rad = [...] })",
                "none",
            );
            Waypoint::Joints(vec![0.0; n_a])
        }
    };
    let segments: Vec<Segment> = f
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| segment(s, &format!("{key}.segments[{i}]"), robot, c))
        .collect();
    c.require(
        segments.iter().any(|s| matches!(s, Segment::Move(_))),
        &k("segments"),
        "at least one move",
        "none",
    );
    // a payload event after the last move or dwell would take effect once the cycle is over
    let last_timed = segments
        .iter()
        .rposition(|s| !matches!(s, Segment::Payload { .. }));
    if let Some(i) = last_timed.map(|t| t + 1).filter(|&i| i < segments.len()) {
        c.fail(
            &format!("{key}.segments[{i}].payload"),
            "a segment before the cycle's end (an event after the last move or dwell never acts; put it first in the cycle)",
            "a payload event after the end",
        );
    }
    let repeat = f.repeat.unwrap_or(1);
    c.require(repeat >= 1, &k("repeat"), "at least 1 cycle", repeat);
    let window = required(c, &k("settling_window_s"), f.settling_window_s, 0.0);
    let window = c.positive(&k("settling_window_s"), window, "s");
    checked(c, &k("settling_window_s"), window, &r::TASK_TIME);
    let floor = f.settling_band_min_rad.map(|x| {
        let x = c.positive(&k("settling_band_min_rad"), x, "rad");
        checked(c, &k("settling_band_min_rad"), x, &r::ANGLE)
    });
    Task {
        start,
        segments,
        repeat,
        settling_band: band,
        settling_band_min: floor,
        settling_window: window,
        legacy: false,
        key: key.to_string(),
        resolved_duration: None,
    }
}

fn segment(f: &SegmentFile, key: &str, robot: &Robot, c: &mut Checker) -> Segment {
    let kinds = [f.to.is_some(), f.dwell_s.is_some(), f.payload.is_some()];
    if kinds.iter().filter(|k| **k).count() != 1 {
        c.fail(
            key,
            "exactly one of move, dwell_s, payload",
            format!("{} of them", kinds.iter().filter(|k| **k).count()),
        );
    }
    if let Some(d) = f.dwell_s {
        let d = c.non_negative(&format!("{key}.dwell_s"), d, "s");
        if d > 0.0 {
            checked(c, &format!("{key}.dwell_s"), d, &r::TASK_TIME);
        }
        no_move_keys(f, key, "a dwell", c);
        return Segment::Dwell(d);
    }
    if let Some(p) = &f.payload {
        no_move_keys(f, key, "a payload event", c);
        return payload(p, &format!("{key}.payload"), robot, c);
    }
    let n_a = robot.actuated_dof();
    let to = match &f.to {
        Some(w) => waypoint(w, &format!("{key}.move"), n_a, false, c),
        None => Waypoint::Joints(vec![0.0; n_a]),
    };
    let profile = match f.profile {
        Some(ProfileFile::Step) => Profile::Step,
        Some(ProfileFile::Quintic) => Profile::Quintic,
        Some(ProfileFile::Trapezoidal) => Profile::Trapezoidal,
        Some(ProfileFile::SCurve) => Profile::SCurve,
        None => {
            c.fail(
                &format!("{key}.profile"),
                "\"step\", \"quintic\", \"trapezoidal\" or \"s-curve\"",
                "none",
            );
            Profile::Step
        }
    };
    let duration = f.duration_s.map(|d| {
        let d = c.positive(&format!("{key}.duration_s"), d, "s");
        checked(c, &format!("{key}.duration_s"), d, &r::TASK_TIME)
    });
    let limits = limits(f, key, profile, n_a, c);
    c.require(
        duration.is_some() || limits.is_some(),
        &format!("{key}.duration_s"),
        "a duration, or limits (v_max_rad_s, a_max_rad_s2, ...)",
        "neither",
    );
    Segment::Move(Move {
        to,
        profile,
        duration,
        limits,
    })
}

/// The limits a profile takes; the rest are refused, so that no key is silently ignored.
fn limits(
    f: &SegmentFile,
    key: &str,
    profile: Profile,
    n_a: usize,
    c: &mut Checker,
) -> Option<Limits> {
    let given = f.v_max_rad_s.is_some() || f.a_max_rad_s2.is_some() || f.j_max_rad_s3.is_some();
    if profile == Profile::Step {
        let given = [
            ("v_max_rad_s", f.v_max_rad_s.is_some()),
            ("a_max_rad_s2", f.a_max_rad_s2.is_some()),
            ("j_max_rad_s3", f.j_max_rad_s3.is_some()),
            ("synchronized", f.synchronized.is_some()),
        ];
        refuse(c, key, given, |_| {
            "no limits for a step (it only has a duration)".to_string()
        });
        return None;
    }
    if !given {
        c.require(
            f.synchronized.is_none(),
            &format!("{key}.synchronized"),
            "synchronized only with limits",
            "a value",
        );
        return None;
    }
    let per_joint = |name: &str, v: &Option<Vec<f64>>, c: &mut Checker| -> Option<Vec<f64>> {
        let v = v.as_ref()?;
        let k = format!("{key}.{name}");
        // a robot that failed to load has no coordinates to count; its error says why
        c.require(
            v.len() == n_a || super::robot::urdf_failed(c),
            &k,
            format!("{n_a} values (one per actuated coordinate)"),
            v.len(),
        );
        for (j, x) in v.iter().enumerate() {
            c.positive(&format!("{k}[{j}]"), *x, "");
        }
        Some(v.clone())
    };
    let v = per_joint("v_max_rad_s", &f.v_max_rad_s, c);
    let a = per_joint("a_max_rad_s2", &f.a_max_rad_s2, c);
    let j = per_joint("j_max_rad_s3", &f.j_max_rad_s3, c);
    let need = |name: &str, v: &Option<Vec<f64>>, c: &mut Checker| {
        c.require(
            v.is_some(),
            &format!("{key}.{name}"),
            "a limit per joint (with the other limits of this profile)",
            "none",
        );
    };
    need("v_max_rad_s", &v, c);
    need("a_max_rad_s2", &a, c);
    match profile {
        Profile::SCurve => need("j_max_rad_s3", &j, c),
        Profile::Trapezoidal => {
            c.require(
                j.is_none(),
                &format!("{key}.j_max_rad_s3"),
                "no jerk limit for a trapezoid (its jerk is unbounded)",
                "a value",
            );
        }
        _ => {}
    }
    Some(Limits {
        velocity: v.unwrap_or_else(|| vec![1.0; n_a]),
        acceleration: a.unwrap_or_else(|| vec![1.0; n_a]),
        jerk: j,
        synchronized: f.synchronized.unwrap_or(false),
    })
}

fn no_move_keys(f: &SegmentFile, key: &str, what: &str, c: &mut Checker) {
    let given = [
        ("profile", f.profile.is_some()),
        ("duration_s", f.duration_s.is_some()),
        ("v_max_rad_s", f.v_max_rad_s.is_some()),
        ("a_max_rad_s2", f.a_max_rad_s2.is_some()),
        ("j_max_rad_s3", f.j_max_rad_s3.is_some()),
        ("synchronized", f.synchronized.is_some()),
    ];
    refuse(c, key, given, |name| {
        format!("no {name} for {what} (only a move has one)")
    });
}

/// Reports each of `given`'s keys that the file sets but this form does not take.
fn refuse<const N: usize>(
    c: &mut Checker,
    key: &str,
    given: [(&str, bool); N],
    expected: impl Fn(&str) -> String,
) {
    for (name, set) in given {
        c.require(!set, &format!("{key}.{name}"), expected(name), "a value");
    }
}

fn payload(f: &PayloadFile, key: &str, robot: &Robot, c: &mut Checker) -> Segment {
    let link = link_ref(&robot.links, &format!("{key}.link"), &f.link, c);
    let mass = c.non_negative(&format!("{key}.mass_kg"), f.mass_kg, "kg");
    if mass > 0.0 {
        c.plausible(&format!("{key}.mass_kg"), mass, &r::LINK_MASS);
    }
    c.inertia(&format!("{key}.inertia_kg_m2"), f.inertia_kg_m2);
    Segment::Payload {
        link,
        inertial: Inertial {
            mass,
            com: length3(c, &format!("{key}.com_m"), f.com_m),
            inertia: f.inertia_kg_m2,
        },
    }
}

/// A waypoint; the start has no previous waypoint, so a pose there needs its seed.
fn waypoint(f: &WaypointFile, key: &str, n_a: usize, first: bool, c: &mut Checker) -> Waypoint {
    match (&f.q_rad, f.tcp_m) {
        (Some(q), None) => {
            for name in ["rpy_rad", "seed_rad"] {
                let set = if name == "rpy_rad" {
                    f.rpy_rad.is_some()
                } else {
                    f.seed_rad.is_some()
                };
                c.require(
                    !set,
                    &format!("{key}.{name}"),
                    "no orientation or seed with q_rad (a joint-space waypoint)",
                    "a value",
                );
            }
            angles(c, &format!("{key}.q_rad"), q, n_a);
            Waypoint::Joints(q.clone())
        }
        (None, Some(tcp)) => {
            let tcp = length3(c, &format!("{key}.tcp_m"), tcp);
            let rpy = f.rpy_rad.map(|rpy| {
                c.require(
                    n_a >= 6,
                    &format!("{key}.rpy_rad"),
                    format!("no orientation on a robot with {n_a} actuated joints (orientation IK needs at least 6; position-only below)"),
                    format!("{rpy:?}"),
                );
                c.finite3(&format!("{key}.rpy_rad"), rpy);
                c.plausible3(&format!("{key}.rpy_rad"), rpy, &r::ANGLE)
            });
            let seed = f.seed_rad.as_ref().map(|s| {
                angles(c, &format!("{key}.seed_rad"), s, n_a);
                s.clone()
            });
            c.require(
                !(first && seed.is_none()),
                &format!("{key}.seed_rad"),
                "a seed for the start's inverse kinematics (no earlier waypoint to start from)",
                "none",
            );
            Waypoint::Pose { tcp, rpy, seed }
        }
        _ => {
            c.fail(
                key,
                "exactly one of q_rad (joint space) or tcp_m (a TCP pose)",
                "neither or both",
            );
            Waypoint::Joints(vec![0.0; n_a])
        }
    }
}

/// n_a finite, plausible angles (any number when the URDF failed to load: its error says why).
fn angles(c: &mut Checker, key: &str, v: &[f64], n_a: usize) {
    // a URDF that did not load has no joints: it is reported once, not at every list
    c.require(
        v.len() == n_a || super::robot::urdf_failed(c),
        key,
        format!("{n_a} angles in rad (one per actuated coordinate)"),
        v.len(),
    );
    for (j, x) in v.iter().enumerate() {
        checked(c, &format!("{key}[{j}]"), *x, &r::ANGLE);
    }
}

/// A value the form needs: reports a missing one and goes on with `fallback`.
fn required<T>(c: &mut Checker, key: &str, v: Option<T>, fallback: T) -> T {
    match v {
        Some(v) => v,
        None => {
            c.fail(key, "a value", "none");
            fallback
        }
    }
}

/// The file form of a task: the P1/P2 form for a task that came from it, else the cycle.
pub(crate) fn task_to_file(t: &Task, link_name: &dyn Fn(usize) -> String) -> TaskFile {
    let mut f = TaskFile {
        p1_m: None,
        p2_m: None,
        final_time_s: None,
        settling_time_s: None,
        settling_band_fraction: t.settling_band,
        reference: None,
        ik_seed_p1_rad: None,
        ik_seed_p2_rad: None,
        start: None,
        segments: Vec::new(),
        repeat: None,
        settling_band_min_rad: t.settling_band_min,
        settling_window_s: None,
    };
    if let (true, Some(legacy)) = (t.legacy, legacy_parts(t)) {
        let (p1, seed1, p2, seed2, reference) = legacy;
        let final_time = t.duration();
        f.p1_m = Some(p1);
        f.p2_m = Some(p2);
        f.ik_seed_p1_rad = Some(seed1);
        f.ik_seed_p2_rad = Some(seed2);
        f.final_time_s = Some(final_time);
        f.settling_time_s = Some(final_time - t.settling_window);
        f.reference = Some(match reference {
            Reference::Step => ReferenceFile {
                kind: ReferenceKind::Step,
                duration_s: None,
            },
            Reference::Quintic { duration } => ReferenceFile {
                kind: ReferenceKind::Quintic,
                duration_s: Some(duration),
            },
        });
        return f;
    }
    f.start = Some(waypoint_to_file(&t.start));
    f.segments = t
        .segments
        .iter()
        .map(|s| segment_to_file(s, link_name))
        .collect();
    f.repeat = Some(t.repeat);
    f.settling_window_s = Some(t.settling_window);
    f
}

type LegacyParts = ([f64; 3], Vec<f64>, [f64; 3], Vec<f64>, Reference);

fn legacy_parts(t: &Task) -> Option<LegacyParts> {
    let Waypoint::Pose {
        tcp: p1,
        seed: Some(seed1),
        ..
    } = &t.start
    else {
        return None;
    };
    let Some(Segment::Move(m)) = t.segments.first() else {
        return None;
    };
    let Waypoint::Pose {
        tcp: p2,
        seed: Some(seed2),
        ..
    } = &m.to
    else {
        return None;
    };
    let reference = match (m.profile, m.duration) {
        (Profile::Step, _) => Reference::Step,
        (Profile::Quintic, Some(duration)) => Reference::Quintic { duration },
        _ => return None,
    };
    Some((*p1, seed1.clone(), *p2, seed2.clone(), reference))
}

fn waypoint_to_file(w: &Waypoint) -> WaypointFile {
    match w {
        Waypoint::Joints(q) => WaypointFile {
            q_rad: Some(q.clone()),
            tcp_m: None,
            rpy_rad: None,
            seed_rad: None,
        },
        Waypoint::Pose { tcp, rpy, seed } => WaypointFile {
            q_rad: None,
            tcp_m: Some(*tcp),
            rpy_rad: *rpy,
            seed_rad: seed.clone(),
        },
    }
}

fn segment_to_file(s: &Segment, link_name: &dyn Fn(usize) -> String) -> SegmentFile {
    let mut f = SegmentFile {
        to: None,
        profile: None,
        duration_s: None,
        v_max_rad_s: None,
        a_max_rad_s2: None,
        j_max_rad_s3: None,
        synchronized: None,
        dwell_s: None,
        payload: None,
    };
    match s {
        Segment::Dwell(d) => f.dwell_s = Some(*d),
        Segment::Payload { link, inertial } => {
            f.payload = Some(PayloadFile {
                link: link_name(*link),
                mass_kg: inertial.mass,
                com_m: inertial.com,
                inertia_kg_m2: inertial.inertia,
            })
        }
        Segment::Move(m) => {
            f.to = Some(waypoint_to_file(&m.to));
            f.profile = Some(match m.profile {
                Profile::Step => ProfileFile::Step,
                Profile::Quintic => ProfileFile::Quintic,
                Profile::Trapezoidal => ProfileFile::Trapezoidal,
                Profile::SCurve => ProfileFile::SCurve,
            });
            f.duration_s = m.duration;
            if let Some(l) = &m.limits {
                f.v_max_rad_s = Some(l.velocity.clone());
                f.a_max_rad_s2 = Some(l.acceleration.clone());
                f.j_max_rad_s3 = l.jerk.clone();
                f.synchronized = Some(l.synchronized);
            }
        }
    }
    f
}
