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

    /// The highest electrical speed at which the motor, motoring, holds q current `iq` with
    /// i_d = 0 (the d reference of the controller, eq. 39) inside the voltage amplitude
    /// `v_max` (eq. 63): the bus's voltage limit on the torque-speed plane. In steady state
    /// (29)-(30) give v_q = R i_q + omega_e lambda_af and v_d = -omega_e L_q i_q, so
    /// |v_dq| = v_max at the positive root of
    /// (lambda_af^2 + L_q^2 i_q^2) omega_e^2 + 2 R lambda_af |i_q| omega_e + R^2 i_q^2 - v_max^2 = 0.
    /// `None` when even standstill needs more than `v_max` (R |i_q| > v_max).
    pub fn voltage_limited_speed(&self, iq: f64, v_max: f64) -> Option<f64> {
        let i = iq.abs();
        let a = self.flux.powi(2) + (self.lq * i).powi(2);
        let b = 2.0 * self.resistance * self.flux * i;
        let c = (self.resistance * i).powi(2) - v_max.powi(2);
        // a is 0 (or NaN) only for a motor without flux or inductance: no finite root.
        if c > 0.0 || a.is_nan() || a <= 0.0 {
            return None;
        }
        // The root as 2c / (-b - sqrt(...)): no cancellation when b dominates.
        let root = (b * b - 4.0 * a * c).sqrt();
        let omega = if b + root > 0.0 {
            -2.0 * c / (b + root)
        } else {
            0.0
        };
        omega.is_finite().then_some(omega)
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

    /// A salient motor (L_q != L_d) with resistance.
    fn motor() -> Pmsm {
        Pmsm {
            resistance: 0.7,
            lq: 6e-3,
            ld: 4e-3,
            flux: 0.26,
            pole_pairs: 4.0,
        }
    }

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
    fn voltage_limited_speed_is_where_the_steady_state_voltage_reaches_the_limit() {
        let m = motor();
        let v_max = 180.0;
        // No current: the no-load speed v_max / lambda_af.
        let w0 = m.voltage_limited_speed(0.0, v_max).unwrap();
        assert!((w0 - v_max / m.flux).abs() < 1e-9 * w0);
        // Lossless: v_max / sqrt(lambda^2 + (L_q i_q)^2).
        let lossless = Pmsm {
            resistance: 0.0,
            ..m
        };
        let w = lossless.voltage_limited_speed(20.0, v_max).unwrap();
        let expected = v_max / (m.flux.powi(2) + (m.lq * 20.0).powi(2)).sqrt();
        assert!((w - expected).abs() < 1e-9 * expected);
        // With losses: the voltages that hold the currents still under (29)-(30) have
        // amplitude v_max at that speed, motoring either way round, and more current means a
        // lower speed.
        for iq in [1.0, 10.0, 40.0, -25.0] {
            let we = m.voltage_limited_speed(iq, v_max).unwrap() * f64::signum(iq);
            let (vq, vd) = (m.resistance * iq + we * m.flux, -we * m.lq * iq);
            let (diq, did) = m.current_derivatives(vq, vd, iq, 0.0, we);
            assert!(diq.abs() < 1e-9 && did.abs() < 1e-9, "steady state");
            assert!((vq.hypot(vd) - v_max).abs() < 1e-9 * v_max, "iq {iq}");
        }
        assert!(
            m.voltage_limited_speed(40.0, v_max).unwrap()
                < m.voltage_limited_speed(10.0, v_max).unwrap()
        );
        // Standstill already needs R i_q > v_max.
        assert_eq!(m.voltage_limited_speed(300.0, v_max), None);
    }

    #[test]
    fn electrical_power_balance() {
        // (3/2)(v_q i_q + v_d i_d) = copper loss + mechanical power + d/dt magnetic energy
        let m = motor();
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
