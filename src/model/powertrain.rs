//! The motor-reducer-load powertrain of each actuated joint, eqs. (2)-(6) and (17)-(21).
//!
//! All the powertrain matrices are diagonal, so they are kept per joint, and the coupled
//! matrices H, D, G of (17) are formed from the mechanism's M_A and h_A on the fly.
//!
//! Two efficiency models ([`crate::scenario::EfficiencyModel`]):
//! - the paper's eq. (6): the reducer's input torque is tau / (n_r eta) whichever way the
//!   power flows, so a back-driven reducer hands the motor more power than the load gives it;
//! - power-flow ([`PowerFlow`]): motoring (output power tau qdot > 0) T_in = tau / (eta n_r),
//!   back-driving T_in = eta_b tau / n_r, so the reducer loses power both ways. The switch is
//!   smoothed over a small band of output power (see [`PowerFlow::factor`]) so that the stiff
//!   integrator sees a smooth right-hand side, whose derivatives [`PowerFlow::input_torque`]
//!   gives for its Jacobian.

use crate::scenario::{Motor, Reducer};

/// One joint's powertrain, SI, seen from the motor shaft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Powertrain {
    /// n_r
    pub ratio: f64,
    /// eta
    pub efficiency: f64,
    /// J_eq = J_motor + J_reducer, eq. (3), kg m^2
    pub inertia: f64,
    /// b_eq = b_motor + b_reducer, eq. (4), N m s/rad
    pub friction: f64,
    /// `None`: the paper's eq. (6); otherwise the power-flow model. The controller's model
    /// has it too when the plant has it: its computed torque then inverts the plant's map.
    pub power_flow: Option<PowerFlow>,
}

/// The power-flow reducer: losses in both power directions, switched smoothly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerFlow {
    /// n_r
    pub ratio: f64,
    /// eta, motoring.
    pub efficiency: f64,
    /// eta_b, back-driving.
    pub backdrive_efficiency: f64,
    /// P_0, W: the output power over which the direction switches (`factor`).
    pub band: f64,
}

impl PowerFlow {
    /// phi(P) with T_in = phi tau / n_r, and dphi/dx at x = P / P_0.
    ///
    /// phi = 1 + g(x), g(x) = c tanh x + d (1 - sech x), c = (a + b)/2, d = (a - b)/2 with
    /// a = 1/eta - 1 (motoring loss per output power) and b = 1 - eta_b (back-driving). So
    /// g -> a for P >> P_0 (T_in = tau / (eta n_r)), g -> -b for P << -P_0
    /// (T_in = eta_b tau / n_r), g(0) = 0, and g has the sign of P everywhere (as 0 <= b and
    /// |tanh x| >= 1 - sech x): the loss P g(x) is never negative, inside the band too. At
    /// |P| = 3 P_0 the factor is within 10 % of its limit, at 5 P_0 within 1.4 %.
    ///
    /// tanh x and sech x come from one `expm1`: with e = exp(-|x|) = 1 + u,
    /// tanh |x| = (1 - e^2) / (1 + e^2) = -u (2 + u) / (1 + e^2), sech x = 2 e / (1 + e^2) and
    /// 1 - sech x = u^2 / (1 + e^2), each without cancellation (u is exact to rounding near
    /// x = 0, and e cannot overflow). The simulator evaluates this a few times per joint in
    /// every right-hand side; libm's tanh and cosh cost twice the instructions of one expm1.
    pub fn factor(&self, output_power: f64) -> (f64, f64) {
        let a = 1.0 / self.efficiency - 1.0;
        let b = 1.0 - self.backdrive_efficiency;
        let (c, d) = (0.5 * (a + b), 0.5 * (a - b));
        let x = output_power / self.band;
        let u = (-x.abs()).exp_m1();
        let e = 1.0 + u;
        let den = 1.0 + e * e;
        let t = (-u * (2.0 + u) / den).copysign(x);
        let sech = 2.0 * e / den;
        let g = c * t + d * (u * u / den);
        let dg = sech * (c * sech + d * t);
        (1.0 + g, dg)
    }

    /// T_in(tau, qdot) = phi(tau qdot) tau / n_r at the input, with dT_in/dtau and
    /// dT_in/dqdot (for the Jacobian).
    pub fn input_torque(&self, tau: f64, dq: f64) -> (f64, f64, f64) {
        let (phi, dg) = self.factor(tau * dq);
        let x = tau * dq / self.band;
        let n = self.ratio;
        (
            phi * tau / n,
            (phi + x * dg) / n,
            tau * tau * dg / (self.band * n),
        )
    }
}

impl Powertrain {
    /// The powertrain of `motor` driving through reducer `r` (the actuator's fixed one or a
    /// catalog choice).
    pub fn new(r: &Reducer, motor: &Motor, friction_scale: f64) -> Self {
        Powertrain {
            ratio: r.ratio,
            efficiency: r.efficiency,
            inertia: motor.rotor_inertia + r.inertia,
            friction: friction_scale * (r.motor_viscous_friction + r.viscous_friction),
            power_flow: None,
        }
    }

    /// (n_r eta)^{-1}: what the reducer divides the load torque by on its way to the motor.
    pub fn load_factor(&self) -> f64 {
        1.0 / (self.ratio * self.efficiency)
    }

