//! The closed-loop mechatronic model (46)-(49) as a first-order ODE, with its signals.
//!
//! State layout, n = n_a joints, each block n long:
//! `[q_a, qdot_a, i_q, i_d, z_q, z_d | quadratures]`, where z are the PI integrator states of
//! (38)-(39). The quadratures are running integrals of what the objectives and the RMS
//! constraints need (50)-(52), (57), (60), (62), (76), (77); they ride along as ODE states so
//! that both integrators integrate them to their own order, and they never feed back. The
//! Jacobian has their rows too (how each integrand moves with the currents, voltages and
//! speeds), for a stiff stepper that steps them (RODASP's stages); ROS34PW2 steps the core
//! states only, and the fast mode sums the quadratures from the accepted points
//! (`crate::sim::quadrature`).

use crate::model::control::{computed_torque, pi_voltage, reference_acceleration, JointGains};
use crate::model::pmsm::Pmsm;
use crate::model::powertrain::{motor_side, Powertrain};
use crate::sim::integrate::{OdeSystem, StepMatrix, StiffSystem};
use crate::sim::motion::Cycle;
use crate::sim::rodasp::TimeDependent;
use crate::sim::slopes::{Evaluated, MotorSide, Slopes};

/// What the simulator needs of the mechanism: eq. (12) in the actuated coordinates.
pub trait Mechanics {
    /// M_A (n x n, row-major) and h_A = C_A qdot_a + g_A. C_A must be the Christoffel form
    /// of M_A, as it is for any mechanism (eqs. 12-16): the Jacobian's speed columns are
    /// formed from dM_A/dq_a on that ground (`crate::sim::slopes`).
    fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]);
    /// Coordinates that M_A and h_A do not depend on at all (a waist turning about the
    /// vertical, say): the Jacobian takes no differences along them.
    fn cyclic_coordinates(&self) -> Vec<usize> {
        Vec::new()
    }
}

/// Per-joint magnitudes (the motor's limits, say) that set what "accurate" means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// A, |i_dq|
    pub current: f64,
    /// rad/s at the joint
    pub speed: f64,
    /// V, |v_dq|
    pub voltage: f64,
    /// N m at the motor shaft
    pub torque: f64,
    /// s, the run's length
    pub duration: f64,
}

/// The RMS quadratures are measured against this fraction of their limit: the margins they
/// feed must agree with the reference within 0.5 % of the limit. 2 % passes
/// `tests/sim_accuracy.rs` with room to spare. (With the Jacobian of an earlier version, which
/// lacked the mechanism's terms, 5 % and 10 % missed on the RMS voltage of a ringing design,
/// design 11 there; with the full Jacobian that design's error is 100 times smaller.)
const RMS_FLOOR: f64 = 0.02;

/// Error-control magnitudes of every state. The quadratures are controlled too: the RMS
/// constraints (57), (60), (62) and f1 are integrals of fast signals (the PI voltages spike
/// with each current transient), and a step that is accurate for the states can still
/// misjudge them. Their floors are [`RMS_FLOOR`] of the limit's RMS over the run (1 % for f1).
fn error_scales(l: Layout, motion: &Cycle, scales: &[Scale]) -> Vec<f64> {
    let mut out = vec![0.0; l.dim()];
    let sq = |x: f64, t: f64, frac: f64| (frac * x).powi(2) * t;
    let mut power = 0.0;
    let mut travel_sq = 0.0;
    let travels = motion.travel();
    for (k, s) in scales.iter().enumerate() {
        let travel = travels[k].max(1e-3);
        out[l.q(k)] = travel;
        out[l.w(k)] = s.speed;
        out[l.iq(k)] = s.current;
        out[l.id(k)] = s.current;
        // z is an integral of current error: a current times the electrical time scale
        out[l.zq(k)] = 1e-3 * s.current;
        out[l.zd(k)] = 1e-3 * s.current;
        out[l.torque_sq(k)] = sq(s.torque, s.duration, RMS_FLOOR);
        out[l.current_sq(k)] = sq(s.current, s.duration, RMS_FLOOR);
        out[l.voltage_sq(k)] = sq(s.voltage, s.duration, RMS_FLOOR);
        power += s.voltage * s.current;
        travel_sq += travel * travel;
    }
    out[l.energy()] = sq(power, scales.first().map_or(1.0, |s| s.duration), 0.01);
    out[l.tracking()] = 0.01 * travel_sq;
    out
}

/// One actuated joint's drive: motor, gains and powertrain as the plant has it and as the
/// controller believes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub motor: Pmsm,
    pub gains: JointGains,
    pub plant: Powertrain,
    pub nominal: Powertrain,
}

/// Index arithmetic of the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub n: usize,
    /// Whether the tau_a^2 quadratures ride at the end ([`Layout::load_torque_sq`]).
    pub load_torque: bool,
}

impl Layout {
    /// The layout of n joints, without the tau_a^2 quadratures.
    pub fn new(n: usize) -> Self {
        Layout {
            n,
            load_torque: false,
        }
    }

    pub fn q(self, k: usize) -> usize {
        k
    }
    pub fn w(self, k: usize) -> usize {
        self.n + k
    }
    pub fn iq(self, k: usize) -> usize {
        2 * self.n + k
    }
    pub fn id(self, k: usize) -> usize {
        3 * self.n + k
    }
    pub fn zq(self, k: usize) -> usize {
        4 * self.n + k
    }
    pub fn zd(self, k: usize) -> usize {
        5 * self.n + k
    }
    /// Number of dynamic (non-quadrature) states.
    pub fn core(self) -> usize {
        6 * self.n
    }
    /// Integral of T_m^2, per joint.
    pub fn torque_sq(self, k: usize) -> usize {
        6 * self.n + k
    }
    /// Integral of i_q^2 + i_d^2, per joint.
    pub fn current_sq(self, k: usize) -> usize {
        7 * self.n + k
    }
    /// Integral of v_q^2 + v_d^2, per joint.
    pub fn voltage_sq(self, k: usize) -> usize {
        8 * self.n + k
    }
    /// f_1 so far, eq. (76).
    pub fn energy(self) -> usize {
        9 * self.n
    }
    /// f_2 so far, eq. (77).
    pub fn tracking(self) -> usize {
        9 * self.n + 1
    }
    pub fn dim(self) -> usize {
        self.load_torque_sq(0) + if self.load_torque { self.n } else { 0 }
    }
    /// States under step-size control: all but the energy quadratures, which ride along
    /// without a say in the step (so that adding them left every trajectory as it was).
    pub fn controlled(self) -> usize {
        9 * self.n + 2
    }
    /// The first of the [`ENERGY_QUADRATURES`] per-run energy integrals, J: electrical
    /// energy drawn from the DC bus, returned to it, copper loss, viscous friction loss,
    /// reducer loss (in that order; see [`crate::sim::metrics::Energy`]).
    pub fn energy_quadratures(self) -> usize {
        self.controlled()
    }
    /// Integral of tau_a^2 per joint, for the reducer's rated (RMS) output torque; after
    /// the energy integrals and, like them, without a say in the step. Only with
    /// `load_torque` (a run that checks a rated reducer): it costs 6.7 % of the instructions
    /// of a run of the paper's case, which needs none.
    pub fn load_torque_sq(self, k: usize) -> usize {
        self.energy_quadratures() + ENERGY_QUADRATURES + k
    }
}

/// How many energy integrals ride at the end of the state (see [`Layout::energy_quadratures`]).
pub const ENERGY_QUADRATURES: usize = 5;

/// Algebraic signals at one evaluation point, per joint.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    /// e = q_a* - q_a, eq. (42)
    pub e: Vec<f64>,
    /// edot, eq. (43)
    pub de: Vec<f64>,
    pub qdd: Vec<f64>,
    /// a* = qdd* + K_1 e + K_2 edot, the acceleration (44) asks of the controller's model
    pub accel_ref: Vec<f64>,
    /// I_q*, eq. (40)
    pub iq_ref: Vec<f64>,
    pub vq: Vec<f64>,
    pub vd: Vec<f64>,
    /// Shaft torque T_m, eq. (47)
    pub tm: Vec<f64>,
    /// T_m*, eq. (44)
    pub tm_ref: Vec<f64>,
    /// Load torque tau_a at the reducer output, eq. (12)
    pub tau: Vec<f64>,
    /// Motor speed n_r qdot_a, rad/s
    pub motor_speed: Vec<f64>,
    /// Electrical angle theta_e = n_P n_r q_a, eq. (22)
    pub theta_e: Vec<f64>,
    /// P_M = W_E + W_M per joint, eq. (75)
    pub power: Vec<f64>,
}

