//! The motor-reducer-load powertrain of each actuated joint, eqs. (2)-(6) and (17)-(21).
//!
//! All the powertrain matrices are diagonal, so they are kept per joint, and the coupled
//! matrices H, D, G of (17) are formed from the mechanism's M_A and h_A on the fly.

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
        }
    }

    /// (n_r eta)^{-1}: what the reducer divides the load torque by on its way to the motor.
    pub fn load_factor(&self) -> f64 {
        1.0 / (self.ratio * self.efficiency)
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
        };
        let (tau, dq, ddq) = (2400.0, 0.4, -1.2);
        let tm =
            p.inertia * p.ratio * ddq + p.friction * p.ratio * dq + tau / (p.ratio * p.efficiency);
        assert!((p.load_torque(tm, dq, ddq) - tau).abs() < 1e-9 * tau);
    }
}
