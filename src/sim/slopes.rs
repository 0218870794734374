//! The mechanism's part of the closed loop's Jacobian: how the computed torque (44) and the
//! plant's acceleration (46) move with q_a and qdot_a.
//!
//! T_m* = H(q) a* + b(q, qdot) with a* = qdd* + K_1 e + K_2 edot, and qdd = H^-1 (T_m - b), so
//! both need dH/dq_j and db/dq_j, db/dqdot_j.
//! - dH/dq_j and db/dq_j come from forward differences of
//!   [`crate::sim::closed_loop::Mechanics::mass_and_bias`] (n_a evaluations). They are kept
//!   while the mechanism has moved little since, because they change on the arm's time scale
//!   while the integrator steps on the currents'.
//! - db/dqdot needs no evaluation: the reduced dynamics are Lagrangian in q_a (eqs. 12-16 are
//!   those of the kinetic energy 1/2 qdot_a^T M_A qdot_a for any holonomic coupling), so
//!   h_A = C_A qdot_a + g_A is quadratic in qdot_a with the Christoffel symbols of M_A, and
//!   d h_A,i / d qdot_m = sum_j (dM_im/dq_j + dM_ij/dq_m - dM_mj/dq_i) qdot_j.
//!   It is formed from the kept dH/dq, again whenever qdot_a has moved `REFRESH` since (at
//!   no evaluation's cost; forming it at every step cost more instructions than it saved).
//!   Before, these columns were differences too: n_a more evaluations (at the kept
//!   kinematics) whenever qdot_a moved.
//! - Coordinates the dynamics do not depend on (the waist about the vertical) take no
//!   differences, and when the controller's model is the plant one set serves both.
//!
//! These three cut the instructions of `benches/simulate.rs`'s 32 random designs by 7.6 %,
//! and of its most-stepping design by 10 % (callgrind).
//!
//! The products with a*, qdd and H^-1 are formed fresh at every step too. A W-method keeps its
//! order with any Jacobian, so reuse costs at most a few more steps, and it saved more than it
//! cost (see `REFRESH`).

use crate::model::control::JointGains;

/// H and bias at one (q, qdot) on the motor side: plant H, plant bias, nominal H, nominal bias.
pub type Evaluated<'a> = [&'a [f64]; 4];

/// How one model's motor-side H and bias are made from M_A and h_A (eqs. 18-21), per joint i:
/// H_ik = f_i M_A,ik (+ a constant on the diagonal), b_i = f_i h_A,i + c_i qdot_i.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotorSide {
    /// f_i = (n_r eta)^-1
    pub load_factor: Vec<f64>,
    /// c_i, the viscous torque per joint speed
    pub viscous: Vec<f64>,
}

/// The differences are taken again once any q_a has moved this far (rad) from where they
/// were taken. On the paper's case (`benches/simulate.rs`'s designs): refreshing at every
/// step, a feasible design took 77 steps and 0.74 ms, and 32 random designs 13,700 steps; at
/// 0.05, 78 steps and 0.53 ms, and 13,850 steps in 30 % less time (all at rtol 2e-5).
/// Thresholds of 0.1-0.2 add 5-10 % steps and save nothing measurable.
const REFRESH: f64 = 0.05;

/// db/dq depends on qdot too (through the Coriolis terms, quadratically), so the differences
/// are also taken again once any qdot_a has moved this far from where they were taken (rad/s).
/// Other thresholds (0.02-0.2 rad for q, 0.4-1 rad/s here) moved the instructions of
/// `benches/simulate.rs`'s 32 designs by -2.4 to +2.3 % (callgrind), so the round numbers stay.
const REFRESH_BY_SPEED: f64 = 4.0 * REFRESH;

fn moved(a: &[f64], b: &[f64], by: f64) -> bool {
    a.iter().zip(b).any(|(x, y)| (x - y).abs() > by)
}

#[derive(Debug, Clone, Default)]
pub struct Slopes {
    n: usize,
    /// Per model (plant, nominal).
    forms: [MotorSide; 2],
    /// How many models differ: 1 when the controller's model is the plant, whose slopes then
    /// serve both.
    models: usize,
    /// The q_a that neither model depends on: their columns stay zero.
    varied: Vec<usize>,
    /// Per model: dH/dq_j as [j][i][k], db/dq_j and db/dqdot_j as [i][j].
    dh_dq: [Vec<f64>; 2],
    db_dq: [Vec<f64>; 2],
    db_dw: [Vec<f64>; 2],
    /// q_a and qdot_a where the differences were taken, and qdot_a where db/dqdot was formed;
    /// `taken` is false before the first.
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
    /// The moves after which the differences are taken again, as a fraction of `REFRESH`
    /// and `REFRESH_BY_SPEED` ([`Slopes::refresh_after`]).
    refresh: f64,
}

