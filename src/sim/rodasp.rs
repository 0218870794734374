//! A selectable fast integrator: RODASP, a 6-stage Rosenbrock method of order 4 with an
//! embedded order-3 solution (G. Steinebach, "Order-reduction of ROW-methods for DAEs and
//! method of lines applications", Preprint 1741, FB Mathematik, TH Darmstadt, 1995). It has
//! the structure and gamma = 1/4 of Hairer & Wanner's RODAS4 (Solving Ordinary Differential
//! Equations II, 2nd ed., Springer 1996, §VI.4, and their code `rodas.f`), with coefficients
//! chosen so that the Prothero-Robinson problem y' = lambda (y - phi(t)) + phi'(t) is solved
//! without order reduction for any h lambda; the digits below are as published, in Hairer &
//! Wanner's alpha_ij and beta_ij = alpha_ij + gamma_ij. `simulation.method = "rodasp"`
//! selects it; ROS34PW2 ([`crate::sim::rosenbrock`]) stays the default.
//!
//! Why this method:
//! - like ROS34PW2 it is L-stable and stiffly accurate, so the current loops' fast modes are
//!   damped at any step size, and linearly implicit: one factorization of (I/(gamma h) - J)
//!   per step by the same block elimination ([`crate::sim::step_matrix`]), six solves
//!   instead of four, five new right-hand sides instead of three;
//! - its embedded solution is of order 3, so the step size follows err^(1/4): fewer, longer
//!   steps at the same tolerance, which the peak search between the steps
//!   ([`crate::sim::peak_search`]) makes usable;
//! - a current loop tracking its reference is a Prothero-Robinson problem with lambda =
//!   -(K_p + R)/L. RODAS4 itself is order-reduced there: on the unit test's stiff component
//!   (lambda = -1e4) its error fell only as h (2e-7 to 2e-8 from h = 0.1 to 0.0125), RODASP's
//!   as h^3 or faster (2e-10 to 3e-13);
//! - but neither is a W-method: orders 2 and up hold only with the exact Jacobian and df/dt
//!   (the unit test: order 1 with J off by 10 %). The 4-stage methods that tolerate an
//!   approximate J (ROS34PW3, order 3 as a W-method and not L-stable; ROS4) took 1.4-2.8x
//!   ROS34PW2's steps in an earlier round (README, Speed). So the closed loop takes the
//!   mechanism's terms of J again after a fifth of the moves that ROS34PW2 keeps them over
//!   ([`SLOPE_REFRESH`]): with the usual moves two ringing designs of `benches/simulate.rs`'s
//!   32 took 2.5x ROS34PW2's steps (4,346 and 4,362 against 1,737 and 1,652), with a fifth
//!   986 and 977; all 32 took 14,631 and 6,412 steps against ROS34PW2's 12,379 (a
//!   twenty-fifth: 6,369). It now takes them again after a twentieth, for its interpolant (see
//!   below). And it needs df/dt at each new point: f depends on t through the reference
//!   alone, and the closed loop gives that derivative in closed form ([`TimeDependent`]),
//!   except where the reference stands still within every piece (the paper's step
//!   reference), where it is zero. A forward difference of f there, as `rodas.f` takes when
//!   none is supplied, cost one more right-hand side a step: on the first five designs of
//!   `tests/six_axis_instructions.rs` 709.0 M instructions against 669.1 M (-5.6 %, 2,271
//!   and 2,261 steps, callgrind).
//!
//! Implemented in the transformed variables u_i = sum_j gamma_ij k_j of Hairer & Wanner II,
//! §IV.7 (7.24)-(7.25), as ROS34PW2 is: (I/(gamma h) - J) u_i = f(t + alpha_i h, x +
//! sum_j a'_ij u_j) + sum_j (c'_ij / h) u_j + gamma_i h df/dt, x_new = x + sum_i m_i u_i,
//! with A' = A Gamma^-1, C' = -Gamma^-1 (below the diagonal), m = b Gamma^-1 and gamma_i
//! Gamma's row sums.
//!
//! The quadratures are treated as ROS34PW2 treats them (see there): their rows of W are
//! I/(gamma h) - G with G their Jacobian over the core states, so each stage costs
//! u = gamma h (rhs + G u_core) and no solve, and their values are replaced by the rule on
//! the accepted points ([`crate::sim::quadrature`]): a Rosenbrock method's stages are as
//! inaccurate in the stiff components whatever its order.
//!
//! RODASP has a dense output of order 3 (Steinebach's coefficients, [`H`]), built from the
//! stages, which the peak search and the sampled signals read on its steps
//! ([`crate::sim::dense`]). Before it, both methods shared ROS34PW2's interpolant (a Hermite
//! cubic, and a cubic through the last accepted values for the stiff currents), which does not
//! follow this method's long steps: a sampled i_q was 2.1 % of its peak off the reference
//! (tolerance 0.5 %), at t = 0.106 s. With its own, 0.19 % at most.
//!
//! That interpolant is what the peak search reads, and its error between the step points is
//! not controlled: under the fast mode's 10 % position floor (`crate::sim::fast_measure`),
//! with a fifth of the moves and [`RTOL_SCALE`] 0.5, the ignored test's random UR10 design 2
//! had its joint-2 peak |v_dq| (3.8275 V, at t = 0.68 s in the move) 3.5e-3 high, against
//! 2e-3. Against the reference the fast |v_dq| was right at every step point and bulged up
//! to 0.017 V in the middle of each 22 ms step: v = K_p (i* - i) + K_I z is a small
//! difference of large terms, and K_p multiplies the interpolant's error in i_q (3e-4 A of
//! 9.5 A, three times the step's tolerance) against i*. With steps capped at 10 ms the bulges
//! alternated, 0.013 V on every other step and 0.001 V between: the steps whose mechanism
//! terms of J were kept. RODASP is not a W-method, and its continuous extension, built from
//! the stages, loses its order with a stale J as the step does, but no error estimate sees
//! it. With those terms fresh at every step the large bulges went, and what is left is the
//! extension's own O(h^4) error, which the tolerance sets. Hence [`SLOPE_REFRESH`] 0.05 and
//! [`RTOL_SCALE`] 0.3 (against the reference runs of the ignored test's six designs and
//! `tests/sim_accuracy.rs`'s 27 and 48 paper designs: worst peaks 1.29e-3, 2.4e-5 and
//! 3.5e-4, tolerances 2e-3, 5e-4, 5e-4; the whole of it passes). A RODASP-only position floor was no cure (1 %:
//! 1.7e-3; 3 %: 8.9e-4; 5 %: 3.4e-3), and neither tolerance nor refresh alone held with a
//! margin: the error moves with where the step points fall (refresh 0.05 passes the UR10
//! designs at 0.4 and 0.3 of the tolerance, 2.1e-3 at 0.35; at 0.4 a paper design's RMS
//! current margin broke, 6.2e-3 against 5e-3).
//!
//! What it costs against ROS34PW2 (callgrind, budgeted as the search evaluates; README, Fast
//! mode): 21 % fewer instructions on eight UR10 bench designs (1,541.9 M against 1,962.3 M),
//! 74 % fewer on the shipped UR10 design, 2.7 % fewer on the paper's search front (17,818
//! steps against 29,998, each 1.64 times as costly), 6.4 % more on ur10-pick-place's design
//! and 4.9 % more on the paper's random designs. The paper keeps ROS34PW2.

