//! The decision vector X = [z_m, x_c] of Section IV.B: one catalog motor per actuated joint
//! and six gains per joint.

use crate::model::control::JointGains;
use crate::scenario::{Bounds, Catalog, Scenario};

/// One candidate design.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Positions in the catalog (0-based), one per actuated joint.
    pub motors: Vec<usize>,
    pub gains: Vec<JointGains>,
}

/// The six gain families in the paper's order of x_c:
/// [K_p,q; K_p,d; K_I,q; K_I,d; K_1; K_2], each a block of n_a values.
pub const GAIN_FAMILIES: [&str; 6] = ["kp_q", "kp_d", "ki_q", "ki_d", "k1", "k2"];

/// The layout of the decision vector: which catalog motors each joint's motor gene spans.
/// Gene z_k = i picks the i-th of joint k's allowed motors (`Actuator::allowed_motors`), so a
/// joint restricted to three motors searches three values, not the whole catalog.
#[derive(Debug, Clone, PartialEq)]
pub struct Genes {
    /// Per joint, ascending catalog positions.
    motors: Vec<Vec<usize>>,
}

impl Genes {
    pub fn new(s: &Scenario, catalog: &Catalog) -> Self {
        let all: Vec<usize> = (0..catalog.motors.len()).collect();
        let motors = s
            .actuators
            .iter()
            .map(|a| match a.allowed_motors.is_empty() {
                true => all.clone(),
                false => a.allowed_motors.clone(),
            })
            .collect();
        Genes { motors }
    }

    /// The catalog positions joint `k`'s gene spans.
    pub fn motor_choices(&self, k: usize) -> &[usize] {
        &self.motors[k]
    }

    /// Decision vector to design: each motor gene through its joint's list.
    pub fn design(&self, x: &[f64]) -> Design {
        let mut d = Design::from_vector(x, self.motors.len());
        for (m, choices) in d.motors.iter_mut().zip(&self.motors) {
            *m = choices[(*m).min(choices.len() - 1)];
        }
        d
    }

    /// Design to decision vector; `None` when a motor is not in its joint's list.
    pub fn vector(&self, d: &Design) -> Option<Vec<f64>> {
        let mut x = d.to_vector();
        for (z, choices) in x.iter_mut().zip(&self.motors) {
            *z = choices.binary_search(&(*z as usize)).ok()? as f64;
        }
        Some(x)
    }
}

impl Design {
    /// Reads X = [z_1..z_n, kp_q(1..n), kp_d(..), ki_q(..), ki_d(..), k1(..), k2(..)] with the
    /// motor entries taken as catalog positions (already rounded): the layout of a scenario
    /// whose joints may use every motor. [`Genes::design`] reads any scenario's.
    pub fn from_vector(x: &[f64], n: usize) -> Self {
        let motors = x[..n].iter().map(|z| z.round().max(0.0) as usize).collect();
        let g = |family: usize, k: usize| x[n + family * n + k];
        let gains = (0..n)
            .map(|k| JointGains {
                kp_q: g(0, k),
                kp_d: g(1, k),
                ki_q: g(2, k),
                ki_d: g(3, k),
                k1: g(4, k),
                k2: g(5, k),
            })
            .collect();
        Design { motors, gains }
    }

    pub fn to_vector(&self) -> Vec<f64> {
        let mut x: Vec<f64> = self.motors.iter().map(|&m| m as f64).collect();
        for family in 0..GAIN_FAMILIES.len() {
            x.extend(self.gains.iter().map(|g| gain(g, family)));
        }
        x
    }

    /// f_3, eq. (78): the mass of the chosen motors, kg.
    pub fn weight(&self, catalog: &Catalog) -> f64 {
        self.motors.iter().map(|&m| catalog.motors[m].mass).sum()
    }
}

/// Gain `family` (index into [`GAIN_FAMILIES`]) of one joint.
pub fn gain(g: &JointGains, family: usize) -> f64 {
    [g.kp_q, g.kp_d, g.ki_q, g.ki_d, g.k1, g.k2][family]
}

/// The search bounds of gain `family`.
pub fn gain_bounds(s: &Scenario, family: usize) -> Bounds {
    let b = &s.gains;
    [b.kp_q, b.kp_d, b.ki_q, b.ki_d, b.k1, b.k2][family]
}

impl Design {
    /// A design drawn uniformly over each joint's allowed motors and log-uniformly inside each
    /// gain family's bounds: what a first generation looks like. For tests, benchmarks and
    /// sampling studies.
    pub fn random<R: rand::Rng>(s: &Scenario, catalog: &Catalog, rng: &mut R) -> Self {
        let genes = Genes::new(s, catalog);
        let n = s.actuators.len();
        let mut draw = |family: usize| {
            let b = gain_bounds(s, family);
            (b.lo.ln() + rng.random::<f64>() * (b.hi.ln() - b.lo.ln())).exp()
        };
        let gains = (0..n)
            .map(|_| JointGains {
                kp_q: draw(0),
                kp_d: draw(1),
                ki_q: draw(2),
                ki_d: draw(3),
                k1: draw(4),
                k2: draw(5),
            })
            .collect();
        let motors = (0..n)
            .map(|k| {
                let choices = genes.motor_choices(k);
                choices[rng.random_range(0..choices.len())]
            })
            .collect();
        Design { motors, gains }
    }
}
