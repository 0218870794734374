//! Peaks between the accepted steps: the maxima of the peak-constrained quantities (53)-(56),
//! (64) on the integrator's interpolant rather than at its step points alone.
//!
//! The steps of the fast mode are long (a feasible design takes 70-300 over 8 s), so a peak
//! read at the step points alone comes out low by up to 0.4 %, as much as the whole error
//! budget of a margin. Several of the quantities are not states but algebraic functions of
//! the state, the time and the controller: |v_dq| through the PI law and the computed torque
//! (38)-(44), tau_a through the mechanism's acceleration (12). So the search does not fit the
//! quantities themselves; it evaluates the closed loop ([`OdeSystem::rhs`]) at interpolated
//! states and reads every signal there, as the model defines them.
//!
//! The interpolant is [`crate::sim::dense`]'s: on a ROS34PW2 step Hermite cubics for the slow
//! states and the cubic through the last accepted values for the stiff currents, on a RODASP
//! step that method's own continuous extension.
//!
//! Bracket and refine: a quantity whose value at a step point b is at least its value at the
//! point a before and above its value at the point c after has a maximum in [a, c]. The
//! parabola through the three samples locates it; when the parabola's top could reach the
//! running peak (its rise counted twice, for safety), the quantity is evaluated on the
//! interpolant at the parabola's vertex, and the parabola through the best sample and its
//! neighbours is refined until its prediction holds to `CONVERGED` (at most
//! `MAX_REFINEMENTS` evaluations). Maxima well below the running peak cost nothing: on a
//! ringing design the search evaluates only the few swings that set the peak.

use crate::sim::closed_loop::{ClosedLoop, EvaluationStore, Layout, Mechanics};
use crate::sim::dense::Dense;
use crate::sim::integrate::OdeSystem;
use crate::sim::metrics::{peaked, Peaks, PEAKED};

/// A refinement ends once the parabola predicts the value it then finds to this fraction.
const CONVERGED: f64 = 1e-6;
/// Evaluations of the closed loop per maximum, at most.
const MAX_REFINEMENTS: usize = 4;

/// The search's memory: the quantities at the last three accepted points a, b, c.
pub struct PeakSearch {
    layout: Layout,
    /// |quantity| per joint and kind (joint-major, [`PEAKED`] each) at a, b and c.
    at_a: Vec<f64>,
    at_b: Vec<f64>,
    at_c: Vec<f64>,
    x: Vec<f64>,
    dx: Vec<f64>,
    /// Closed-loop evaluations the search has made.
    pub evaluations: usize,
    /// Where the accepted point's evaluation waits while the search evaluates elsewhere
    /// (`set_aside` while it does): the stepper's Jacobian there reuses it.
    store: EvaluationStore,
    set_aside: bool,
}

impl PeakSearch {
    /// Starts at the run's initial point, whose signals `cl` holds.
    pub fn new<M: Mechanics>(cl: &ClosedLoop<M>, x0: &[f64]) -> Self {
        let l = cl.layout();
        let mut s = PeakSearch {
            layout: l,
            at_a: vec![0.0; PEAKED * l.n],
            at_b: vec![0.0; PEAKED * l.n],
            at_c: vec![0.0; PEAKED * l.n],
            x: vec![0.0; l.dim()],
            dx: vec![0.0; l.dim()],
            evaluations: 0,
            store: cl.evaluation_store(),
            set_aside: false,
        };
        quantities(cl, x0, &mut s.at_c);
        s
    }

    /// After an accepted step, with its end x1 pushed onto `dense` and `cl` still holding
    /// the signals there: records the peaks at x1 (`in_band` from t_e on), then looks for
    /// maxima in [a, c] around the step's start b and folds what it finds into `peaks`.
    /// `settling_time` is t_e, where the settling band begins.
    pub fn after_step<M: Mechanics>(
        &mut self,
        cl: &mut ClosedLoop<M>,
        dense: &Dense,
        x1: &[f64],
        peaks: &mut Peaks,
        in_band: bool,
        settling_time: f64,
    ) {
        std::mem::swap(&mut self.at_a, &mut self.at_b);
        std::mem::swap(&mut self.at_b, &mut self.at_c);
        // the quantities once, for the peaks and the search (computing them twice cost 0.8 %
        // of a run's instructions)
        let (l, sig) = (self.layout, cl.signals());
        for (k, chunk) in self.at_c.chunks_exact_mut(PEAKED).enumerate() {
            let q = peaked(sig, x1, l, k);
            peaks.record_joint(k, q, sig.e[k], in_band);
            for (o, v) in chunk.iter_mut().zip(q) {
                *o = v.abs();
            }
        }
        peaks.record_position(x1, l);
        let (Some(t_a), Some(t_b), Some(t_c)) =
            (dense.time_back(2), dense.time_back(1), dense.time_back(0))
        else {
            return;
        };
        for j in 0..self.at_b.len() {
            let (a, b, c) = (self.at_a[j], self.at_b[j], self.at_c[j]);
            if b >= a && b > c {
                self.refine(
                    cl,
                    dense,
                    [(t_a, a), (t_b, b), (t_c, c)],
                    j,
                    peaks,
                    settling_time,
                );
            }
        }
        if self.set_aside {
            cl.exchange_evaluation(&mut self.store);
            self.set_aside = false;
        }
    }

