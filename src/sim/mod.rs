//! Integration of the closed loop, signals and metrics.

pub mod closed_loop;
pub mod dense;
pub mod dopri;
pub mod integrate;
pub mod linalg;
pub mod metrics;
pub mod motion;
pub mod peak_search;
pub mod quadrature;
pub mod rodasp;
pub mod rosenbrock;
pub mod slopes;
pub mod step_matrix;
pub mod trace;

use closed_loop::{ClosedLoop, Mechanics};
use dense::Dense;
use integrate::{Control, Ending, Flow, Integration, OdeSystem, StepView, Stepper};
use metrics::{Metrics, Peaks};
use peak_search::PeakSearch;
use trace::Trace;

use crate::scenario::types::FastMethod;
use crate::scenario::InitialState;

/// Which integrator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// The scenario's fast method (ROS34PW2 unless `simulation.method` says otherwise) at
    /// its rtol: what the optimizer uses.
    #[default]
    Fast,
    /// Dormand-Prince 5(4) at the scenario's tight reference rtol.
    Reference,
}

/// Settings of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    pub mode: Mode,
    pub rtol: f64,
    pub final_time: f64,
    pub settling_time: f64,
    /// Per joint: a run counts as diverged once |i_dq| exceeds this (A).
    pub current_limit: Vec<f64>,
    /// Per joint: ... or once the motor speed exceeds this (rad/s).
    pub speed_limit: Vec<f64>,
    /// Step budget of the fast mode (the reference has none).
    pub max_steps: usize,
    /// How the drives stand at t = 0.
    pub initial_state: InitialState,
    /// The fast mode's integrator.
    pub method: FastMethod,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEnd {
    Completed,
    /// Stopped at time t: a current or speed ran away, or the state stopped being finite.
    Diverged {
        t: f64,
    },
    /// The integrator's step budget ran out at time t, or the run was stopped by its
    /// [`EarlyStop`].
    StepLimit {
        t: f64,
    },
}

/// A run's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    pub metrics: Metrics,
    pub end: RunEnd,
    pub steps: usize,
    pub rejected: usize,
}

/// Stops a run whose design is already known to be infeasible once it has cost `after`
/// attempts: the search's budget for the designs it will reject anyway.
///
/// Sound because every constraint bounds a quantity that can only grow during a run: a peak,
/// an integral of a square over [0, t_f] (the RMS of (50)-(52) divides by t_f, not by the time
/// so far), or the settling error from t_e on. A constraint broken at t is broken at t_f, so
/// the stop never loses a feasible design.
pub struct EarlyStop<'a> {
    /// Attempts (accepted and rejected) after which the metrics so far are first checked, and
    /// then again after each as many more.
    pub after: usize,
    /// Whether metrics so far already break a constraint.
    pub infeasible: &'a dyn Fn(&Metrics) -> bool,
}

/// Simulates [0, t_f]; `trace` (if given) is filled at its sampling interval.
pub fn run<M: Mechanics>(
    cl: &mut ClosedLoop<M>,
    s: &RunSettings,
    trace: Option<&mut Trace>,
    early: Option<EarlyStop>,
) -> RunResult {
    let l = cl.layout();
    match s.mode {
        Mode::Fast => {
            let ctl = fast_control(cl, s.method, s.rtol, s.max_steps);
            match s.method {
                FastMethod::Ros34pw2 => {
                    let mut st = rosenbrock::Rosenbrock::new(cl);
                    drive(cl, &mut st, &ctl, s, trace, early)
                }
                FastMethod::Rodasp => {
                    cl.refresh_slopes_after(rodasp::SLOPE_REFRESH);
                    let mut st = rodasp::Rodasp::new(cl, !cl.motion().holds_within_pieces());
                    drive(cl, &mut st, &ctl, s, trace, early)
                }
            }
        }
        Mode::Reference => {
            let ctl = Control {
                rtol: s.rtol,
                h_init: 1e-8,
                h_max: 0.01,
                h_min: 1e-15,
                max_steps: 100_000_000,
                measure: None,
            };
            let mut st = dopri::DormandPrince::new(l.dim());
            drive(cl, &mut st, &ctl, s, trace, early)
        }
    }
}

