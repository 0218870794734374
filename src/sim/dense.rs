//! The state between accepted steps (dense output), for the peak search and the sampled
//! signals.
//!
//! ROS34PW2 comes with no dense output (Rang and Angermann 2005 give none), so the state is
//! interpolated from the accepted points, in two ways:
//! - the slow states (positions, speeds, PI integrators, quadratures) by the cubic Hermite
//!   polynomial through the values and derivatives at the two ends of the step
//!   ([`hermite`]): of the method's own order, its error O(h^4) like the step's;
//! - the stiff ones, the currents i_q and i_d, on a step longer than their loop's time
//!   constant L/(K_p + R), by the cubic through their values at the four nearest accepted
//!   points ([`lagrange`]), as a BDF code interpolates. Their derivative at a step point is
//!   no good for Hermite interpolation there: the method damps the current loops' fast
//!   modes over steps far longer, and f multiplies the step's own error in i by
//!   (K_p + R)/L. Hermite interpolation of the currents on every step, tried first, put a
//!   random design's peak current 3 % above the reference's (design 44 of
//!   `tests/sim_accuracy.rs`'s second sample); interpolating the values leaves its error at
//!   that of the step points. On steps that resolve the loop (the transients, where the step
//!   size grows fivefold a step and a stencil of past values is lopsided) the currents are
//!   Hermite-interpolated like the rest.
//!
//! The stencil never reaches across a breakpoint (the end of the reference motion, t_e),
//! where the reference's jerk jumps and so the currents' slope.

/// Cubic Hermite interpolation on [t0, t1] through (x0, f0) and (x1, f1), at t.
// The two ends of a step are its natural arguments; a struct for them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn hermite(
    t: f64,
    t0: f64,
    x0: &[f64],
    f0: &[f64],
    t1: f64,
    x1: &[f64],
    f1: &[f64],
    out: &mut [f64],
) {
    let h = t1 - t0;
    let s = if h > 0.0 { (t - t0) / h } else { 1.0 };
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    );
    for (i, o) in out.iter_mut().enumerate() {
        *o = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
    }
}

/// The continuous extension x(t0 + s h) = (1 - s) x0 + s (x1 + (1 - s) (K1 + s K2)) at s,
/// over the components of `k1` (the rest of `out` is left as it is).
pub fn extension(s: f64, x0: &[f64], x1: &[f64], k1: &[f64], k2: &[f64], out: &mut [f64]) {
    let r = 1.0 - s;
    for ((((o, a), b), c), d) in out.iter_mut().zip(x0).zip(x1).zip(k1).zip(k2) {
        *o = r * a + s * (b + r * (c + s * d));
    }
}

/// The Lagrange basis weights at t of distinct nodes (at most four).
pub fn lagrange(t: f64, nodes: &[f64], weights: &mut [f64]) {
    for (i, w) in weights.iter_mut().enumerate().take(nodes.len()) {
        *w = nodes
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, &tj)| (t - tj) / (nodes[i] - tj))
            .product();
    }
}

/// One accepted point.
#[derive(Debug, Clone)]
struct Point {
    t: f64,
    x: Vec<f64>,
    f: Vec<f64>,
    /// Which stretch between breakpoints the step that ended here belongs to.
    segment: usize,
    /// The stepper's continuous extension of the step that ended here, if it gave one.
    terms: [Vec<f64>; 2],
    has_terms: bool,
}

/// The last four accepted points and the interpolant over the last two steps.
#[derive(Debug, Clone)]
pub struct Dense {
    /// Components interpolated through values alone on steps longer than their time
    /// constant: (component, its rate in 1/s).
    stiff: Vec<(usize, f64)>,
    /// Oldest first; `len` of them are filled.
    points: Vec<Point>,
    len: usize,
    segment: usize,
}

impl Dense {
    /// Starts at (t0, x0) with f(t0, x0) = f0; `stiff` are the components whose derivative is
    /// not used on a step h with h * rate > 1.
    pub fn new(stiff: Vec<(usize, f64)>, t0: f64, x0: &[f64], f0: &[f64]) -> Self {
        let p = Point {
            t: t0,
            x: x0.to_vec(),
            f: f0.to_vec(),
            segment: 0,
            terms: [Vec::new(), Vec::new()],
            has_terms: false,
        };
        let mut points = vec![p; 4];
        points.rotate_right(1);
        Dense {
            stiff,
            points,
            len: 1,
            segment: 0,
        }
    }

    /// Appends the end of an accepted step; `from_breakpoint` when the step began at one.
    pub fn push(&mut self, from_breakpoint: bool, t1: f64, x1: &[f64], f1: &[f64]) {
        if from_breakpoint {
            self.segment += 1;
        }
        self.points.rotate_left(1);
        let p = &mut self.points[3];
        p.t = t1;
        p.x.copy_from_slice(x1);
        p.f.copy_from_slice(f1);
        p.segment = self.segment;
        p.has_terms = false;
        self.len = (self.len + 1).min(4);
    }

