//! The move profiles, analytically: each reaches its waypoint exactly, keeps its limits and
//! is as continuous as it promises; derivatives agree with finite differences; a cycle's
//! moves join continuously.

use servopt::scenario::{Limits, Move, Profile, Segment, Task, Waypoint};
use servopt::sim::motion::{fastest, Cycle, CycleError, Shape};

/// s, ds, dds of a shape over `travel` rad.
fn scaled(s: &Shape, t: f64, travel: f64) -> (f64, f64, f64) {
    let (a, b, c) = s.at(t);
    (a * travel, b * travel, c * travel)
}

/// The cases of the s-curve: cruise reached with constant acceleration, cruise reached
/// without, neither reached with constant acceleration, only jerk phases; and trapezoids
/// with and without cruise.
fn cases() -> Vec<(Profile, f64, f64, f64, Option<f64>)> {
    vec![
        (Profile::SCurve, 2.0, 1.0, 2.0, Some(10.0)),
        (Profile::SCurve, 2.0, 1.0, 4.0, Some(5.0)),
        (Profile::SCurve, 0.3, 1.0, 2.0, Some(10.0)),
        (Profile::SCurve, 0.01, 1.0, 2.0, Some(10.0)),
        (Profile::Trapezoidal, 2.0, 1.0, 2.0, None),
        (Profile::Trapezoidal, 0.2, 1.0, 2.0, None),
        (Profile::Quintic, 1.5, 1.0, 2.0, Some(30.0)),
    ]
}

#[test]
fn every_profile_reaches_its_waypoint_at_rest() {
    for (p, d, v, a, j) in cases() {
        let s = fastest(p, d, v, a, j);
        let t = s.duration();
        assert!(t > 0.0);
        for at in [t, t * 1.5, t + 10.0] {
            assert_eq!(s.at(at), (1.0, 0.0, 0.0), "{p:?} d={d} at {at}");
        }
        let (s0, v0, a0) = s.at(0.0);
        assert!(
            s0.abs() < 1e-15 && v0.abs() < 1e-15,
            "{p:?}: starts at rest"
        );
        assert!(
            a0.abs() < 1e-12 || p == Profile::Trapezoidal,
            "{p:?}: a(0) = {a0}"
        );
        // just before the end: the position has (nearly) arrived and the velocity is small
        let (s1, v1, _) = s.at(t * (1.0 - 1e-9));
        assert!(
            (s1 - 1.0).abs() < 1e-9 && v1.abs() < 1e-6,
            "{p:?}: {s1} {v1}"
        );
    }
}

#[test]
fn the_trapezoids_area_is_the_travel() {
    for (d, v, a) in [(2.0, 1.0, 2.0), (0.2, 1.0, 2.0), (5.0, 0.7, 0.3)] {
        let s = fastest(Profile::Trapezoidal, d, v, a, None);
        let t = s.duration();
        // Simpson on the velocity, piecewise linear: exact on each piece, so the sum is the
        // area to rounding when the nodes straddle the kinks finely
        let n = 200_000;
        let h = t / n as f64;
        let area: f64 = (0..n)
            .map(|i| {
                let (t0, t1) = (i as f64 * h, (i + 1) as f64 * h);
                let f = |t: f64| scaled(&s, t, d).1;
                h / 6.0 * (f(t0) + 4.0 * f(0.5 * (t0 + t1)) + f(t1))
            })
            .sum();
        assert!((area - d).abs() < 1e-6 * d, "area {area} vs travel {d}");
        // the limits hold, and the faster one is reached
        let peak_v = (0..=1000)
            .map(|i| scaled(&s, t * i as f64 / 1000.0, d).1)
            .fold(0.0, f64::max);
        assert!(peak_v <= v * (1.0 + 1e-12), "v {peak_v} > {v}");
        let (_, _, a0) = scaled(&s, 1e-9, d);
        assert!(
            (a0 - a).abs() < 1e-9 * a,
            "accelerates at a_max: {a0} vs {a}"
        );
    }
}

