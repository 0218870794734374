//! The reference integrator: the explicit Dormand-Prince 5(4) pair with FSAL stages
//! (J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta formulae", J. Comput.
//! Appl. Math. 6 (1980) 19-26; coefficients as in Hairer, Norsett & Wanner, Solving ODEs I,
//! Table II.5.2).
//!
//! It shares no idea with the fast Rosenbrock-W method: no Jacobian, no linear solve, a
//! different order and error estimator. Run at a tight tolerance it is an independent check
//! of the fast mode, paid for in steps, since on the stiff current loops its step size is
//! bound by stability. `ode_solvers` has this pair too, but with one scalar absolute
//! tolerance for all states and every step kept in memory; the states here span A, rad and
//! A s, and a run may take millions of steps, so the step is written out here.

use crate::sim::integrate::{OdeSystem, Stepper};

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (= the last row of A: first same as last).
const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// 4th-order embedded weights.
const B_HAT: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

pub struct DormandPrince {
    k: Vec<Vec<f64>>,
    stage: Vec<f64>,
}

impl DormandPrince {
    pub fn new(dim: usize) -> Self {
        DormandPrince {
            k: vec![vec![0.0; dim]; 7],
            stage: vec![0.0; dim],
        }
    }
}

impl<Sys: OdeSystem> Stepper<Sys> for DormandPrince {
    fn embedded_order(&self) -> f64 {
        4.0
    }

    fn step(
        &mut self,
        sys: &mut Sys,
        t: f64,
        h: f64,
        x: &[f64],
        fx: &[f64],
        _new_point: bool,
        x_new: &mut [f64],
        err: &mut [f64],
    ) -> bool {
        self.k[0].copy_from_slice(fx);
        for i in 1..7 {
            self.stage.copy_from_slice(x);
            for (a_ij, k_j) in A[i][..i].iter().zip(&self.k) {
                let a = h * a_ij;
                if a != 0.0 {
                    self.stage
                        .iter_mut()
                        .zip(k_j)
                        .for_each(|(s, k)| *s += a * k);
                }
            }
            let (_, rest) = self.k.split_at_mut(i);
            if !sys.rhs(t + C[i] * h, &self.stage, &mut rest[0]) {
                return false;
            }
        }
        // stage 7 was evaluated at the 5th-order solution itself
        x_new.copy_from_slice(&self.stage);
        for (m, e) in err.iter_mut().enumerate() {
            *e = h
                * (0..7)
                    .map(|i| (B[i] - B_HAT[i]) * self.k[i][m])
                    .sum::<f64>();
        }
        true
    }
}