/// The fast mode's error floors, as a fraction of each state's limit-based scale
/// ([`OdeSystem::scale`]: the motor's current and speed, the move's travel).
///
/// Why not the limits themselves: a lightly loaded joint (a UR10 wrist draws a few per cent
/// of its motor's current) was then resolved to a few per cent of its own signals, and its
/// peaks came out up to 4 % off; a heavily loaded one is measured against its own size anyway.
/// At 2 % or 3 % (with the 20 % position floor) a search's front took 0.7 % or 1.4 % fewer
/// steps, and the UR10's currents and PI integrators were resolved less (the speeds alone at
/// 3 % left steps and errors where they were): in tests/sim_accuracy.rs the shipped design's
/// f2 came to 0.90 and 1.04 of its tolerance, a random design's wrist load-torque peak to 0.91
/// and 0.99.
const FLOOR: f64 = 0.01;

/// The floor of the positions, as a fraction of the move's travel: twenty times [`FLOOR`].
/// Positions are measured against their floor alone (see [`fast_measure`]), so this floor is
/// their whole scale, and at 1 % it set the step on most of the paper run's steps: on the
/// feasible designs of `optimize --seed 1 --population 100 --generations 200`, 76 % of the
/// accepted steps had a position as the largest term of the error norm, through the whole
/// hold after the move. At 10 % the 100 designs of that run's front took 29,245 steps
/// instead of 43,952 (2.09 against 3.06 G instructions).
///
/// At 20 % (it was 10 %) the 100 designs of that run's front (this build's run) take 26,489
/// steps instead of 29,998 and 1.905 G instructions instead of 2.156 G (-11.6 %, callgrind,
/// `evaluate_a_front_budgeted`); the bench's 32 random designs, budgeted, 9,577 steps instead
/// of 9,967; the UR10's steps stay where they were (its currents set them). In
/// tests/sim_accuracy.rs the largest error over the tolerance is 0.775 (the shipped UR10
/// design's f2, a property of the rtol: 0.772 at 10 %); what the floor moves is the peaks,
/// worst on the 48 designs at 0.74 of their tolerance (design 9's joint-2 load torque,
/// 3.7e-4), from 0.59, and the sampled signals, 0.29 of theirs from 0.17. At 30 % the front
/// took 25,087 steps but that peak came to 0.86 of its tolerance, at 50 % 1.16 (it fails),
/// at 100 % also design 7's settling margin (1.23). Measuring positions against their own
/// magnitude as well (the arm's pose) broke the settling margin and the peaks there.
const POSITION_FLOOR: f64 = 0.2;

/// The fast mode measures the core states at this fraction of the scenario's rtol: with the
/// quadratures out of the control, f2 (the integral of the square of a small tracking error,
/// sensitive to the positions' global error) of the shipped UR10 design came out 0.53 % off
/// the reference at the scenario's rtol, against the 0.5 % that margins and objectives must
/// hold; at 0.7 of it, 0.36 %. Checked again with the 20 % position floor: at 0.85 every check
/// of tests/sim_accuracy.rs passes, but that f2 takes 0.96 of its tolerance and a peak 0.90
/// (the front -6 % steps); at 1 that f2 fails (0.57 % off), and so do paper design 4's
/// continuous-torque margin (1.01 of its tolerance) and a peak (1.07). The f2 and the margin
/// grow about in proportion to the rtol; the position floor does not move them.
const RTOL_FACTOR: f64 = 0.7;

/// How the fast mode measures a step's error ([`integrate::Measure`]):
/// - the core states only. The quadratures are summed from the accepted points
///   ([`quadrature`]); the stages' estimate of their error is as wrong as the stages' values
///   of their stiff integrands, and on the shipped UR10 design the base joint's ∫|v_dq|^2 set
///   98 % of the error norm on 18,600 of its 19,200 steps, while the states' own error was
///   10^4 times under the tolerance;
/// - every state against the largest magnitude it has had in the run, with a floor of
///   [`FLOOR`] of its limit-based scale;
/// - positions against their floor alone ([`POSITION_FLOOR`] of the travel: their magnitude
///   is where the arm stands, not how much it moves);
/// - i_d and i_q against the larger of the two, z_d and z_q too: i_d is held near zero, and
///   measured against its own size alone it set the steps of the UR10 example.
/// The fast mode's step control for `method` at the scenario's `rtol`, within `max_steps`
/// attempts. RODASP takes its own tolerance and position floor ([`rodasp::RTOL_SCALE`],
/// [`rodasp::POSITION_FLOOR`]).
pub fn fast_control<M: Mechanics>(
    cl: &ClosedLoop<M>,
    method: FastMethod,
    rtol: f64,
    max_steps: usize,
) -> Control {
    let (scale, position_floor) = match method {
        FastMethod::Ros34pw2 => (1.0, POSITION_FLOOR),
        FastMethod::Rodasp => (rodasp::RTOL_SCALE, rodasp::POSITION_FLOOR),
    };
    Control {
        rtol: rtol * RTOL_FACTOR * scale,
        h_init: 1e-6,
        h_max: 0.5,
        h_min: 1e-13,
        max_steps,
        measure: Some(fast_measure(cl, position_floor)),
    }
}

