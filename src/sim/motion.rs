//! Reference motions q_a*(t) for the outer loop (docs/model.md section 4): a task's cycle
//! resolved to joint space with every time known ([`Cycle`]), and the profiles of its moves
//! ([`Shape`]).
//!
//! Every move is written q*(t) = from + s_k(t) (to - from) per joint k, with s_k a
//! rest-to-rest path from 0 to 1 on [0, T_k], held at 1 after: the paper's step (s = 1 from
//! the move's start), a quintic, a trapezoid of velocity or a seven-phase s-curve. A joint's
//! profile depends on its own travel only through T_k, which the limits set; synchronising
//! joints, or meeting a given duration, stretches time (v / k, a / k^2, j / k^3 for a stretch
//! k >= 1), which keeps every limit and every continuity.

use crate::scenario::{Inertial, Limits, Move, Profile, Reference, Segment, Task, Waypoint};

/// The legacy one-move reference from `start` to `goal` (the P1/P2 form, and the simulator's
/// own tests). [`Cycle`] takes it as a one-move cycle without settling windows.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub kind: Reference,
}

/// A rest-to-rest path s(t) from 0 to 1 over unit travel, held at 1 after its duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// s = 1 from t = 0 on: the set-point jumps (the paper's step).
    Step,
    /// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / duration.
    Quintic { duration: f64 },
    /// Symmetric seven phases: jerk `jerk` long, constant acceleration, jerk down, cruise,
    /// and the mirror image; `accel` is the whole acceleration phase (2 jerk phases
    /// included). `jerk` = 0 is the trapezoid of velocity.
    Phased {
        duration: f64,
        accel: f64,
        jerk: f64,
    },
}

impl Shape {
    /// s, ds/dt, d2s/dt2 at time t from the move's start.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Shape::Step => (1.0, 0.0, 0.0),
            Shape::Quintic { duration } => quintic(t, duration),
            Shape::Phased {
                duration,
                accel,
                jerk,
            } => phased(t, duration, accel, jerk),
        }
    }

    /// d3s/dt3 where it is defined (the jerk), for the tests of the bound.
    pub fn jerk_at(&self, t: f64) -> f64 {
        match *self {
            Shape::Step => 0.0,
            Shape::Quintic { duration } => {
                if !(0.0..duration).contains(&t) {
                    return 0.0;
                }
                let tau = t / duration;
                60.0 * (1.0 - 6.0 * tau + 6.0 * tau * tau) / duration.powi(3)
            }
            Shape::Phased {
                duration,
                accel,
                jerk,
            } => {
                let (_, _, a_peak) = phased_peaks(duration, accel, jerk);
                if jerk == 0.0 || !(0.0..duration).contains(&t) {
                    return 0.0;
                }
                let j = a_peak / jerk;
                let u = t.min(duration - t);
                let sign = if t < duration - accel { 1.0 } else { -1.0 };
                if u < jerk {
                    sign * j
                } else if u > accel - jerk && u < accel {
                    -sign * j
                } else {
                    0.0
                }
            }
        }
    }

    /// How long the path moves, s (0 for a step).
    pub fn duration(&self) -> f64 {
        match *self {
            Shape::Step => 0.0,
            Shape::Quintic { duration } | Shape::Phased { duration, .. } => duration,
        }
    }

    /// The inner times, from the path's start, where a phased path's highest continuous
    /// derivative jumps, in time order: a trapezoid's acceleration at its two corners, an
    /// s-curve's jerk at its six phase boundaries. The reference is continuous there but not
    /// smooth, and so is the closed loop's right-hand side (the computed torque feeds the
    /// acceleration forward): a step across one is rejected down to the kink's scale. Landing
    /// on them took 10 % fewer steps with RODASP on the pick-and-place cycle, as many with
    /// ROS34PW2 (docs/load-cases.md, "What a cycle's steps cost").
    fn corners(&self) -> Vec<f64> {
        let Shape::Phased {
            duration,
            accel,
            jerk,
        } = *self
        else {
            return Vec::new();
        };
        if jerk == 0.0 {
            return vec![accel, duration - accel];
        }
        // in time order: the acceleration phase's, then their mirror images
        let half = [jerk, accel - jerk, accel];
        half.iter()
            .copied()
            .chain(half.iter().rev().map(|u| duration - u))
            .collect()
    }

    /// The same path over `duration` (>= its own): time stretched.
    fn stretched(self, duration: f64) -> Shape {
        match self {
            Shape::Step => Shape::Step,
            Shape::Quintic { .. } => Shape::Quintic { duration },
            Shape::Phased {
                duration: own,
                accel,
                jerk,
            } => {
                let k = duration / own;
                Shape::Phased {
                    duration,
                    accel: accel * k,
                    jerk: jerk * k,
                }
            }
        }
    }
}

/// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, T], at rest at both ends, held after T.
fn quintic(t: f64, duration: f64) -> (f64, f64, f64) {
    if t >= duration {
        return (1.0, 0.0, 0.0);
    }
    let tau = (t / duration).max(0.0);
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
    let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration);
    (s, ds, dds)
}

/// Peak velocity and acceleration of a unit-travel phased path, and the latter again: the
/// cruise velocity covers the travel in (T - T_a), the acceleration reaches it in T_a - T_j.
fn phased_peaks(duration: f64, accel: f64, jerk: f64) -> (f64, f64, f64) {
    let v = 1.0 / (duration - accel);
    let a = v / (accel - jerk);
    (v, a, a)
}

fn phased(t: f64, duration: f64, accel: f64, jerk: f64) -> (f64, f64, f64) {
    if t >= duration {
        return (1.0, 0.0, 0.0);
    }
    let t = t.max(0.0);
    let (v, a, _) = phased_peaks(duration, accel, jerk);
    if t <= accel {
        speeding_up(t, v, a, accel, jerk)
    } else if t < duration - accel {
        (v * accel / 2.0 + v * (t - accel), v, 0.0)
    } else {
        let (s, ds, dds) = speeding_up(duration - t, v, a, accel, jerk);
        (1.0 - s, ds, -dds)
    }
}

/// The acceleration phase [0, T_a] of a phased path with cruise velocity v and peak
/// acceleration a: jerk up for T_j, constant a, jerk down for T_j.
fn speeding_up(t: f64, v: f64, a: f64, accel: f64, jerk: f64) -> (f64, f64, f64) {
    if t < jerk {
        let j = a / jerk;
        (j * t * t * t / 6.0, j * t * t / 2.0, j * t)
    } else if t <= accel - jerk {
        let u = t - jerk;
        let (s1, v1) = (a * jerk * jerk / 6.0, a * jerk / 2.0);
        (s1 + v1 * u + a * u * u / 2.0, v1 + a * u, a)
    } else {
        let (u, j) = (accel - t, a / jerk);
        (
            v * accel / 2.0 - v * u + j * u * u * u / 6.0,
            v - j * u * u / 2.0,
            j * u,
        )
    }
}

/// The fastest path of one joint over `travel` (rad, >= 0) within its limits, at rest at
/// both ends (Biagiotti & Melchiorri, Trajectory Planning for Automatic Machines and
/// Robots, 2008, sections 3.2.2 and 3.4.2, symmetric case).
pub fn fastest(profile: Profile, travel: f64, v: f64, a: f64, j: Option<f64>) -> Shape {
    let d = travel;
    match profile {
        Profile::Step => Shape::Step,
        Profile::Quintic => {
            // peaks of the quintic: v = 15/8 D/T, a = 10/sqrt(3) D/T^2, j = 60 D/T^3
            let mut t = (15.0 * d / (8.0 * v)).max((10.0 * d / (3f64.sqrt() * a)).sqrt());
            if let Some(j) = j {
                t = t.max((60.0 * d / j).cbrt());
            }
            Shape::Quintic { duration: t }
        }
        Profile::Trapezoidal => {
            let (accel, duration) = if d >= v * v / a {
                (v / a, d / v + v / a)
            } else {
                let ta = (d / a).sqrt();
                (ta, 2.0 * ta)
            };
            Shape::Phased {
                duration,
                accel,
                jerk: 0.0,
            }
        }
        Profile::SCurve => {
            let j = j.unwrap_or(f64::INFINITY);
            let (mut tj, mut ta) = if v * j >= a * a {
                (a / j, a / j + v / a)
            } else {
                let tj = (v / j).sqrt();
                (tj, 2.0 * tj)
            };
            let cruise = d / v - ta;
            let duration = if cruise >= 0.0 {
                2.0 * ta + cruise
            } else {
                if d >= 2.0 * a * a * a / (j * j) {
                    tj = a / j;
                    ta = tj / 2.0 + (tj * tj / 4.0 + d / a).sqrt();
                } else {
                    tj = (d / (2.0 * j)).cbrt();
                    ta = 2.0 * tj;
                }
                2.0 * ta
            };
            Shape::Phased {
                duration,
                accel: ta,
                jerk: tj,
            }
        }
    }
}