impl Signals {
    fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Signals {
            e: z.clone(),
            de: z.clone(),
            qdd: z.clone(),
            accel_ref: z.clone(),
            iq_ref: z.clone(),
            vq: z.clone(),
            vd: z.clone(),
            tm: z.clone(),
            tm_ref: z.clone(),
            tau: z.clone(),
            motor_speed: z.clone(),
            theta_e: z.clone(),
            power: z,
        }
    }
}

/// Buffers reused by every evaluation, so that the hot loop never allocates.
#[derive(Debug, Clone)]
struct Workspace {
    m_a: Vec<f64>,
    h_a: Vec<f64>,
    h_plant: Vec<f64>,
    bias_plant: Vec<f64>,
    h_nom: Vec<f64>,
    bias_nom: Vec<f64>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    qref: Vec<f64>,
    dqref: Vec<f64>,
    ddqref: Vec<f64>,
    /// The plant's H^{-1} at the last evaluation (with the power-flow reducer: the inverse of
    /// the linearized [`flow_solve`] matrix, which is what dqdd/dT_m is).
    h_inv: Vec<f64>,
    slopes: Slopes,
    /// Power-flow reducer only ([`flow_solve`]): the plant's M_A and h_A, the Newton matrix,
    /// dT_in/dtau and dT_in/dqdot per joint, tau_a, the residual, and H^-1 scaled for the slopes.
    m_a_plant: Vec<f64>,
    h_a_plant: Vec<f64>,
    flow_a: Vec<f64>,
    flow_dt: Vec<f64>,
    flow_dw: Vec<f64>,
    flow_tau: Vec<f64>,
    flow_r: Vec<f64>,
    scaled_inv: Vec<f64>,
    /// Power-flow controller's model only ([`flow_command`]): per joint dT_in/dtau over the
    /// paper's 1/(n_r eta), and dT_in/dqdot, at the output torque the controller asks for.
    command_scale: Vec<f64>,
    command_dw: Vec<f64>,
    /// Power-flow reducer only ([`flow_solve`]): T_in per joint at the solution, which with
    /// `flow_dt` and `flow_dw` the loss and its slopes reuse ([`ClosedLoop::plant_input`]).
    flow_t_in: Vec<f64>,
    /// Power-flow reducer only: `flow_a`, the Newton matrix at the solution, and `h_inv`, its
    /// inverse, are still to be formed ([`ClosedLoop::flow_inverse`]).
    flow_inverse_due: bool,
    /// Power-flow reducer only ([`flow_solve`]): per joint, where the last solve converged,
    /// from which the next one starts; J_eq n_r per joint, and the Newton step.
    flow_start: Vec<FlowPoint>,
    flow_c: Vec<f64>,
    flow_x: Vec<f64>,
    /// Per joint k, the factors [`ClosedLoop::energy_entries`] multiplies joint k's slopes by,
    /// formed once per Jacobian ([`ClosedLoop::energy_factors`]): the bus power's
    /// 1.5 i_q,k K_p,q,k / k_t,k, and the reducer loss's dL_k/dT_in J_eq,k n_r,k.
    bus_factor: Vec<f64>,
    loss_factor: Vec<f64>,
}

/// One joint's reducer map T_in(tau, qdot) at a point, with its slopes dT_in/dtau and
/// dT_in/dqdot: its linearization there ([`flow_solve`]'s first guess).
#[derive(Debug, Clone, Copy)]
struct FlowPoint {
    tau: f64,
    qdot: f64,
    t_in: f64,
    dt: f64,
    dw: f64,
}

impl FlowPoint {
    /// Eq. (6)'s T_in = tau / (n_r eta), which is linear: a solve started from it starts from
    /// the paper's qdd.
    fn paper(p: &Powertrain) -> Self {
        FlowPoint {
            tau: 0.0,
            qdot: 0.0,
            t_in: 0.0,
            dt: p.load_factor(),
            dw: 0.0,
        }
    }
}

impl Workspace {
    /// Forms [`flow_solve`]'s Newton matrix A = diag(`flow_dt`) M_A + diag(`flow_c`) in
    /// `flow_a` and its inverse in `h_inv`. False when A is singular.
    fn invert_newton_matrix(&mut self, n: usize) -> bool {
        for i in 0..n {
            let row = &self.m_a_plant[i * n..(i + 1) * n];
            for (a, m) in self.flow_a[i * n..(i + 1) * n].iter_mut().zip(row) {
                *a = self.flow_dt[i] * m;
            }
            self.flow_a[i * n + i] += self.flow_c[i];
        }
        crate::sim::linalg::invert(
            &self.flow_a,
            n,
            &mut self.h_inv,
            &mut self.lu,
            &mut self.piv,
        )
    }

    /// What [`ClosedLoop::mechanics`] fills: plant H and bias, nominal H and bias.
    fn evaluated(&self) -> Evaluated<'_> {
        [&self.h_plant, &self.bias_plant, &self.h_nom, &self.bias_nom]
    }

    fn evaluated_mut(&mut self) -> [&mut Vec<f64>; 4] {
        [
            &mut self.h_plant,
            &mut self.bias_plant,
            &mut self.h_nom,
            &mut self.bias_nom,
        ]
    }
}

/// An evaluation set aside ([`ClosedLoop::exchange_evaluation`]).
pub struct EvaluationStore {
    ws: Workspace,
    sig: Signals,
    last_t: f64,
    last_x: Vec<f64>,
}

/// Newton iterations of [`flow_solve`] before a step is refused; from its first guess it
/// takes 1.3 on average (see there).
const FLOW_ITERATIONS: usize = 30;
/// [`flow_solve`]'s residual, relative to the torques it balances (rounding leaves ~1e-15).
const FLOW_TOLERANCE: f64 = 1e-12;

/// The plant's qdd with the power-flow reducer: per joint
/// T_m = J_eq n_r qdd + b_eq n_r qdot + T_in(tau_a, qdot) (eq. 2 with the reducer of
/// [`crate::model::powertrain::PowerFlow`]) with tau_a = M_A qdd + h_A (eq. 12). T_in
/// depends on the direction of the power, so on qdd itself: solved by Newton's method. Leaves
/// tau_a and T_in's derivatives in `ws`, from which the Newton matrix
/// A = J_eq n_r + diag(dT_in/dtau) M_A at the solution follows, whose inverse is dqdd/dT_m.
/// Only the Jacobian needs A and its inverse, at one evaluation in four or fewer, so they are
/// formed there ([`ClosedLoop::flow_inverse`]). False when a Newton matrix is singular or Newton does not
/// converge. (A is not singular as long as every dT_in/dtau > 0, as
/// [`crate::model::powertrain::PowerFlow`] has it: then A = diag(dT_in/dtau) (M_A +
/// diag(J_eq n_r / (dT_in/dtau))), an SPD matrix scaled, which [`flow_step`] solves by
/// Cholesky.)
///
/// The first guess is T_in linearized where the last solve converged (`ws.flow_start`), which
/// is one Newton step from there: the stages of a step, and the steps, lie close together, so
/// the guess is off by the map's curvature over that distance only. At the first call the
/// start is eq. (6)'s map, so the guess is the paper's qdd. Callgrind over 5 of the UR10 bench
/// designs: from the paper's qdd it took 3.54 residuals and 2.54 inverses (plus H's, for the
/// guess) a right-hand side; from this guess 2.26 residuals and as many Cholesky solves.
///
/// `N` is the number of joints when it is known at compile time, 0 for any number (as for
/// `crate::sim::step_matrix::BlockStep`): with it known the loops over the joints unroll, the
/// same operations in the same order. [`flow_solve_for`] picks N.
fn flow_solve<const N: usize>(
    pt: &[Powertrain],
    ws: &mut Workspace,
    tm: &[f64],
    w: &[f64],
    qdd: &mut [f64],
) -> bool {
    let n = if N == 0 { pt.len() } else { N };
    ws.flow_inverse_due = false;
    for i in 0..n {
        let at = ws.flow_start[i];
        let t_in = at.t_in + at.dt * (ws.h_a_plant[i] - at.tau) + at.dw * (w[i] - at.qdot);
        ws.flow_r[i] = tm[i] - pt[i].viscous() * w[i] - t_in;
        ws.flow_dt[i] = at.dt;
    }
    if !flow_step::<N>(pt, ws) {
        return false;
    }
    qdd[..n].copy_from_slice(&ws.flow_x[..n]);
    for _ in 0..FLOW_ITERATIONS {
        // the largest residual relative to the torques it balances
        let mut worst = 0.0_f64;
        for i in 0..n {
            let row = &ws.m_a_plant[i * n..(i + 1) * n];
            let tau = row.iter().zip(&*qdd).map(|(m, a)| m * a).sum::<f64>() + ws.h_a_plant[i];
            let p = &pt[i];
            let (t_in, dt, dw) = p.input_torque(tau, w[i]);
            let (accel, viscous) = (p.inertia * p.ratio * qdd[i], p.viscous() * w[i]);
            let r = tm[i] - accel - viscous - t_in;
            let size = tm[i].abs() + accel.abs() + viscous.abs() + t_in.abs() + f64::MIN_POSITIVE;
            ws.flow_tau[i] = tau;
            ws.flow_t_in[i] = t_in;
            ws.flow_dt[i] = dt;
            ws.flow_dw[i] = dw;
            ws.flow_r[i] = r;
            worst = worst.max(r.abs() / size);
        }
        if worst <= FLOW_TOLERANCE {
            for (i, start) in ws.flow_start[..n].iter_mut().enumerate() {
                *start = FlowPoint {
                    tau: ws.flow_tau[i],
                    qdot: w[i],
                    t_in: ws.flow_t_in[i],
                    dt: ws.flow_dt[i],
                    dw: ws.flow_dw[i],
                };
            }
            ws.flow_inverse_due = true;
            return true;
        }
        if !worst.is_finite() || !flow_step::<N>(pt, ws) {
            return false;
        }
        for (a, d) in qdd.iter_mut().zip(&ws.flow_x) {
            *a += d;
        }
    }
    false
}

