//! Permanent-magnet synchronous motor in the rotor (q, d) frame, eqs. (22)-(37).
//!
//! Two corrections to the paper, both in docs/model.md section 3:
//! - the shaft torque is T_m = (3/2) n_P [lambda_af + (L_d - L_q) i_d] i_q. Eqs. (28), (31) and
//!   (34) carry an extra factor n_r, but (2) and (5) define T_m at the motor shaft, where the
//!   reducer has not yet multiplied it;
//! - the electrical speed is omega_e = n_P n_r qdot_a (eq. 22 differentiated), which (24)-(25) use.
//!
//! Quantities are per phase under the amplitude-invariant transform of eq. (23): |i_dq| is the
//! phase-current amplitude and |v_dq| the phase-voltage amplitude.

use crate::scenario::Motor;
use std::f64::consts::PI;

/// Electrical parameters of one motor, per phase, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pmsm {
    /// R_s, ohm
    pub resistance: f64,
    /// L_q, H
    pub lq: f64,
    /// L_d, H
    pub ld: f64,
    /// lambda_af, Wb
    pub flux: f64,
    /// n_P
    pub pole_pairs: f64,
}

impl Pmsm {
    pub fn from_motor(m: &Motor) -> Self {
        Pmsm {
            resistance: m.resistance,
            lq: m.inductance_q,
            ld: m.inductance_d,
            flux: m.flux_linkage,
            pole_pairs: f64::from(m.pole_pairs),
        }
    }

    /// d/dt (i_q, i_d) from eqs. (29)-(30), at electrical speed `omega_e` (rad/s).
    pub fn current_derivatives(
        &self,
        vq: f64,
        vd: f64,
        iq: f64,
        id: f64,
        omega_e: f64,
    ) -> (f64, f64) {
        let diq = (vq - self.resistance * iq - omega_e * (self.ld * id + self.flux)) / self.lq;
        let did = (vd - self.resistance * id + omega_e * self.lq * iq) / self.ld;
        (diq, did)
    }

    /// Shaft torque, eq. (31) without the spurious n_r (docs/model.md section 3).
    pub fn torque(&self, iq: f64, id: f64) -> f64 {
        1.5 * self.pole_pairs * (self.flux + (self.ld - self.lq) * id) * iq
    }

    /// dT_m/di_q at the given i_d, N m/A.
    pub fn torque_per_iq(&self, id: f64) -> f64 {
        1.5 * self.pole_pairs * (self.flux + (self.ld - self.lq) * id)
    }

    /// The q current that gives torque `tm` with i_d = 0: eq. (40) without n_r.
    pub fn iq_for_torque(&self, tm: f64) -> f64 {
        tm / (1.5 * self.pole_pairs * self.flux)
    }
}

/// Inverse Park/Clarke, S(a,b,c) = T_p^{-1} S(q,d,0), with T_p the amplitude-invariant matrix
/// of eq. (23) whose first row (cos) gives q and second (sin) gives d.
pub fn qd0_to_abc(q: f64, d: f64, zero: f64, theta_e: f64) -> [f64; 3] {
    let phase = |shift: f64| q * (theta_e + shift).cos() + d * (theta_e + shift).sin() + zero;
    [phase(0.0), phase(-2.0 * PI / 3.0), phase(2.0 * PI / 3.0)]
}

/// Park/Clarke, S(q,d,0) = T_p S(a,b,c), eq. (23).
pub fn abc_to_qd0(abc: [f64; 3], theta_e: f64) -> [f64; 3] {
    let shifts = [0.0, -2.0 * PI / 3.0, 2.0 * PI / 3.0];
    let mut out = [0.0; 3];
    for (x, s) in abc.iter().zip(shifts) {
        out[0] += 2.0 / 3.0 * x * (theta_e + s).cos();
        out[1] += 2.0 / 3.0 * x * (theta_e + s).sin();
        out[2] += 1.0 / 3.0 * x;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn park_round_trip_and_amplitude() {
        for k in 0..50 {
            let theta = 0.37 * k as f64 - 4.0;
            let abc = qd0_to_abc(3.0, -1.5, 0.25, theta);
            let back = abc_to_qd0(abc, theta);
            assert!((back[0] - 3.0).abs() < 1e-12 && (back[1] + 1.5).abs() < 1e-12);
            assert!((back[2] - 0.25).abs() < 1e-12);
            // balanced: with zero homopolar part the phases sum to zero and peak at |i_dq|
            let bal = qd0_to_abc(3.0, 4.0, 0.0, theta);
            assert!((bal.iter().sum::<f64>()).abs() < 1e-12);
        }
        let peak = (0..3600)
            .map(|k| qd0_to_abc(3.0, 4.0, 0.0, k as f64 * 2.0 * PI / 3600.0)[0])
            .fold(f64::MIN, f64::max);
        assert!(
            (peak - 5.0).abs() < 1e-5,
            "amplitude-invariant: peak {peak} != |dq| = 5"
        );
    }

    #[test]
    fn electrical_power_balance() {
        // (3/2)(v_q i_q + v_d i_d) = copper loss + mechanical power + d/dt magnetic energy
        let m = Pmsm {
            resistance: 0.7,
            lq: 6e-3,
            ld: 4e-3,
            flux: 0.26,
            pole_pairs: 4.0,
        };
        let (iq, id, vq, vd, wm) = (12.0, -3.0, 150.0, -20.0, 80.0);
        let we = m.pole_pairs * wm;
        let (diq, did) = m.current_derivatives(vq, vd, iq, id, we);
        let p_in = 1.5 * (vq * iq + vd * id);
        let copper = 1.5 * m.resistance * (iq * iq + id * id);
        let mech = m.torque(iq, id) * wm;
        let magnetic = 1.5 * (m.lq * iq * diq + m.ld * id * did);
        assert!((p_in - copper - mech - magnetic).abs() < 1e-9 * p_in.abs());
    }
}
