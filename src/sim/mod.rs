//! Integration of the closed loop, signals and metrics.

pub mod closed_loop;
pub mod dopri;
pub mod integrate;
pub mod linalg;
pub mod metrics;
pub mod motion;
pub mod rosenbrock;
pub mod slopes;
pub mod step_matrix;
pub mod trace;

use closed_loop::{ClosedLoop, Mechanics};
use integrate::{Control, Ending, Flow, Integration, OdeSystem, StepView, Stepper};
use metrics::{Metrics, Peaks};
use trace::Trace;

/// Which integrator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// ROS34PW2 at the scenario's rtol: what the optimizer uses.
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
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEnd {
    Completed,
    /// Stopped at time t: a current or speed ran away, or the state stopped being finite.
    Diverged {
        t: f64,
    },
    /// The integrator's step budget ran out at time t.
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

/// Simulates [0, t_f]; `trace` (if given) is filled at its sampling interval.
pub fn run<M: Mechanics>(
    cl: &mut ClosedLoop<M>,
    s: &RunSettings,
    trace: Option<&mut Trace>,
) -> RunResult {
    let l = cl.layout();
    match s.mode {
        Mode::Fast => {
            let ctl = Control {
                rtol: s.rtol,
                h_init: 1e-6,
                h_max: 0.5,
                h_min: 1e-13,
                max_steps: s.max_steps,
            };
            let mut st = rosenbrock::Rosenbrock::new(cl);
            drive(cl, &mut st, &ctl, s, trace)
        }
        Mode::Reference => {
            let ctl = Control {
                rtol: s.rtol,
                h_init: 1e-8,
                h_max: 0.01,
                h_min: 1e-15,
                max_steps: 100_000_000,
            };
            let mut st = dopri::DormandPrince::new(l.dim());
            drive(cl, &mut st, &ctl, s, trace)
        }
    }
}

fn drive<M: Mechanics, St: Stepper<ClosedLoop<M>>>(
    cl: &mut ClosedLoop<M>,
    stepper: &mut St,
    ctl: &Control,
    s: &RunSettings,
    mut trace: Option<&mut Trace>,
) -> RunResult {
    let l = cl.layout();
    let mut peaks = Peaks::new(l.n);
    let x0 = cl.initial_state();
    let Some(mut run) = Integration::start(cl, 0.0, x0, ctl.h_init) else {
        return diverged_at_start(cl, s);
    };
    peaks.record(cl.signals(), &run.x, l, s.settling_time <= 0.0);
    if let Some(tr) = trace.as_deref_mut() {
        tr.push(0.0, &run.x, cl.signals(), l);
    }
    let mut scratch = vec![0.0; l.dim()];
    let mut interp = vec![0.0; l.dim()];
    let mut runaway = false;
    let mut observe = |sys: &mut ClosedLoop<M>, v: &StepView| {
        peaks.record(
            sys.signals(),
            v.x1,
            l,
            v.t1 >= s.settling_time * (1.0 - 1e-12),
        );
        runaway = (0..l.n).any(|k| {
            peaks.current[k] > s.current_limit[k] || peaks.motor_speed[k] > s.speed_limit[k]
        });
        if let Some(tr) = trace.as_deref_mut() {
            while tr.next_time() <= v.t1 * (1.0 + 1e-12)
                && tr.next_time() <= s.final_time * (1.0 + 1e-12)
            {
                let t = tr.next_time();
                v.interpolate(t, &mut interp);
                sys.rhs(t, &interp, &mut scratch);
                tr.push(t, &interp, sys.signals(), l);
            }
        }
        if runaway {
            Flow::Stop
        } else {
            Flow::Continue
        }
    };
    let mut ending = Ending::Reached;
    for t_stop in breakpoints(cl, s) {
        ending = run.advance(cl, stepper, ctl, t_stop, &mut observe);
        if ending != Ending::Reached {
            break;
        }
    }
    let end = match ending {
        Ending::Reached => RunEnd::Completed,
        Ending::TooManySteps => RunEnd::StepLimit { t: run.t },
        Ending::Stopped | Ending::StepTooSmall => RunEnd::Diverged { t: run.t },
    };
    let final_error: Vec<f64> = (0..l.n)
        .map(|k| cl.motion().goal[k] - run.x[l.q(k)])
        .collect();
    let metrics = Metrics::from_run(&run.x, l, &peaks, s.final_time, run.t, &final_error);
    RunResult {
        metrics,
        end,
        steps: run.stats.accepted,
        rejected: run.stats.rejected,
    }
}

/// Times the integrator must land on: the end of the reference motion, t_e, and t_f.
fn breakpoints<M: Mechanics>(cl: &ClosedLoop<M>, s: &RunSettings) -> Vec<f64> {
    let mut b: Vec<f64> = [
        cl.motion().end_time(),
        Some(s.settling_time),
        Some(s.final_time),
    ]
    .into_iter()
    .flatten()
    .filter(|t| *t > 0.0 && *t <= s.final_time)
    .collect();
    b.sort_by(f64::total_cmp);
    b.dedup();
    b
}

fn diverged_at_start<M: Mechanics>(cl: &ClosedLoop<M>, s: &RunSettings) -> RunResult {
    let l = cl.layout();
    let peaks = Peaks::new(l.n);
    let x = cl.initial_state();
    let err: Vec<f64> = (0..l.n).map(|k| cl.motion().goal[k] - x[k]).collect();
    let metrics = Metrics::from_run(&x, l, &peaks, s.final_time, 0.0, &err);
    RunResult {
        metrics,
        end: RunEnd::Diverged { t: 0.0 },
        steps: 0,
        rejected: 0,
    }
}