// The tableau keeps the digits as published.
#![allow(clippy::excessive_precision)]

use crate::sim::integrate::{StepMatrix, Stepper, StiffSystem};
use crate::sim::rosenbrock::{combine, Linearized};

/// The closed loop's mechanism terms are taken again after this fraction of the moves that
/// ROS34PW2 keeps them over ([`crate::sim::slopes`]): a fifth was enough for the steps, a
/// twentieth keeps the continuous extension accurate too (module docs).
pub const SLOPE_REFRESH: f64 = 0.05;

/// RODASP keeps the position floor it was checked under, 10 % of the travel: at ROS34PW2's
/// 20 % ([`crate::sim`]'s `POSITION_FLOOR`) a paper design's settling margin (design 0 of
/// `tests/sim_accuracy.rs`'s 27, joint 1: -5.715 against the reference's -5.749) came out
/// 0.59 % off, against the 0.5 % allowed.
pub const POSITION_FLOOR: f64 = 0.1;

/// RODASP measures its steps at this fraction of the fast mode's tolerance. At the same one
/// as ROS34PW2 the wrist's reducer torque peak of the shipped UR10 design (0.0114 N m, 2e-4
/// of its rating) came out 2.6e-3 off the reference, against the 2e-3 that
/// `tests/sim_accuracy.rs` holds the six-axis peaks to; the error is the step points' own
/// (it falls with the tolerance: 1.3e-3 at 2/3 of it, 1.0e-3 at 1/2, 2e-5 at 1/10), not the
/// interpolant's. At 1/2 the UR10 design took 895 steps instead of 745 (ROS34PW2: 6,078).
/// Under the 10 % position floor the interpolant's error between the step points wants 3/10
/// with [`SLOPE_REFRESH`]'s twentieth (module docs): the shipped design then takes 1,018
/// steps (ROS34PW2: 6,084), its worst peak 1.1e-3 off.
pub const RTOL_SCALE: f64 = 0.3;