/// `ws.flow_x` = A^-1 `ws.flow_r` for the Newton matrix A = diag(`ws.flow_dt`) M_A +
/// diag(`ws.flow_c`), `ws.flow_c` = J_eq n_r, of [`flow_solve`]: by Cholesky ([`crate::sim::linalg::solve_scaled_spd`]),
/// or, should A not have that form in rounding, through its inverse (into `ws.h_inv`, which
/// [`ClosedLoop::flow_inverse`] forms anew when the Jacobian wants it). False when A is
/// singular. Callgrind over 5 of the UR10 bench designs: the 6 x 6 inverse took 1,350
/// instructions.
fn flow_step<const N: usize>(pt: &[Powertrain], ws: &mut Workspace) -> bool {
    let n = if N == 0 { pt.len() } else { N };
    let (a, s, c, r) = (&ws.m_a_plant, &ws.flow_dt, &ws.flow_c, &ws.flow_r);
    if crate::sim::linalg::solve_scaled_spd::<N>(a, s, c, r, &mut ws.flow_x, &mut ws.lu) {
        return true;
    }
    if !ws.invert_newton_matrix(n) {
        return false;
    }
    for (x, row) in ws.flow_x.iter_mut().zip(ws.h_inv.chunks_exact(n)) {
        *x = row.iter().zip(&ws.flow_r).map(|(h, r)| h * r).sum();
    }
    true
}

type FlowSolve = fn(&[Powertrain], &mut Workspace, &[f64], &[f64], &mut [f64]) -> bool;

/// [`flow_solve`] compiled for `n` joints up to 7, the general one beyond. Callgrind over 5
/// of the UR10 bench designs: 938.5 -> 916.7 million instructions, the same results.
fn flow_solve_for(n: usize) -> FlowSolve {
    match n {
        1 => flow_solve::<1>,
        2 => flow_solve::<2>,
        3 => flow_solve::<3>,
        4 => flow_solve::<4>,
        5 => flow_solve::<5>,
        6 => flow_solve::<6>,
        7 => flow_solve::<7>,
        _ => flow_solve::<0>,
    }
}

/// The computed torque (44) through each power-flow reducer of the controller's model, so
/// that the controller inverts the map the plant follows. `tm_ref` holds (44) in the paper's
/// form T_m* = H a* + b = J_eq n_r a* + b_eq n_r qdot + f tau_d (f = 1/(n_r eta), eqs. 18-21),
/// where tau_d = M_A a* + h_A is the output torque the controller wants; for a power-flow
/// reducer that becomes J_eq n_r a* + b_eq n_r qdot + T_in(tau_d, qdot) (eq. 2 with the
/// reducer of [`crate::model::powertrain::PowerFlow`]), at the measured speed as the plant
/// has it. At rest T_in = tau_d / n_r, the plant's holding torque, so a held arm has no
/// offset. `accel(k)` is joint k's a* = qdd* + K_1 e + K_2 edot. Per such joint `scale` gets
/// dT_in/dtau / f (how much more the reducer passes on of a change in tau_d than (6) does)
/// and `speed` dT_in/dqdot, for the Jacobian ([`ClosedLoop::command_slopes`]); other joints
/// are left as they are.
fn flow_command(
    pt: &[Powertrain],
    accel: impl Fn(usize) -> f64,
    w: &[f64],
    tm_ref: &mut [f64],
    scale: &mut [f64],
    speed: &mut [f64],
) {
    for (k, p) in pt.iter().enumerate() {
        if p.power_flow.is_none() {
            continue;
        }
        let a = accel(k);
        let tau = p.load_torque(tm_ref[k], w[k], a);
        let (t_in, dt, dw) = p.input_torque(tau, w[k]);
        tm_ref[k] = p.inertia * p.ratio * a + p.viscous() * w[k] + t_in;
        scale[k] = dt / p.load_factor();
        speed[k] = dw;
    }
}

/// The reducer's loss, W, at output torque tau and joint speed dq (`energy_rates`):
/// (n_r T_in - tau) qdot, written for eq. (6) as tau qdot (1/eta - 1). `at` is
/// [`Powertrain::input_torque`] at (tau, dq) ([`ClosedLoop::plant_input`]), read only by the
/// power-flow reducer, here and in the two slopes below.
fn reducer_loss(p: &Powertrain, tau: f64, dq: f64, at: (f64, f64, f64)) -> f64 {
    match p.power_flow {
        None => tau * dq * (1.0 / p.efficiency - 1.0),
        Some(_) => (p.ratio * at.0 - tau) * dq,
    }
}

/// How [`reducer_loss`] moves with the reducer's input torque T_in, at fixed qdot, and with
/// qdot at fixed T_in (tau then follows T_in's inverse: dtau = (dT_in - T_in,qdot dqdot) /
/// T_in,tau). With L = (n_r T_in - tau) qdot: dL/dT_in = qdot (n_r - 1/T_in,tau) and
/// dL/dqdot = n_r T_in - tau + qdot T_in,qdot / T_in,tau; under eq. (6), T_in = tau/(n_r eta),
/// these are (1/eta - 1) qdot n_r eta and (1/eta - 1) tau.
fn reducer_loss_slopes(p: &Powertrain, tau: f64, dq: f64, at: (f64, f64, f64)) -> (f64, f64) {
    match p.power_flow {
        None => {
            let a = 1.0 / p.efficiency - 1.0;
            (a * dq * p.ratio * p.efficiency, a * tau)
        }
        Some(_) => {
            let (t_in, dt, dw) = at;
            (
                dq * (p.ratio - 1.0 / dt),
                p.ratio * t_in - tau + dq * dw / dt,
            )
        }
    }
}

/// How the output torque tau moves with the reducer's input torque T_in at fixed qdot, and
/// with qdot at fixed T_in: n_r eta and 0 under eq. (6); 1/T_in,tau and -T_in,qdot/T_in,tau
/// under the power-flow map (its inverse).
fn output_torque_slopes(p: &Powertrain, at: (f64, f64, f64)) -> (f64, f64) {
    match p.power_flow {
        None => (p.ratio * p.efficiency, 0.0),
        Some(_) => {
            let (_, dt, dw) = at;
            (1.0 / dt, -dw / dt)
        }
    }
}

/// How a model's motor-side H and bias are made, for the Jacobian's speed columns.
fn motor_side_form(drives: &[Drive], pick: impl Fn(&Drive) -> Powertrain) -> MotorSide {
    MotorSide {
        load_factor: drives.iter().map(|d| pick(d).load_factor()).collect(),
        viscous: drives.iter().map(|d| pick(d).viscous()).collect(),
    }
}

/// The closed loop (46)-(49): plant mechanics, PMSMs, FOC, and the controller's nominal model.
pub struct ClosedLoop<M: Mechanics> {
    layout: Layout,
    plant: M,
    /// The controller's model of the mechanism; `None` when it is exactly the plant.
    nominal: Option<M>,
    drives: Vec<Drive>,
    // Split out of `drives` once, because the hot loop wants them as slices.
    gains: Vec<JointGains>,
    plant_pt: Vec<Powertrain>,
    nominal_pt: Vec<Powertrain>,
    motion: Cycle,
    ws: Workspace,
    sig: Signals,
    /// Where the last successful evaluation was, so the Jacobian can reuse it.
    last_t: f64,
    last_x: Vec<f64>,
    scratch: Vec<f64>,
    /// Error-control magnitudes of the core states (see [`OdeSystem::scale`]).
    scales: Vec<f64>,
    /// The piece of the cycle the reference follows, and the payload state in force.
    piece: usize,
    payload: usize,
    /// (plant, controller's model) per payload state of the cycle; `None` at the one in force
    /// (it is `plant` and `nominal`) and at states never set up.
    payload_models: Vec<Option<(M, Option<M>)>>,
    /// Whether any plant reducer follows the power-flow model ([`flow_solve`]).
    power_flow: bool,
    /// Whether any reducer of the controller's model does ([`flow_command`]).
    controller_flow: bool,
}

