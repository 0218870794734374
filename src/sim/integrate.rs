//! Adaptive time stepping shared by both integrators: error norm, step-size control,
//! breakpoints and a per-step observer.
//!
//! The steppers ([`crate::sim::rosenbrock`], [`crate::sim::dopri`]) only take one step and
//! estimate its local error; everything about accepting, rejecting and reporting is here, so
//! the two modes differ in the method alone.

use crate::sim::quadrature::PointQuadrature;

/// A first-order system x' = f(t, x). The first `core_dim` components are dynamic states;
/// the rest are quadratures that never feed back (no Jacobian columns, but error-controlled).
pub trait OdeSystem {
    fn dim(&self) -> usize;
    fn core_dim(&self) -> usize;
    /// Writes f(t, x) into `dx`; returns false when f is undefined there (non-finite values).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool;
    /// The magnitude that state `i` is measured against: the step's error on it must stay
    /// under rtol * (scale + |x_i|).
    fn scale(&self, i: usize) -> f64;
    /// The states that step-size control measures: the first this many (the rest are
    /// quadratures that only report).
    fn controlled_dim(&self) -> usize {
        self.dim()
    }
}

/// A system that can also give (an approximation of) its Jacobian over the core states.
pub trait StiffSystem: OdeSystem {
    type StepMatrix: StepMatrix;
    /// df/dx over the core states: row-major dim x core_dim. The quadratures' rows say how
    /// their integrands move with the core states; without them a quadrature would be summed
    /// from the stiff stages' values, which a Rosenbrock method does not make accurate.
    /// Only the entries of [`StiffSystem::jacobian_pattern`] are read: the others may be left
    /// as they are.
    fn jacobian(&mut self, t: f64, x: &[f64], jac: &mut [f64]);
    /// The solver of (c I - J) over the core states, for J as [`StiffSystem::jacobian`]
    /// writes it: the system knows its structure.
    fn step_matrix(&self) -> Self::StepMatrix;
    /// The (row, col) entries that [`StiffSystem::jacobian`] may set; the rest stay zero.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;
}

/// The step matrix of a linearly implicit method, c I - J (c = 1/(gamma h)), over the core
/// states.
pub trait StepMatrix {
    /// Factors c I - J, with J row-major `dim x core_dim` as [`StiffSystem::jacobian`] wrote
    /// it. Returns false when the matrix is singular or not finite.
    fn factor(&mut self, c: f64, jac: &[f64]) -> bool;
    /// Solves (c I - J) x = b in place over the core states, with the last factors.
    fn solve(&mut self, b: &mut [f64]);
}

/// A step matrix chosen at run time (its size picks the compiled one).
impl<T: StepMatrix + ?Sized> StepMatrix for Box<T> {
    fn factor(&mut self, c: f64, jac: &[f64]) -> bool {
        (**self).factor(c, jac)
    }

    fn solve(&mut self, b: &mut [f64]) {
        (**self).solve(b)
    }
}

/// One method: takes a step of size h from (t, x) with f(t, x) = fx, writes the new state and
/// the local error estimate.
pub trait Stepper<S: OdeSystem> {
    /// Order of the embedded (lower-order) solution: the step-size exponent is 1/(order + 1).
    fn embedded_order(&self) -> f64;
    /// Whether the quadratures (the states past `core_dim`) are to be summed from the
    /// accepted points ([`crate::sim::quadrature`]) rather than taken from the step: a
    /// method whose stages are inaccurate in the stiff components says so. Such a method's
    /// quadrature error estimate is as inaccurate; its [`Control::measure`] leaves the
    /// quadratures out.
    fn quadratures_from_points(&self) -> bool {
        false
    }
    /// `new_point` is true for the first attempt from a point (a Jacobian may be formed then).
    // Inputs and outputs are the loop's own buffers; bundling them would only rename them.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &[f64],
        fx: &[f64],
        new_point: bool,
        x_new: &mut [f64],
        err: &mut [f64],
    ) -> bool;
    /// The method's own continuous extension of the step just accepted, if it has one: the
    /// two coefficient vectors (K1, K2) over the core states of
    /// x(t0 + s h) = (1 - s) x0 + s (x1 + (1 - s) (K1 + s K2)) ([`crate::sim::dense`]).
    fn dense_terms(&mut self) -> Option<[&[f64]; 2]> {
        None
    }
}

/// Step-size control settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    pub rtol: f64,
    pub h_init: f64,
    pub h_max: f64,
    pub h_min: f64,
    pub max_steps: usize,
    /// How a step's error is measured; `None`: against [`OdeSystem::scale`] and the state's
    /// current magnitude, over [`OdeSystem::controlled_dim`] states (the reference's way).
    /// With a measure, a step that would leave a sliver before `t_end` is split in two.
    pub measure: Option<Measure>,
}