const S: usize = 6;
const GAMMA: f64 = 0.25;
/// alpha_ij (Steinebach 1995; Hairer & Wanner's notation, II §IV.7 (7.4)).
const ALPHA: [[f64; S]; S] = [
    [0.0; S],
    [0.75, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        8.6120400814152190e-2,
        0.1238795991858478,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.7749345355073236,
        0.1492651549508680,
        -0.2941996904581916,
        0.0,
        0.0,
        0.0,
    ],
    [
        5.308746682646142,
        1.330892140037269,
        -5.374137811655562,
        -0.2655010110278497,
        0.0,
        0.0,
    ],
    [
        -1.764437648774483,
        -0.4747565572063027,
        2.369691846915802,
        0.6195023590649829,
        0.25,
        0.0,
    ],
];
/// beta_ij = alpha_ij + gamma_ij below the diagonal, as published (gamma_ii = GAMMA).
const BETA: [[f64; S]; S] = [
    [0.0; S],
    [0.0; S],
    [-0.049392, -0.014112, 0.0, 0.0, 0.0, 0.0],
    [
        -0.4820494693877561,
        -0.1008795555555556,
        0.9267290249433117,
        0.0,
        0.0,
        0.0,
    ],
    [
        -1.764437648774483,
        -0.4747565572063027,
        2.369691846915802,
        0.6195023590649829,
        0.0,
        0.0,
    ],
    [
        -8.0368370789113464e-2,
        -5.6490613592447572e-2,
        0.4882856300427991,
        0.5057162114816189,
        -0.1071428571428569,
        0.0,
    ],
];
/// b_i: stiffly accurate, b_i = beta_6i and b_6 = gamma.
const B: [f64; S] = [
    -8.0368370789113464e-2,
    -5.6490613592447572e-2,
    0.4882856300427991,
    0.5057162114816189,
    -0.1071428571428569,
    GAMMA,
];
/// The embedded order-3 solution, the sixth stage's point: b^_i = alpha_6i = beta_5i.
const B_HAT: [f64; S] = [
    -1.764437648774483,
    -0.4747565572063027,
    2.369691846915802,
    0.6195023590649829,
    GAMMA,
    0.0,
];

/// The continuous extension of order 3 (Steinebach 1995), in the transformed variables u_i:
/// K1 = sum_i H[0][i] u_i, K2 = sum_i H[1][i] u_i, and on the step
/// x(t0 + s h) = (1 - s) x0 + s (x1 + (1 - s) (K1 + s K2)). Digits as in `Rodas4PTableau`
/// of OrdinaryDiffEq.jl (lib/OrdinaryDiffEqRosenbrock/src/rosenbrock_tableaus.jl, its `H`),
/// whose A and C are this tableau's a'_ij and c'_ij (checked in the tests).
const H: [[f64; S]; 2] = [
    [
        25.09876703708589,
        11.62013104361867,
        28.49148307714626,
        -5.664021568594133,
        0.0,
        0.0,
    ],
    [
        1.638054557396973,
        -0.7373619806678748,
        8.477918219238990,
        15.99253148779520,
        -1.882352941176471,
        0.0,
    ],
];

