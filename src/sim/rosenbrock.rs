//! The fast integrator: ROS34PW2, a Rosenbrock-W method of order 3 with an embedded order-2
//! solution (J. Rang and L. Angermann, "New Rosenbrock W-methods of order 3 for partial
//! differential algebraic equations of index 1", BIT Numer. Math. 45 (2005) 761-787).
//!
//! Why this method for the closed loop (docs/model.md section 6):
//! - the current loops are stiff (L/(R + K_p) down to microseconds) while the task lasts 8 s,
//!   so an explicit method would be bound by stability, not accuracy, to 10^5+ steps;
//! - it is L-stable and stiffly accurate, so the fast electrical modes are damped, not rung;
//! - it is linearly implicit: one factorization of (I/(gamma h) - J) per step (by the
//!   system's own block elimination, `crate::sim::step_matrix`) and no Newton iteration,
//!   which matters when each evaluation must cost well under a millisecond;
//! - as a W-method it keeps order 3 with an *approximate* Jacobian, so the expensive part of
//!   J (the mechanism's dH/dq, Coriolis and gravity stiffness) can be kept over several steps
//!   (`crate::sim::slopes`). Leaving those terms out altogether is also legal, and was tried:
//!   it took twice the steps.
//!
//! Implemented in the transformed variables u_i = sum_j gamma_ij k_j of Hairer & Wanner,
//! Solving ODEs II, §IV.7 (7.24)-(7.25), so that J is never multiplied by a vector:
//! (I/(gamma h) - J) u_i = f(t + alpha_i h, x + sum_j a'_ij u_j) + sum_j (c'_ij / h) u_j,
//! x_new = x + sum_i m_i u_i, with A' = A Gamma^-1, C' = -Gamma^-1 (below the diagonal) and
//! m = b Gamma^-1.
//!
//! The quadratures (integrands g(x) that nothing depends on) are not stepped: their stages
//! are first-order in the stiff currents, so the integration sums them from the accepted
//! points instead ([`crate::sim::quadrature`]), and the fast mode's error measure leaves them
//! out (`crate::sim::fast_measure`). The stages, the solution and the error estimate are
//! formed over the core states alone; x_new keeps the quadratures of x (the point rule then
//! overwrites them) and their error is zero. They were once stepped as rows of the same
//! system with Jacobian G = dg/dx (rows I/(gamma h) - G of W, u = gamma h (rhs + G u_core)),
//! which made their stage values accurate to first order; once the point rule replaced those
//! values and the measure left them out, that work fed nothing. Leaving it out kept every
//! result bit for bit and cut the instructions (callgrind, `tests/six_axis_instructions.rs`
//! with `SIX_AXIS_DESIGNS=5` and `tests/sim_instructions.rs`'s `..._budgeted`) by 8.0 % on
//! the UR10 and 8.8 % on the paper's case. RODASP still steps them
//! (`Linearized::solve_stage`).

// The tableau keeps the digits as published.
#![allow(clippy::excessive_precision)]

use crate::sim::integrate::{StepMatrix, Stepper, StiffSystem};