    /// T_in(tau, qdot), the torque the reducer takes at its input to deliver tau at joint
    /// speed qdot, with dT_in/dtau and dT_in/dqdot: tau / (n_r eta) by eq. (6), or the
    /// power-flow map ([`PowerFlow::input_torque`]).
    pub fn input_torque(&self, tau: f64, dq: f64) -> (f64, f64, f64) {
        match self.power_flow {
            Some(f) => f.input_torque(tau, dq),
            None => (self.load_factor() * tau, self.load_factor(), 0.0),
        }
    }

    /// F_R of (21): the motor-side viscous torque per joint speed, b_eq n_r.
    pub fn viscous(&self) -> f64 {
        self.friction * self.ratio
    }

    /// Load torque tau_a that the motor torque leaves over for the mechanism: eq. (2) solved
    /// for tau_a.
    pub fn load_torque(&self, tm: f64, dqa: f64, ddqa: f64) -> f64 {
        (tm - self.inertia * self.ratio * ddqa - self.viscous() * dqa) / self.load_factor()
    }
}

/// Motor-side dynamics (17): H = J_eq Phi + (Phi Upsilon)^{-1} M_A (18) and
/// bias = (Phi Upsilon)^{-1} h_A + F_R qdot_a (19)-(21), where h_A = C_A qdot_a + g_A.
/// `m_a` and `h` are n x n row-major.
pub fn motor_side(
    pt: &[Powertrain],
    m_a: &[f64],
    h_a: &[f64],
    dqa: &[f64],
    h: &mut [f64],
    bias: &mut [f64],
) {
    let n = pt.len();
    for i in 0..n {
        let f = pt[i].load_factor();
        for j in 0..n {
            h[i * n + j] = f * m_a[i * n + j];
        }
        h[i * n + i] += pt[i].inertia * pt[i].ratio;
        bias[i] = f * h_a[i] + pt[i].viscous() * dqa[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_torque_inverts_eq_2() {
        let p = Powertrain {
            ratio: 120.0,
            efficiency: 0.85,
            inertia: 7e-3,
            friction: 1.5e-3,
            power_flow: None,
        };
        let (tau, dq, ddq) = (2400.0, 0.4, -1.2);
        let tm =
            p.inertia * p.ratio * ddq + p.friction * p.ratio * dq + tau / (p.ratio * p.efficiency);
        assert!((p.load_torque(tm, dq, ddq) - tau).abs() < 1e-9 * tau);
    }

    fn flow() -> PowerFlow {
        PowerFlow {
            ratio: 100.0,
            efficiency: 0.8,
            backdrive_efficiency: 0.6,
            band: 5.0,
        }
    }

    #[test]
    fn power_flow_limits_and_sign_of_the_loss() {
        let f = flow();
        let (tau, n) = (400.0, 100.0);
        // far outside the band: the two branches of the sharp model
        let (motoring, _, _) = f.input_torque(tau, 1.0);
        assert!((motoring - tau / (0.8 * n)).abs() < 1e-9 * motoring);
        let (braking, _, _) = f.input_torque(tau, -1.0);
        assert!((braking - 0.6 * tau / n).abs() < 1e-9 * braking);
        // loss = T_in n qdot - tau qdot >= 0 everywhere, inside the band too
        for i in -400..=400 {
            let dq = f64::from(i) * 1e-4;
            let (t_in, _, _) = f.input_torque(tau, dq);
            let loss = t_in * n * dq - tau * dq;
            assert!(loss >= -1e-12, "loss {loss} at qdot {dq}");
        }
    }

    #[test]
    fn power_flow_factor_is_the_tanh_and_sech_formula() {
        let f = flow();
        let (a, b) = (1.0 / 0.8 - 1.0, 1.0 - 0.6);
        let (c, d) = (0.5 * (a + b), 0.5 * (a - b));
        for i in -3000..=3000 {
            // x = P / P_0 from -750 to 750, densest near 0
            let x = f64::from(i).powi(3) * 2.8e-8;
            let (phi, dg) = f.factor(x * f.band);
            let (t, sech) = (x.tanh(), 1.0 / x.cosh());
            let g = c * t + d * (1.0 - sech);
            assert!((phi - (1.0 + g)).abs() < 4e-16, "phi at x = {x}");
            let want = sech * (c * sech + d * t);
            assert!((dg - want).abs() < 1e-15, "dphi/dx at x = {x}");
            // the loss P g(x) keeps the sign of P in the band: g itself, not just 1 + g
            assert!((phi - 1.0) * x >= 0.0, "g = {} at x = {x}", phi - 1.0);
        }
        assert_eq!(f.factor(0.0), (1.0, c));
        assert_eq!(f.factor(f64::INFINITY).0, 1.0 + a);
        assert!(f.factor(f64::NAN).0.is_nan());
    }

    #[test]
    fn power_flow_derivatives_match_finite_differences() {
        let f = flow();
        for &(tau, dq) in &[(400.0, 0.01), (-250.0, 0.004), (30.0, -0.2), (400.0, 2.0)] {
            let (_, dt, dw) = f.input_torque(tau, dq);
            let h = 1e-6;
            let fd_t = (f.input_torque(tau + h, dq).0 - f.input_torque(tau - h, dq).0) / (2.0 * h);
            let hw = 1e-8;
            let fd_w =
                (f.input_torque(tau, dq + hw).0 - f.input_torque(tau, dq - hw).0) / (2.0 * hw);
            assert!(
                (dt - fd_t).abs() < 1e-6 * fd_t.abs().max(1e-3),
                "{dt} vs {fd_t}"
            );
            assert!(
                (dw - fd_w).abs() < 1e-5 * fd_w.abs().max(1e-3),
                "{dw} vs {fd_w}"
            );
        }
    }
}