impl<M: Mechanics> ClosedLoop<M> {
    /// `scales` give, per joint, the magnitudes that error control measures states against.
    pub fn new(
        plant: M,
        nominal: Option<M>,
        drives: Vec<Drive>,
        motion: impl Into<Cycle>,
        scales: &[Scale],
    ) -> Self {
        let motion: Cycle = motion.into();
        let n = drives.len();
        let z = |len: usize| vec![0.0; len];
        let layout = Layout::new(n);
        let scales = error_scales(layout, &motion, scales);
        let mut cyclic = plant.cyclic_coordinates();
        if let Some(nom) = &nominal {
            let also = nom.cyclic_coordinates();
            cyclic.retain(|k| also.contains(k));
        }
        let forms = [
            motor_side_form(&drives, |d| d.plant),
            motor_side_form(&drives, |d| d.nominal),
        ];
        // the power-flow reducer is applied after H and bias (`flow_solve`, `flow_command`):
        // its forms match
        let shared = nominal.is_none()
            && drives.iter().all(|d| {
                Powertrain {
                    power_flow: None,
                    ..d.plant
                } == Powertrain {
                    power_flow: None,
                    ..d.nominal
                }
            });
        let power_flow = drives.iter().any(|d| d.plant.power_flow.is_some());
        let controller_flow = drives.iter().any(|d| d.nominal.power_flow.is_some());
        let slopes = Slopes::new(forms, cyclic, shared);
        let plant_pt: Vec<Powertrain> = drives.iter().map(|d| d.plant).collect();
        ClosedLoop {
            layout,
            plant,
            nominal,
            gains: drives.iter().map(|d| d.gains).collect(),
            plant_pt: plant_pt.clone(),
            nominal_pt: drives.iter().map(|d| d.nominal).collect(),
            drives,
            motion,
            scales,
            ws: Workspace {
                m_a: z(n * n),
                h_a: z(n),
                h_plant: z(n * n),
                bias_plant: z(n),
                h_nom: z(n * n),
                bias_nom: z(n),
                lu: z(n * (n + 1)),
                piv: vec![0; n],
                qref: z(n),
                dqref: z(n),
                ddqref: z(n),
                h_inv: z(n * n),
                slopes,
                m_a_plant: z(n * n),
                h_a_plant: z(n),
                flow_a: z(n * n),
                flow_dt: z(n),
                flow_dw: z(n),
                flow_tau: z(n),
                flow_r: z(n),
                scaled_inv: z(n * n),
                command_scale: z(n),
                command_dw: z(n),
                flow_t_in: z(n),
                flow_inverse_due: false,
                flow_start: plant_pt.iter().map(FlowPoint::paper).collect(),
                flow_c: plant_pt.iter().map(|p| p.inertia * p.ratio).collect(),
                flow_x: z(n),
                bus_factor: z(n),
                loss_factor: z(n),
            },
            last_t: f64::NAN,
            last_x: z(layout.dim()),
            scratch: z(layout.dim()),
            sig: Signals::new(n),
            piece: 0,
            payload: 0,
            payload_models: Vec::new(),
            power_flow,
            controller_flow,
        }
    }

    /// Integrates tau_a^2 per joint too (for the RMS output torque) when `wanted`.
    pub fn with_load_torque_rms(mut self, wanted: bool) -> Self {
        if wanted && !self.layout.load_torque {
            self.layout.load_torque = true;
            let dim = self.layout.dim();
            // beyond the controlled states no scale is read
            self.scales.resize(dim, 0.0);
            self.last_x = vec![0.0; dim];
            self.scratch = vec![0.0; dim];
            self.last_t = f64::NAN;
        }
        self
    }

    /// The mechanics of the cycle's payload states (index as [`Cycle::payloads`]), `None` at
    /// state 0, which is the `plant` and `nominal` given to [`ClosedLoop::new`].
    pub fn with_payload_models(mut self, models: Vec<Option<(M, Option<M>)>>) -> Self {
        self.payload_models = models;
        self
    }

    /// Continues on piece `piece` of the cycle from a stop: the reference follows it, and
    /// plant and controller switch to its payload at this instant (the controller is told
    /// the load, as a robot controller is). Returns whether anything changed.
    pub fn enter(&mut self, piece: usize) -> bool {
        let changed = piece != self.piece;
        self.piece = piece;
        let wanted = self
            .motion
            .pieces
            .get(piece)
            .map_or(self.payload, |p| p.payload);
        if wanted == self.payload {
            return changed;
        }
        let Some((plant, nominal)) = self.payload_models.get_mut(wanted).and_then(Option::take)
        else {
            return changed;
        };
        let old = (
            std::mem::replace(&mut self.plant, plant),
            std::mem::replace(&mut self.nominal, nominal),
        );
        if self.payload_models.len() <= self.payload {
            self.payload_models.resize_with(self.payload + 1, || None);
        }
        self.payload_models[self.payload] = Some(old);
        self.payload = wanted;
        self.last_t = f64::NAN;
        true
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    pub fn motion(&self) -> &Cycle {
        &self.motion
    }

    /// Takes the mechanism's slopes again after `fraction` of the usual moves
    /// ([`Slopes::refresh_after`]).
    pub fn refresh_slopes_after(&mut self, fraction: f64) {
        self.ws.slopes.refresh_after(fraction);
    }

    /// The current loops' rates (K_p + R)/L, 1/s, by state index of i_q and i_d: how stiff
    /// they are (`crate::sim::dense`).
    pub fn current_loop_rates(&self) -> Vec<(usize, f64)> {
        let l = self.layout;
        self.drives
            .iter()
            .enumerate()
            .flat_map(|(k, d)| {
                let (m, g) = (d.motor, d.gains);
                [
                    (l.iq(k), (g.kp_q + m.resistance) / m.lq),
                    (l.id(k), (g.kp_d + m.resistance) / m.ld),
                ]
            })
            .collect()
    }

    /// Signals of the most recent evaluation.
    pub fn signals(&self) -> &Signals {
        &self.sig
    }

    /// A place to keep an evaluation in while the closed loop is evaluated elsewhere
    /// ([`ClosedLoop::exchange_evaluation`]).
    pub fn evaluation_store(&self) -> EvaluationStore {
        EvaluationStore {
            ws: self.ws.clone(),
            sig: self.sig.clone(),
            last_t: f64::NAN,
            last_x: self.last_x.clone(),
        }
    }

    /// Exchanges what the last evaluation left (signals, mechanics, H^-1, the point) with
    /// `store`'s, in O(1). An observer that evaluates between the steps (the peak search, the
    /// sampled signals) puts the accepted point's evaluation aside first and brings it back
    /// after, so that the Jacobian there still finds it, as the stepper expects; evaluating
    /// it again cost 1 % of a run's instructions. The mechanism's slopes stay: they belong to
    /// the Jacobian, not to an evaluation. Everything [`ClosedLoop::evaluate`] writes lives
    /// in `ws`, `sig`, `last_t` and `last_x`.
    pub fn exchange_evaluation(&mut self, store: &mut EvaluationStore) {
        std::mem::swap(&mut self.ws, &mut store.ws);
        std::mem::swap(&mut self.ws.slopes, &mut store.ws.slopes);
        std::mem::swap(&mut self.sig, &mut store.sig);
        std::mem::swap(&mut self.last_t, &mut store.last_t);
        std::mem::swap(&mut self.last_x, &mut store.last_x);
    }

    /// The unpowered start: at rest at the motion's start, currents and integrators zero.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.layout.dim()];
        x[..self.layout.n].copy_from_slice(&self.motion.start);
        x
    }

    /// The holding start: at rest, every drive holding its gravity load in the steady state
    /// of the design's own loops under the reference held at its start (what the drive did
    /// before the move). Solved from f = 0 over the core states:
    /// - q' = qdot = 0 and qdot' = H^-1 (T_m - bias) = 0: T_m = bias(q, 0), the gravity load
    ///   at the motor shaft (46);
    /// - z_d' = -i_d = 0, so T_m = 1.5 n_P lambda i_q (47): i_q = bias / k_t;
    /// - i_d' = v_d / L_d = 0 with i_d = 0: z_d = 0;
    /// - z_q' = I_q* - i_q = 0: the controller's torque (44) must equal the plant's load,
    ///   which holds at q = q_start when the controller's model is the plant; with a
    ///   mismatched plant it holds a little off the start, where K_1 e makes up the
    ///   difference (`holding_position`);
    /// - i_q' = (v_q - R i_q) / L_q = 0 with v_q = K_I z_q (the PI's error is zero):
    ///   z_q = R i_q / K_I.
    ///
    /// With a quintic reference the state's derivative is zero at t = 0; a step reference
    /// moves the set-point at t = 0 itself, so there only the arm's hold is steady.
    pub fn holding_state(&mut self) -> Vec<f64> {
        let l = self.layout;
        let q = self.holding_position();
        let rest = vec![0.0; l.n];
        self.mechanics(&q, &rest);
        let mut x = vec![0.0; l.dim()];
        x[..l.n].copy_from_slice(&q);
        for (k, d) in self.drives.iter().enumerate() {
            let iq = self.rest_load(k) / d.motor.torque_per_iq(0.0);
            x[l.iq(k)] = iq;
            // without integral action no current is steady; the integrator then starts empty
            if d.gains.ki_q != 0.0 {
                x[l.zq(k)] = d.motor.resistance * iq / d.gains.ki_q;
            }
        }
        x
    }