#[test]
fn the_s_curve_keeps_its_jerk_acceleration_and_velocity_bounds() {
    for (p, d, v, a, j) in cases().into_iter().filter(|c| c.0 == Profile::SCurve) {
        let j = j.unwrap();
        let s = fastest(p, d, v, a, Some(j));
        let t = s.duration();
        let n = 20_000;
        let h = t / n as f64;
        let mut max = [0.0_f64; 3];
        for i in 0..n {
            let (t0, t1) = (i as f64 * h, (i + 1) as f64 * h);
            let (_, v0, a0) = scaled(&s, t0, d);
            let (_, _, a1) = scaled(&s, t1, d);
            max[0] = max[0].max(v0.abs());
            max[1] = max[1].max(a0.abs());
            // the jerk as the acceleration's slope over the step
            max[2] = max[2].max(((a1 - a0) / h).abs());
            assert!((s.jerk_at(t0) * d).abs() <= j * (1.0 + 1e-9));
        }
        assert!(max[0] <= v * (1.0 + 1e-9), "{d}: v {} > {v}", max[0]);
        assert!(max[1] <= a * (1.0 + 1e-9), "{d}: a {} > {a}", max[1]);
        assert!(max[2] <= j * (1.0 + 1e-6), "{d}: jerk {} > {j}", max[2]);
        // time-optimal: some bound is reached (the jerk always is)
        assert!(
            max[2] >= j * 0.999,
            "{d}: jerk {} never reaches {j}",
            max[2]
        );
    }
}

#[test]
fn derivatives_match_finite_differences_and_are_continuous() {
    let h = 1e-6;
    for (p, d, v, a, j) in cases() {
        let s = fastest(p, d, v, a, j);
        let t = s.duration();
        for i in 1..400 {
            let at = t * i as f64 / 400.0;
            let (_, ds, dds) = s.at(at);
            let (sp, dsp, _) = s.at(at + h);
            let (sm, dsm, _) = s.at(at - h);
            // (at the trapezoid's corners the difference straddles a jump of the acceleration)
            let tol = if p == Profile::Trapezoidal {
                1e-5
            } else {
                1e-6
            };
            assert!(
                ((sp - sm) / (2.0 * h) - ds).abs() < tol * (1.0 + ds.abs()),
                "{p:?} ds at {at}"
            );
            // acceleration jumps at the trapezoid's corners: there only one side agrees
            if p != Profile::Trapezoidal {
                let fd = (dsp - dsm) / (2.0 * h);
                assert!(
                    (fd - dds).abs() < 1e-5 * (1.0 + dds.abs()),
                    "{p:?} dds at {at}: {fd} vs {dds}"
                );
            }
        }
        // continuity across every phase boundary: position and velocity always, the
        // acceleration for the quintic and the s-curve
        let eps = 1e-10;
        for i in 1..2000 {
            let at = t * i as f64 / 2000.0;
            let (s0, v0, a0) = s.at(at - eps);
            let (s1, v1, a1) = s.at(at + eps);
            assert!(
                (s1 - s0).abs() < 1e-8 && (v1 - v0).abs() < 1e-7,
                "{p:?} jump at {at}"
            );
            if p != Profile::Trapezoidal {
                assert!(
                    (a1 - a0).abs() < 1e-6 * (1.0 + a0.abs()),
                    "{p:?} acceleration jump at {at}"
                );
            }
        }
    }
}

fn joints(q: &[f64]) -> Waypoint {
    Waypoint::Joints(q.to_vec())
}

fn task(segments: Vec<Segment>) -> Task {
    Task {
        start: joints(&[0.0, 0.0]),
        segments,
        repeat: 1,
        settling_band: 0.02,
        settling_band_min: None,
        settling_window: 0.3,
        legacy: false,
        key: "task".to_string(),
        resolved_duration: None,
    }
}

fn limits(synchronized: bool) -> Limits {
    Limits {
        velocity: vec![1.0, 2.0],
        acceleration: vec![2.0, 3.0],
        jerk: Some(vec![10.0, 20.0]),
        synchronized,
    }
}

fn to(q: &[f64], profile: Profile, duration: Option<f64>, limits: Option<Limits>) -> Segment {
    Segment::Move(Move {
        to: joints(q),
        profile,
        duration,
        limits,
    })
}

fn resolve(t: &Task) -> Result<Cycle, CycleError> {
    Cycle::resolve(t, |w, _| match w {
        Waypoint::Joints(q) => Ok(q.clone()),
        _ => Err("joint waypoints only here".into()),
    })
}

/// Reference at t on the piece that holds it.
fn reference(c: &Cycle, t: f64) -> [Vec<f64>; 3] {
    let piece = c.piece_after(t);
    let n = c.start.len();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    c.at(piece, t, &mut q, &mut dq, &mut ddq);
    [q, dq, ddq]
}