/// The tableau in the transformed variables, with Gamma's row sums gamma_i (the factors of
/// h df/dt) and the error weights m - m^.
struct Transformed {
    a: [[f64; S]; S],
    c: [[f64; S]; S],
    alpha: [f64; S],
    gamma: [f64; S],
    m: [f64; S],
    e: [f64; S],
}

/// Gamma with its diagonal: gamma_ij = beta_ij - alpha_ij below it.
fn gamma_matrix() -> [[f64; S]; S] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| match j.cmp(&i) {
            std::cmp::Ordering::Less => BETA[i][j] - ALPHA[i][j],
            std::cmp::Ordering::Equal => GAMMA,
            std::cmp::Ordering::Greater => 0.0,
        })
    })
}

// The index form mirrors the matrix formulas of the module docs.
#[allow(clippy::needless_range_loop)]
fn transform() -> Transformed {
    let gam = gamma_matrix();
    // Gamma is lower triangular: invert by forward substitution
    let mut inv = [[0.0; S]; S];
    for col in 0..S {
        for i in 0..S {
            let mut s = if i == col { 1.0 } else { 0.0 };
            for k in 0..i {
                s -= gam[i][k] * inv[k][col];
            }
            inv[i][col] = s / gam[i][i];
        }
    }
    let times_inv = |row: &[f64; S]| -> [f64; S] {
        std::array::from_fn(|j| (0..S).map(|k| row[k] * inv[k][j]).sum())
    };
    let m = times_inv(&B);
    let m_hat = times_inv(&B_HAT);
    Transformed {
        a: std::array::from_fn(|i| times_inv(&ALPHA[i])),
        c: std::array::from_fn(|i| std::array::from_fn(|j| if j < i { -inv[i][j] } else { 0.0 })),
        alpha: std::array::from_fn(|i| ALPHA[i].iter().sum()),
        gamma: std::array::from_fn(|i| gam[i].iter().sum()),
        m,
        e: std::array::from_fn(|i| m[i] - m_hat[i]),
    }
}

/// A system that gives its partial derivative in t, which RODASP's order needs (it is not a
/// W-method, see the module docs).
pub trait TimeDependent: StiffSystem {
    /// Writes df/dt at (t, x) into `out` (the core states; the quadratures' entries may be
    /// left at zero: they are summed from the points). Called right after
    /// [`StiffSystem::jacobian`] at the same point. Returns false when f is undefined there.
    fn time_derivative(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> bool;
}

/// RODASP with its work buffers.
pub struct Rodasp<W> {
    tab: Transformed,
    lin: Linearized<W>,
    u: Vec<Vec<f64>>,
    stage: Vec<f64>,
    /// df/dt at the current point ([`TimeDependent`]); `None` when f does not depend on t
    /// between the breakpoints.
    dfdt: Option<Vec<f64>>,
    /// The continuous extension's K1 and K2 of the last step, over the core states.
    terms: [Vec<f64>; 2],
}

impl<W: StepMatrix> Rodasp<W> {
    /// `time_dependent`: whether f depends on t between breakpoints, so that df/dt is needed.
    pub fn new<Sys: StiffSystem<StepMatrix = W>>(sys: &Sys, time_dependent: bool) -> Self {
        let dim = sys.dim();
        Rodasp {
            tab: transform(),
            lin: Linearized::new(sys),
            u: vec![vec![0.0; dim]; S],
            stage: vec![0.0; dim],
            dfdt: time_dependent.then(|| vec![0.0; dim]),
            terms: std::array::from_fn(|_| vec![0.0; sys.core_dim()]),
        }
    }

    /// J and df/dt at a new point (t, x). J first: df/dt reads the evaluation it leaves.
    /// Returns false when f is undefined at the point.
    fn linearize<Sys: TimeDependent<StepMatrix = W>>(
        &mut self,
        sys: &mut Sys,
        t: f64,
        x: &[f64],
    ) -> bool {
        self.lin.jacobian(sys, t, x);
        match self.dfdt.as_mut() {
            Some(dfdt) => sys.time_derivative(t, x, dfdt),
            None => true,
        }
    }
}

impl<Sys: TimeDependent> Stepper<Sys> for Rodasp<Sys::StepMatrix> {
    fn embedded_order(&self) -> f64 {
        3.0
    }