    /// Where the held arm rests: q with T_m*(q) = bias_plant(q) at rest, the controller's
    /// torque (44) for the reference held at the start against the plant's load. That is
    /// the start itself unless the plant differs from the controller's model; then Newton's
    /// method from the start, with a forward-difference Jacobian. Should it not converge
    /// (a mismatch no gain can hold), the start: the run then begins with a small transient.
    fn holding_position(&mut self) -> Vec<f64> {
        let n = self.layout.n;
        let start = self.motion.start.clone();
        let mut q = start.clone();
        let mut r = self.holding_residual(&q);
        let scale = self
            .ws
            .bias_plant
            .iter()
            .fold(1.0_f64, |m, b| m.max(b.abs()));
        let mut jac = vec![0.0; n * n];
        for _ in 0..20 {
            if r.iter().all(|v| v.abs() <= 1e-13 * scale) {
                return q;
            }
            for j in 0..n {
                let dq = 1e-7 * (1.0 + q[j].abs());
                let mut qp = q.clone();
                qp[j] += dq;
                let rp = self.holding_residual(&qp);
                for i in 0..n {
                    jac[i * n + j] = (rp[i] - r[i]) / dq;
                }
            }
            let mut inv = vec![0.0; n * n];
            let (mut lu, mut piv) = (vec![0.0; n * (n + 1)], vec![0; n]);
            if !crate::sim::linalg::invert(&jac, n, &mut inv, &mut lu, &mut piv) {
                break;
            }
            for i in 0..n {
                q[i] -= (0..n).map(|j| inv[i * n + j] * r[j]).sum::<f64>();
            }
            r = self.holding_residual(&q);
        }
        if r.iter().all(|v| v.abs() <= 1e-9 * scale) {
            q
        } else {
            start
        }
    }

    /// T_m*(q) - bias_plant(q) at rest with the reference held at the start.
    fn holding_residual(&mut self, q: &[f64]) -> Vec<f64> {
        let n = self.layout.n;
        let rest = vec![0.0; n];
        self.mechanics(q, &rest);
        let e: Vec<f64> = self
            .motion
            .start
            .iter()
            .zip(q)
            .map(|(s, q)| s - q)
            .collect();
        let (mut accel_ref, mut tm_ref) = (vec![0.0; n], vec![0.0; n]);
        reference_acceleration(&rest, &e, &rest, &self.gains, &mut accel_ref);
        computed_torque(&self.ws.h_nom, &self.ws.bias_nom, &accel_ref, &mut tm_ref);
        let (mut scale, mut speed) = (vec![0.0; n], vec![0.0; n]);
        let accel = |k: usize| self.gains[k].k1 * e[k];
        flow_command(
            &self.nominal_pt,
            accel,
            &rest,
            &mut tm_ref,
            &mut scale,
            &mut speed,
        );
        tm_ref
            .iter()
            .enumerate()
            .map(|(k, t)| t - self.rest_load(k))
            .collect()
    }

    /// The plant's motor-side load of joint k at rest (qdot = qdd = 0), right after
    /// [`ClosedLoop::mechanics`] at rest: the bias, or with the power-flow reducer its input
    /// torque at zero power.
    fn rest_load(&self, k: usize) -> f64 {
        match self.plant_pt[k].power_flow {
            Some(f) => f.input_torque(self.ws.h_a_plant[k], 0.0).0,
            None => self.ws.bias_plant[k],
        }
    }

    /// Evaluates the mechanism for plant and controller, filling H and bias for both.
    fn mechanics(&mut self, q: &[f64], w: &[f64]) {
        let ws = &mut self.ws;
        self.plant.mass_and_bias(q, w, &mut ws.m_a, &mut ws.h_a);
        if self.power_flow {
            ws.m_a_plant.copy_from_slice(&ws.m_a);
            ws.h_a_plant.copy_from_slice(&ws.h_a);
        }
        motor_side(
            &self.plant_pt,
            &ws.m_a,
            &ws.h_a,
            w,
            &mut ws.h_plant,
            &mut ws.bias_plant,
        );
        match self.nominal.as_mut() {
            Some(nom) => {
                nom.mass_and_bias(q, w, &mut ws.m_a, &mut ws.h_a);
                motor_side(
                    &self.nominal_pt,
                    &ws.m_a,
                    &ws.h_a,
                    w,
                    &mut ws.h_nom,
                    &mut ws.bias_nom,
                );
            }
            None => {
                ws.h_nom.copy_from_slice(&ws.h_plant);
                ws.bias_nom.copy_from_slice(&ws.bias_plant);
            }
        }
    }

    /// The right-hand side and all signals at (t, x). Returns false when H is singular or the
    /// state is not finite, in which case `dx` is filled with NaN so the integrator rejects it.
    fn evaluate(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool {
        self.last_t = f64::NAN;
        let l = self.layout;
        let n = l.n;
        let (q, w) = (&x[..n], &x[n..2 * n]);
        self.mechanics(q, w);
        self.motion.at(
            self.piece,
            t,
            &mut self.ws.qref,
            &mut self.ws.dqref,
            &mut self.ws.ddqref,
        );
        let sig = &mut self.sig;
        for k in 0..n {
            sig.e[k] = self.ws.qref[k] - q[k];
            sig.de[k] = self.ws.dqref[k] - w[k];
        }
        let ws = &mut self.ws;
        reference_acceleration(&ws.ddqref, &sig.e, &sig.de, &self.gains, &mut sig.accel_ref);
        computed_torque(&ws.h_nom, &ws.bias_nom, &sig.accel_ref, &mut sig.tm_ref);
        if self.controller_flow {
            let accel_ref = &sig.accel_ref;
            let accel = |k: usize| accel_ref[k];
            flow_command(
                &self.nominal_pt,
                accel,
                w,
                &mut sig.tm_ref,
                &mut ws.command_scale,
                &mut ws.command_dw,
            );
        }
        for (k, d) in self.drives.iter().enumerate() {
            let (iq, id) = (x[l.iq(k)], x[l.id(k)]);
            let gk = d.gains;
            sig.iq_ref[k] = d.motor.iq_for_torque(sig.tm_ref[k]);
            sig.vq[k] = pi_voltage(gk.kp_q, gk.ki_q, sig.iq_ref[k], iq, x[l.zq(k)]);
            sig.vd[k] = pi_voltage(gk.kp_d, gk.ki_d, 0.0, id, x[l.zd(k)]);
            let ratio = d.plant.ratio;
            sig.motor_speed[k] = ratio * w[k];
            sig.theta_e[k] = d.motor.pole_pairs * ratio * q[k];
            let omega_e = d.motor.pole_pairs * sig.motor_speed[k];
            let (diq, did) = d
                .motor
                .current_derivatives(sig.vq[k], sig.vd[k], iq, id, omega_e);
            dx[l.iq(k)] = diq;
            dx[l.id(k)] = did;
            dx[l.zq(k)] = sig.iq_ref[k] - iq;
            dx[l.zd(k)] = -id;
            sig.tm[k] = d.motor.torque(iq, id);
            // (75) with the copper loss of three phases under the amplitude-invariant transform
            sig.power[k] =
                1.5 * d.motor.resistance * (iq * iq + id * id) + sig.tm[k] * sig.motor_speed[k];
        }
        // (46): qdd = H^{-1} (T_m - D qdot - F qdot - G)
        // H^{-1} itself rather than its factors: the Jacobian needs it too (with the power-flow
        // reducer it needs its Newton matrix's inverse instead: `flow_solve`)
        let ws = &mut self.ws;
        if self.power_flow {
            if !flow_solve_for(n)(&self.plant_pt, ws, &sig.tm, w, &mut sig.qdd) {
                dx.fill(f64::NAN);
                return false;
            }
        } else {
            if !crate::sim::linalg::invert(&ws.h_plant, n, &mut ws.h_inv, &mut ws.lu, &mut ws.piv) {
                dx.fill(f64::NAN);
                return false;
            }
            for (i, row) in ws.h_inv.chunks_exact(n).enumerate() {
                sig.qdd[i] = row
                    .iter()
                    .zip(&sig.tm)
                    .zip(&ws.bias_plant)
                    .map(|((a, tm), b)| a * (tm - b))
                    .sum();
            }
        }
        for (k, d) in self.drives.iter().enumerate() {
            dx[l.q(k)] = w[k];
            dx[l.w(k)] = sig.qdd[k];
            sig.tau[k] = if self.power_flow {
                ws.flow_tau[k]
            } else {
                d.plant.load_torque(sig.tm[k], w[k], sig.qdd[k])
            };
            let i_sq = x[l.iq(k)].powi(2) + x[l.id(k)].powi(2);
            dx[l.torque_sq(k)] = sig.tm[k] * sig.tm[k];
            dx[l.current_sq(k)] = i_sq;
            dx[l.voltage_sq(k)] = sig.vq[k] * sig.vq[k] + sig.vd[k] * sig.vd[k];
            if l.load_torque {
                dx[l.load_torque_sq(k)] = sig.tau[k] * sig.tau[k];
            }
        }
        dx[l.energy()] = sig.power.iter().map(|p| p * p).sum();
        dx[l.tracking()] = sig.e.iter().map(|e| e * e).sum();
        self.energy_rates(x, dx);
        // without the early exit the test vectorizes: -0.4 % of the instructions of the
        // UR10 and the paper's workloads (callgrind, `tests/*_instructions.rs`)
        let ok = dx.iter().fold(true, |ok, v| ok & v.is_finite());
        if ok {
            self.last_t = t;
            self.last_x.copy_from_slice(x);
        } else {
            self.last_t = f64::NAN;
        }
        ok
    }
}

impl<M: Mechanics> ClosedLoop<M> {
    /// The power-flow reducer's T_in, dT_in/dtau and dT_in/dqdot of joint k at the last
    /// evaluation, as [`flow_solve`] left them, for the loss and its slopes: each new one would
    /// be a tanh and a cosh, and the Jacobian's loss rows wanted some 4 n_a^2 of them per call.
    /// Only a joint whose plant has that reducer reads them, and then `flow_solve` has run.
    fn plant_input(&self, k: usize) -> (f64, f64, f64) {
        let ws = &self.ws;
        (ws.flow_t_in[k], ws.flow_dt[k], ws.flow_dw[k])
    }

