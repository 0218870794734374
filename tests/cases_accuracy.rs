//! The fast integrator against the reference on a pick-and-place cycle: the shipped example
//! (`scenarios/nachi-pick-place.toml`: s-curve moves, payload events, dwells and a settling
//! window per move, two load cases) with its shipped design, which is feasible in both cases
//! under both integrators. sim_accuracy.rs holds the paper's one step move; this holds what a
//! cycle adds: the payload transients, the s-curves' phase boundaries, the windows.
//!
//! Per case it checks f1, f2 and every margin as sim_accuracy.rs does (0.5 %), every peak
//! (53)-(56), (64) within [`PEAK_TOLERANCE`], every RMS value (50)-(52) within
//! [`RMS_TOLERANCE`], and the settling error of each move's window (max |e| over the
//! window's samples, 500 Hz) within [`SETTLING_TOLERANCE`] of the window's band.

mod sim_common;

use servopt::design::file::parse_design;
use servopt::design::{Evaluator, Outcome};
use servopt::sim::trace::Trace;
use servopt::sim::{Mode, RunEnd};
use std::path::Path;

/// The paper case's peak tolerance (sim_accuracy.rs, 5e-4) doubled. Measured on this cycle
/// (session 11): at most 2.7e-4 under ROS34PW2 and 1.8e-4 under RODASP
/// (`SIM_METHOD=rodasp`).
const PEAK_TOLERANCE: f64 = 1e-3;

/// The 0.5 % for margins and objectives, which the RMS constraints are.
const RMS_TOLERANCE: f64 = 5e-3;

/// Of the window's band: the settling margin is 1 - max|e| / band, held to 0.5 % like the
/// others.
const SETTLING_TOLERANCE: f64 = 5e-3;

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// f1, f2 and the margins within 0.5 % (the rule of sim_accuracy.rs).
fn compare_outcomes(case: &str, fast: &Outcome, reference: &Outcome, failures: &mut Vec<String>) {
    for (what, f, r) in [
        ("f1", fast.objectives.energy, reference.objectives.energy),
        (
            "f2",
            fast.objectives.tracking,
            reference.objectives.tracking,
        ),
    ] {
        let rel = relative(f, r);
        eprintln!("{case} {what}: fast {f:.6e} reference {r:.6e} ({rel:.2e})");
        if rel > 5e-3 {
            failures.push(format!("{case} {what}: fast {f:.6e} vs reference {r:.6e}"));
        }
    }
    failures.extend(sim_common::margins_disagree(case, fast, reference));
}

/// Peaks and RMS values per joint; returns the largest relative peak difference.
fn compare_joints(
    case: &str,
    fast: &Outcome,
    reference: &Outcome,
    failures: &mut Vec<String>,
) -> f64 {
    let mut worst = 0.0_f64;
    let joints = fast.metrics.joints.iter().zip(&reference.metrics.joints);
    for (j, (f, r)) in joints.enumerate() {
        let peaks = [
            ("peak torque", f.peak_torque, r.peak_torque),
            ("peak motor speed", f.peak_motor_speed, r.peak_motor_speed),
            ("peak current", f.peak_current, r.peak_current),
            ("peak voltage", f.peak_voltage, r.peak_voltage),
            ("peak load torque", f.peak_load_torque, r.peak_load_torque),
        ];
        let rms = [
            ("rms torque", f.rms_torque, r.rms_torque),
            ("rms current", f.rms_current, r.rms_current),
            ("rms voltage", f.rms_voltage, r.rms_voltage),
        ];
        let checks = peaks
            .iter()
            .map(|p| (p, PEAK_TOLERANCE))
            .chain(rms.iter().map(|p| (p, RMS_TOLERANCE)));
        for (&(what, a, b), tolerance) in checks {
            let rel = relative(a, b);
            if what.starts_with("peak") {
                worst = worst.max(rel);
            }
            if rel > tolerance {
                failures.push(format!(
                    "{case} joint {} {what}: fast {a:.8e} vs reference {b:.8e} ({rel:.2e})",
                    j + 1
                ));
            }
        }
    }
    worst
}