impl Slopes {
    /// `forms`: how the plant's and the nominal model's H and bias are made; `cyclic`: the
    /// coordinates neither depends on; `shared`: the nominal model is the plant.
    pub fn new(forms: [MotorSide; 2], cyclic: Vec<usize>, shared: bool) -> Self {
        let n = forms[0].load_factor.len();
        let z = |len: usize| vec![0.0; len];
        let per_model = |len: usize| [z(len), z(len)];
        Slopes {
            n,
            models: if shared { 1 } else { 2 },
            forms,
            varied: (0..n).filter(|j| !cyclic.contains(j)).collect(),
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
            refresh: 1.0,
        }
    }

    /// Whether the differences must be taken (again) at (q, w).
    pub fn stale(&self, q: &[f64], w: &[f64]) -> bool {
        let (by_q, by_w) = (self.refresh * REFRESH, self.refresh * REFRESH_BY_SPEED);
        !self.taken || moved(q, &self.at[0], by_q) || moved(w, &self.at[1], by_w)
    }

    /// Takes the differences again after `fraction` of the usual moves: for a method that
    /// is not a W-method and so needs a fresher Jacobian (`crate::sim::rodasp`).
    pub fn refresh_after(&mut self, fraction: f64) {
        self.refresh = fraction;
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

    /// Takes the q differences at (q, w), whose evaluation [`Slopes::keep_base`] has kept;
    /// `eval` evaluates the mechanism at a perturbed q into the four buffers it is given.
    /// Steps of sqrt(eps) relative: J is needed to a few digits only.
    pub fn differentiate(
        &mut self,
        q: &[f64],
        w: &[f64],
        mut eval: impl FnMut(&[f64], &[f64], &mut [Vec<f64>; 4]),
    ) {
        let n = self.n;
        for &j in &self.varied {
            self.q.copy_from_slice(q);
            let delta = 1.5e-8 * q[j].abs().max(1.0);
            self.q[j] += delta;
            eval(&self.q, w, &mut self.now);
            for model in 0..self.models {
                let (h, bias) = (&self.now[2 * model], &self.now[2 * model + 1]);
                let (h0, bias0) = (&self.base[2 * model], &self.base[2 * model + 1]);
                let dh = &mut self.dh_dq[model][j * n * n..(j + 1) * n * n];
                for (d, (a, b)) in dh.iter_mut().zip(h.iter().zip(h0)) {
                    *d = (a - b) / delta;
                }
                for i in 0..n {
                    self.db_dq[model][i * n + j] = (bias[i] - bias0[i]) / delta;
                }
            }
        }
        self.at[0].copy_from_slice(q);
        self.at[1].copy_from_slice(w);
        self.taken = true;
        self.speed_columns(w);
    }

    /// db/dqdot at `w` from the kept dH/dq by the Christoffel symbols (module docs). With
    /// D_jik = dH_ik/dq_j = f_i dM_ik/dq_j: db_i/dqdot_m = sum_j (D_jim + D_mij - (f_i/f_m)
    /// D_imj) qdot_j + c_i [i = m].
    fn speed_columns(&mut self, w: &[f64]) {
        self.at[2].copy_from_slice(w);
        let n = self.n;
        let nn = n * n;
        for model in 0..self.models {
            let (dh, form) = (&self.dh_dq[model], &self.forms[model]);
            let db = &mut self.db_dw[model];
            for i in 0..n {
                for m in 0..n {
                    let (mut p, mut t, mut t_mirror) = (0.0, 0.0, 0.0);
                    for (j, wj) in w.iter().enumerate() {
                        p += dh[j * nn + i * n + m] * wj;
                        t += dh[m * nn + i * n + j] * wj;
                        t_mirror += dh[i * nn + m * n + j] * wj;
                    }
                    let ratio = form.load_factor[i] / form.load_factor[m];
                    db[i * n + m] = p + t - ratio * t_mirror;
                }
                db[i * n + i] += form.viscous[i];
            }
        }
    }

    /// Where to write a* = qdd* + K_1 e + K_2 edot, the acceleration (44) asks of the
    /// nominal model, before [`Slopes::combine`].
    pub fn accel_ref_mut(&mut self) -> &mut [f64] {
        &mut self.accel_ref
    }

    /// Forms the slopes at the current point: its joint speeds `w`, `h_nom` and `h_inv` (the
    /// plant's H^-1) there, the plant's qdd, and the outer-loop gains' own pull (e = q* - q
    /// gives -H K_1 and -H K_2).
    pub fn combine(
        &mut self,
        w: &[f64],
        h_nom: &[f64],
        h_inv: &[f64],
        qdd: &[f64],
        gains: &[JointGains],
    ) {
        if moved(w, &self.at[2], REFRESH) {
            self.speed_columns(w);
        }
        match self.n {
            1 => self.products::<1>(h_nom, h_inv, qdd, gains),
            2 => self.products::<2>(h_nom, h_inv, qdd, gains),
            3 => self.products::<3>(h_nom, h_inv, qdd, gains),
            4 => self.products::<4>(h_nom, h_inv, qdd, gains),
            5 => self.products::<5>(h_nom, h_inv, qdd, gains),
            6 => self.products::<6>(h_nom, h_inv, qdd, gains),
            7 => self.products::<7>(h_nom, h_inv, qdd, gains),
            _ => self.products::<0>(h_nom, h_inv, qdd, gains),
        }
    }

    /// [`Slopes::combine`]'s products, for `N` joints known at compile time (0: any number, as
    /// `crate::sim::step_matrix::BlockStep` has it): every slice cut to its length first, so
    /// that the unrolled loops index without checks. The same sums in the same order as by
    /// index over `self.n`: callgrind over 5 of the UR10 bench designs, 11,800 instructions a
    /// call (speed columns included) by index, 3,000 this way.
    fn products<const N: usize>(
        &mut self,
        h_nom: &[f64],
        h_inv: &[f64],
        qdd: &[f64],
        gains: &[JointGains],
    ) {
        let n = if N == 0 { self.n } else { N };
        let nn = n * n;
        const PLANT: usize = 0;
        let nominal = self.models - 1;
        let (h_nom, h_inv, qdd, gains) = (&h_nom[..nn], &h_inv[..nn], &qdd[..n], &gains[..n]);
        // dH_ik/dq_j . a over k
        let along = |dh: &[f64], j: usize, i: usize, a: &[f64]| -> f64 {
            let row = &dh[j * nn + i * n..j * nn + (i + 1) * n];
            row.iter().zip(a).map(|(d, a)| d * a).sum()
        };
        let (dh, db_dq, db_dw) = (
            &self.dh_dq[nominal][..nn * n],
            &self.db_dq[nominal][..nn],
            &self.db_dw[nominal][..nn],
        );
        let accel_ref = &self.accel_ref[..n];
        let (tq, tw) = (&mut self.torque_ref_dq[..nn], &mut self.torque_ref_dw[..nn]);
        for i in 0..n {
            for j in 0..n {
                let (ij, h) = (i * n + j, h_nom[i * n + j]);
                tq[ij] = along(dh, j, i, accel_ref) + db_dq[ij] - h * gains[j].k1;
                tw[ij] = db_dw[ij] - h * gains[j].k2;
            }
        }
        // dqdd/dx_j = -H^-1 (dH/dx_j qdd + db/dx_j), the bracket formed once per column
        let (dh, db_dq, db_dw) = (
            &self.dh_dq[PLANT][..nn * n],
            &self.db_dq[PLANT][..nn],
            &self.db_dw[PLANT][..nn],
        );
        let pull = &mut self.pull[..n];
        let (aq, aw) = (&mut self.accel_dq[..nn], &mut self.accel_dw[..nn]);
        for j in 0..n {
            for (k, p) in pull.iter_mut().enumerate() {
                *p = along(dh, j, k, qdd) + db_dq[k * n + j];
            }
            for i in 0..n {
                let (mut dq, mut dw) = (0.0, 0.0);
                for k in 0..n {
                    let inv = h_inv[i * n + k];
                    dq += inv * pull[k];
                    dw += inv * db_dw[k * n + j];
                }
                aq[i * n + j] = -dq;
                aw[i * n + j] = -dw;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-link planar arm (Lagrangian: M11 = a + 2 b cos q2, M12 = c + b cos q2, M22 = c)
    /// seen through motor-side factors f and viscous terms c like those of eqs. (18)-(21):
    /// the plant with f = (0.5, 2), c = (0.1, 0.3), the nominal model with f = 1, c = 0.
    const ARM: (f64, f64, f64, f64) = (3.0, 0.8, 1.1, 9.0);

    fn forms() -> [MotorSide; 2] {
        [
            MotorSide {
                load_factor: vec![0.5, 2.0],
                viscous: vec![0.1, 0.3],
            },
            MotorSide {
                load_factor: vec![1.0, 1.0],
                viscous: vec![0.0, 0.0],
            },
        ]
    }

    fn eval(q: &[f64], w: &[f64], out: &mut [Vec<f64>; 4]) {
        let (a, b, c, g) = ARM;
        let (s2, c2) = q[1].sin_cos();
        let m = [a + 2.0 * b * c2, c + b * c2, c + b * c2, c];
        let h = [
            -b * s2 * (2.0 * w[0] * w[1] + w[1] * w[1]) + g * q[0].cos(),
            b * s2 * w[0] * w[0],
        ];
        for (model, form) in forms().iter().enumerate() {
            for i in 0..2 {
                let f = form.load_factor[i];
                for k in 0..2 {
                    out[2 * model][i * 2 + k] = f * m[i * 2 + k] + if i == k { 0.7 } else { 0.0 };
                }
                out[2 * model + 1][i] = f * h[i] + form.viscous[i] * w[i];
            }
        }
    }

    /// db/dqdot of the arm, by hand, row-major.
    fn speed_slopes(q: &[f64], w: &[f64], form: &MotorSide) -> [f64; 4] {
        let bs = ARM.1 * q[1].sin();
        let dh = [
            -2.0 * bs * w[1],
            -2.0 * bs * (w[0] + w[1]),
            2.0 * bs * w[0],
            0.0,
        ];
        std::array::from_fn(|k| {
            let (i, m) = (k / 2, k % 2);
            form.load_factor[i] * dh[k] + if i == m { form.viscous[i] } else { 0.0 }
        })
    }

    fn base_at(q: &[f64], w: &[f64]) -> [Vec<f64>; 4] {
        let mut base = [vec![0.0; 4], vec![0.0; 2], vec![0.0; 4], vec![0.0; 2]];
        eval(q, w, &mut base);
        base
    }

    fn taken_at(q: &[f64], w: &[f64], cyclic: Vec<usize>) -> Slopes {
        let mut sl = Slopes::new(forms(), cyclic, false);
        let base = base_at(q, w);
        sl.keep_base([&base[0], &base[1], &base[2], &base[3]]);
        sl.differentiate(q, w, eval);
        sl
    }

    #[test]
    fn speed_columns_follow_from_the_mass_matrix() {
        let (q, w) = ([0.3, 0.9], [1.5, -0.7]);
        let mut sl = taken_at(&q, &w, Vec::new());
        for faster in [w, [-0.4, 2.5]] {
            sl.speed_columns(&faster);
            for (model, form) in forms().iter().enumerate() {
                let want = speed_slopes(&q, &faster, form);
                for (got, want) in sl.db_dw[model].iter().zip(want) {
                    assert!((got - want).abs() < 1e-6, "model {model}: {got} vs {want}");
                }
            }
        }
        // and the q columns are the differences: dH_00/dq_1 = -2 b f_0 sin q_1
        let want = -2.0 * ARM.1 * 0.5 * q[1].sin();
        assert!((sl.dh_dq[0][4] - want).abs() < 1e-6);
    }

    #[test]
    fn cyclic_coordinates_take_no_differences() {
        let (q, w) = ([0.3, 0.9], [1.5, -0.7]);
        let mut sl = Slopes::new(forms(), vec![0], false);
        let base = base_at(&q, &w);
        sl.keep_base([&base[0], &base[1], &base[2], &base[3]]);
        let mut perturbed = Vec::new();
        sl.differentiate(&q, &w, |q, w, out| {
            perturbed.push(q.to_vec());
            eval(q, w, out);
        });
        assert_eq!(perturbed.len(), 1);
        assert_eq!(perturbed[0][0], q[0], "q_0 is never moved");
        assert!(sl.dh_dq[0][..4].iter().all(|d| *d == 0.0));
    }

    #[test]
    fn differences_are_kept_until_the_mechanism_moves() {
        let (q, w) = ([0.5, -1.0], [2.0, 0.5]);
        assert!(Slopes::new(forms(), Vec::new(), false).stale(&q, &w));
        let sl = taken_at(&q, &w, Vec::new());
        assert!(!sl.stale(&[0.5 + 0.9 * REFRESH, -1.0], &w));
        assert!(sl.stale(&[0.5, -1.1], &w));
        assert!(!sl.stale(&q, &[2.0 + 3.9 * REFRESH, 0.5]));
        assert!(sl.stale(&q, &[2.0 + 4.1 * REFRESH, 0.5]));
    }
}