    /// The integrands of the energy quadratures, from the signals just computed. The drives
    /// share one DC bus, as a robot cabinet's do: what one axis regenerates another may draw,
    /// so "drawn" and "returned" split the sum of the drives' electrical powers
    /// 1.5 (v_q i_q + v_d i_d) (amplitude-invariant dq, like (75)'s copper term).
    /// Reducer loss is what the reducer takes between the motor side and the load,
    /// (n_r T_in - tau_a) qdot_a with the plant's T_in ([`Powertrain::input_torque`]). Under
    /// eq. (6) that is tau_a qdot_a (1/eta - 1), negative when the load drives the motor
    /// (tau_a qdot_a < 0), where that model returns more than the load gives
    /// (docs/load-cases.md); under the power-flow model it is never negative.
    fn energy_rates(&self, x: &[f64], dx: &mut [f64]) {
        let l = self.layout;
        let sig = &self.sig;
        let (mut bus, mut copper, mut friction, mut reducer) = (0.0, 0.0, 0.0, 0.0);
        for (k, d) in self.drives.iter().enumerate() {
            let (iq, id) = (x[l.iq(k)], x[l.id(k)]);
            bus += 1.5 * (sig.vq[k] * iq + sig.vd[k] * id);
            copper += 1.5 * d.motor.resistance * (iq * iq + id * id);
            friction += d.plant.friction * sig.motor_speed[k] * sig.motor_speed[k];
            reducer += reducer_loss(&d.plant, sig.tau[k], x[l.w(k)], self.plant_input(k));
        }
        let e = l.energy_quadratures();
        dx[e] = bus.max(0.0);
        dx[e + 1] = (-bus).max(0.0);
        dx[e + 2] = copper;
        dx[e + 3] = friction;
        dx[e + 4] = reducer;
    }
}

impl<M: Mechanics> OdeSystem for ClosedLoop<M> {
    fn dim(&self) -> usize {
        self.layout.dim()
    }

    fn controlled_dim(&self) -> usize {
        self.layout.controlled()
    }

    fn core_dim(&self) -> usize {
        self.layout.core()
    }

    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> bool {
        self.evaluate(t, x, dx)
    }

    fn scale(&self, i: usize) -> f64 {
        self.scales[i]
    }
}

impl<M: Mechanics> StiffSystem for ClosedLoop<M> {
    type StepMatrix = Box<dyn StepMatrix>;

    /// Block elimination onto the joint speeds (`crate::sim::step_matrix`).
    fn step_matrix(&self) -> Box<dyn StepMatrix> {
        crate::sim::step_matrix::for_layout(self.layout)
    }

    /// The Jacobian of the core states and the quadratures: analytic in the electrical and
    /// control terms, and the mechanism's terms (dH/dq, Coriolis, gravity stiffness) by
    /// forward differences of [`Mechanics::mass_and_bias`] in q_a: n_a more evaluations (one
    /// fewer per cyclic coordinate) each time the arm has moved enough since the last ones;
    /// the qdot terms follow from dH/dq (`crate::sim::slopes`).
    ///
    /// A W-method keeps its order without the mechanism's terms, and this Jacobian once left
    /// them out. But through the computed torque they reach the current loops multiplied by
    /// K_p/L_q, so they are not small there: without them random designs took twice the
    /// steps (up to 6 times on ringing ones) and one design's RMS voltage quadrature came out
    /// 10 % high while its states were right.
    fn jacobian(&mut self, t: f64, x: &[f64], jac: &mut [f64]) {
        let nc = self.layout.core();
        // The integrator asks for J right where it last evaluated f: reuse that evaluation.
        // (f never reads the quadratures, which the integrator may have rewritten since)
        if !(self.last_t == t && self.last_x[..nc] == x[..nc]) {
            let mut dx = std::mem::take(&mut self.scratch);
            let ok = self.evaluate(t, x, &mut dx);
            self.scratch = dx;
            if !ok {
                // J stays the last point's: any J serves a W-method, and the step that
                // follows fails on f anyway
                return;
            }
        }
        if !self.flow_inverse() {
            // (not seen: see `flow_solve`) J stays the last point's
            return;
        }
        self.mechanism_slopes(x);
        self.energy_factors(x);
        // every entry of the pattern is emitted exactly once, and the rest of J keeps the
        // zeros it started with
        self.jacobian_entries(x, |r, c, v| jac[r * nc + c] = v);
    }

    /// Every entry [`StiffSystem::jacobian`] writes, whatever its value here.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let mut pattern = Vec::new();
        self.jacobian_entries(&self.initial_state(), |r, c, _| pattern.push((r, c)));
        let emitted = pattern.len();
        pattern.sort_unstable();
        pattern.dedup();
        // `jacobian` writes each entry rather than adding to it
        assert_eq!(pattern.len(), emitted, "a Jacobian entry emitted twice");
        pattern
    }
}

impl<M: Mechanics> TimeDependent for ClosedLoop<M> {
    /// f depends on t through the reference alone, and the reference reaches f through the
    /// computed torque (44) only: a* = qdd* + K_1 e + K_2 edot moves at
    /// a*' = qddd* + K_1 qdot* + K_2 qdd* with x held, T_m*' = H a*' (the power-flow command's
    /// T_m* = J n_r a* + c qdot + T_in(tau_d, qdot) at J n_r a*' + s (H a*' - J n_r a*'),
    /// [`flow_command`]'s s), and i_q* = T_m* / (1.5 n_P lambda) (40) moves z_q' = i_q* - i_q
    /// and, through v_q (38) and (29), i_q' = K_p,q i_q*' / L_q. Only qddd* is a difference: of the
    /// reference's acceleration, forward, so that at a phased path's corner (a breakpoint,
    /// where steps start) it is the jerk of the phase ahead.
    fn time_derivative(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> bool {
        let (l, n) = (self.layout, self.layout.n);
        if !(self.last_t == t && self.last_x[..l.core()] == x[..l.core()]) {
            let mut dx = std::mem::take(&mut self.scratch);
            let ok = self.evaluate(t, x, &mut dx);
            self.scratch = dx;
            if !ok {
                return false;
            }
        }
        // `rodas.f`'s step for its difference in t: sqrt(unit roundoff * max(1e-5, |t|))
        let delta = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
        let mut ahead = std::mem::take(&mut self.scratch);
        let (rate, rest) = ahead.split_at_mut(n);
        let (dq, ddq) = rest.split_at_mut(n);
        self.motion
            .at(self.piece, t + delta, rate, dq, &mut ddq[..n]);
        let ws = &self.ws;
        for (k, (r, g)) in rate.iter_mut().zip(&self.gains).enumerate() {
            *r = (ddq[k] - ws.ddqref[k]) / delta + g.k1 * ws.dqref[k] + g.k2 * ws.ddqref[k];
        }
        out.fill(0.0);
        for (k, d) in self.drives.iter().enumerate() {
            let row = &ws.h_nom[k * n..(k + 1) * n];
            let mut torque: f64 = row.iter().zip(rate.iter()).map(|(h, a)| h * a).sum();
            let p = &self.nominal_pt[k];
            if p.power_flow.is_some() {
                let direct = p.inertia * p.ratio * rate[k];
                torque = direct + ws.command_scale[k] * (torque - direct);
            }
            let current = d.motor.iq_for_torque(torque);
            out[l.iq(k)] = d.gains.kp_q * current / d.motor.lq;
            out[l.zq(k)] = current;
        }
        self.scratch = ahead;
        true
    }
}

impl<M: Mechanics> ClosedLoop<M> {
    /// Forms `ws.h_inv` of the last evaluation if [`flow_solve`] left it due: the inverse of
    /// its Newton matrix at the solution, A = diag(dT_in/dtau) M_A + diag(J_eq n_r), formed
    /// here rather than at every solve (-0.4 % of the UR10 workload's instructions). False
    /// when A is singular.
    fn flow_inverse(&mut self) -> bool {
        let ws = &mut self.ws;
        if ws.flow_inverse_due {
            if !ws.invert_newton_matrix(self.layout.n) {
                return false;
            }
            ws.flow_inverse_due = false;
        }
        true
    }