/// Error measured against the run's own magnitudes: the error on state i must stay under
/// rtol * (floor_i + own_i * the largest |x_i| of the run so far), over the first
/// `controlled` states (RMS over them). A state is then resolved by how large it has been in
/// this run, not by a limit it may never come near (`crate::sim::fast_measure`).
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    pub floor: Vec<f64>,
    /// 1 where the run's own magnitude counts, 0 where the floor alone is the scale.
    pub own: Vec<f64>,
    /// The state whose magnitude state i shares (the other axis of one vector, so that a
    /// component held at zero is measured against the vector's size), or i itself.
    pub partner: Vec<usize>,
    pub controlled: usize,
}

/// One accepted step, with the derivatives at both ends (for its interpolation,
/// `crate::sim::dense`).
pub struct StepView<'a> {
    pub t0: f64,
    pub x0: &'a [f64],
    pub f0: &'a [f64],
    pub t1: f64,
    pub x1: &'a [f64],
    pub f1: &'a [f64],
    /// Attempts so far, accepted and rejected, this step's included: what the run has cost.
    pub attempts: usize,
    /// The stepper's own interpolant of this step ([`Stepper::dense_terms`]).
    pub terms: Option<[&'a [f64]; 2]>,
}

/// What the observer wants after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Why an integration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Reached,
    /// The observer stopped it (e.g. divergence detected).
    Stopped,
    /// The step size fell below h_min, or f was undefined: the solution blew up.
    StepTooSmall,
    TooManySteps,
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
}

/// The integrator's moving parts between calls, so that one run can be split at breakpoints
/// (t_e, the end of a quintic) without losing its step size.
pub struct Integration {
    pub t: f64,
    pub x: Vec<f64>,
    pub fx: Vec<f64>,
    pub h: f64,
    pub stats: Stats,
    x_new: Vec<f64>,
    f_new: Vec<f64>,
    err: Vec<f64>,
    /// The quadratures summed from the accepted points, for a stepper that asks for it.
    points: Option<PointQuadrature>,
    /// The largest |x_i| at the accepted points so far ([`Measure`]).
    largest: Vec<f64>,
}

impl Integration {
    /// Starts at (t, x); evaluates f there. Returns `None` when f is undefined at the start.
    pub fn start<S: OdeSystem>(sys: &mut S, t: f64, x: Vec<f64>, h: f64) -> Option<Self> {
        let dim = sys.dim();
        let mut fx = vec![0.0; dim];
        if !sys.rhs(t, &x, &mut fx) {
            return None;
        }
        Some(Integration {
            t,
            fx,
            h,
            stats: Stats::default(),
            x_new: vec![0.0; dim],
            f_new: vec![0.0; dim],
            err: vec![0.0; dim],
            points: None,
            largest: x.iter().map(|v| v.abs()).collect(),
            x,
        })
    }

    /// Advances to `t_end` exactly. After each accepted step the system's last evaluation is
    /// at the new point, so the observer can read its signals there.
    pub fn advance<S, St, O>(
        &mut self,
        sys: &mut S,
        stepper: &mut St,
        ctl: &Control,
        t_end: f64,
        observe: &mut O,
    ) -> Ending
    where
        S: OdeSystem,
        St: Stepper<S>,
        O: FnMut(&mut S, &StepView) -> Flow,
    {
        if stepper.quadratures_from_points() {
            // a new stretch: f may change at the breakpoint it starts from
            let points = self
                .points
                .get_or_insert_with(|| PointQuadrature::new(sys.core_dim(), sys.dim()));
            points.restart(self.t, &self.fx);
        }
        let mut new_point = true;
        // (h, error) of the last rejected attempt from the current point
        let mut rejected: Option<(f64, f64)> = None;
        while self.t < t_end {
            if self.stats.accepted + self.stats.rejected >= ctl.max_steps {
                return Ending::TooManySteps;
            }
            let h_next = self.h.min(ctl.h_max);
            let left = t_end - self.t;
            let last = left <= h_next * (1.0 + 1e-9);
            let h = if last {
                left
            } else if ctl.measure.is_some() && left < 2.0 * h_next {
                // (fast mode) two equal steps rather than a full one and a sliver: a
                // sliver's end sits next to the point before it, where an interpolant through
                // the points (the stiff currents', `crate::sim::dense`) is ill-conditioned
                0.5 * left
            } else {
                h_next
            };
            let ok = stepper.step(
                sys,
                self.t,
                h,
                &self.x,
                &self.fx,
                new_point,
                &mut self.x_new,
                &mut self.err,
            );
            new_point = false;
            let e = if !ok {
                f64::INFINITY
            } else if let Some(m) = &ctl.measure {
                measured_norm(m, &self.largest, &self.x_new, &self.err, ctl.rtol)
            } else {
                error_norm(sys, &self.x, &self.x_new, &self.err, ctl.rtol)
            };
            let t1 = if last { t_end } else { self.t + h };
            if e <= 1.0 && sys.rhs(t1, &self.x_new, &mut self.f_new) {
                self.stats.accepted += 1;
                if let Some(points) = self.points.as_mut() {
                    points.step(&self.x, t1, &self.f_new, &mut self.x_new);
                }
                if ctl.measure.is_some() {
                    // the magnitudes only the measure reads
                    for (m, v) in self.largest.iter_mut().zip(&self.x_new) {
                        *m = m.max(v.abs());
                    }
                }
                let view = StepView {
                    t0: self.t,
                    x0: &self.x,
                    f0: &self.fx,
                    t1,
                    x1: &self.x_new,
                    f1: &self.f_new,
                    attempts: self.stats.accepted + self.stats.rejected,
                    terms: stepper.dense_terms(),
                };
                let flow = observe(sys, &view);
                std::mem::swap(&mut self.x, &mut self.x_new);
                std::mem::swap(&mut self.fx, &mut self.f_new);
                self.t = t1;
                self.h = next_step(h, e, stepper.embedded_order(), ctl.h_max);
                if rejected.take().is_some() {
                    // no growth right after a rejection (Hairer & Wanner II, IV.8)
                    self.h = self.h.min(h);
                }
                new_point = true;
                if flow == Flow::Stop {
                    return Ending::Stopped;
                }
            } else {
                self.stats.rejected += 1;
                self.h = if e.is_finite() {
                    retry_step(h, e, rejected, stepper.embedded_order())
                } else {
                    0.1 * h
                };
                rejected = Some((h, e));
                if self.h < ctl.h_min {
                    return Ending::StepTooSmall;
                }
            }
        }
        Ending::Reached
    }
}

