//! Pieces the closed-loop tests share: a lumped mechanism with an analytic answer, and the
//! check of the stiff integrator's Jacobian against central differences of the right-hand
//! side.
#![allow(dead_code)] // each test file uses its own part

use servopt::model::control::JointGains;
use servopt::model::pmsm::Pmsm;
use servopt::model::powertrain::Powertrain;
use servopt::sim::closed_loop::{Drive, Mechanics, Scale};
use servopt::sim::integrate::StiffSystem;

/// A mechanism with constant inertia and constant gravity torque.
pub struct Lumped {
    pub m: Vec<f64>,
    pub g: Vec<f64>,
}

impl Mechanics for Lumped {
    fn mass_and_bias(&mut self, _qa: &[f64], _dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        m_a.copy_from_slice(&self.m);
        h_a.copy_from_slice(&self.g);
    }
}

/// Joint `k`'s drive for the Jacobian tests: a salient motor (so the reluctance terms are
/// exercised) and gains that differ by joint, on the given plant and controller powertrains.
pub fn salient_drive(k: usize, plant: Powertrain, nominal: Powertrain) -> Drive {
    let kf = k as f64;
    Drive {
        motor: Pmsm {
            resistance: 0.4 + 0.1 * kf,
            lq: 4e-3,
            ld: 2.5e-3 + 1e-4 * kf,
            flux: 0.2 + 0.05 * kf,
            pole_pairs: 4.0,
        },
        gains: JointGains {
            kp_q: 5.0 + kf,
            kp_d: 3.0 + kf,
            ki_q: 400.0 + 50.0 * kf,
            ki_d: 300.0,
            k1: 2.0 + kf,
            k2: 3.0 + 0.5 * kf,
        },
        plant,
        nominal,
    }
}

/// Error scales of a small test arm (20 A, 1 rad/s, 200 V, 20 N m over 8 s).
pub fn scale() -> Scale {
    Scale {
        current: 20.0,
        speed: 1.0,
        voltage: 200.0,
        torque: 20.0,
        duration: 8.0,
    }
}

/// Every core column of the Jacobian at `(t, x)` against central differences, and every
/// entry the differences find in the Jacobian's pattern. Returns the pattern.
pub fn assert_jacobian_matches_differences<S: StiffSystem>(
    cl: &mut S,
    t: f64,
    x: &[f64],
) -> Vec<(usize, usize)> {
    let (dim, core) = (cl.dim(), cl.core_dim());
    let mut jac = vec![0.0; dim * core];
    cl.jacobian(t, x, &mut jac);
    let pattern = cl.jacobian_pattern();
    let (mut fp, mut fm) = (vec![0.0; dim], vec![0.0; dim]);
    for c in 0..core {
        let h = 1e-6 * (1.0 + x[c].abs());
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[c] += h;
        xm[c] -= h;
        assert!(cl.rhs(t, &xp, &mut fp) && cl.rhs(t, &xm, &mut fm));
        for r in 0..dim {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let j = jac[r * core + c];
            // the Jacobian's mechanism terms are forward differences with sqrt(eps) steps;
            // the rounding of these central ones is eps |f| / h
            let rounding = 1e-14 * fp[r].abs().max(fm[r].abs()) / h;
            let tol = 2e-5 * fd.abs().max(j.abs()) + rounding + 1e-9;
            assert!(
                (fd - j).abs() <= tol,
                "d f[{r}] / d x[{c}]: Jacobian {j:.9e}, differences {fd:.9e}"
            );
            if fd.abs() > tol {
                assert!(
                    pattern.contains(&(r, c)),
                    "({r}, {c}) missing from the pattern"
                );
            }
        }
    }
    pattern
}

/// The fast method of a test's workload: the scenario's, or `SIM_METHOD` ("ros34pw2" |
/// "rodasp", as `simulation.method` takes it), so that `SIM_METHOD=rodasp cargo test
/// --release --test sim_accuracy` holds the other method to the same tolerances; and
/// `SIM_RTOL_SCALE` multiplies the scenario's `simulation.rtol` (how a method's tolerance is
/// chosen: the accuracy test and the instruction counts at other tolerances, one build).
pub fn with_method(mut loaded: servopt::scenario::Loaded) -> servopt::scenario::Loaded {
    if let Ok(name) = std::env::var("SIM_METHOD") {
        loaded.scenario.simulation.method = toml::Value::String(name)
            .try_into()
            .expect("SIM_METHOD: \"ros34pw2\" or \"rodasp\"");
    }
    if let Ok(f) = std::env::var("SIM_RTOL_SCALE") {
        loaded.scenario.simulation.rtol *= f.parse::<f64>().expect("SIM_RTOL_SCALE");
    }
    loaded
}

/// The accuracy tests' rule for margins (1 - value/limit): the fast and the reference run
/// agree within 0.5 % of the larger of value and limit. One line per margin that does not.
pub fn margins_disagree(
    label: &str,
    fast: &servopt::design::Outcome,
    reference: &servopt::design::Outcome,
) -> Vec<String> {
    fast.margins
        .iter()
        .zip(&reference.margins)
        .filter(|(f, r)| (f.margin - r.margin).abs() > 5e-3 * (1.0 - r.margin).abs().max(1.0))
        .map(|(f, r)| {
            format!(
                "{label} {} joint {}: margin fast {:.6} vs reference {:.6}",
                f.constraint.key(),
                f.joint + 1,
                f.margin,
                r.margin
            )
        })
        .collect()
}

/// A state away from rest for checks against differences: moving joints, currents of both
/// signs, wound-up integrators in the `core` states, zero quadratures.
pub fn state_away_from_rest(dim: usize, core: usize) -> Vec<f64> {
    (0..dim)
        .map(|i| {
            if i < core {
                3.0 * ((i as f64) * 1.7).sin() + 1.0
            } else {
                0.0
            }
        })
        .collect()
}