fn fast_measure<M: Mechanics>(cl: &ClosedLoop<M>, position_floor: f64) -> integrate::Measure {
    let l = cl.layout();
    let core = l.core();
    integrate::Measure {
        floor: (0..core)
            .map(|i| if i < l.n { position_floor } else { FLOOR } * cl.scale(i))
            .collect(),
        own: (0..core).map(|i| if i < l.n { 0.0 } else { 1.0 }).collect(),
        partner: (0..core)
            .map(|i| {
                let k = i % l.n;
                match i / l.n {
                    2 => l.id(k),
                    3 => l.iq(k),
                    4 => l.zd(k),
                    5 => l.zq(k),
                    _ => i,
                }
            })
            .collect(),
        controlled: core,
    }
}

fn drive<M: Mechanics, St: Stepper<ClosedLoop<M>>>(
    cl: &mut ClosedLoop<M>,
    stepper: &mut St,
    ctl: &Control,
    s: &RunSettings,
    mut trace: Option<&mut Trace>,
    early: Option<EarlyStop>,
) -> RunResult {
    let l = cl.layout();
    let mut peaks = Peaks::new(l.n);
    let windows = settling_windows(cl, s);
    peaks.settling_band = windows[0].band.clone();
    peaks.enter_window(&windows[0].band);
    cl.enter(0);
    let x0 = match s.initial_state {
        InitialState::Holding => cl.holding_state(),
        InitialState::Unpowered => cl.initial_state(),
    };
    let Some(mut run) = Integration::start(cl, 0.0, x0.clone(), ctl.h_init) else {
        return diverged_at_start(cl, &x0, s, &windows[0].band);
    };
    peaks.record(cl.signals(), &run.x, l, windows[0].start <= 0.0);
    let mut search = PeakSearch::new(cl, &run.x);
    let mut dense = Dense::new(cl.current_loop_rates(), 0.0, &run.x, &run.fx);
    let stops = breakpoints(cl, s);
    // per stop interval (t_prev, t_stop]: where its settling window starts (+inf: none)
    let bands = settling_per_stop(&stops, &windows);
    let interval = std::cell::Cell::new(0);
    if let Some(tr) = trace.as_deref_mut() {
        tr.push(0.0, &run.x, cl.signals(), l);
    }
    let mut scratch = vec![0.0; l.dim()];
    let mut interp = vec![0.0; l.dim()];
    let mut runaway = false;
    let mut next_check = early.as_ref().map(|e| e.after);
    let mut known_infeasible = false;
    // the accepted point's evaluation, set aside while the signals are sampled
    let mut aside = trace.is_some().then(|| cl.evaluation_store());
    let mut observe = |sys: &mut ClosedLoop<M>, v: &StepView| {
        let (band_start, band) = &bands[interval.get()];
        peaks.enter_window(band);
        dense.push(stops.contains(&v.t0), v.t1, v.x1, v.f1);
        if let Some(terms) = v.terms {
            dense.attach(terms);
        }
        let in_band = v.t1 >= band_start * (1.0 - 1e-12);
        search.after_step(sys, &dense, v.x1, &mut peaks, in_band, *band_start);
        runaway = (0..l.n).any(|k| {
            peaks.current[k] > s.current_limit[k] || peaks.motor_speed[k] > s.speed_limit[k]
        });
        if let (Some(tr), Some(aside)) = (trace.as_deref_mut(), aside.as_mut()) {
            let due = |tr: &Trace| {
                tr.next_time() <= v.t1 * (1.0 + 1e-12)
                    && tr.next_time() <= s.final_time * (1.0 + 1e-12)
            };
            if due(tr) {
                sys.exchange_evaluation(aside);
                while due(tr) {
                    let t = tr.next_time();
                    dense.state_at(t, &mut interp);
                    sys.rhs(t, &interp, &mut scratch);
                    tr.push(t, &interp, sys.signals(), l);
                }
                sys.exchange_evaluation(aside);
            }
        }
        if let (Some(e), Some(at)) = (&early, next_check) {
            if v.attempts >= at {
                let so_far = metrics_at(sys, v.x1, &peaks, s.final_time, v.t1);
                known_infeasible = (e.infeasible)(&so_far);
                next_check = Some(at + e.after);
            }
        }
        if runaway || known_infeasible {
            Flow::Stop
        } else {
            Flow::Continue
        }
    };
    let mut ending = Ending::Reached;
    for (i, &t_stop) in stops.iter().enumerate() {
        interval.set(i);
        ending = run.advance(cl, stepper, ctl, t_stop, &mut observe);
        if ending != Ending::Reached {
            break;
        }
        // the next piece of the cycle (a new move, a payload picked up) starts here: the
        // right-hand side changes at this instant, so the integrator restarts from f there
        if cl.enter(cl.motion().piece_after(t_stop)) && !cl.rhs(run.t, &run.x, &mut run.fx) {
            ending = Ending::StepTooSmall;
            break;
        }
    }
    let end = match ending {
        Ending::Reached => RunEnd::Completed,
        Ending::TooManySteps => RunEnd::StepLimit { t: run.t },
        // a runaway is the plainer verdict when both hold at the same step
        Ending::Stopped if !runaway => RunEnd::StepLimit { t: run.t },
        Ending::Stopped | Ending::StepTooSmall => RunEnd::Diverged { t: run.t },
    };
    let metrics = metrics_at(cl, &run.x, &peaks, s.final_time, run.t);
    RunResult {
        metrics,
        end,
        steps: run.stats.accepted,
        rejected: run.stats.rejected,
    }
}