#[test]
fn a_cycle_joins_its_moves_continuously_and_arrives_at_each_waypoint() {
    let t = task(vec![
        to(&[1.0, -0.5], Profile::SCurve, None, Some(limits(false))),
        Segment::Dwell(0.5),
        to(&[0.2, 0.7], Profile::Quintic, Some(1.2), None),
        to(
            &[0.2, 0.0],
            Profile::Trapezoidal,
            None,
            Some(Limits {
                jerk: None,
                ..limits(true)
            }),
        ),
        to(&[0.0, 0.0], Profile::SCurve, Some(4.0), Some(limits(true))),
    ]);
    let c = resolve(&t).unwrap();
    assert_eq!(c.waypoints.len(), 5);
    // each move's end: exactly its waypoint, at rest
    for p in c.pieces.iter().filter(|p| p.moving) {
        let [q, dq, ddq] = {
            let n = 2;
            let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let i = c.pieces.iter().position(|x| x == p).unwrap();
            c.at(i, p.t1, &mut q, &mut dq, &mut ddq);
            [q, dq, ddq]
        };
        assert_eq!(q, p.to);
        assert!(dq.iter().chain(&ddq).all(|x| *x == 0.0));
    }
    // across every join: position and velocity continuous
    for w in c.pieces.windows(2) {
        let t = w[0].t1;
        let before = reference(&c, t - 1e-9);
        let after = reference(&c, t + 1e-9);
        for k in 0..2 {
            assert!((before[0][k] - after[0][k]).abs() < 1e-7, "q jumps at {t}");
            assert!(
                (before[1][k] - after[1][k]).abs() < 1e-6,
                "qdot jumps at {t}"
            );
        }
    }
    assert_eq!(c.goal(), &[0.0, 0.0]);
    assert!((c.duration - c.pieces.last().unwrap().t1).abs() == 0.0);
}

#[test]
fn synchronized_joints_finish_together_and_unsynchronized_each_at_its_own_time() {
    let free = resolve(&task(vec![to(
        &[1.0, 0.1],
        Profile::SCurve,
        None,
        Some(limits(false)),
    )]))
    .unwrap();
    let sync = resolve(&task(vec![to(
        &[1.0, 0.1],
        Profile::SCurve,
        None,
        Some(limits(true)),
    )]))
    .unwrap();
    let ends = |c: &Cycle| {
        c.pieces[0]
            .shapes
            .iter()
            .map(Shape::duration)
            .collect::<Vec<_>>()
    };
    let (f, s) = (ends(&free), ends(&sync));
    assert!(f[1] < f[0], "the short joint finishes early: {f:?}");
    assert_eq!(s[0], s[1]);
    assert_eq!(free.duration, sync.duration);
    assert_eq!(s[0], f[0]);
}

#[test]
fn a_move_that_cannot_meet_its_duration_within_its_limits_is_refused() {
    let t = task(vec![to(
        &[1.0, 0.1],
        Profile::SCurve,
        Some(0.5),
        Some(limits(false)),
    )]);
    match resolve(&t) {
        Err(CycleError::TooShort {
            segment: 0,
            joint: 0,
            needed,
            duration,
        }) => {
            assert!(needed > duration && duration == 0.5);
        }
        other => panic!("expected TooShort, got {other:?}"),
    }
    // with time to spare, the move is stretched to the duration and keeps its limits
    let c = resolve(&task(vec![to(
        &[1.0, 0.1],
        Profile::SCurve,
        Some(5.0),
        Some(limits(false)),
    )]))
    .unwrap();
    assert_eq!(c.duration, 5.0);
    assert!(c.pieces[0].shapes.iter().all(|s| s.duration() == 5.0));
}

#[test]
fn settling_windows_sit_before_each_next_move_with_each_moves_band() {
    let mut t = task(vec![
        to(&[1.0, -0.5], Profile::Quintic, Some(1.0), None),
        Segment::Dwell(0.5),
        to(&[1.0, 0.5], Profile::Quintic, Some(1.0), None),
    ]);
    t.repeat = 2;
    let c = resolve(&t).unwrap();
    assert_eq!(c.duration, 5.0);
    assert_eq!(c.windows.len(), 4);
    let w = &c.windows[0];
    // the first move's window: the last 0.3 s before the second move starts (t = 1.5)
    assert_eq!((w.start, w.end), (1.5 - 0.3, 1.5));
    assert_eq!(w.band, vec![0.02 * 1.0, 0.02 * 0.5]);
    // the second move has no dwell: its window is the last 0.3 s of its own motion
    assert_eq!((c.windows[1].start, c.windows[1].end), (2.5 - 0.3, 2.5));
    assert_eq!(c.windows[1].band, vec![0.02 * 1e-9, 0.02 * 1.0]);
    // the repetition starts from the first cycle's end
    assert_eq!(c.pieces[3].from, vec![1.0, 0.5]);
    assert_eq!(c.windows[2].band, vec![0.02 * 1e-9, 0.02 * 1.0]);
}