/// max |e| per joint over each settling window, from a trace's samples.
fn window_errors(trace: &Trace, windows: &[(f64, f64)]) -> Vec<Vec<f64>> {
    windows
        .iter()
        .map(|&(start, end)| {
            trace
                .joints
                .iter()
                .map(|s| {
                    trace
                        .t
                        .iter()
                        .zip(&s.e)
                        .filter(|(t, _)| start <= **t && **t <= end)
                        .map(|(_, e)| e.abs())
                        .fold(0.0, f64::max)
                })
                .collect()
        })
        .collect()
}

#[test]
fn pick_and_place_cycle_agrees_with_the_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = scenario_loaded(root);
    let (s, catalog) = (&loaded.scenario, &loaded.catalog);
    let (design, _) = parse_design(
        include_str!("../scenarios/nachi-pick-place.design.toml"),
        "scenarios/nachi-pick-place.design.toml",
        s,
        catalog,
    )
    .expect("the shipped design");
    let ev = Evaluator::new(s, catalog).expect("the cycle resolves");
    let n_cases = ev.cases().count();
    let traces = |_| Trace::new(ev.n_joints(), s.simulation.output_interval);
    let mut fast_traces: Vec<Trace> = (0..n_cases).map(traces).collect();
    let mut reference_traces: Vec<Trace> = (0..n_cases).map(traces).collect();
    let fast = ev
        .evaluate_traced(&design, Mode::Fast, &mut fast_traces)
        .expect("fast run");
    let reference = ev
        .evaluate_traced(&design, Mode::Reference, &mut reference_traces)
        .expect("reference run");
    // the cases share their timing (the same moves and dwells): one set of windows
    let windows: Vec<(f64, f64)> = ev
        .cycle()
        .windows
        .iter()
        .map(|w| (w.start, w.end))
        .collect();
    let bands: Vec<Vec<f64>> = ev.cycle().windows.iter().map(|w| w.band.clone()).collect();
    assert_eq!(windows.len(), 2, "a window per move");
    let mut failures = Vec::new();
    for (i, (f, r)) in fast.cases.iter().zip(&reference.cases).enumerate() {
        let case = f.name.as_str();
        for o in [&f.outcome, &r.outcome] {
            assert_eq!(o.end, RunEnd::Completed, "{case}");
            assert!(
                o.feasible(),
                "{case}: the shipped design is feasible in both cases"
            );
        }
        compare_outcomes(case, &f.outcome, &r.outcome, &mut failures);
        let peak = compare_joints(case, &f.outcome, &r.outcome, &mut failures);
        eprintln!(
            "{case}: largest relative peak difference {peak:.2e}, fast steps {}",
            f.outcome.steps
        );
        let fast_e = window_errors(&fast_traces[i], &windows);
        let reference_e = window_errors(&reference_traces[i], &windows);
        for (w, ((fe, re), band)) in fast_e.iter().zip(&reference_e).zip(&bands).enumerate() {
            for (j, ((a, b), band)) in fe.iter().zip(re).zip(band).enumerate() {
                let off = (a - b).abs() / band;
                eprintln!(
                    "{case} window {} joint {}: max|e| fast {a:.4e} reference {b:.4e} rad, {off:.2e} of the band",
                    w + 1,
                    j + 1
                );
                if off > SETTLING_TOLERANCE {
                    failures.push(format!(
                        "{case} window {} joint {}: max|e| fast {a:.6e} vs reference {b:.6e} (band {band:.4e})",
                        w + 1,
                        j + 1
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn scenario_loaded(root: &Path) -> servopt::scenario::Loaded {
    let path = root.join("scenarios/nachi-pick-place.toml");
    let loaded = servopt::scenario::load(Some(&path), None).expect("the pick-and-place example");
    sim_common::with_method(loaded)
}