    /// Quantity j's maximum near b, on the interpolant over [a, c].
    fn refine<M: Mechanics>(
        &mut self,
        cl: &mut ClosedLoop<M>,
        dense: &Dense,
        samples: [(f64, f64); 3],
        j: usize,
        peaks: &mut Peaks,
        settling_time: f64,
    ) {
        let running = peak_of(peaks, j);
        // samples (t, value), kept sorted by t
        let mut pts = [(0.0, 0.0); 3 + MAX_REFINEMENTS];
        pts[..3].copy_from_slice(&samples);
        let mut len = 3;
        let mut best = 1;
        for round in 0..MAX_REFINEMENTS {
            if best == 0 || best == len - 1 {
                return;
            }
            let Some((t, predicted)) = vertex(pts[best - 1], pts[best], pts[best + 1]) else {
                return;
            };
            let top = pts[best].1;
            if round == 0 && top + 2.0 * (predicted - top) <= running {
                return;
            }
            let width = pts[best + 1].0 - pts[best - 1].0;
            if (t - pts[best].0).abs() <= 1e-9 * width {
                return;
            }
            let Some(value) = self.evaluate_at(cl, dense, t, j, peaks, settling_time) else {
                return;
            };
            let at = pts[..len].partition_point(|p| p.0 < t);
            pts.copy_within(at..len, at + 1);
            pts[at] = (t, value);
            len += 1;
            best = (0..len)
                .max_by(|&p, &q| pts[p].1.total_cmp(&pts[q].1))
                .unwrap_or(at);
            if (value - predicted).abs() <= CONVERGED * value.abs() {
                return;
            }
        }
    }

    /// Evaluates the closed loop on the interpolant at t in [a, c], records every peak there
    /// and returns quantity j's value (`None` where the closed loop is undefined).
    fn evaluate_at<M: Mechanics>(
        &mut self,
        cl: &mut ClosedLoop<M>,
        dense: &Dense,
        t: f64,
        j: usize,
        peaks: &mut Peaks,
        settling_time: f64,
    ) -> Option<f64> {
        dense.state_at(t, &mut self.x);
        self.evaluations += 1;
        if !self.set_aside {
            cl.exchange_evaluation(&mut self.store);
            self.set_aside = true;
        }
        if !cl.rhs(t, &self.x, &mut self.dx) {
            return None;
        }
        let l = self.layout;
        peaks.record(cl.signals(), &self.x, l, t >= settling_time * (1.0 - 1e-12));
        let (k, kind) = (j / PEAKED, j % PEAKED);
        Some(peaked(cl.signals(), &self.x, l, k)[kind].abs())
    }
}

/// |quantities| of every joint at x, from the signals `cl` holds for x.
fn quantities<M: Mechanics>(cl: &ClosedLoop<M>, x: &[f64], out: &mut [f64]) {
    let l = cl.layout();
    for (k, chunk) in out.chunks_exact_mut(PEAKED).enumerate() {
        for (o, q) in chunk.iter_mut().zip(peaked(cl.signals(), x, l, k)) {
            *o = q.abs();
        }
    }
}

/// The running peak of quantity j (joint-major, in [`peaked`]'s order).
fn peak_of(p: &Peaks, j: usize) -> f64 {
    let k = j / PEAKED;
    [
        p.torque[k],
        p.motor_speed[k],
        p.current[k],
        p.voltage[k],
        p.load_torque[k],
    ][j % PEAKED]
}

/// The top (t, value) of the parabola through three samples, when it opens downwards and its
/// top lies between the outer two.
fn vertex(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<(f64, f64)> {
    // Newton form p(t) = v_a + d1 (t - t_a) + c2 (t - t_a)(t - t_b)
    let d1 = (b.1 - a.1) / (b.0 - a.0);
    let d2 = (c.1 - b.1) / (c.0 - b.0);
    let c2 = (d2 - d1) / (c.0 - a.0);
    if !(c2 < 0.0) {
        return None;
    }
    let t = 0.5 * (a.0 + b.0) - d1 / (2.0 * c2);
    if !(t > a.0 && t < c.0) {
        return None;
    }
    let value = a.1 + d1 * (t - a.0) + c2 * (t - a.0) * (t - b.0);
    Some((t, value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_of_a_parabola_is_exact() {
        let p = |t: f64| 3.0 - 2.0 * (t - 0.37).powi(2);
        let (t, v) = vertex((0.0, p(0.0)), (0.3, p(0.3)), (1.1, p(1.1))).expect("a top");
        assert!((t - 0.37).abs() < 1e-14 && (v - 3.0).abs() < 1e-14);
        // a valley has no top
        assert!(vertex((0.0, 1.0), (1.0, 0.0), (2.0, 1.0)).is_none());
    }
}