    /// Its stages are first-order in the stiff currents, like ROS34PW2's.
    fn quadratures_from_points(&self) -> bool {
        true
    }

    fn step(
        &mut self,
        sys: &mut Sys,
        t: f64,
        h: f64,
        x: &[f64],
        fx: &[f64],
        new_point: bool,
        x_new: &mut [f64],
        err: &mut [f64],
    ) -> bool {
        let nc = sys.core_dim();
        if new_point && !self.linearize(sys, t, x) {
            return false;
        }
        if !self.lin.factor(h, GAMMA) {
            return false;
        }
        for i in 0..S {
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0];
            // right-hand side of stage i, its sum_j (c_ij / h) u_j and h d_i df/dt
            if i == 0 {
                ui.copy_from_slice(fx);
            } else {
                // only the core: f never reads the quadratures (`OdeSystem`)
                let a = self.tab.a[i];
                combine(&mut self.stage[..nc], Some(&x[..nc]), &a[..i], done);
                if !sys.rhs(t + self.tab.alpha[i] * h, &self.stage, ui) {
                    return false;
                }
                let c = self.tab.c[i].map(|c| c / h);
                combine(ui, None, &c[..i], done);
            }
            let hd = h * self.tab.gamma[i];
            if let (Some(dfdt), true) = (&self.dfdt, hd != 0.0) {
                ui.iter_mut().zip(dfdt).for_each(|(u, d)| *u += hd * d);
            }
            self.lin.solve_stage(ui, nc, GAMMA * h);
        }
        combine(x_new, Some(x), &self.tab.m, &self.u);
        err.fill(0.0);
        combine(err, None, &self.tab.e, &self.u);
        true
    }

