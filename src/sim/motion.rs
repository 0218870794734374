//! Reference motions q_a*(t) for the outer loop (docs/model.md section 4).

use crate::scenario::Reference;

/// A reference from `start` to `goal` in actuated coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub kind: Reference,
}

impl Motion {
    /// Desired position, velocity and acceleration at time t.
    pub fn at(&self, t: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let (s, ds, dds) = match self.kind {
            // A set-point: the error at t = 0 is the whole travel, as the paper's step reading.
            Reference::Step => (1.0, 0.0, 0.0),
            Reference::Quintic { duration } => quintic(t, duration),
        };
        for k in 0..self.goal.len() {
            let travel = self.goal[k] - self.start[k];
            q[k] = self.start[k] + s * travel;
            dq[k] = ds * travel;
            ddq[k] = dds * travel;
        }
    }

    /// True when the desired acceleration can change within a step (the integrator must not
    /// step over the end of the motion).
    pub fn end_time(&self) -> Option<f64> {
        match self.kind {
            Reference::Step => None,
            Reference::Quintic { duration } => Some(duration),
        }
    }
}

/// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, T], at rest at both ends, held after T.
fn quintic(t: f64, duration: f64) -> (f64, f64, f64) {
    if t >= duration {
        return (1.0, 0.0, 0.0);
    }
    let tau = (t / duration).max(0.0);
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration;
    let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration);
    (s, ds, dds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let h = 1e-6;
        for k in 1..40 {
            let t = k as f64 * 0.1;
            let (s, ds, dds) = quintic(t, 4.0);
            let (sp, dsp, _) = quintic(t + h, 4.0);
            let (sm, dsm, _) = quintic(t - h, 4.0);
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 1e-7, "t={t}");
            assert!(((dsp - dsm) / (2.0 * h) - dds).abs() < 1e-6, "t={t}");
            assert!((0.0..=1.0).contains(&s));
        }
        assert_eq!(quintic(5.0, 4.0), (1.0, 0.0, 0.0));
    }
}
