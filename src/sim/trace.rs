//! Time series of a run, sampled at a fixed interval for display and export.

use crate::model::pmsm::qd0_to_abc;
use crate::sim::closed_loop::{Layout, Signals};

/// One joint's signals over time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointSeries {
    pub q: Vec<f64>,
    pub e: Vec<f64>,
    pub qd: Vec<f64>,
    pub iq: Vec<f64>,
    pub id: Vec<f64>,
    pub vq: Vec<f64>,
    pub vd: Vec<f64>,
    /// Three-phase voltages by the inverse of eq. (23).
    pub v_abc: [Vec<f64>; 3],
    /// Three-phase currents by the inverse of eq. (23).
    pub i_abc: [Vec<f64>; 3],
    pub tm: Vec<f64>,
    pub tau: Vec<f64>,
}

/// A sampled record of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub interval: f64,
    pub t: Vec<f64>,
    pub joints: Vec<JointSeries>,
}

impl Trace {
    pub fn new(n: usize, interval: f64) -> Self {
        Trace {
            interval,
            t: Vec::new(),
            joints: vec![JointSeries::default(); n],
        }
    }

    /// Time of the next sample to take.
    pub fn next_time(&self) -> f64 {
        self.t.len() as f64 * self.interval
    }

    pub fn push(&mut self, t: f64, x: &[f64], sig: &Signals, l: Layout) {
        self.t.push(t);
        for (k, s) in self.joints.iter_mut().enumerate() {
            let (iq, id) = (x[l.iq(k)], x[l.id(k)]);
            s.q.push(x[l.q(k)]);
            s.e.push(sig.e[k]);
            s.qd.push(x[l.w(k)]);
            s.iq.push(iq);
            s.id.push(id);
            s.vq.push(sig.vq[k]);
            s.vd.push(sig.vd[k]);
            let v = qd0_to_abc(sig.vq[k], sig.vd[k], 0.0, sig.theta_e[k]);
            let i = qd0_to_abc(iq, id, 0.0, sig.theta_e[k]);
            for p in 0..3 {
                s.v_abc[p].push(v[p]);
                s.i_abc[p].push(i[p]);
            }
            s.tm.push(sig.tm[k]);
            s.tau.push(sig.tau[k]);
        }
    }
}
