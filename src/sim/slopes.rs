//! The mechanism's part of the closed loop's Jacobian: how the computed torque (44) and the
//! plant's acceleration (46) move with q_a and qdot_a.
//!
//! T_m* = H(q) a* + b(q, qdot) with a* = qdd* + K_1 e + K_2 edot, and qdd = H^-1 (T_m - b), so
//! both need dH/dq_j and db/dq_j, db/dqdot_j. These come from forward differences of
//! [`crate::sim::closed_loop::Mechanics::mass_and_bias`] (2 n_a evaluations) and are kept
//! while the mechanism has moved little since, because they change on the arm's time scale
//! while the integrator steps on the currents'; the products with a*, qdd and H^-1 are formed
//! fresh at every step. A W-method keeps its order with any Jacobian, so reuse costs at
//! most a few more steps, and it saved more than it cost (see `REFRESH`).

use crate::model::control::JointGains;

/// H and bias at one (q, qdot) on the motor side: plant H, plant bias, nominal H, nominal bias.
pub type Evaluated<'a> = [&'a [f64]; 4];

/// The differences are taken again once any q_a has moved this far (rad) or any qdot_a this
/// far (rad/s) from where they were taken. On the paper's case (`benches/simulate.rs`'s
/// designs): refreshing at every step, a feasible design took 77 steps and 0.74 ms, and 32
/// random designs 13,700 steps; at 0.05, 78 steps and 0.53 ms, and 13,850 steps in 30 % less
/// time (all at rtol 2e-5). Thresholds of 0.1-0.2 (also relative in qdot) add 5-10 % steps
/// and save nothing measurable.
const REFRESH: f64 = 0.05;

/// When only qdot_a has moved, only the qdot columns are taken again: at an unchanged q the
/// dynamics reuse their kinematics and M, so those columns cost about a third of the q ones.
/// The q columns also depend on qdot (through the Coriolis terms, quadratically), so they are
/// taken again once qdot_a has moved this much further from where they were taken (rad/s).
/// On ringing designs qdot swings by more than `REFRESH` every step or two while q barely
/// moves: there most refreshes need the qdot columns only (one of `benches/simulate.rs`'s
/// designs: 1,270 of its 1,302 refreshes). Other thresholds (0.02-0.2 rad for q, 0.1-0.2 rad/s
/// for qdot, 0.4-1 rad/s here) move the instructions of those 32 designs by -2.4 to +2.3 %
/// (callgrind), so the round numbers stay.
const REFRESH_Q_BY_SPEED: f64 = 4.0 * REFRESH;

/// Which of the differences must be taken again at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refresh {
    /// Both kept: the mechanism has moved little.
    Keep,
    /// Only qdot_a has moved: the qdot columns.
    Speed,
    /// All columns.
    All,
}

#[derive(Debug, Clone, Default)]
pub struct Slopes {
    n: usize,
    /// Per model (plant, nominal): dH/dq_j as [j][i][k], db/dq_j and db/dqdot_j as [i][j].
    dh_dq: [Vec<f64>; 2],
    db_dq: [Vec<f64>; 2],
    db_dw: [Vec<f64>; 2],
    /// Where the differences were taken: q_a and qdot_a of the q columns, and qdot_a of the
    /// qdot columns; `taken` is false before the first.
    at: [Vec<f64>; 3],
    taken: bool,
    /// dT_m*/dq_a and dT_m*/dqdot_a, n x n row-major.
    pub torque_ref_dq: Vec<f64>,
    pub torque_ref_dw: Vec<f64>,
    /// dqdd/dq_a and dqdd/dqdot_a, n x n row-major.
    pub accel_dq: Vec<f64>,
    pub accel_dw: Vec<f64>,
    base: [Vec<f64>; 4],
    now: [Vec<f64>; 4],
    accel_ref: Vec<f64>,
    pull: Vec<f64>,
    q: Vec<f64>,
    w: Vec<f64>,
}

