//! Pieces the closed-loop tests share: a lumped mechanism with an analytic answer, and the
//! check of the stiff integrator's Jacobian against central differences of the right-hand
//! side.
#![allow(dead_code)] // each test file uses its own part

use servopt::sim::closed_loop::Mechanics;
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
