//! The stiff integrator's Jacobian against central differences of the right-hand side.
//!
//! On a mechanism with constant inertia and constant gravity the terms the Jacobian leaves
//! out (dH/dq, Coriolis, gravity stiffness) are zero, so every entry, the quadratures' rows
//! included, must match the differences.

use servopt::model::control::JointGains;
use servopt::model::pmsm::Pmsm;
use servopt::model::powertrain::Powertrain;
use servopt::scenario::Reference;
use servopt::sim::closed_loop::{ClosedLoop, Drive, Mechanics, Scale};
use servopt::sim::integrate::{OdeSystem, StiffSystem};
use servopt::sim::motion::Motion;

struct Lumped {
    m: Vec<f64>,
    g: Vec<f64>,
}

impl Mechanics for Lumped {
    fn mass_and_bias(&mut self, _qa: &[f64], _dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        m_a.copy_from_slice(&self.m);
        h_a.copy_from_slice(&self.g);
    }
}

fn drive(k: usize) -> Drive {
    let kf = k as f64;
    let pt = Powertrain {
        ratio: 80.0 + 20.0 * kf,
        efficiency: 1.0,
        inertia: 4e-4 * (1.0 + kf),
        friction: 1e-3 * (1.0 + kf),
    };
    Drive {
        // a salient motor, so the reluctance terms are exercised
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
        plant: pt,
        nominal: pt,
    }
}

fn closed_loop() -> ClosedLoop<Lumped> {
    let n = 3;
    let m = vec![2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 0.8];
    let plant = Lumped {
        m,
        g: vec![5.0, -3.0, 1.0],
    };
    let motion = Motion {
        start: vec![0.1, 0.2, -0.3],
        goal: vec![1.0, -0.5, 0.4],
        kind: Reference::Quintic { duration: 2.0 },
    };
    let scale = Scale {
        current: 20.0,
        speed: 1.0,
        voltage: 200.0,
        torque: 20.0,
        duration: 8.0,
    };
    ClosedLoop::new(
        plant,
        None,
        (0..n).map(drive).collect(),
        motion,
        &[scale; 3],
    )
}

#[test]
fn jacobian_matches_central_differences_in_every_row() {
    let mut cl = closed_loop();
    let (dim, core) = (cl.dim(), cl.core_dim());
    // a state away from rest: moving joints, currents of both signs, wound-up integrators
    let x: Vec<f64> = (0..dim)
        .map(|i| {
            if i < core {
                0.3 * ((i as f64) * 1.7).sin() + 0.1
            } else {
                0.0
            }
        })
        .map(|v| v * 10.0)
        .collect();
    let t = 0.7;
    let mut jac = vec![0.0; dim * core];
    cl.jacobian(t, &x, &mut jac);
    let pattern = cl.jacobian_pattern();
    let (mut fp, mut fm) = (vec![0.0; dim], vec![0.0; dim]);
    for c in 0..core {
        let h = 1e-6 * (1.0 + x[c].abs());
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[c] += h;
        xm[c] -= h;
        assert!(cl.rhs(t, &xp, &mut fp) && cl.rhs(t, &xm, &mut fm));
        for r in 0..dim {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let j = jac[r * core + c];
            // truncation is nil for the linear entries; rounding is eps |f| / h
            let rounding = 1e-14 * fp[r].abs().max(fm[r].abs()) / h;
            let tol = 1e-7 * fd.abs().max(j.abs()) + rounding + 1e-9;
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
}