const S: usize = 4;
const GAMMA: f64 = 4.3586652150845900e-1;
/// Stage coefficients a_ij, Rang & Angermann (2005), Table 2 (ROS34PW2).
const A: [[f64; S]; S] = [
    [0.0, 0.0, 0.0, 0.0],
    [8.7173304301691801e-1, 0.0, 0.0, 0.0],
    [8.4457060015369423e-1, -1.1299064236484185e-1, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];
/// gamma_ij below the diagonal (gamma_ii = GAMMA).
const G: [[f64; S]; S] = [
    [0.0, 0.0, 0.0, 0.0],
    [-8.7173304301691801e-1, 0.0, 0.0, 0.0],
    [-9.0338057013044082e-1, 5.4180672388095326e-2, 0.0, 0.0],
    [
        2.4212380706095346e-1,
        -1.2232505839045147,
        5.4526025533510214e-1,
        0.0,
    ],
];
const B: [f64; S] = [
    2.4212380706095346e-1,
    -1.2232505839045147,
    1.5452602553351020,
    4.3586652150845900e-1,
];
const B_HAT: [f64; S] = [
    3.7810903145819369e-1,
    -9.6042292212423178e-2,
    0.5,
    2.1793326075422950e-1,
];

/// The tableau in the transformed variables.
struct Transformed {
    a: [[f64; S]; S],
    c: [[f64; S]; S],
    alpha: [f64; S],
    m: [f64; S],
    m_hat: [f64; S],
}

// The index form mirrors the matrix formulas of the module docs.
#[allow(clippy::needless_range_loop)]
fn transform() -> Transformed {
    // Gamma is lower triangular with GAMMA on the diagonal: invert by forward substitution.
    let mut gam = G;
    for (i, row) in gam.iter_mut().enumerate() {
        row[i] = GAMMA;
    }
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
    let mut t = Transformed {
        a: [[0.0; S]; S],
        c: [[0.0; S]; S],
        alpha: [0.0; S],
        m: [0.0; S],
        m_hat: [0.0; S],
    };
    for i in 0..S {
        t.alpha[i] = A[i].iter().sum();
        for j in 0..S {
            t.a[i][j] = (0..S).map(|k| A[i][k] * inv[k][j]).sum();
            if j < i {
                t.c[i][j] = -inv[i][j];
            }
        }
        t.m[i] = (0..S).map(|k| B[k] * inv[k][i]).sum();
        t.m_hat[i] = (0..S).map(|k| B_HAT[k] * inv[k][i]).sum();
    }
    t
}

/// ROS34PW2 with its work buffers.
pub struct Rosenbrock<W> {
    tab: Transformed,
    lin: Linearized<W>,
    u: Vec<Vec<f64>>,
    stage: Vec<f64>,
}

impl<W: StepMatrix> Rosenbrock<W> {
    pub fn new<Sys: StiffSystem<StepMatrix = W>>(sys: &Sys) -> Self {
        let dim = sys.dim();
        Rosenbrock {
            tab: transform(),
            lin: Linearized::new(sys),
            u: vec![vec![0.0; dim]; S],
            stage: vec![0.0; dim],
        }
    }
}

/// The linear algebra a Rosenbrock step shares between its stages, whatever its tableau
/// (ROS34PW2 here, RODASP in [`crate::sim::rodasp`]): J at the step's point, the factored
/// W = I/(gamma h) - J, and the quadratures' rows of J.
pub(crate) struct Linearized<W> {
    jac: Vec<f64>,
    /// W = I/(gamma h) - J, factored by the system's own solver.
    w: W,
    /// The quadratures' rows of J: (quadrature, core state, index in J), row by row, and
    /// their values at the current point, gathered once for all the stages.
    quadrature_entries: Vec<(usize, usize, usize)>,
    quadrature_jac: Vec<f64>,
    /// The same rows compressed: (quadrature, end of its entries), and each entry's core
    /// state. Summing a row in a register rather than through `quad[q]` entry by entry
    /// (same terms, same order) cut the stages' quadrature work by half.
    quadrature_rows: Vec<(usize, usize)>,
    quadrature_cols: Vec<usize>,
    /// Step size that `w` was factored for (NaN when it must be refactored).
    h_factored: f64,
}

impl<W: StepMatrix> Linearized<W> {
    pub fn new<Sys: StiffSystem<StepMatrix = W>>(sys: &Sys) -> Self {
        let (dim, core) = (sys.dim(), sys.core_dim());
        let quadrature_entries = sys
            .jacobian_pattern()
            .into_iter()
            .filter(|&(r, _)| r >= core)
            .map(|(r, c)| (r - core, c, r * core + c))
            .collect::<Vec<_>>();
        let mut quadrature_rows: Vec<(usize, usize)> = Vec::new();
        for (end, &(q, _, _)) in quadrature_entries.iter().enumerate() {
            match quadrature_rows.last_mut() {
                Some(row) if row.0 == q => row.1 = end + 1,
                _ => quadrature_rows.push((q, end + 1)),
            }
        }
        Linearized {
            quadrature_jac: vec![0.0; quadrature_entries.len()],
            quadrature_rows,
            quadrature_cols: quadrature_entries.iter().map(|e| e.1).collect(),
            jac: vec![0.0; dim * core],
            w: sys.step_matrix(),
            quadrature_entries,
            h_factored: f64::NAN,
        }
    }

    /// J at a new point; W must then be factored again.
    pub fn jacobian<Sys: StiffSystem<StepMatrix = W>>(&mut self, sys: &mut Sys, t: f64, x: &[f64]) {
        sys.jacobian(t, x, &mut self.jac);
        for (g, &(_, _, k)) in self.quadrature_jac.iter_mut().zip(&self.quadrature_entries) {
            *g = self.jac[k];
        }
        self.h_factored = f64::NAN;
    }

    /// W factored for step h with diagonal coefficient `gamma`, unless it already is.
    /// False when W is singular.
    pub fn factor(&mut self, h: f64, gamma: f64) -> bool {
        if self.h_factored != h {
            if !self.w.factor(1.0 / (gamma * h), &self.jac) {
                self.h_factored = f64::NAN;
                return false;
            }
            self.h_factored = h;
        }
        true
    }

    /// A stage's solve over the core states alone, in place on their right-hand side: for a
    /// stepper whose quadratures nothing reads ([`Rosenbrock`]'s).
    pub fn solve_core(&mut self, core: &mut [f64]) {
        self.w.solve(core);
    }

    /// A stage's solve, in place on its right-hand side `ui` (its first `core` entries the
    /// core states): the core with W; the quadratures, whose rows of W are I/(gamma h) - G
    /// with G their Jacobian over the core, and on which nothing depends, by
    /// u = gamma h (rhs + G u_core).
    pub fn solve_stage(&mut self, ui: &mut [f64], core: usize, gamma_h: f64) {
        let (core, quad) = ui.split_at_mut(core);
        self.w.solve(core);
        let mut start = 0;
        for &(q, end) in &self.quadrature_rows {
            let mut sum = quad[q];
            let cols = &self.quadrature_cols[start..end];
            for (&c, g) in cols.iter().zip(&self.quadrature_jac[start..end]) {
                sum += g * core[c];
            }
            quad[q] = sum;
            start = end;
        }
        quad.iter_mut().for_each(|q| *q *= gamma_h);
    }
}

impl<Sys: StiffSystem> Stepper<Sys> for Rosenbrock<Sys::StepMatrix> {
    fn embedded_order(&self) -> f64 {
        2.0
    }

    /// Its stages are first-order in the stiff currents: see [`crate::sim::quadrature`].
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
        if new_point {
            self.lin.jacobian(sys, t, x);
        }
        if !self.lin.factor(h, GAMMA) {
            return false;
        }
        for i in 0..S {
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0];
            // right-hand side of stage i, then its sum_j (c'_ij / h) u_j, over the core only
            if i == 0 {
                ui[..nc].copy_from_slice(&fx[..nc]);
            } else {
                // f never reads the quadratures (`OdeSystem`)
                let a = self.tab.a[i];
                combine(&mut self.stage[..nc], Some(&x[..nc]), &a[..i], done);
                if !sys.rhs(t + self.tab.alpha[i] * h, &self.stage, ui) {
                    return false;
                }
                let c = self.tab.c[i].map(|c| c / h);
                combine(&mut ui[..nc], None, &c[..i], done);
            }
            self.lin.solve_core(&mut ui[..nc]);
        }
        // The quadratures are not stepped (`quadratures_from_points`): the integration sums
        // them from the accepted points and its measure leaves them out, so x_new keeps x's
        // and their error is zero.
        x_new[nc..].copy_from_slice(&x[nc..]);
        combine(&mut x_new[..nc], Some(&x[..nc]), &self.tab.m, &self.u);
        let diff: [f64; S] = std::array::from_fn(|i| self.tab.m[i] - self.tab.m_hat[i]);
        err.fill(0.0);
        combine(&mut err[..nc], None, &diff, &self.u);
        true
    }
}

