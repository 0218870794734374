//! A hand-tuned design that tests and benches share.

use servopt::design::Design;
use servopt::model::control::JointGains;

/// Motor 21 on every joint with moderate current loops (K_P 5 V/A, K_I 500 V/(A s)) and the
/// outer loop's K1 and K2 as given. With K1 = 1.5, K2 = 3 it is feasible on the paper's case
/// (69 steps).
pub fn tuned(k1: f64, k2: f64) -> Design {
    let g = JointGains {
        kp_q: 5.0,
        kp_d: 5.0,
        ki_q: 500.0,
        ki_d: 500.0,
        k1,
        k2,
    };
    Design {
        motors: vec![21, 21, 21],
        gains: vec![g; 3],
        reducers: Vec::new(),
    }
}
