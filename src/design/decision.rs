//! The decision vector X = [z_m, z_r, x_c]: one catalog motor per actuated joint (Section
//! IV.B), one reducer gene per joint that lists `reducers` (none in the paper's case, whose X
//! is unchanged), and six gains per joint.

use crate::model::control::JointGains;
use crate::scenario::{Bounds, Catalog, ReducerCatalog, Scenario};

/// One candidate design.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Positions in the catalog (0-based), one per actuated joint.
    pub motors: Vec<usize>,
    pub gains: Vec<JointGains>,
    /// Reducer-catalog position per joint, `None` for the scenario's fixed reducer. Empty
    /// means every joint's reducer is fixed.
    pub reducers: Vec<Option<usize>>,
}

/// The six gain families in the paper's order of x_c:
/// [K_p,q; K_p,d; K_I,q; K_I,d; K_1; K_2], each a block of n_a values.
pub const GAIN_FAMILIES: [&str; 6] = ["kp_q", "kp_d", "ki_q", "ki_d", "k1", "k2"];

/// The layout of the decision vector X = [motor genes (n_a), reducer genes (one per joint
/// that lists `reducers`, in joint order), gains (6 n_a)]. Motor gene z_k = i picks the i-th
/// of joint k's allowed motors (`Actuator::allowed_motors`), so a joint restricted to three
/// motors searches three values, not the whole catalog; a reducer gene picks one of its
/// joint's `Actuator::reducer_choices`. For the paper's case X is the paper's [z_m, x_c].
#[derive(Debug, Clone, PartialEq)]
pub struct Genes {
    /// Per joint, ascending catalog positions.
    motors: Vec<Vec<usize>>,
    /// (joint, its reducer-catalog choices) per reducer gene, in joint order.
    reducers: Vec<(usize, Vec<usize>)>,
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
        let reducers = s
            .actuators
            .iter()
            .enumerate()
            .filter(|(_, a)| !a.reducer_choices.is_empty())
            .map(|(k, a)| (k, a.reducer_choices.clone()))
            .collect();
        Genes { motors, reducers }
    }

    /// The catalog positions joint `k`'s gene spans.
    pub fn motor_choices(&self, k: usize) -> &[usize] {
        &self.motors[k]
    }

    /// Per reducer gene: its joint and the reducer-catalog positions it spans.
    pub fn reducer_genes(&self) -> &[(usize, Vec<usize>)] {
        &self.reducers
    }

    /// Decision vector to design: each motor gene through its joint's list, each reducer gene
    /// through its joint's choices.
    pub fn design(&self, x: &[f64]) -> Design {
        let (n, m) = (self.motors.len(), self.reducers.len());
        let mut motors_and_gains = x[..n].to_vec();
        motors_and_gains.extend_from_slice(&x[n + m..]);
        let mut d = Design::from_vector(&motors_and_gains, n);
        for (z, choices) in d.motors.iter_mut().zip(&self.motors) {
            *z = choices[(*z).min(choices.len() - 1)];
        }
        if m > 0 {
            d.reducers = vec![None; n];
        }
        for (g, (k, choices)) in self.reducers.iter().enumerate() {
            let i = (x[n + g].round().max(0.0) as usize).min(choices.len() - 1);
            d.reducers[*k] = Some(choices[i]);
        }
        d
    }

    /// Design to decision vector; `None` when a motor or reducer is not in its joint's list.
    pub fn vector(&self, d: &Design) -> Option<Vec<f64>> {
        let n = self.motors.len();
        let mut x = d.to_vector();
        for (z, choices) in x.iter_mut().zip(&self.motors) {
            *z = choices.binary_search(&(*z as usize)).ok()? as f64;
        }
        let reducer_genes = self
            .reducers
            .iter()
            .map(|(k, choices)| {
                let r = d.reducer(*k)?;
                choices.iter().position(|&c| c == r).map(|i| i as f64)
            })
            .collect::<Option<Vec<f64>>>()?;
        let gains = x.split_off(n);
        x.extend(reducer_genes);
        x.extend(gains);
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
        Design {
            motors,
            gains,
            reducers: Vec::new(),
        }
    }

    pub fn to_vector(&self) -> Vec<f64> {
        let mut x: Vec<f64> = self.motors.iter().map(|&m| m as f64).collect();
        for family in 0..GAIN_FAMILIES.len() {
            x.extend(self.gains.iter().map(|g| gain(g, family)));
        }
        x
    }

    /// f_3, the drive-train weight, kg: the chosen motors (eq. 78) plus the chosen catalog
    /// reducers. A fixed reducer has no mass key, so the paper's f_3 is its motor weight.
    pub fn weight(&self, catalog: &Catalog, reducers: Option<&ReducerCatalog>) -> f64 {
        let motors: f64 = self.motors.iter().map(|&m| catalog.motors[m].mass).sum();
        match reducers {
            Some(cat) if self.reducers.iter().any(Option::is_some) => {
                motors
                    + self
                        .reducers
                        .iter()
                        .flatten()
                        .map(|&r| cat.reducers[r].mass)
                        .sum::<f64>()
            }
            _ => motors,
        }
    }

    /// Joint k's chosen reducer (catalog position), or `None` for its fixed one.
    pub fn reducer(&self, k: usize) -> Option<usize> {
        self.reducers.get(k).copied().flatten()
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
        let mut d = Design {
            motors,
            gains,
            reducers: Vec::new(),
        };
        // drawn after the rest, so that the paper's case keeps its draws
        if !genes.reducer_genes().is_empty() {
            d.reducers = s
                .actuators
                .iter()
                .map(|a| {
                    let c = &a.reducer_choices;
                    (!c.is_empty()).then(|| c[rng.random_range(0..c.len())])
                })
                .collect();
        }
        d
    }
}