/// The path of a move given only its duration: a trapezoid accelerates for a third of it,
/// an s-curve too, with jerk phases a quarter of that.
fn over(profile: Profile, duration: f64) -> Shape {
    match profile {
        Profile::Step => Shape::Step,
        Profile::Quintic => Shape::Quintic { duration },
        Profile::Trapezoidal => Shape::Phased {
            duration,
            accel: duration / 3.0,
            jerk: 0.0,
        },
        Profile::SCurve => Shape::Phased {
            duration,
            accel: duration / 3.0,
            jerk: duration / 12.0,
        },
    }
}

/// A stretch of the run over which the reference follows one move, a dwell or the start.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub t0: f64,
    pub t1: f64,
    pub from: Vec<f64>,
    pub to: Vec<f64>,
    pub shapes: Vec<Shape>,
    /// Index into [`Cycle::payloads`]: the payload in force over the piece.
    pub payload: usize,
    /// Index of the task segment it comes from (within one cycle).
    pub segment: Option<usize>,
    /// A move (its settling is checked), rather than a dwell.
    pub moving: bool,
}

/// Where the settling band is checked, and its half-width per joint, rad.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub start: f64,
    pub end: f64,
    pub band: Vec<f64>,
}

/// A task resolved to joint space, every time known: what the outer loop follows.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Where the reference starts, rad.
    pub start: Vec<f64>,
    /// In time order, back to back, covering [0, duration].
    pub pieces: Vec<Piece>,
    /// The settling windows, in time order, disjoint (end of one <= start of the next).
    pub windows: Vec<Window>,
    /// t_f, s: the cycle's time x repeat.
    pub duration: f64,
    /// The payload states the run passes through: link overrides of the scenario's robot.
    /// Entry 0 is the scenario's own (no override).
    pub payloads: Vec<Vec<(usize, Inertial)>>,
    /// The joint waypoints of one cycle: the start, then each move's (for checks and reports).
    pub waypoints: Vec<Vec<f64>>,
}

/// Why a task cannot become a cycle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleError {
    /// A waypoint (0 = the start, i + 1 = segment i) cannot be solved.
    #[error("waypoint {waypoint}: {message}")]
    Waypoint { waypoint: usize, message: String },
    /// A move cannot meet its duration within its limits.
    #[error("segment {segment}: joint {joint} needs {needed} s within its limits, more than the move's duration {duration} s")]
    TooShort {
        segment: usize,
        joint: usize,
        needed: f64,
        duration: f64,
    },
}

impl Cycle {
    /// Whether the reference stands still within every piece (a step reference, or dwells):
    /// then f depends on t only through the breakpoints, and df/dt is zero between them.
    pub fn holds_within_pieces(&self) -> bool {
        let still = |p: &Piece| p.from == p.to || p.shapes.iter().all(|s| *s == Shape::Step);
        self.pieces.iter().all(still)
    }