/// The metrics of a run that has reached (t, x).
fn metrics_at<M: Mechanics>(
    cl: &ClosedLoop<M>,
    x: &[f64],
    peaks: &Peaks,
    final_time: f64,
    t: f64,
) -> Metrics {
    let l = cl.layout();
    let final_error: Vec<f64> = (0..l.n)
        .map(|k| cl.motion().goal()[k] - x[l.q(k)])
        .collect();
    Metrics::from_run(x, l, peaks, final_time, t, &final_error)
}

/// Times the integrator must land on: where a piece of the cycle begins or a profile ends
/// (the reference, and with a payload event the plant, change there), where a settling
/// window begins or ends, and t_f.
fn breakpoints<M: Mechanics>(cl: &ClosedLoop<M>, s: &RunSettings) -> Vec<f64> {
    let mut b: Vec<f64> = cl.motion().stops();
    b.extend(
        settling_windows(cl, s)
            .iter()
            .flat_map(|w| [w.start, w.end]),
    );
    b.push(s.final_time);
    b.retain(|t| *t > 0.0 && *t <= s.final_time);
    b.sort_by(f64::total_cmp);
    // stops that coincide up to rounding (an s-curve without a constant-acceleration or a
    // cruise phase) would leave a sliver of a step: keep the later one
    let close = 1e-12 * s.final_time.max(1.0);
    b.dedup_by(|later, earlier| {
        let same = *later - *earlier <= close;
        if same {
            *earlier = *later;
        }
        same
    });
    b
}

/// The cycle's settling windows; a cycle without any (a legacy [`motion::Motion`]) is
/// settled over [settling_time, t_f].
fn settling_windows<M: Mechanics>(cl: &ClosedLoop<M>, s: &RunSettings) -> Vec<motion::Window> {
    let windows = &cl.motion().windows;
    if windows.is_empty() {
        return vec![motion::Window {
            start: s.settling_time,
            end: s.final_time,
            band: vec![1.0; cl.layout().n],
        }];
    }
    windows.clone()
}

/// For each stop interval (t_prev, t_stop]: the start of the settling window that holds
/// t_stop (the points from there on are in it) and its band, or +inf when none does.
fn settling_per_stop(stops: &[f64], windows: &[motion::Window]) -> Vec<(f64, Vec<f64>)> {
    stops
        .iter()
        .map(|&t| {
            windows
                .iter()
                .find(|w| w.start <= t && t <= w.end)
                .map_or((f64::INFINITY, Vec::new()), |w| (w.start, w.band.clone()))
        })
        .collect()
}

fn diverged_at_start<M: Mechanics>(
    cl: &ClosedLoop<M>,
    x0: &[f64],
    s: &RunSettings,
    band: &[f64],
) -> RunResult {
    let mut peaks = Peaks::new(cl.layout().n);
    peaks.settling_band = band.to_vec();
    let metrics = metrics_at(cl, x0, &peaks, s.final_time, 0.0);
    RunResult {
        metrics,
        end: RunEnd::Diverged { t: 0.0 },
        steps: 0,
        rejected: 0,
    }
}
