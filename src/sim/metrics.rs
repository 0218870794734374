//! What a run measured: the quantities of (50)-(65) per joint and the objectives (76)-(77).

use crate::sim::closed_loop::{Layout, Signals};

/// Peaks of a run: over its accepted step points and the maxima found between them
/// (`crate::sim::peak_search`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Peaks {
    /// ||T_m||_inf, eq. (53)
    pub torque: Vec<f64>,
    /// ||omega_m||_inf, eq. (54): also the reducer input speed of (65)
    pub motor_speed: Vec<f64>,
    /// ||I_m||_inf, eq. (56)
    pub current: Vec<f64>,
    /// ||V_m||_inf, eq. (55)
    pub voltage: Vec<f64>,
    /// max |tau_a|, eq. (64)
    pub load_torque: Vec<f64>,
    /// max |e| over the settling window that comes nearest its band (relative to the band):
    /// the settling band's test. With one window (the paper's [t_e, t_f]), max |e| there.
    pub settling_error: Vec<f64>,
    /// The band of that window, rad.
    pub settling_band: Vec<f64>,
    /// The band of the window the run is in now (set by the driver at each stop).
    band_now: Vec<f64>,
    /// min q_a over the run, rad (a joint's position limit)
    pub min_position: Vec<f64>,
    /// max q_a over the run, rad
    pub max_position: Vec<f64>,
}

impl Peaks {
    pub fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Peaks {
            torque: z.clone(),
            motor_speed: z.clone(),
            current: z.clone(),
            voltage: z.clone(),
            load_torque: z.clone(),
            settling_error: z.clone(),
            settling_band: z.clone(),
            band_now: z,
            min_position: vec![f64::INFINITY; n],
            max_position: vec![f64::NEG_INFINITY; n],
        }
    }

    /// The run is now in a settling window with this band per joint (empty: in none).
    pub fn enter_window(&mut self, band: &[f64]) {
        if !band.is_empty() {
            self.band_now.copy_from_slice(band);
        }
    }

    /// Folds in the signals at one point; `in_band` is true from t_e on.
    pub fn record(&mut self, sig: &Signals, x: &[f64], layout: Layout, in_band: bool) {
        for k in 0..layout.n {
            self.record_joint(k, peaked(sig, x, layout, k), sig.e[k], in_band);
        }
        self.record_position(x, layout);
    }

    /// Folds in the joint positions q_a of the state x (for the joints' position limits).
    pub fn record_position(&mut self, x: &[f64], layout: Layout) {
        for k in 0..layout.n {
            let q = x[layout.q(k)];
            // NaN must not hide here either: it widens the range to everything
            let (lo, hi) = if q.is_nan() {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (q, q)
            };
            self.min_position[k] = self.min_position[k].min(lo);
            self.max_position[k] = self.max_position[k].max(hi);
        }
    }

    /// Folds in joint k's [`peaked`] quantities and its tracking error e at one point.
    pub fn record_joint(&mut self, k: usize, quantities: [f64; PEAKED], e: f64, in_band: bool) {
        let [torque, speed, current, voltage, load] = quantities;
        up(&mut self.torque[k], torque);
        up(&mut self.motor_speed[k], speed);
        up(&mut self.current[k], current);
        up(&mut self.voltage[k], voltage);
        up(&mut self.load_torque[k], load);
        if in_band {
            self.settle(k, e);
        }
    }
}

/// Joint k's peak-constrained quantities at one point, in the order of [`Peaks`]' fields:
/// T_m, motor speed, |i_dq|, |v_dq|, tau_a (signed where the signal is; [`Peaks`] takes |.|).
pub fn peaked(sig: &Signals, x: &[f64], layout: Layout, k: usize) -> [f64; PEAKED] {
    [
        sig.tm[k],
        sig.motor_speed[k],
        x[layout.iq(k)].hypot(x[layout.id(k)]),
        sig.vq[k].hypot(sig.vd[k]),
        sig.tau[k],
    ]
}

/// How many peak-constrained quantities each joint has.
pub const PEAKED: usize = 5;

impl Peaks {
    /// Folds |e| of joint k into the worst window: against the same band, the larger error;
    /// against another band, the error nearer its band (the smaller margin).
    fn settle(&mut self, k: usize, e: f64) {
        let band = self.band_now[k];
        if band == self.settling_band[k] || self.settling_band[k] == 0.0 {
            self.settling_band[k] = band;
            up(&mut self.settling_error[k], e);
            return;
        }
        let mut a = 0.0;
        up(&mut a, e);
        if a / band > self.settling_error[k] / self.settling_band[k] {
            self.settling_error[k] = a;
            self.settling_band[k] = band;
        }
    }
}