impl Slopes {
    pub fn new(n: usize) -> Self {
        let z = |len: usize| vec![0.0; len];
        let per_model = |len: usize| [z(len), z(len)];
        Slopes {
            n,
            dh_dq: per_model(n * n * n),
            db_dq: per_model(n * n),
            db_dw: per_model(n * n),
            at: [z(n), z(n), z(n)],
            taken: false,
            torque_ref_dq: z(n * n),
            torque_ref_dw: z(n * n),
            accel_dq: z(n * n),
            accel_dw: z(n * n),
            base: [z(n * n), z(n), z(n * n), z(n)],
            now: [z(n * n), z(n), z(n * n), z(n)],
            accel_ref: z(n),
            pull: z(n),
            q: z(n),
            w: z(n),
        }
    }

    /// Which differences must be taken (again) at (q, w).
    pub fn stale(&self, q: &[f64], w: &[f64]) -> Refresh {
        let moved =
            |a: &[f64], b: &[f64], by: f64| a.iter().zip(b).any(|(x, y)| (x - y).abs() > by);
        if !self.taken
            || moved(q, &self.at[0], REFRESH)
            || moved(w, &self.at[1], REFRESH_Q_BY_SPEED)
        {
            Refresh::All
        } else if moved(w, &self.at[2], REFRESH) {
            Refresh::Speed
        } else {
            Refresh::Keep
        }
    }

    /// Keeps what the mechanism evaluated to at the point to differentiate at (and to
    /// restore once the differences are taken).
    pub fn keep_base(&mut self, base: Evaluated) {
        for (b, from) in self.base.iter_mut().zip(base) {
            b.copy_from_slice(from);
        }
    }

    /// The point's evaluation, as kept by [`Slopes::keep_base`].
    pub fn base(&self) -> &[Vec<f64>; 4] {
        &self.base
    }

    /// Takes the differences `which` asks for at (q, w), whose evaluation
    /// [`Slopes::keep_base`] has kept; `eval` evaluates the mechanism at a perturbed point into
    /// the four buffers it is given. Steps of sqrt(eps) relative: J is needed to a few digits
    /// only.
    pub fn differentiate(
        &mut self,
        q: &[f64],
        w: &[f64],
        which: Refresh,
        mut eval: impl FnMut(&[f64], &[f64], &mut [Vec<f64>; 4]),
    ) {
        let n = self.n;
        let q_columns = if which == Refresh::All { 0..n } else { 0..0 };
        // qdot first: at the evaluated q the dynamics reuse their kinematics (see
        // `crate::model::tree`), which only holds while no q has been perturbed yet
        for j in (n..2 * n).chain(q_columns) {
            self.q.copy_from_slice(q);
            self.w.copy_from_slice(w);
            let var = if j < n {
                &mut self.q[j]
            } else {
                &mut self.w[j - n]
            };
            let delta = 1.5e-8 * var.abs().max(1.0);
            *var += delta;
            eval(&self.q, &self.w, &mut self.now);
            let col = j % n;
            for model in 0..2 {
                let (h, bias) = (&self.now[2 * model], &self.now[2 * model + 1]);
                let (h0, bias0) = (&self.base[2 * model], &self.base[2 * model + 1]);
                let db = if j < n {
                    let dh = &mut self.dh_dq[model][col * n * n..(col + 1) * n * n];
                    for (d, (a, b)) in dh.iter_mut().zip(h.iter().zip(h0)) {
                        *d = (a - b) / delta;
                    }
                    &mut self.db_dq[model]
                } else {
                    &mut self.db_dw[model]
                };
                for i in 0..n {
                    db[i * n + col] = (bias[i] - bias0[i]) / delta;
                }
            }
        }
        if which == Refresh::All {
            self.at[0].copy_from_slice(q);
            self.at[1].copy_from_slice(w);
        }
        self.at[2].copy_from_slice(w);
        self.taken = true;
    }

    /// Where to write a* = qdd* + K_1 e + K_2 edot, the acceleration (44) asks of the
    /// nominal model, before [`Slopes::combine`].
    pub fn accel_ref_mut(&mut self) -> &mut [f64] {
        &mut self.accel_ref
    }