    /// Resolves `task`: `solve(waypoint, previous)` gives a waypoint's joint coordinates
    /// (inverse kinematics seeded by `previous` unless the waypoint has its own seed).
    pub fn resolve(
        task: &Task,
        mut solve: impl FnMut(&Waypoint, &[f64]) -> Result<Vec<f64>, String>,
    ) -> Result<Cycle, CycleError> {
        let start = match &task.start {
            Waypoint::Joints(q) => q.clone(),
            w => {
                let seed = vec![0.0; seed_len(w)];
                solve(w, &seed).map_err(|message| CycleError::Waypoint {
                    waypoint: 0,
                    message,
                })?
            }
        };
        // joint targets and shapes of one cycle, and the payload index of each segment
        let mut waypoints = vec![start.clone()];
        let mut payloads = vec![Vec::new()];
        let mut plan = Vec::with_capacity(task.segments.len());
        let mut at = start.clone();
        // None until the cycle's first payload event: those segments inherit the state the
        // previous repetition ended with
        let mut payload: Option<usize> = None;
        for (i, s) in task.segments.iter().enumerate() {
            match s {
                Segment::Move(m) => {
                    let to = solve(&m.to, &at).map_err(|message| CycleError::Waypoint {
                        waypoint: i + 1,
                        message,
                    })?;
                    let (shapes, time) = shapes(m, &at, &to, i)?;
                    waypoints.push(to.clone());
                    plan.push(Plan {
                        segment: i,
                        from: at.clone(),
                        to: to.clone(),
                        shapes,
                        time,
                        payload,
                        moving: true,
                    });
                    at = to;
                }
                Segment::Dwell(d) => {
                    let hold = vec![Shape::Step; at.len()];
                    plan.push(Plan {
                        segment: i,
                        from: at.clone(),
                        to: at.clone(),
                        shapes: hold,
                        time: *d,
                        payload,
                        moving: false,
                    });
                }
                Segment::Payload { link, inertial } => {
                    let mut next: Vec<(usize, Inertial)> = payloads[payload.unwrap_or(0)].clone();
                    next.retain(|(l, _)| l != link);
                    next.push((*link, *inertial));
                    payload = Some(match payloads.iter().position(|p| *p == next) {
                        Some(p) => p,
                        None => {
                            payloads.push(next);
                            payloads.len() - 1
                        }
                    });
                }
            }
        }
        let mut cycle = Cycle {
            start,
            pieces: Vec::new(),
            windows: Vec::new(),
            duration: 0.0,
            payloads,
            waypoints,
        };
        cycle.lay_out(task, &plan, payload);
        Ok(cycle)
    }

    /// Lays the cycle out `repeat` times: pieces back to back, then the settling windows.
    /// A repetition's first move starts from where the last one ended; payload events keep
    /// their state across repetitions (the state at the end of one is the next's start).
    fn lay_out(&mut self, task: &Task, plan: &[Plan], end_payload: Option<usize>) {
        let mut t = 0.0;
        let mut carried = 0;
        for _ in 0..task.repeat {
            for p in plan {
                // each piece starts where the last ended: a repetition from the cycle's end
                let from = self
                    .pieces
                    .last()
                    .map_or(p.from.clone(), |last| last.to.clone());
                self.pieces.push(Piece {
                    t0: t,
                    t1: t + p.time,
                    to: if p.moving { p.to.clone() } else { from.clone() },
                    from,
                    shapes: p.shapes.clone(),
                    payload: p.payload.unwrap_or(carried),
                    segment: Some(p.segment),
                    moving: p.moving,
                });
                t += p.time;
            }
            carried = end_payload.unwrap_or(carried);
        }
        self.duration = t;
        self.windows = self.settling_windows(task);
    }

    /// One window per move: the last `settling_window` s before the next move starts (or the
    /// run ends), not reaching before the move's own start. Band: fraction x the move's
    /// travel per joint, floored.
    fn settling_windows(&self, task: &Task) -> Vec<Window> {
        let moves: Vec<&Piece> = self.pieces.iter().filter(|p| p.moving).collect();
        let mut out = Vec::with_capacity(moves.len());
        for (i, m) in moves.iter().enumerate() {
            let end = moves.get(i + 1).map_or(self.duration, |next| next.t0);
            let start = (end - task.settling_window).max(m.t0);
            let band = m
                .from
                .iter()
                .zip(&m.to)
                .map(|(a, b)| {
                    let travel = (b - a).abs();
                    match task.settling_band_min {
                        None => task.settling_band * travel.max(1e-9),
                        Some(floor) => (task.settling_band * travel).max(floor),
                    }
                })
                .collect();
            out.push(Window { start, end, band });
        }
        out
    }