    /// Formed on accepted steps only, from the stages the step leaves behind.
    fn dense_terms(&mut self) -> Option<[&[f64]; 2]> {
        for (k, h) in self.terms.iter_mut().zip(&H) {
            k.fill(0.0);
            combine(k, None, h, &self.u);
        }
        Some([&self.terms[0], &self.terms[1]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::integrate::OdeSystem;
    use crate::sim::linalg::{lu_factor, lu_solve};

    /// A dense step matrix for the small test systems.
    struct Dense {
        n: usize,
        lu: Vec<f64>,
        piv: Vec<usize>,
    }

    impl StepMatrix for Dense {
        fn factor(&mut self, c: f64, jac: &[f64]) -> bool {
            let n = self.n;
            for (k, v) in self.lu.iter_mut().enumerate() {
                *v = -jac[k] + if k / n == k % n { c } else { 0.0 };
            }
            lu_factor(&mut self.lu, n, &mut self.piv)
        }

        fn solve(&mut self, b: &mut [f64]) {
            lu_solve(&self.lu, self.n, &self.piv, b)
        }
    }

    /// x' = A x + g(t), linear with an exact solution: a damped oscillator (omega = 3,
    /// damping 0.4) driven by cos(2t), and a stiff Prothero-Robinson component
    /// y' = lambda (y - sin t) + cos t with lambda = -1e4 (solution sin t from y(0) = 0),
    /// so that df/dt matters; `jac_error` perturbs J (a W-method would not mind).
    struct Linear {
        jac_error: f64,
    }

    const LAMBDA: f64 = -1e4;
    const OSC: [[f64; 2]; 2] = [[0.0, 1.0], [-9.0, -0.4]];

    impl OdeSystem for Linear {
        fn dim(&self) -> usize {
            3
        }
        fn core_dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool {
            dx[0] = OSC[0][0] * x[0] + OSC[0][1] * x[1];
            dx[1] = OSC[1][0] * x[0] + OSC[1][1] * x[1] + (2.0 * t).cos();
            dx[2] = LAMBDA * (x[2] - t.sin()) + t.cos();
            true
        }
        fn scale(&self, _: usize) -> f64 {
            1.0
        }
    }

    impl StiffSystem for Linear {
        type StepMatrix = Dense;
        fn jacobian(&mut self, _: f64, _: &[f64], jac: &mut [f64]) {
            jac.fill(0.0);
            for i in 0..2 {
                for k in 0..2 {
                    jac[i * 3 + k] = OSC[i][k] * (1.0 + self.jac_error);
                }
            }
            jac[8] = LAMBDA;
        }
        fn step_matrix(&self) -> Dense {
            Dense {
                n: 3,
                lu: vec![0.0; 9],
                piv: vec![0; 3],
            }
        }
        fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
            (0..3).flat_map(|i| (0..3).map(move |k| (i, k))).collect()
        }
    }

    impl TimeDependent for Linear {
        fn time_derivative(&mut self, t: f64, _: &[f64], out: &mut [f64]) -> bool {
            out[0] = 0.0;
            out[1] = -2.0 * (2.0 * t).sin();
            out[2] = -LAMBDA * t.cos() - t.sin();
            true
        }
    }

    /// The oscillator's solution from (1, 0) at t = 0, by its exact linear algebra: the
    /// homogeneous part plus the particular a cos 2t + b sin 2t.
    fn oscillator(t: f64) -> [f64; 2] {
        // particular: (9 - 4) a + 0.8 b = 1, (9 - 4) b - 0.8 a = 0
        let det = 25.0 + 0.64;
        let (a, b) = (5.0 / det, 0.8 / det);
        let (sigma, omega) = (-0.2, (9.0f64 - 0.04).sqrt());
        // homogeneous e^(sigma t) (p cos wt + q sin wt) with x(0) = 1 - a, x'(0) = -2b
        let p = 1.0 - a;
        let q = (-2.0 * b - sigma * p) / omega;
        let (s, c) = (omega * t).sin_cos();
        let e = (sigma * t).exp();
        let x = e * (p * c + q * s) + a * (2.0 * t).cos() + b * (2.0 * t).sin();
        let v = e * ((sigma * p + omega * q) * c + (sigma * q - omega * p) * s)
            - 2.0 * a * (2.0 * t).sin()
            + 2.0 * b * (2.0 * t).cos();
        [x, v]
    }

    /// The largest error at t = 1 after `n` equal steps, and the largest error estimate.
    fn run(n: usize, jac_error: f64) -> (f64, f64) {
        let mut sys = Linear { jac_error };
        let mut st = Rodasp::new(&sys, true);
        let h = 1.0 / n as f64;
        let mut x = vec![1.0, 0.0, 0.0];
        let (mut fx, mut x_new, mut err) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        let mut estimate = 0.0_f64;
        for k in 0..n {
            let t = k as f64 * h;
            sys.rhs(t, &x, &mut fx);
            assert!(st.step(&mut sys, t, h, &x, &fx, true, &mut x_new, &mut err));
            estimate = estimate.max(err.iter().fold(0.0, |m, e| m.max(e.abs())));
            std::mem::swap(&mut x, &mut x_new);
        }
        let want = oscillator(1.0);
        eprintln!(
            "n={n} osc {:.3e} {:.3e} stiff {:.3e}",
            x[0] - want[0],
            x[1] - want[1],
            x[2] - 1.0f64.sin()
        );
        let e = (x[0] - want[0])
            .abs()
            .max((x[1] - want[1]).abs())
            .max((x[2] - 1.0f64.sin()).abs());
        (e, estimate)
    }

    /// The observed orders between successive halvings of h.
    fn orders(jac_error: f64) -> Vec<f64> {
        let errors: Vec<f64> = [10, 20, 40, 80]
            .iter()
            .map(|&n| run(n, jac_error).0)
            .collect();
        errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
    }

    #[test]
    fn converges_at_order_four_with_the_exact_jacobian() {
        let p = orders(0.0);
        eprintln!("observed orders {p:?}");
        assert!(p.iter().all(|p| (3.7..4.5).contains(p)), "orders {p:?}");
    }

    /// ... and the embedded solution's difference, the error estimate, is O(h^4) locally.
    #[test]
    fn the_error_estimate_falls_as_h_to_the_fourth() {
        let (e20, e40) = (run(20, 0.0).1, run(40, 0.0).1);
        let p = (e20 / e40).log2();
        assert!((3.5..4.6).contains(&p), "estimate order {p}");
    }

    /// Not a W-method: with J off by 10 % in the slow block the order falls (to about 2),
    /// which is why the closed loop's kept mechanism terms cost it steps.
    #[test]
    fn an_approximate_jacobian_costs_it_order() {
        let p = orders(0.1);
        eprintln!("observed orders with J off by 10 %: {p:?}");
        assert!(p.iter().all(|p| *p < 3.0), "orders {p:?}");
    }

    /// The tableau is OrdinaryDiffEq.jl's `Rodas4PTableau` (the source of [`H`]): its A and C
    /// (transformed variables, as here) and its c and d (our alpha_i and gamma_i).
    #[test]
    fn the_tableau_is_the_one_the_dense_output_was_built_for() {
        let a: [[f64; 5]; 5] = [
            [3.0, 0.0, 0.0, 0.0, 0.0],
            [1.831036793486759, 0.4955183967433795, 0.0, 0.0, 0.0],
            [
                2.304376582692669,
                -0.05249275245743001,
                -1.176798761832782,
                0.0,
                0.0,
            ],
            [
                -7.170454962423024,
                -4.741636671481785,
                -16.31002631330971,
                -1.062004044111401,
                0.0,
            ],
            [
                -7.170454962423024,
                -4.741636671481785,
                -16.31002631330971,
                -1.062004044111401,
                1.0,
            ],
        ];
        let c: [[f64; 5]; 5] = [
            [-12.0, 0.0, 0.0, 0.0, 0.0],
            [-8.791795173947035, -2.207865586973518, 0.0, 0.0, 0.0],
            [
                10.81793056857153,
                6.780270611428266,
                19.53485944642410,
                0.0,
                0.0,
            ],
            [
                34.19095006749676,
                15.49671153725963,
                54.74760875964130,
                14.16005392148534,
                0.0,
            ],
            [
                34.62605830930532,
                15.30084976114473,
                56.99955578662667,
                18.40807009793095,
                -5.714285714285717,
            ],
        ];
        let t = transform();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-10 * (1.0 + y.abs());
        for i in 1..S {
            for j in 0..i {
                assert!(
                    close(t.a[i][j], a[i - 1][j]),
                    "a'[{i}][{j}] = {}",
                    t.a[i][j]
                );
                assert!(
                    close(t.c[i][j], c[i - 1][j]),
                    "c'[{i}][{j}] = {}",
                    t.c[i][j]
                );
            }
        }
        let (alpha, gamma) = (
            [0.0, 0.75, 0.21, 0.63, 1.0, 1.0],
            [0.25, -0.5, -0.023504, -0.0362, 0.0, 0.0],
        );
        for i in 0..S {
            assert!(
                close(t.alpha[i], alpha[i]) && close(t.gamma[i], gamma[i]),
                "row {i}"
            );
        }
    }

    /// One step of size h from the exact state at t0; the continuous extension's largest
    /// error at s = 0.3 and 0.7 in the oscillator and in the stiff component, and the values at
    /// both ends against the step's own.
    fn one_step_dense(t0: f64, h: f64) -> ([f64; 2], [f64; 2]) {
        let mut sys = Linear { jac_error: 0.0 };
        let mut st = Rodasp::new(&sys, true);
        let o = oscillator(t0);
        let x = vec![o[0], o[1], t0.sin()];
        let (mut fx, mut x1, mut err) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        sys.rhs(t0, &x, &mut fx);
        assert!(st.step(&mut sys, t0, h, &x, &fx, true, &mut x1, &mut err));
        let [k1, k2] = Stepper::<Linear>::dense_terms(&mut st).expect("RODASP has a dense output");
        let mut out = [0.0; 3];
        let ends = [(0.0, &x), (1.0, &x1)].map(|(s, want)| {
            crate::sim::dense::extension(s, &x, &x1, k1, k2, &mut out);
            out.iter()
                .zip(want.iter())
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
        });
        let mut worst = [0.0_f64; 2];
        for s in [0.3, 0.7] {
            crate::sim::dense::extension(s, &x, &x1, k1, k2, &mut out);
            let t = t0 + s * h;
            let o = oscillator(t);
            worst[0] = worst[0]
                .max((out[0] - o[0]).abs())
                .max((out[1] - o[1]).abs());
            worst[1] = worst[1].max((out[2] - t.sin()).abs());
        }
        (worst, ends)
    }

    /// The extension meets the step's ends exactly; inside, its error on one step falls as
    /// h^4 (order 3) in the smooth oscillator, and in the stiff Prothero-Robinson component
    /// (h lambda from -2000 to -125) it falls as fast and stays far under the smooth one's.
    #[test]
    fn the_dense_output_is_of_order_three_and_stiffly_accurate() {
        let hs = [0.2, 0.1, 0.05, 0.025, 0.0125];
        let runs: Vec<_> = hs.iter().map(|&h| one_step_dense(0.3, h)).collect();
        for (h, (worst, ends)) in hs.iter().zip(&runs) {
            eprintln!(
                "h={h} dense error smooth {:.3e} stiff {:.3e}",
                worst[0], worst[1]
            );
            assert!(ends[0] == 0.0 && ends[1] == 0.0, "ends off by {ends:?}");
        }
        let order = |c: usize| -> Vec<f64> {
            runs.windows(2)
                .map(|w| (w[0].0[c] / w[1].0[c]).log2())
                .collect()
        };
        let (smooth, stiff) = (order(0), order(1));
        eprintln!("observed local orders: smooth {smooth:?}, stiff {stiff:?}");
        assert!(
            smooth.iter().all(|p| (3.5..4.6).contains(p)),
            "smooth {smooth:?}"
        );
        assert!(stiff.iter().all(|p| *p > 3.5), "stiff {stiff:?}");
        assert!(runs.iter().all(|(w, _)| w[1] < w[0]), "stiff above smooth");
    }

    /// The order conditions of Hairer & Wanner II, Table IV.7.1 (in alpha_ij, beta_ij =
    /// alpha_ij + gamma_ij and gamma) up to order 4 for the solution and 3 for the embedded
    /// one; a mistyped digit breaks them. And the transformed tableau gives the new point as
    /// the sixth stage's point plus u_6 (stiff accuracy).
    #[test]
    fn the_tableau_meets_the_order_conditions() {
        let alpha = ALPHA;
        let (b, b_hat) = (B, B_HAT);
        let t = transform();
        for j in 0..S {
            assert!((t.m[j] - t.a[S - 1][j] - if j == S - 1 { 1.0 } else { 0.0 }).abs() < 1e-12);
        }
        let beta = |i: usize, j: usize| BETA[i][j];
        let a_sum = |i: usize| -> f64 { alpha[i].iter().sum() };
        let b_sum = |i: usize| -> f64 { (0..S).map(|j| beta(i, j)).sum() };
        let sum = |f: &dyn Fn(usize) -> f64| -> f64 { (0..S).map(f).sum() };
        let g = GAMMA;
        let conditions = |w: &[f64; S], order: usize| {
            let mut c = vec![
                (sum(&|j| w[j]), 1.0),
                (sum(&|j| w[j] * b_sum(j)), 0.5 - g),
                (sum(&|j| w[j] * a_sum(j).powi(2)), 1.0 / 3.0),
                (
                    sum(&|j| w[j] * sum(&|k| beta(j, k) * b_sum(k))),
                    1.0 / 6.0 - g + g * g,
                ),
            ];
            if order == 4 {
                let bbb = |j: usize| sum(&|k| beta(j, k) * sum(&|l| beta(k, l) * b_sum(l)));
                c.extend([
                    (sum(&|j| w[j] * a_sum(j).powi(3)), 0.25),
                    (
                        sum(&|j| w[j] * a_sum(j) * sum(&|k| alpha[j][k] * b_sum(k))),
                        1.0 / 8.0 - g / 3.0,
                    ),
                    (
                        sum(&|j| w[j] * sum(&|k| beta(j, k) * a_sum(k).powi(2))),
                        1.0 / 12.0 - g / 3.0,
                    ),
                    (
                        sum(&|j| w[j] * bbb(j)),
                        1.0 / 24.0 - g / 2.0 + 1.5 * g * g - g * g * g,
                    ),
                ]);
            }
            for (k, (got, want)) in c.into_iter().enumerate() {
                assert!(
                    (got - want).abs() < 1e-10,
                    "order {order} condition {k}: {got} vs {want}"
                );
            }
        };
        conditions(&b, 4);
        conditions(&b_hat, 3);
    }
}