fn up(peak: &mut f64, v: f64) {
    // NaN must not hide: a poisoned value makes the peak infinite
    let a = if v.is_nan() { f64::INFINITY } else { v.abs() };
    if a > *peak {
        *peak = a;
    }
}

/// Per-joint results of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMetrics {
    /// T_m,rms, eq. (50)
    pub rms_torque: f64,
    pub peak_torque: f64,
    pub peak_motor_speed: f64,
    /// I_rms, eq. (52)
    pub rms_current: f64,
    pub peak_current: f64,
    /// V_rms, eq. (51)
    pub rms_voltage: f64,
    pub peak_voltage: f64,
    pub peak_load_torque: f64,
    pub settling_error: f64,
    /// |e| at the end of the run
    pub final_error: f64,
    /// The band `settling_error` is held against, rad (its window's).
    pub settling_band: f64,
    /// min and max q_a over the run, rad
    pub min_position: f64,
    pub max_position: f64,
    /// RMS of the output torque tau_a over the run, N m (as (50) for T_m); `None` when the
    /// run did not integrate it ([`Layout::load_torque`])
    pub rms_load_torque: Option<f64>,
}

/// Everything one simulation measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub joints: Vec<JointMetrics>,
    /// f_1 = int P_M^T P_M dt, W^2 s, eq. (76)
    pub energy: f64,
    /// f_2 = int e^T e dt, rad^2 s, eq. (77)
    pub tracking: f64,
    /// Where the run ended (t_f unless it diverged).
    pub t_end: f64,
    /// The run's energy flows, J.
    pub energy_j: Energy,
}

/// Energy of one run, J, integrated over the run (all drives together).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Electrical energy the drives drew from the common DC bus: int max(sum P_el, 0) dt.
    pub drawn: f64,
    /// Electrical energy they returned to it (regeneration): int max(-sum P_el, 0) dt.
    pub regenerated: f64,
    /// int 1.5 R (i_q^2 + i_d^2) dt.
    pub copper_loss: f64,
    /// int b_eq omega_m^2 dt, the viscous terms of (4).
    pub friction_loss: f64,
    /// int tau_a qdot_a (1/eta - 1) dt; negative where the load back-drives a reducer of
    /// efficiency < 1, which the efficiency of (2) does not model as a loss.
    pub reducer_loss: f64,
}

impl Energy {
    /// The five integrals at the end of a state vector.
    pub fn from_state(x: &[f64], layout: Layout) -> Self {
        let e = layout.energy_quadratures();
        Energy {
            drawn: x[e],
            regenerated: x[e + 1],
            copper_loss: x[e + 2],
            friction_loss: x[e + 3],
            reducer_loss: x[e + 4],
        }
    }

    /// `self + w * other`, field by field (the duty-weighted sum over load cases).
    pub fn add_scaled(&self, w: f64, other: &Energy) -> Energy {
        Energy {
            drawn: self.drawn + w * other.drawn,
            regenerated: self.regenerated + w * other.regenerated,
            copper_loss: self.copper_loss + w * other.copper_loss,
            friction_loss: self.friction_loss + w * other.friction_loss,
            reducer_loss: self.reducer_loss + w * other.reducer_loss,
        }
    }
}

impl Metrics {
    /// RMS values divide by t_f, as (50)-(52) do, whatever time the run reached.
    pub fn from_run(
        x: &[f64],
        layout: Layout,
        peaks: &Peaks,
        final_time: f64,
        t_end: f64,
        final_error: &[f64],
    ) -> Self {
        let rms = |v: f64| (v.max(0.0) / final_time).sqrt();
        let joints = (0..layout.n)
            .map(|k| JointMetrics {
                rms_torque: rms(x[layout.torque_sq(k)]),
                peak_torque: peaks.torque[k],
                peak_motor_speed: peaks.motor_speed[k],
                rms_current: rms(x[layout.current_sq(k)]),
                peak_current: peaks.current[k],
                rms_voltage: rms(x[layout.voltage_sq(k)]),
                peak_voltage: peaks.voltage[k],
                peak_load_torque: peaks.load_torque[k],
                settling_error: peaks.settling_error[k],
                final_error: final_error[k].abs(),
                settling_band: peaks.settling_band[k],
                min_position: peaks.min_position[k],
                max_position: peaks.max_position[k],
                rms_load_torque: layout.load_torque.then(|| rms(x[layout.load_torque_sq(k)])),
            })
            .collect();
        Metrics {
            joints,
            energy: x[layout.energy()],
            tracking: x[layout.tracking()],
            t_end,
            energy_j: Energy::from_state(x, layout),
        }
    }
}