    /// Fills `ws.slopes` at x, right after an evaluation there.
    fn mechanism_slopes(&mut self, x: &[f64]) {
        let n = self.layout.n;
        let mut sl = std::mem::take(&mut self.ws.slopes);
        let (q, w) = (&x[..n], &x[n..2 * n]);
        if sl.stale(q, w) {
            sl.keep_base(self.ws.evaluated());
            sl.differentiate(q, w, |q, w, out| {
                self.mechanics(q, w);
                for (o, from) in out.iter_mut().zip(self.ws.evaluated()) {
                    o.copy_from_slice(from);
                }
            });
            for (to, from) in self.ws.evaluated_mut().into_iter().zip(sl.base()) {
                to.copy_from_slice(from);
            }
        }
        sl.accel_ref_mut().copy_from_slice(&self.sig.accel_ref);
        if self.power_flow {
            self.flow_slopes(&mut sl, w);
        } else {
            sl.combine(
                w,
                &self.ws.h_nom,
                &self.ws.h_inv,
                &self.sig.qdd,
                &self.gains,
            );
        }
        if self.controller_flow {
            self.command_slopes(&mut sl);
        }
        self.ws.slopes = sl;
    }

    /// dT_m*/dx with the controller's power-flow reducers ([`flow_command`]). The slopes are
    /// of (44) in the paper's form, T_m* = J n_r a* + c qdot + f tau_d (c = b_eq n_r), and the
    /// power-flow command is J n_r a* + c qdot + T_in(tau_d, qdot). With s = T_in,tau / f,
    /// row i of the mechanism's and the gains' pull through tau_d scales by s:
    /// dT_m*/dq_j = s (paper's row) - (1 - s) J n_r K_1 [i = j] (J n_r a* is not scaled; a*
    /// moves with q by -K_1), and dT_m*/dqdot_j = s (paper's row) + ((1 - s) (c - J n_r K_2)
    /// + T_in,qdot) [i = j].
    fn command_slopes(&self, sl: &mut Slopes) {
        let n = self.layout.n;
        for (i, p) in self.nominal_pt.iter().enumerate() {
            if p.power_flow.is_none() {
                continue;
            }
            let s = self.ws.command_scale[i];
            let (jn, g) = (p.inertia * p.ratio, self.gains[i]);
            for j in 0..n {
                sl.torque_ref_dq[i * n + j] *= s;
                sl.torque_ref_dw[i * n + j] *= s;
            }
            sl.torque_ref_dq[i * n + i] -= (1.0 - s) * jn * g.k1;
            sl.torque_ref_dw[i * n + i] +=
                (1.0 - s) * (p.viscous() - jn * g.k2) + self.ws.command_dw[i];
        }
    }

    /// The slopes with the power-flow reducer. The mechanism's slopes are of the paper's form
    /// H = f M_A + .., b = f h_A + c qdot (f = 1/(n_r eta), as `mechanics` forms them), while
    /// the plant solves T_m = J n_r qdd + c qdot + T_in(tau, qdot), tau = M_A qdd + h_A
    /// ([`flow_solve`]). Differentiating that: dqdd/dx = -A^-1 (T_in,tau (dM_A/dx qdd +
    /// dh_A/dx) + ..), so scaling H^-1 = A^-1 by T_in,tau / f per column turns the paper's
    /// slopes into these; the speed columns then differ by the viscous term (not scaled) and
    /// the smoothing's own dT_in/dqdot, added here.
    fn flow_slopes(&mut self, sl: &mut Slopes, w: &[f64]) {
        let n = self.layout.n;
        let ws = &mut self.ws;
        for i in 0..n {
            for k in 0..n {
                let f = self.plant_pt[k].load_factor();
                ws.scaled_inv[i * n + k] = ws.h_inv[i * n + k] * ws.flow_dt[k] / f;
            }
        }
        sl.combine(w, &ws.h_nom, &ws.scaled_inv, &self.sig.qdd, &self.gains);
        for j in 0..n {
            let p = &self.plant_pt[j];
            let c = p.viscous();
            let extra = ws.flow_dw[j] + c - ws.flow_dt[j] * c / p.load_factor();
            for i in 0..n {
                sl.accel_dw[i * n + j] -= ws.h_inv[i * n + j] * extra;
            }
        }
    }

    /// The Jacobian's entries as (row, col, value), each once. Reads H^-1 and
    /// the signals of the last evaluation; the positions do not depend on them, so the same
    /// walk gives [`StiffSystem::jacobian_pattern`].
    fn jacobian_entries(&self, x: &[f64], mut emit: impl FnMut(usize, usize, f64)) {
        let l = self.layout;
        let n = l.n;
        let h_inv = &self.ws.h_inv;
        let sl = &self.ws.slopes;
        for i in 0..n {
            let d = &self.drives[i];
            let (m, g) = (d.motor, d.gains);
            let (iq, id) = (x[l.iq(i)], x[l.id(i)]);
            let omega_e = m.pole_pairs * self.sig.motor_speed[i];
            let back_emf = m.pole_pairs * d.plant.ratio;
            let back_emf_row = -back_emf * (m.ld * id + m.flux) / m.lq;
            emit(l.q(i), l.w(i), 1.0);
            for j in 0..n {
                let dj = &self.drives[j];
                let (xiq, xid) = (x[l.iq(j)], x[l.id(j)]);
                let hij_inv = h_inv[i * n + j];
                emit(l.w(i), l.iq(j), hij_inv * dj.motor.torque_per_iq(xid));
                let reluctance = 1.5 * dj.motor.pole_pairs * (dj.motor.ld - dj.motor.lq) * xiq;
                emit(l.w(i), l.id(j), hij_inv * reluctance);
                emit(l.w(i), l.q(j), sl.accel_dq[i * n + j]);
                emit(l.w(i), l.w(j), sl.accel_dw[i * n + j]);
                // I_q* = T_m*/k_t, eq. (40), with T_m* from (44)
                let c = 1.0 / m.torque_per_iq(0.0);
                let diq_dq = c * sl.torque_ref_dq[i * n + j];
                let diq_dw = c * sl.torque_ref_dw[i * n + j];
                emit(l.iq(i), l.q(j), g.kp_q * diq_dq / m.lq);
                // on its own speed, i_q's row also has the back-EMF term
                let own = if i == j { back_emf_row } else { 0.0 };
                emit(l.iq(i), l.w(j), g.kp_q * diq_dw / m.lq + own);
                emit(l.zq(i), l.q(j), diq_dq);
                emit(l.zq(i), l.w(j), diq_dw);
                let vq2 = 2.0 * self.sig.vq[i] * g.kp_q;
                emit(l.voltage_sq(i), l.q(j), vq2 * diq_dq);
                emit(l.voltage_sq(i), l.w(j), vq2 * diq_dw);
            }
            self.quadrature_entries(i, x, &mut emit);
            emit(l.iq(i), l.iq(i), -(g.kp_q + m.resistance) / m.lq);
            emit(l.iq(i), l.id(i), -omega_e * m.ld / m.lq);
            emit(l.iq(i), l.zq(i), g.ki_q / m.lq);
            emit(l.id(i), l.id(i), -(g.kp_d + m.resistance) / m.ld);
            emit(l.id(i), l.iq(i), omega_e * m.lq / m.ld);
            emit(l.id(i), l.w(i), back_emf * m.lq * iq / m.ld);
            emit(l.id(i), l.zd(i), g.ki_d / m.ld);
            emit(l.zq(i), l.iq(i), -1.0);
            emit(l.zd(i), l.id(i), -1.0);
        }
        self.energy_entries(x, &mut emit);
    }