    /// Forms the slopes from the differences at the current point: `h_nom` and `h_inv` (the
    /// plant's H^-1) there, the plant's qdd, and the outer-loop gains' own pull (e = q* - q
    /// gives -H K_1 and -H K_2).
    pub fn combine(&mut self, h_nom: &[f64], h_inv: &[f64], qdd: &[f64], gains: &[JointGains]) {
        let n = self.n;
        const PLANT: usize = 0;
        const NOMINAL: usize = 1;
        let along = |model: usize, j: usize, i: usize, a: &[f64]| -> f64 {
            let dh = &self.dh_dq[model][j * n * n + i * n..j * n * n + (i + 1) * n];
            dh.iter().zip(a).map(|(d, a)| d * a).sum()
        };
        for i in 0..n {
            for j in 0..n {
                let h = h_nom[i * n + j];
                self.torque_ref_dq[i * n + j] = along(NOMINAL, j, i, &self.accel_ref)
                    + self.db_dq[NOMINAL][i * n + j]
                    - h * gains[j].k1;
                self.torque_ref_dw[i * n + j] = self.db_dw[NOMINAL][i * n + j] - h * gains[j].k2;
            }
        }
        // dqdd/dx_j = -H^-1 (dH/dx_j qdd + db/dx_j), the bracket formed once per column
        let mut pull = std::mem::take(&mut self.pull);
        for j in 0..n {
            for (k, p) in pull.iter_mut().enumerate() {
                *p = along(PLANT, j, k, qdd) + self.db_dq[PLANT][k * n + j];
            }
            for i in 0..n {
                let (mut dq, mut dw) = (0.0, 0.0);
                for k in 0..n {
                    let inv = h_inv[i * n + k];
                    dq += inv * pull[k];
                    dw += inv * self.db_dw[PLANT][k * n + j];
                }
                self.accel_dq[i * n + j] = -dq;
                self.accel_dw[i * n + j] = -dw;
            }
        }
        self.pull = pull;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// H = diag(1 + q_j^2), b = q_j qdot_j^2: dH/dq_j, db/dq_j and db/dqdot_j are known.
    fn eval(q: &[f64], w: &[f64], out: &mut [Vec<f64>; 4]) {
        let n = q.len();
        for model in 0..2 {
            out[2 * model].fill(0.0);
            for j in 0..n {
                out[2 * model][j * n + j] = 1.0 + q[j] * q[j];
                out[2 * model + 1][j] = q[j] * w[j] * w[j];
            }
        }
    }

    #[test]
    fn differences_are_kept_until_the_mechanism_moves() {
        let (q, w) = ([0.5, -1.0], [2.0, 0.5]);
        let mut sl = Slopes::new(2);
        assert_eq!(sl.stale(&q, &w), Refresh::All);
        let mut base = [vec![0.0; 4], vec![0.0; 2], vec![0.0; 4], vec![0.0; 2]];
        eval(&q, &w, &mut base);
        sl.keep_base([&base[0], &base[1], &base[2], &base[3]]);
        sl.differentiate(&q, &w, Refresh::All, eval);
        for model in 0..2 {
            // dH_00/dq_0 = 2 q_0, db_1/dq_1 = qdot_1^2, db_0/dqdot_0 = 2 q_0 qdot_0
            assert!((sl.dh_dq[model][0] - 1.0).abs() < 1e-6);
            assert!((sl.db_dq[model][3] - 0.25).abs() < 1e-6);
            assert!((sl.db_dw[model][0] - 2.0).abs() < 1e-6);
            assert!(sl.db_dq[model][1].abs() < 1e-12, "no cross terms");
        }
        assert_eq!(sl.stale(&[0.5 + 0.9 * REFRESH, -1.0], &w), Refresh::Keep);
        assert_eq!(sl.stale(&[0.5, -1.1], &w), Refresh::All);
        let faster = [2.0 + 1.1 * REFRESH, 0.5];
        assert_eq!(sl.stale(&q, &faster), Refresh::Speed);
        // only the qdot columns move; the q columns stay where they were taken
        let mut base_faster = base.clone();
        eval(&q, &faster, &mut base_faster);
        let kept = [
            &base_faster[0][..],
            &base_faster[1],
            &base_faster[2],
            &base_faster[3],
        ];
        sl.keep_base(kept);
        sl.differentiate(&q, &faster, Refresh::Speed, eval);
        for model in 0..2 {
            assert!((sl.db_dw[model][0] - 2.0 * 0.5 * faster[0]).abs() < 1e-6);
            assert!((sl.db_dq[model][0] - 4.0).abs() < 1e-6, "q columns kept");
        }
        assert_eq!(sl.stale(&q, &faster), Refresh::Keep);
        assert_eq!(sl.stale(&q, &[2.0 + 4.1 * REFRESH, 0.5]), Refresh::All);
    }
}