    /// The stepper's continuous extension (K1, K2 over the core states) of the step just
    /// pushed: that step is then interpolated by it.
    pub fn attach(&mut self, terms: [&[f64]; 2]) {
        let p = &mut self.points[3];
        for (own, k) in p.terms.iter_mut().zip(terms) {
            own.clear();
            own.extend_from_slice(k);
        }
        p.has_terms = true;
    }

    /// Time of the i-th point back from the newest (0 = the newest); `None` before the start.
    pub fn time_back(&self, i: usize) -> Option<f64> {
        (i < self.len).then(|| self.points[3 - i].t)
    }

    /// The state at t within the last two steps.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let first = 4 - self.len;
        // the step [points[e-1], points[e]] holding t
        let e = if self.len >= 3 && t < self.points[2].t {
            2
        } else {
            3
        };
        let (p0, p1) = (&self.points[e - 1], &self.points[e]);
        if p1.has_terms {
            // the method's own extension over the core states, Hermite over the quadratures
            let [k1, k2] = &p1.terms;
            let c = k1.len();
            let (x0, f0, x1, f1) = (&p0.x[c..], &p0.f[c..], &p1.x[c..], &p1.f[c..]);
            hermite(t, p0.t, x0, f0, p1.t, x1, f1, &mut out[c..]);
            let h = p1.t - p0.t;
            let s = if h > 0.0 { (t - p0.t) / h } else { 1.0 };
            extension(s, &p0.x, &p1.x, k1, k2, out);
            return;
        }
        hermite(t, p0.t, &p0.x, &p0.f, p1.t, &p1.x, &p1.f, out);
        // stencil: points of this step's stretch only, the step's ends and its neighbours
        let segment = p1.segment;
        let mut lo = e - 1;
        while lo > first && self.points[lo].segment == segment {
            lo -= 1;
        }
        let hi = if e < 3 && self.points[3].segment == segment {
            3
        } else {
            e
        };
        let h = p1.t - p0.t;
        // a neighbour much closer to the step's end than the step is long would make the
        // cubic through the values ill-conditioned (it fits a slope over a sliver): leave it
        let apart = |i: usize| self.points[i + 1].t - self.points[i].t >= 0.2 * h;
        let lo = (lo..e - 1)
            .rev()
            .take_while(|&i| apart(i))
            .last()
            .unwrap_or(e - 1);
        let hi = if hi > e && !apart(e) { e } else { hi };
        let mut nodes = [0.0; 4];
        let mut weights = [0.0; 4];
        let span = (lo.max(hi.saturating_sub(3)))..=hi;
        let count = span.clone().count();
        for (n, i) in nodes.iter_mut().zip(span.clone()) {
            *n = self.points[i].t;
        }
        lagrange(t, &nodes[..count], &mut weights[..count]);
        for &(c, _) in self.stiff.iter().filter(|(_, rate)| h * rate > 1.0) {
            out[c] = span
                .clone()
                .zip(&weights)
                .map(|(i, w)| w * self.points[i].x[c])
                .sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_a_cubic() {
        let x = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t + 3.0 * t * t * t;
        let f = |t: f64| -2.0 + t + 9.0 * t * t;
        let (t0, t1) = (0.2, 0.9);
        let mut out = [0.0];
        for t in [0.2, 0.35, 0.6, 0.9] {
            hermite(t, t0, &[x(t0)], &[f(t0)], t1, &[x(t1)], &[f(t1)], &mut out);
            assert!((out[0] - x(t)).abs() < 1e-13, "t={t}");
        }
    }

    /// Component 0 by Hermite, component 1 through values: both reproduce cubics, on
    /// unequal steps and whichever of the last two steps t is in; after a breakpoint the
    /// stencil holds only the points from it on (a straight line there is reproduced, the
    /// cubic before it is not used).
    #[test]
    fn dense_output_reproduces_cubics_and_respects_breakpoints() {
        let x = |t: f64| 0.3 + t - 2.0 * t * t + 0.7 * t * t * t;
        let f = |t: f64| 1.0 - 4.0 * t + 2.1 * t * t;
        let state = |t: f64| [x(t), x(t)];
        let slope = |t: f64| [f(t), 1e9];
        let mut d = Dense::new(vec![(1, 1e3)], 0.0, &state(0.0), &slope(0.0));
        for t in [0.1, 0.35, 0.5, 1.2] {
            d.push(false, t, &state(t), &slope(t));
        }
        let mut out = [0.0; 2];
        for t in [0.36, 0.45, 0.5, 0.8, 1.19] {
            d.state_at(t, &mut out);
            assert!((out[0] - x(t)).abs() < 1e-12, "hermite t={t}");
            assert!((out[1] - x(t)).abs() < 1e-12, "values t={t}");
        }
        // a kink at 1.2: a line from there on
        let line = |t: f64| [x(1.2) + 5.0 * (t - 1.2); 2];
        d.push(true, 1.5, &line(1.5), &[5.0, 1e9]);
        d.state_at(1.3, &mut out);
        assert!((out[1] - line(1.3)[1]).abs() < 1e-12);
    }

    #[test]
    fn lagrange_weights_sum_to_one() {
        let mut w = [0.0; 4];
        lagrange(0.37, &[0.0, 0.2, 0.5, 1.1], &mut w);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }
}