    /// Fills `ws.bus_factor` and `ws.loss_factor` at x, right after an evaluation there. Per
    /// joint k the reducer loss moves with T_in = T_m - J n qdd - b n qdot by dL_k/dT_in
    /// (`reducer_loss_slopes`). Each is the leading product of its terms in
    /// [`ClosedLoop::energy_entries`], which formed it n times (once per column joint j);
    /// callgrind over 5 of the UR10 bench designs: -0.6 % of all instructions formed once.
    fn energy_factors(&mut self, x: &[f64]) {
        let l = self.layout;
        for k in 0..l.n {
            let d = &self.drives[k];
            let c = 1.0 / d.motor.torque_per_iq(0.0);
            self.ws.bus_factor[k] = 1.5 * x[l.iq(k)] * d.gains.kp_q * c;
            let p = &d.plant;
            let coef = reducer_loss_slopes(p, self.sig.tau[k], x[l.w(k)], self.plant_input(k)).0;
            self.ws.loss_factor[k] = coef * (p.inertia * p.ratio);
        }
    }

    /// The rows of the bus-energy and reducer-loss quadratures (`energy_rates`), over every
    /// core state of every joint (emitted whatever their value, so the pattern is fixed).
    /// Drawn and returned take the bus power's slope on their side of its kink.
    fn energy_entries(&self, x: &[f64], emit: &mut impl FnMut(usize, usize, f64)) {
        let l = self.layout;
        let n = l.n;
        let (sig, sl, h_inv) = (&self.sig, &self.ws.slopes, &self.ws.h_inv);
        let e = l.energy_quadratures();
        let bus: f64 = (0..n)
            .map(|k| 1.5 * (sig.vq[k] * x[l.iq(k)] + sig.vd[k] * x[l.id(k)]))
            .sum();
        let (drawn, returned) = (
            f64::from(u8::from(bus > 0.0)),
            f64::from(u8::from(bus < 0.0)),
        );
        let mut both = |col: usize, d_bus: f64, d_reducer: f64| {
            emit(e, col, drawn * d_bus);
            emit(e + 1, col, -returned * d_bus);
            emit(e + 4, col, d_reducer);
        };
        let (bus_factor, loss_factor) = (&self.ws.bus_factor, &self.ws.loss_factor);
        let torque_per_i = |j: usize| {
            let m = self.drives[j].motor;
            let (iq, id) = (x[l.iq(j)], x[l.id(j)]);
            (m.torque_per_iq(id), 1.5 * m.pole_pairs * (m.ld - m.lq) * iq)
        };
        for j in 0..n {
            let d = &self.drives[j];
            let g = d.gains;
            let (iq, id) = (x[l.iq(j)], x[l.id(j)]);
            let (mut bus_q, mut bus_w, mut red_q, mut red_w) = (0.0, 0.0, 0.0, 0.0);
            let (mut red_iq, mut red_id) = (0.0, 0.0);
            let (tq_j, td_j) = torque_per_i(j);
            for k in 0..n {
                let (bus, loss) = (bus_factor[k], loss_factor[k]);
                bus_q += bus * sl.torque_ref_dq[k * n + j];
                bus_w += bus * sl.torque_ref_dw[k * n + j];
                red_q -= loss * sl.accel_dq[k * n + j];
                red_w -= loss * sl.accel_dw[k * n + j];
                red_iq -= loss * h_inv[k * n + j] * tq_j;
                red_id -= loss * h_inv[k * n + j] * td_j;
            }
            let p = d.plant;
            let (coef_j, own) = reducer_loss_slopes(&p, sig.tau[j], x[l.w(j)], self.plant_input(j));
            red_w += own - coef_j * p.friction * p.ratio;
            red_iq += coef_j * tq_j;
            red_id += coef_j * td_j;
            both(l.q(j), bus_q, red_q);
            both(l.w(j), bus_w, red_w);
            both(l.iq(j), 1.5 * (sig.vq[j] - g.kp_q * iq), red_iq);
            both(l.id(j), 1.5 * (sig.vd[j] - g.kp_d * id), red_id);
            both(l.zq(j), 1.5 * g.ki_q * iq, 0.0);
            both(l.zd(j), 1.5 * g.ki_d * id, 0.0);
        }
        if l.load_torque {
            self.load_torque_entries(x, emit);
        }
    }

    /// The rows of the tau_a^2 quadratures: d(tau_k^2) = 2 tau_k dtau_k, with dtau_k from
    /// the reducer's input torque T_in = T_m - J n_r qdd - b_eq n_r qdot
    /// ([`output_torque_slopes`]), over joint j's q, qdot, i_q, i_d.
    fn load_torque_entries(&self, x: &[f64], emit: &mut impl FnMut(usize, usize, f64)) {
        let l = self.layout;
        let n = l.n;
        let (sig, sl, h_inv) = (&self.sig, &self.ws.slopes, &self.ws.h_inv);
        for k in 0..n {
            let p = self.drives[k].plant;
            let tau = sig.tau[k];
            let (per_t_in, per_w) = output_torque_slopes(&p, self.plant_input(k));
            let c = 2.0 * tau * per_t_in;
            let jn = p.inertia * p.ratio;
            let row = l.load_torque_sq(k);
            for j in 0..n {
                let m = self.drives[j].motor;
                let (iq, id) = (x[l.iq(j)], x[l.id(j)]);
                let (tq, td) = (m.torque_per_iq(id), 1.5 * m.pole_pairs * (m.ld - m.lq) * iq);
                // T_m,k moves with joint k's currents only
                let own = f64::from(u8::from(j == k));
                let speed = own * (2.0 * tau * per_w - c * p.viscous());
                emit(row, l.q(j), -c * jn * sl.accel_dq[k * n + j]);
                emit(row, l.w(j), -c * jn * sl.accel_dw[k * n + j] + speed);
                emit(row, l.iq(j), c * (own - jn * h_inv[k * n + j]) * tq);
                emit(row, l.id(j), c * (own - jn * h_inv[k * n + j]) * td);
            }
        }
    }

    /// How the integrands of joint i's quadratures move with its own states (the rows the
    /// stiff integrator needs to integrate them as accurately as the states, see
    /// [`StiffSystem::jacobian`]); the outer loop's pull on v_q is added by the caller.
    fn quadrature_entries(&self, i: usize, x: &[f64], emit: &mut impl FnMut(usize, usize, f64)) {
        let l = self.layout;
        let (d, sig) = (&self.drives[i], &self.sig);
        let (m, g) = (d.motor, d.gains);
        let (iq, id) = (x[l.iq(i)], x[l.id(i)]);
        let dtm_diq = m.torque_per_iq(id);
        let dtm_did = 1.5 * m.pole_pairs * (m.ld - m.lq) * iq;
        emit(l.torque_sq(i), l.iq(i), 2.0 * sig.tm[i] * dtm_diq);
        emit(l.torque_sq(i), l.id(i), 2.0 * sig.tm[i] * dtm_did);
        emit(l.current_sq(i), l.iq(i), 2.0 * iq);
        emit(l.current_sq(i), l.id(i), 2.0 * id);
        let (vq2, vd2) = (2.0 * sig.vq[i], 2.0 * sig.vd[i]);
        emit(l.voltage_sq(i), l.iq(i), -vq2 * g.kp_q);
        emit(l.voltage_sq(i), l.zq(i), vq2 * g.ki_q);
        emit(l.voltage_sq(i), l.id(i), -vd2 * g.kp_d);
        emit(l.voltage_sq(i), l.zd(i), vd2 * g.ki_d);
        // (75): P = 1.5 R |i|^2 + T_m n_r qdot
        let p2 = 2.0 * sig.power[i];
        let speed = sig.motor_speed[i];
        emit(
            l.energy(),
            l.iq(i),
            p2 * (3.0 * m.resistance * iq + dtm_diq * speed),
        );
        emit(
            l.energy(),
            l.id(i),
            p2 * (3.0 * m.resistance * id + dtm_did * speed),
        );
        emit(l.energy(), l.w(i), p2 * sig.tm[i] * d.plant.ratio);
        emit(l.tracking(), l.q(i), -2.0 * sig.e[i]);
        // copper and friction losses (the bus and reducer rows: `energy_entries`)
        let e = l.energy_quadratures();
        emit(e + 2, l.iq(i), 3.0 * m.resistance * iq);
        emit(e + 2, l.id(i), 3.0 * m.resistance * id);
        emit(
            e + 3,
            l.w(i),
            2.0 * d.plant.friction * d.plant.ratio * speed,
        );
    }
}