    /// The goal of the last move: where the run ends up.
    pub fn goal(&self) -> &[f64] {
        self.pieces.last().map_or(&self.start, |p| &p.to)
    }

    /// Largest travel per joint over the moves (what the integrator measures positions
    /// against).
    pub fn travel(&self) -> Vec<f64> {
        let mut out = vec![0.0_f64; self.start.len()];
        for p in &self.pieces {
            for (k, o) in out.iter_mut().enumerate() {
                *o = o.max((p.to[k] - p.from[k]).abs());
            }
        }
        out
    }

    /// Desired position, velocity and acceleration at time t, on piece `piece` (the caller
    /// knows which: at a boundary the piece that ends there, until the run passes it).
    pub fn at(&self, piece: usize, t: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let Some(p) = self.pieces.get(piece) else {
            let goal = self.goal();
            q.copy_from_slice(goal);
            dq.fill(0.0);
            ddq.fill(0.0);
            return;
        };
        for k in 0..p.to.len() {
            let (s, ds, dds) = p.shapes[k].at(t - p.t0);
            let travel = p.to[k] - p.from[k];
            // from the nearer end, so that both ends are exact: s = 1 gives the waypoint
            q[k] = if s < 0.5 {
                p.from[k] + s * travel
            } else {
                p.to[k] - (1.0 - s) * travel
            };
            dq[k] = ds * travel;
            ddq[k] = dds * travel;
        }
    }

    /// The piece a run at a stop at time t continues on: the last one starting at or before
    /// t that is not empty.
    pub fn piece_after(&self, t: f64) -> usize {
        let mut i = 0;
        while i + 1 < self.pieces.len() && self.pieces[i + 1].t0 <= t {
            i += 1;
        }
        i
    }

    /// Times the run must stop at: every piece's end, every window's start and end.
    pub fn stops(&self) -> Vec<f64> {
        let mut out: Vec<f64> = self.pieces.iter().map(|p| p.t1).collect();
        // where a profile ends, and where a phased path's acceleration or jerk jumps
        for p in &self.pieces {
            for s in &p.shapes {
                out.push(p.t0 + s.duration());
                out.extend(s.corners().into_iter().map(|t| p.t0 + t));
            }
        }
        out.extend(self.windows.iter().flat_map(|w| [w.start, w.end]));
        out
    }
}

/// One timed segment of one cycle, before it is laid out.
struct Plan {
    segment: usize,
    from: Vec<f64>,
    to: Vec<f64>,
    shapes: Vec<Shape>,
    time: f64,
    /// `None` before the cycle's first payload event.
    payload: Option<usize>,
    moving: bool,
}

fn seed_len(w: &Waypoint) -> usize {
    match w {
        Waypoint::Joints(q) => q.len(),
        Waypoint::Pose { seed, .. } => seed.as_ref().map_or(0, Vec::len),
    }
}

/// The shapes of one move and its time.
fn shapes(
    m: &Move,
    from: &[f64],
    to: &[f64],
    segment: usize,
) -> Result<(Vec<Shape>, f64), CycleError> {
    let travel: Vec<f64> = from.iter().zip(to).map(|(a, b)| (b - a).abs()).collect();
    let Some(limits) = &m.limits else {
        // a duration alone: every joint on the same path
        let d = m.duration.unwrap_or(0.0);
        return Ok((vec![over(m.profile, d); travel.len()], d));
    };
    let own: Vec<Shape> = travel
        .iter()
        .enumerate()
        .map(|(k, &d)| joint_fastest(m.profile, d, limits, k))
        .collect();
    let slowest = own.iter().map(Shape::duration).fold(0.0, f64::max);
    if let Some(duration) = m.duration {
        if let Some((joint, needed)) = own
            .iter()
            .map(Shape::duration)
            .enumerate()
            .find(|(_, t)| *t > duration * (1.0 + 1e-12))
        {
            return Err(CycleError::TooShort {
                segment,
                joint,
                needed,
                duration,
            });
        }
        return Ok((stretch_all(&own, &travel, m.profile, duration), duration));
    }
    if limits.synchronized || m.profile == Profile::Quintic {
        return Ok((stretch_all(&own, &travel, m.profile, slowest), slowest));
    }
    let own = own
        .iter()
        .zip(&travel)
        .map(|(s, &d)| if d == 0.0 { Shape::Step } else { *s })
        .collect();
    Ok((own, slowest))
}

