//! The fast integrator against the tight-tolerance reference on random designs of the paper's
//! scenario, feasible and infeasible alike (issue: within 0.5 % on f1, f2 and every margin),
//! and on six-axis designs of the UR10 example.

mod sim_common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use servopt::design::decision::Design;
use servopt::design::{Evaluator, Outcome};
use servopt::model::control::JointGains;
use servopt::sim::{Mode, RunEnd};

fn random_design(rng: &mut ChaCha8Rng, ev: &Evaluator) -> Design {
    Design::random(ev.scenario, ev.catalog, rng)
}

/// A design near the feasible region: mid-size motors, moderate gains.
fn moderate_design(rng: &mut ChaCha8Rng, ev: &Evaluator) -> Design {
    let mut d = random_design(rng, ev);
    for g in &mut d.gains {
        g.k1 = 0.5 + 2.0 * rng.random::<f64>();
        g.k2 = 1.5 + 3.0 * rng.random::<f64>();
    }
    d.motors = (0..d.motors.len())
        .map(|_| rng.random_range(17..ev.catalog.motors.len()))
        .collect();
    d
}

/// Designs that a short search found feasible: mid-size motors, current loops a few hundred
/// rad/s fast, an outer loop that settles in about 5 s.
fn feasible_designs() -> Vec<Design> {
    let g = JointGains::equal_loops;
    vec![
        Design {
            motors: vec![21, 21, 21],
            gains: vec![g(5.0, 500.0, 1.5, 3.0); 3],
            reducers: Vec::new(),
        },
        Design {
            motors: vec![19, 21, 21],
            gains: vec![
                g(3.0, 300.0, 1.2, 2.5),
                g(5.0, 500.0, 1.5, 3.0),
                g(8.0, 900.0, 2.0, 3.5),
            ],
            reducers: Vec::new(),
        },
        Design {
            motors: vec![21, 22, 21],
            gains: vec![g(10.0, 2000.0, 2.0, 3.0); 3],
            reducers: Vec::new(),
        },
    ]
}

/// |fast - reference| within 0.5 % of the underlying quantity.
fn check(what: &str, fast: f64, reference: f64, failures: &mut Vec<String>) {
    if (fast - reference).abs() > 5e-3 * reference.abs().max(1e-300) {
        failures.push(format!(
            "{what}: fast {fast:.6e} vs reference {reference:.6e}"
        ));
    }
}

fn compare(k: usize, fast: &Outcome, reference: &Outcome, failures: &mut Vec<String>) {
    let diverged = |o: &Outcome| !matches!(o.end, RunEnd::Completed);
    if diverged(fast) || diverged(reference) {
        // a runaway is exponential: only the verdict has to agree
        if diverged(fast) != diverged(reference) {
            failures.push(format!(
                "design {k}: fast {:?} vs reference {:?}",
                fast.end, reference.end
            ));
        }
        return;
    }
    check(
        &format!("design {k} f1"),
        fast.objectives.energy,
        reference.objectives.energy,
        failures,
    );
    check(
        &format!("design {k} f2"),
        fast.objectives.tracking,
        reference.objectives.tracking,
        failures,
    );
    failures.extend(sim_common::margins_disagree(
        &format!("design {k}"),
        fast,
        reference,
    ));
}

/// Fast-mode peaks (53)-(56), (64) agree with the reference's to this fraction of the
/// reference's peak on the paper's case (issue #20's goal: 5e-4). Measured over the 27 designs
/// here and the 48 of [`peaks_agree_on_more_random_designs`]: at most 2.6e-4 and 3.7e-4 (design
/// 9's joint-2 load torque) with the 20 % position floor (`servopt::sim`'s `POSITION_FLOOR`;
/// 1.7e-4 and 3.0e-4 at 10 %, 5.8e-4 at 50 %), the fast mode's error measured against each
/// state's own magnitude in the run (`fast_measure`). Before that (errors against the motors'
/// limits, the quadratures' stage estimates in the control): 2.4e-3 and 2.6e-3. What is left
/// is the integrator's own error at the peak, not sampling (`servopt::sim::peak_search`).
const PEAK_TOLERANCE: f64 = 5e-4;

/// The same on the UR10 designs: the shipped one at most 7.3e-4 (the wrist's load torque,
/// 1 % of its gear's rating), the six random ones 1.5e-3 (a wrist's load torque; the other
/// peaks at most 5.8e-4). With `FLOOR` at 3 % instead of 1 %, 2.0e-3.
const SIX_AXIS_PEAK_TOLERANCE: f64 = 2e-3;