/// out = (base, or out itself) + sum_j coef_j v_j, skipping zero coefficients. Two terms per
/// pass over `out`, added in order, so the sums are those of one pass per term. RODASP's
/// stages and solution are formed by the same sums ([`crate::sim::rodasp`]).
pub(crate) fn combine(out: &mut [f64], base: Option<&[f64]>, coef: &[f64], v: &[Vec<f64>]) {
    if let Some(b) = base {
        out.copy_from_slice(b);
    }
    let mut terms = coef.iter().zip(v).filter(|(c, _)| **c != 0.0);
    while let Some((&a, u)) = terms.next() {
        match terms.next() {
            Some((&b, w)) => {
                for ((o, u), w) in out.iter_mut().zip(u).zip(w) {
                    *o = *o + a * u + b * w;
                }
            }
            None => out.iter_mut().zip(u).for_each(|(o, u)| *o += a * u),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transformed_tableau_is_consistent() {
        let t = transform();
        // order 1: sum b_i = 1, and the embedded one too
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((B_HAT.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // stiff accuracy: b_i = a_4i + gamma_4i (with gamma_44 = GAMMA)
        for i in 0..S {
            let g = if i == 3 { GAMMA } else { G[3][i] };
            assert!((B[i] - (A[3][i] + g)).abs() < 1e-12, "i={i}");
        }
        assert!(t.m.iter().all(|v| v.is_finite()));
    }
}
