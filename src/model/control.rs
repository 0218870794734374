//! Field-oriented control: PI current loops (38)-(41) and the computed-torque outer loop (44).

/// The six gains of one joint (one column of the paper's x_c, Section IV.B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGains {
    /// K_p,q, V/A
    pub kp_q: f64,
    /// K_p,d, V/A
    pub kp_d: f64,
    /// K_I,q, V/(A s)
    pub ki_q: f64,
    /// K_I,d, V/(A s)
    pub ki_d: f64,
    /// K_1, 1/s^2
    pub k1: f64,
    /// K_2, 1/s
    pub k2: f64,
}

impl JointGains {
    /// Gains whose d and q current loops are tuned alike (K_p,d = K_p,q, K_I,d = K_I,q), as
    /// hand-tuned designs usually are.
    pub fn equal_loops(kp: f64, ki: f64, k1: f64, k2: f64) -> Self {
        JointGains {
            kp_q: kp,
            kp_d: kp,
            ki_q: ki,
            ki_d: ki,
            k1,
            k2,
        }
    }
}

/// The acceleration (44) asks of the model, a* = qdd* + K_1 e + K_2 edot (with the correction
/// K_2 P -> K_2 edot, docs/model.md section 3), per joint into `out`.
pub fn reference_acceleration(
    ddq_ref: &[f64],
    e: &[f64],
    de: &[f64],
    gains: &[JointGains],
    out: &mut [f64],
) {
    for (j, (a, g)) in out.iter_mut().zip(gains).enumerate() {
        *a = ddq_ref[j] + g.k1 * e[j] + g.k2 * de[j];
    }
}

/// Desired motor torques, eq. (44): T_m* = H a* + D qdot + F_R qdot + G with a* from
/// [`reference_acceleration`], where `bias` holds the last three. Under T_m = T_m* the closed
/// loop is (45): edd = -K_1 e - K_2 edot. a* was once formed inside the product, n times per
/// joint; formed once, the same sums took callgrind's count over 5 of the UR10 bench designs
/// (`tests/six_axis_instructions.rs`) from 650.3 to 639.7 M instructions.
pub fn computed_torque(h: &[f64], bias: &[f64], accel: &[f64], out: &mut [f64]) {
    let n = accel.len();
    for ((o, b), row) in out.iter_mut().zip(bias).zip(h.chunks_exact(n)) {
        let mut t = *b;
        for (hij, a) in row.iter().zip(accel) {
            t += hij * a;
        }
        *o = t;
    }
}

/// PI voltage command of one current loop, eqs. (38)-(39): v* = K_p (i* - i) + K_I z, with z
/// the running integral of (i* - i).
pub fn pi_voltage(kp: f64, ki: f64, i_ref: f64, i: f64, integral: f64) -> f64 {
    kp * (i_ref - i) + ki * integral
}