/// The relative peak differences seen: the largest, with where it was, and all of them by
/// kind of quantity, for their distribution.
#[derive(Default)]
struct PeakLog {
    worst: (f64, String),
    by_kind: Vec<(&'static str, Vec<f64>)>,
}

impl PeakLog {
    fn note(&mut self, what: &'static str, rel: f64, here: &str) {
        if rel > self.worst.0 {
            self.worst = (rel, here.to_string());
        }
        match self.by_kind.iter_mut().find(|(w, _)| *w == what) {
            Some((_, v)) => v.push(rel),
            None => self.by_kind.push((what, vec![rel])),
        }
    }

    /// Prints the largest difference and, per quantity, the max and the median.
    fn print(&mut self) {
        eprintln!(
            "largest peak difference {:.3e}: {}",
            self.worst.0, self.worst.1
        );
        for (what, v) in &mut self.by_kind {
            v.sort_by(f64::total_cmp);
            eprintln!(
                "  peak {what}: max {:.3e}, median {:.3e} over {}",
                v[v.len() - 1],
                v[v.len() / 2],
                v.len()
            );
        }
    }
}

/// Every relative peak difference of a completed run noted in `log`, and every peak that
/// breaks `tolerance` pushed to `failures`.
fn compare_peaks(
    k: usize,
    fast: &Outcome,
    reference: &Outcome,
    log: &mut PeakLog,
    tolerance: f64,
    failures: &mut Vec<String>,
) {
    let done = |o: &Outcome| matches!(o.end, RunEnd::Completed);
    if !(done(fast) && done(reference)) {
        return;
    }
    for (j, (f, r)) in fast
        .metrics
        .joints
        .iter()
        .zip(&reference.metrics.joints)
        .enumerate()
    {
        for (what, a, b) in [
            ("torque", f.peak_torque, r.peak_torque),
            ("motor speed", f.peak_motor_speed, r.peak_motor_speed),
            ("current", f.peak_current, r.peak_current),
            ("voltage", f.peak_voltage, r.peak_voltage),
            ("load torque", f.peak_load_torque, r.peak_load_torque),
        ] {
            let rel = (a - b).abs() / b.abs().max(1e-300);
            let here = format!(
                "design {k} joint {} peak {what}: fast {a:.8e} vs reference {b:.8e}",
                j + 1
            );
            log.note(what, rel, &here);
            if rel > tolerance {
                failures.push(here);
            }
        }
    }
}

/// Fast and reference outcomes of every design, in parallel.
fn evaluate_both(ev: &Evaluator, designs: &[Design]) -> Vec<(Outcome, Outcome)> {
    designs
        .par_iter()
        .map(|d| {
            (
                ev.evaluate(d, Mode::Fast, None).expect("fast"),
                ev.evaluate(d, Mode::Reference, None).expect("reference"),
            )
        })
        .collect()
}

#[test]
fn fast_mode_agrees_with_the_reference_on_random_designs() {
    let loaded =
        sim_common::with_method(servopt::scenario::load_default().expect("embedded scenario"));
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK of P1 and P2");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut designs: Vec<Design> = (0..12).map(|_| random_design(&mut rng, &ev)).collect();
    designs.extend((0..12).map(|_| moderate_design(&mut rng, &ev)));
    designs.extend(feasible_designs());
    let results = evaluate_both(&ev, &designs);
    let mut failures = Vec::new();
    let mut log = PeakLog::default();
    let (mut feasible, mut infeasible, mut diverged) = (0, 0, 0);
    for (k, (f, r)) in results.iter().enumerate() {
        eprintln!("design {k:2}: {:?} {:>6} fast / {:>8} ref steps, f1 {:.4e}/{:.4e} f2 {:.4e}/{:.4e} feasible {}", r.end, f.steps, r.steps, f.objectives.energy, r.objectives.energy, f.objectives.tracking, r.objectives.tracking, r.feasible());
        assert!(
            f.objectives.as_array().iter().all(|v| !v.is_nan()),
            "objectives must never be NaN"
        );
        match (r.feasible(), matches!(r.end, RunEnd::Completed)) {
            (true, _) => feasible += 1,
            (false, true) => infeasible += 1,
            (false, false) => diverged += 1,
        }
        compare(k, f, r, &mut failures);
        compare_peaks(k, f, r, &mut log, PEAK_TOLERANCE, &mut failures);
    }
    eprintln!("{feasible} feasible, {infeasible} infeasible, {diverged} diverged");
    log.print();
    assert!(
        feasible > 0 && infeasible + diverged > 0,
        "the sample must hold both kinds"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// 48 more designs drawn the same way (another seed), for the peaks: what the peak
/// tolerance was measured on, besides the designs above.
#[test]
fn peaks_agree_on_more_random_designs() {
    let loaded =
        sim_common::with_method(servopt::scenario::load_default().expect("embedded scenario"));
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK of P1 and P2");
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut designs: Vec<Design> = (0..24).map(|_| random_design(&mut rng, &ev)).collect();
    designs.extend((0..24).map(|_| moderate_design(&mut rng, &ev)));
    let mut failures = Vec::new();
    let mut log = PeakLog::default();
    let mut completed = 0;
    for (k, (f, r)) in evaluate_both(&ev, &designs).iter().enumerate() {
        completed += usize::from(matches!(r.end, RunEnd::Completed));
        compare_peaks(k, f, r, &mut log, PEAK_TOLERANCE, &mut failures);
    }
    eprintln!("{completed} of 48 completed");
    log.print();
    assert!(completed >= 24, "most of the sample must run to the end");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Sampled signals agree with the reference's within this fraction of the signal's peak
/// from t = 0.1 s on (issue #20's goal: 0.5 %).
const SIGNAL_TOLERANCE: f64 = 5e-3;
/// ... and within this one over the first 0.1 s, where the step reference's torque demand
/// jumps at t = 0: there the fast solution itself is off at its step points, not its
/// interpolant. Measured: 1.09e-2 at the scenario's rtol 3e-5 (design 4 joint 1 v_q), 4.0e-3
/// at 1e-5, 1.3e-3 at 3e-6, the same with the currents interpolated by values or by Hermite
/// on those short steps.
const START_TOLERANCE: f64 = 1.3e-2;

/// The sampled signals (what `simulate --out` writes and the explorer plots) come from the
/// fast integrator's interpolant (`servopt::sim::dense`), checked on the feasible designs and
/// six moderate ones at every sample against the reference's (i_d and v_d measured against
/// the peaks of |i_dq| and |v_dq|, since they stay near zero).
#[test]
fn sampled_signals_agree_with_the_reference() {
    use servopt::sim::trace::{JointSeries, Trace};
    let loaded =
        sim_common::with_method(servopt::scenario::load_default().expect("embedded scenario"));
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK of P1 and P2");
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut designs = feasible_designs();
    designs.extend((0..6).map(|_| moderate_design(&mut rng, &ev)));
    let interval = loaded.scenario.simulation.output_interval;
    let traces: Vec<(Outcome, Trace, Trace)> = designs
        .par_iter()
        .map(|d| {
            let (mut fast, mut reference) = (Trace::new(3, interval), Trace::new(3, interval));
            let o = ev.evaluate(d, Mode::Fast, Some(&mut fast)).expect("fast");
            ev.evaluate(d, Mode::Reference, Some(&mut reference))
                .expect("reference");
            (o, fast, reference)
        })
        .collect();
    let signals = |s: &JointSeries| {
        [
            ("q", s.q.clone()),
            ("qdot", s.qd.clone()),
            ("e", s.e.clone()),
            ("i_q", s.iq.clone()),
            ("i_d", s.id.clone()),
            ("v_q", s.vq.clone()),
            ("v_d", s.vd.clone()),
            ("T_m", s.tm.clone()),
            ("tau", s.tau.clone()),
        ]
    };
    let mut failures = Vec::new();
    let mut worst = (0.0, String::new());
    let mut worst_start = (0.0, String::new());
    for (k, (o, fast, reference)) in traces.iter().enumerate() {
        if !matches!(o.end, RunEnd::Completed) {
            continue;
        }
        assert_eq!(fast.t.len(), reference.t.len(), "design {k}: sample count");
        for (j, (f, r)) in fast.joints.iter().zip(&reference.joints).enumerate() {
            let top = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0_f64, |m, x| m.max(x.abs()));
            // i_d and v_d stay near zero: they are measured against |i_dq| and |v_dq|, as
            // the error control measures both currents against one scale
            let current = top(&mut r.iq.iter().zip(&r.id).map(|(q, d)| q.hypot(*d)));
            let voltage = top(&mut r.vq.iter().zip(&r.vd).map(|(q, d)| q.hypot(*d)));
            for ((what, a), (_, b)) in signals(f).into_iter().zip(signals(r)) {
                let peak = match what {
                    "i_d" => current,
                    "v_d" => voltage,
                    _ => top(&mut b.iter().copied()),
                };
                // the largest deviation over the samples from `from` s on
                let largest = |from: f64| {
                    a.iter()
                        .zip(&b)
                        .zip(&fast.t)
                        .enumerate()
                        .filter(|(_, (_, t))| **t >= from)
                        .map(|(i, ((x, y), _))| (i, (x - y).abs() / peak.max(1e-300)))
                        .fold((0, 0.0), |m, (i, d)| if d > m.1 { (i, d) } else { m })
                };
                for (from, tolerance, worst) in [
                    (0.0, START_TOLERANCE, &mut worst_start),
                    (0.1, SIGNAL_TOLERANCE, &mut worst),
                ] {
                    let (at, rel) = largest(from);
                    let here = format!(
                        "design {k} joint {} {what}: {rel:.3e} of its peak {peak:.4e} at t = {:.3} s",
                        j + 1,
                        fast.t[at]
                    );
                    if rel > worst.0 {
                        *worst = (rel, here.clone());
                    }
                    if rel > tolerance {
                        failures.push(here);
                    }
                }
            }
        }
    }
    eprintln!("largest signal difference {:.3e}: {}", worst.0, worst.1);
    eprintln!(
        "largest from t = 0 on {:.3e}: {}",
        worst_start.0, worst_start.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The UR10 example (scenarios/ur10.toml) and its shipped design.
fn six_axis() -> (servopt::scenario::Loaded, Design) {
    let path = std::path::Path::new("scenarios/ur10.toml");
    let loaded = servopt::scenario::load(Some(path), None).expect("the UR10 example loads");
    let loaded = sim_common::with_method(loaded);
    let (design, _) = servopt::design::file::load_design(
        std::path::Path::new("scenarios/ur10.design.toml"),
        &loaded.scenario,
        &loaded.catalog,
    )
    .expect("the shipped design loads");
    (loaded, design)
}

/// Six-axis designs against the reference: f1, f2, every margin and every peak, as above.
fn six_axis_agrees(designs: impl Fn(&Evaluator) -> Vec<Design>) {
    let (loaded, _) = six_axis();
    let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("IK of the UR10 task");
    let designs = designs(&ev);
    let mut failures = Vec::new();
    let mut log = PeakLog::default();
    for (k, (f, r)) in evaluate_both(&ev, &designs).iter().enumerate() {
        eprintln!(
            "UR10 design {k}: {:?} {} fast / {} ref steps, f1 {:.6e}/{:.6e} f2 {:.6e}/{:.6e}",
            r.end,
            f.steps,
            r.steps,
            f.objectives.energy,
            r.objectives.energy,
            f.objectives.tracking,
            r.objectives.tracking
        );
        compare(k, f, r, &mut failures);
        compare_peaks(k, f, r, &mut log, SIX_AXIS_PEAK_TOLERANCE, &mut failures);
    }
    log.print();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The shipped UR10 design: its base joint's current loop (K_p / L_q = 4.5e5 1/s) under a
/// stiff speed loop is where the fast mode's quadratures once came out 3.4 times the
/// reference's RMS voltage (the stages' errors, squared: `servopt::sim::quadrature`). Its
/// reference run is the expensive part (some 760,000 explicit steps, stability-bound).
#[test]
fn six_axis_shipped_design_agrees_with_the_reference() {
    six_axis_agrees(|_| vec![six_axis().1]);
}

/// Random UR10 designs, drawn as `random_design` draws the paper's (seed 10). Slow (each
/// reference run takes up to minutes): `cargo test --release --test sim_accuracy -- --ignored`.
///
/// It passes since the fast mode measures each state against its own magnitude in the run:
/// f1 and f2 within 0.051 %, peaks within 1.5e-3 (a wrist's load torque; the others 5.8e-4),
/// 13,506 fast steps over the six (47,915 before). Kept out of CI: 205 s, its reference runs. Before, with errors against the motors' limits, design 2's
/// joint-5 settling margin was 0.9965 against 0.9809 and its load-torque peak 4.3 % off.
#[test]
#[ignore = "minutes of reference runs"]
fn six_axis_random_designs_agree_with_the_reference() {
    six_axis_agrees(|ev| {
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        (0..6).map(|_| random_design(&mut rng, ev)).collect()
    });
}
