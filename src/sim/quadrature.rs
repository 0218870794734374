//! The fast integrator's quadratures (the running integrals of the RMS constraints, f1, f2
//! and the energies) summed from the integrands at the accepted points, not from the
//! Rosenbrock stages.
//!
//! Why: the stages of a Rosenbrock method are only first-order accurate in their stiff
//! components (Hairer & Wanner, Solving ODEs II, §IV.15, order reduction), and the method
//! makes up for it in the states, not in a nonlinear function of them. The integrands here are
//! squares of stiff signals: v_q = K_p (I_q* - i_q) + K_i z_q is a large gain times a small
//! difference of a stiff current and its reference, so a stage that is off by δ in that
//! difference adds (K_p δ)^2 to v_q^2, and the quadrature's Jacobian row (which makes the
//! linear part exact) cannot take it out. On the six-axis example's base joint (K_p = 61 V/A,
//! L_q = 0.135 mH, a speed loop K_2 = 354 1/s) the stages put |v_dq| near 30 V while the
//! accepted points held 0.7 V: each 1 ms step added about 1 V^2 s to ∫|v_dq|^2 instead of
//! 5e-4, and the RMS voltage came out 20.5 V against the reference's 5.99 V. Both the
//! order-3 and the embedded order-2 solutions carry the same excess, so the error estimate
//! did not see it.
//!
//! The accepted points are accurate (step-size control holds the states there), and the
//! integrands are evaluated there exactly, as the model defines them. Over each step
//! [t0, t1] the integrand is the cubic through its values at the last four accepted points
//! of the same stretch between breakpoints (fewer at a stretch's start: a straight line on
//! its first step), integrated exactly: a variable-step Adams-Moulton rule of order 4, one
//! more than the method's. It costs no evaluation of the closed loop.

use crate::sim::dense::lagrange;

/// Two-point Gauss-Legendre nodes on [-1, 1]: exact for the cubic.
const GAUSS: [f64; 2] = [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8];

/// The integrands at the last accepted points of the current stretch.
pub struct PointQuadrature {
    /// First component integrated (the quadratures are the components from here on).
    first: usize,
    /// Oldest first; `len` of them are filled.
    times: [f64; 4],
    values: [Vec<f64>; 4],
    len: usize,
}

impl PointQuadrature {
    /// Integrands of the components from `first` on, `dim` in all.
    pub fn new(first: usize, dim: usize) -> Self {
        let n = dim - first;
        PointQuadrature {
            first,
            times: [0.0; 4],
            values: std::array::from_fn(|_| vec![0.0; n]),
            len: 0,
        }
    }

    /// Starts a stretch at t with f(t, x) = f (after a breakpoint the integrands may jump or
    /// kink, so nothing before it is used).
    pub fn restart(&mut self, t: f64, f: &[f64]) {
        self.len = 0;
        self.append(t, f);
    }

    fn append(&mut self, t: f64, f: &[f64]) {
        if self.len == 4 {
            self.times.rotate_left(1);
            self.values.rotate_left(1);
            self.len = 3;
        }
        self.times[self.len] = t;
        self.values[self.len].copy_from_slice(&f[self.first..]);
        self.len += 1;
    }

    /// Accepts the step to (t1, f1): writes the quadratures at t1 into `x1`, from their
    /// values `x0` at the step's start.
    pub fn step(&mut self, x0: &[f64], t1: f64, f1: &[f64], x1: &mut [f64]) {
        let t0 = self.times[self.len - 1];
        self.append(t1, f1);
        let w = integral_weights(t0, t1, &self.times[..self.len]);
        let first = self.first;
        for (i, x) in x1[first..].iter_mut().enumerate() {
            let sum: f64 = (0..self.len).map(|j| w[j] * self.values[j][i]).sum();
            *x = x0[first + i] + sum;
        }
    }
}

/// The integrals over [t0, t1] of the Lagrange basis polynomials of `nodes` (at most four),
/// by two-point Gauss-Legendre, exact for them.
fn integral_weights(t0: f64, t1: f64, nodes: &[f64]) -> [f64; 4] {
    let (h, mid) = (t1 - t0, 0.5 * (t0 + t1));
    let mut weights = [0.0; 4];
    let mut at = [0.0; 4];
    for g in GAUSS {
        lagrange(mid + 0.5 * h * g, nodes, &mut at[..nodes.len()]);
        for (w, a) in weights.iter_mut().zip(&at) {
            *w += 0.5 * h * a;
        }
    }
    weights
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On unequal steps the rule integrates a cubic exactly once it has four points, a line
    /// from the first step on.
    #[test]
    fn the_rule_integrates_cubics_exactly() {
        let g = |t: f64| 2.0 - t + 3.0 * t * t - 1.5 * t * t * t;
        let integral = |t: f64| 2.0 * t - 0.5 * t * t + t * t * t - 0.375 * t.powi(4);
        let mut q = PointQuadrature::new(1, 2);
        q.restart(0.0, &[9.0, g(0.0)]);
        let mut x = [0.0, 0.0];
        let mut t0 = 0.0;
        for (k, t1) in [0.1, 0.25, 0.3, 0.7, 1.6].into_iter().enumerate() {
            let mut x1 = [0.0; 2];
            q.step(&x, t1, &[9.0, g(t1)], &mut x1);
            let exact = integral(t1) - integral(t0);
            let got = x1[1] - x[1];
            if k >= 2 {
                assert!((got - exact).abs() < 1e-13, "step {k}: {got} vs {exact}");
            }
            x = x1;
            t0 = t1;
        }
        // a line is exact from the first step
        let mut q = PointQuadrature::new(0, 1);
        q.restart(1.0, &[3.0]);
        let mut x1 = [0.0];
        q.step(&[0.5], 1.5, &[4.0], &mut x1);
        assert!((x1[0] - (0.5 + 0.5 * 3.5)).abs() < 1e-15);
    }
}