fn joint_fastest(profile: Profile, travel: f64, l: &Limits, k: usize) -> Shape {
    if travel == 0.0 {
        return Shape::Step;
    }
    let j = l.jerk.as_ref().map(|j| j[k]);
    fastest(profile, travel, l.velocity[k], l.acceleration[k], j)
}

/// Every joint stretched to `duration`; joints that do not move take the duration's default
/// path (their travel is zero, so it never shows).
fn stretch_all(own: &[Shape], travel: &[f64], profile: Profile, duration: f64) -> Vec<Shape> {
    own.iter()
        .zip(travel)
        .map(|(s, &d)| {
            if d == 0.0 || s.duration() == 0.0 {
                over(profile, duration)
            } else {
                s.stretched(duration)
            }
        })
        .collect()
}

impl From<Motion> for Cycle {
    /// A legacy motion: one piece without end and without settling windows (the run's
    /// settings then give the band's start, `crate::sim::RunSettings::settling_time`).
    fn from(m: Motion) -> Cycle {
        let shape = match m.kind {
            Reference::Step => Shape::Step,
            Reference::Quintic { duration } => Shape::Quintic { duration },
        };
        let n = m.goal.len();
        Cycle {
            pieces: vec![Piece {
                t0: 0.0,
                t1: f64::INFINITY,
                from: m.start.clone(),
                to: m.goal.clone(),
                shapes: vec![shape; n],
                payload: 0,
                segment: None,
                moving: true,
            }],
            windows: Vec::new(),
            duration: f64::INFINITY,
            payloads: vec![Vec::new()],
            waypoints: vec![m.start.clone(), m.goal],
            start: m.start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let h = 1e-6;
        for k in 1..40 {
            let t = k as f64 * 0.1;
            let (s, ds, dds) = quintic(t, 4.0);
            let (sp, dsp, _) = quintic(t + h, 4.0);
            let (sm, dsm, _) = quintic(t - h, 4.0);
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 1e-7, "t={t}");
            assert!(((dsp - dsm) / (2.0 * h) - dds).abs() < 1e-6, "t={t}");
            assert!((0.0..=1.0).contains(&s));
        }
        assert_eq!(quintic(5.0, 4.0), (1.0, 0.0, 0.0));
    }

    /// The corners of a phased path are exactly where its jerk (an s-curve) or its
    /// acceleration (a trapezoid) jumps: constant between two of them, different across each.
    #[test]
    fn corners_are_where_the_phased_paths_jump() {
        let s_curve = Shape::Phased {
            duration: 2.5,
            accel: 0.8,
            jerk: 0.2,
        };
        let trapezoid = Shape::Phased {
            duration: 2.5,
            accel: 0.8,
            jerk: 0.0,
        };
        let jerk = |t: f64| s_curve.jerk_at(t);
        let accel = |t: f64| trapezoid.at(t).2;
        for (shape, jumping) in [(s_curve, &jerk as &dyn Fn(f64) -> f64), (trapezoid, &accel)] {
            let mut times = vec![0.0];
            times.extend(shape.corners());
            times.push(shape.duration());
            assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
            for w in times.windows(2) {
                let (a, b) = (w[0], w[1]);
                let inside: Vec<f64> = (1..10)
                    .map(|i| jumping(a + (b - a) * i as f64 / 10.0))
                    .collect();
                assert!(
                    inside.iter().all(|v| (v - inside[0]).abs() < 1e-9),
                    "[{a}, {b}]: {inside:?}"
                );
            }
            for &c in &times[1..times.len() - 1] {
                let (before, after) = (jumping(c - 1e-6), jumping(c + 1e-6));
                assert!(
                    (before - after).abs() > 1e-3,
                    "no jump at {c}: {before} {after}"
                );
            }
        }
    }
}