/// RMS over the controlled states of err_i / (rtol (scale_i + max|x_i|)), Hairer-Norsett-Wanner I, II.4.
fn error_norm<S: OdeSystem>(sys: &S, x: &[f64], x_new: &[f64], err: &[f64], rtol: f64) -> f64 {
    let nc = sys.controlled_dim();
    let mut sum = 0.0;
    for i in 0..nc {
        let sc = rtol * (sys.scale(i) + x[i].abs().max(x_new[i].abs()));
        let r = err[i] / sc;
        sum += r * r;
    }
    rms(sum, nc)
}

/// RMS of err_i / (rtol (floor_i + own_i max(largest_i, |x_new_i|, the same of its
/// partner))) ([`Measure`]).
fn measured_norm(m: &Measure, largest: &[f64], x_new: &[f64], err: &[f64], rtol: f64) -> f64 {
    let nc = m.controlled;
    let mut sum = 0.0;
    for i in 0..nc {
        let p = m.partner[i];
        let size = largest[i]
            .max(largest[p])
            .max(x_new[i].abs())
            .max(x_new[p].abs());
        let sc = rtol * (m.floor[i] + m.own[i] * size);
        let r = err[i] / sc;
        sum += r * r;
    }
    rms(sum, nc)
}

/// sqrt(sum / n), or infinity where that is not finite (a NaN error rejects the step).
fn rms(sum: f64, n: usize) -> f64 {
    let e = (sum / n as f64).sqrt();
    if e.is_finite() {
        e
    } else {
        f64::INFINITY
    }
}

/// The step to retry with after a rejection at (h, err). The classical controller assumes
/// err ~ h^(q+1), but where a component is stiff or rings faster than the step (a lightly
/// damped current loop, say), the error falls far slower until h nears that mode's time
/// scale: on the paper's case a design rejected 13 steps in a row there, shrinking h by 0.85
/// each time. From the second rejection on, the exponent is the one observed between the
/// last two attempts (at least 1/4; an error that did not fall gets the largest cut). On that
/// design (the most-rejecting of `benches/simulate.rs`'s 32) rejections went from 575 to 285.
/// Aiming the cut at an error of 0.7 instead of 0.9^(q+1) overshot (more accepted steps), and
/// Gustafsson's predictive controller on accepted steps took 5 % more steps over the 32.
fn retry_step(h: f64, err: f64, previous: Option<(f64, f64)>, order: f64) -> f64 {
    let Some((h0, e0)) = previous.filter(|&(h0, _)| h0 > h) else {
        return next_step(h, err, order, f64::INFINITY);
    };
    let observed = (e0 / err).ln() / (h0 / h).ln();
    // NaN (an error that did not move) takes the smallest exponent too
    let exponent = if observed.is_nan() {
        0.25
    } else {
        observed.clamp(0.25, order + 1.0)
    };
    h * (0.9 * err.powf(-1.0 / exponent)).clamp(0.2, 0.9)
}

/// The classical controller h_new = h * 0.9 * err^(-1/(q+1)), limited to [0.2, 5] h.
/// In the fast mode (ROS34PW2 under its error measure, session 12): a safety factor of 0.95
/// took 4.4 % fewer steps on a search's front and passed tests/sim_accuracy.rs, but put the
/// shipped UR10 design's f2 at 0.90 of its tolerance (0.78 at 0.9); 0.8 took 12 % more
/// steps (10 % position floor). Growth limits of 3 and 10 moved the steps by under 0.2 %,
/// and a cap on the first step after each breakpoint (1e-3 or 1e-4 s) added 1.0-1.5 %.
fn next_step(h: f64, err: f64, order: f64, h_max: f64) -> f64 {
    let fac = if err > 0.0 {
        0.9 * err.powf(-1.0 / (order + 1.0))
    } else {
        5.0
    };
    (h * fac.clamp(0.2, 5.0)).min(h_max)
}
