//! The space the variation operators work in, and the way back to the problem's units.
//!
//! SBX and polynomial mutation (Deb et al. 2002, Section V) are defined on bounded reals.
//! A `log_scale` variable is searched as log10(x), so a step is a ratio. An integer is
//! searched as a relaxed real on `[lo - 0.5 + EPS, hi + 0.5 - EPS]` and rounded at decode:
//! every integer, the end values included, then owns the whole interval of values that round
//! to it, so a uniform initial draw and the operators treat all of them alike. (A log-scale
//! integer is relaxed the same way before taking log10, so small values own wider intervals,
//! as a log scale intends.)
//!
//! A categorical gene is not relaxed: it holds its index `0..count` exactly, as a whole f64,
//! and the operators treat it apart (see [`GeneKind`]), so a child's choice is always one
//! that a parent made or that mutation picked.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::error::MooError;
use super::problem::{VarKind, Variable};

/// Keeps the relaxed bounds of an integer off the rounding boundary `k +- 0.5`.
const EPS: f64 = 1e-6;

/// Bounds of one gene in the encoded space, and which operators apply to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Interval {
    pub lo: f64,
    pub hi: f64,
    pub kind: GeneKind,
}

/// How the operators treat a gene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GeneKind {
    /// A bounded real (a real variable, or a relaxed integer): SBX and polynomial mutation.
    Continuous,
    /// A categorical index with no meaningful order: uniform crossover, uniform resampling.
    Unordered,
    /// A categorical index whose order is physical: uniform crossover, a step to a neighbour.
    Ordered,
}

impl Interval {
    /// A continuous gene on `[lo, hi]`.
    pub fn continuous(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            kind: GeneKind::Continuous,
        }
    }

    /// The number of choices of a categorical gene (`hi` is the last index).
    pub fn choices(&self) -> usize {
        self.hi as usize + 1
    }
}

/// How to turn one gene back into a variable's value.
#[derive(Debug, Clone)]
struct Decoder {
    kind: VarKind,
    log_scale: bool,
    lo: f64,
    hi: f64,
    /// A categorical's value per index, when not the index itself.
    order: Vec<usize>,
}

/// Maps genomes (encoded space) to decision vectors (problem units).
#[derive(Debug, Clone)]
pub(crate) struct Codec {
    decoders: Vec<Decoder>,
    intervals: Vec<Interval>,
}

impl Codec {
    pub fn new(variables: &[Variable]) -> Result<Self, MooError> {
        let intervals = variables
            .iter()
            .map(encoded_interval)
            .collect::<Result<Vec<_>, MooError>>()?;
        let decoders = variables
            .iter()
            .map(|v| Decoder {
                kind: v.kind,
                log_scale: v.log_scale,
                lo: v.lo,
                hi: v.hi,
                order: v.order.clone(),
            })
            .collect();
        Ok(Self {
            decoders,
            intervals,
        })
    }

    pub fn intervals(&self) -> &[Interval] {
        &self.intervals
    }

    pub fn len(&self) -> usize {
        self.intervals.len()
    }

    /// Whether every gene of `genome` lies inside its encoded interval.
    pub fn contains(&self, genome: &[f64]) -> bool {
        genome.len() == self.len()
            && genome.iter().zip(&self.intervals).all(|(y, b)| {
                (b.lo..=b.hi).contains(y) && (b.kind == GeneKind::Continuous || y.fract() == 0.0)
            })
    }

    pub fn decode(&self, genome: &[f64]) -> Vec<f64> {
        genome
            .iter()
            .zip(&self.decoders)
            .map(|(&y, d)| d.decode(y))
            .collect()
    }

    /// A genome drawn uniformly in the encoded space.
    pub fn random_genome(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.intervals
            .iter()
            .map(|b| match b.kind {
                GeneKind::Continuous => b.lo + rng.random::<f64>() * (b.hi - b.lo),
                _ => rng.random_range(0..b.choices()) as f64,
            })
            .collect()
    }
}

impl Decoder {
    fn decode(&self, y: f64) -> f64 {
        let x = if self.log_scale { 10f64.powf(y) } else { y };
        let x = match self.kind {
            VarKind::Real => x,
            // + 0.0 turns a rounded -0 into 0.
            VarKind::Integer | VarKind::Categorical => x.round() + 0.0,
        };
        let x = x.clamp(self.lo, self.hi);
        match self.order.get(x as usize) {
            Some(&value) => value as f64,
            None => x,
        }
    }
}

fn encoded_interval(v: &Variable) -> Result<Interval, MooError> {
    let fail = |reason: &str| MooError::Variable {
        name: v.name.clone(),
        reason: reason.to_string(),
    };
    if !(v.lo.is_finite() && v.hi.is_finite()) {
        return Err(fail("bounds must be finite"));
    }
    if v.lo > v.hi {
        return Err(fail("lo must not exceed hi"));
    }
    if v.log_scale && v.lo <= 0.0 {
        return Err(fail("a log-scale variable needs lo > 0"));
    }
    if v.ordered && v.kind != VarKind::Categorical {
        return Err(fail("only a categorical variable can be ordered"));
    }
    let (lo, hi) = match v.kind {
        VarKind::Categorical => return categorical_interval(v).map_err(fail),
        VarKind::Real => (v.lo, v.hi),
        VarKind::Integer if v.lo.fract() != 0.0 || v.hi.fract() != 0.0 => {
            return Err(fail("an integer variable needs whole-valued bounds"))
        }
        VarKind::Integer => (v.lo - 0.5 + EPS, v.hi + 0.5 - EPS),
    };
    if v.log_scale {
        Ok(Interval::continuous(lo.log10(), hi.log10()))
    } else {
        Ok(Interval::continuous(lo, hi))
    }
}

fn is_permutation(order: &[usize], count: usize) -> bool {
    let mut sorted = order.to_vec();
    sorted.sort_unstable();
    sorted.iter().copied().eq(0..count)
}

/// A categorical gene is its index, on `[0, count - 1]`.
fn categorical_interval(v: &Variable) -> Result<Interval, &'static str> {
    if v.log_scale {
        return Err("a categorical variable has no scale to take the log of");
    }
    if v.lo != 0.0 || v.hi < 0.0 || v.hi.fract() != 0.0 {
        return Err("a categorical variable needs at least one choice, indexed from 0");
    }
    if !v.order.is_empty() && !is_permutation(&v.order, v.hi as usize + 1) {
        return Err("the order must list every choice 0..count once");
    }
    let kind = if v.ordered {
        GeneKind::Ordered
    } else {
        GeneKind::Unordered
    };
    Ok(Interval {
        lo: 0.0,
        hi: v.hi,
        kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_round_within_bounds_and_log_decodes() {
        let vars = [
            Variable::integer("n", 1.0, 5.0),
            Variable::real("k", 1e-3, 1e3).log(),
            Variable::integer("g", 1.0, 100.0).log(),
        ];
        let codec = Codec::new(&vars).expect("valid variables");
        let b = codec.intervals();
        assert_eq!(codec.decode(&[b[0].lo, 0.0, b[2].lo]), vec![1.0, 1.0, 1.0]);
        assert_eq!(
            codec.decode(&[b[0].hi, 3.0, b[2].hi]),
            vec![5.0, 1e3, 100.0]
        );
        assert_eq!(codec.decode(&[2.4999, -1.0, 1.0]), vec![2.0, 0.1, 10.0]);
    }

    #[test]
    fn categorical_genes_are_their_index() {
        let vars = [
            Variable::categorical("m", 4),
            Variable::categorical("o", 1).ordered(),
        ];
        let codec = Codec::new(&vars).expect("valid variables");
        let b = codec.intervals();
        assert_eq!(
            (b[0].lo, b[0].hi, b[0].kind),
            (0.0, 3.0, GeneKind::Unordered)
        );
        assert_eq!((b[1].choices(), b[1].kind), (1, GeneKind::Ordered));
        assert_eq!(codec.decode(&[3.0, 0.0]), vec![3.0, 0.0]);
        assert!(!codec.contains(&[1.5, 0.0]), "a categorical gene is whole");
        assert!(!codec.contains(&[4.0, 0.0]));
        let by_key = Variable::categorical("k", 3).ordered_by(vec![2, 0, 1]);
        let codec = Codec::new(&[by_key]).expect("a permutation");
        assert_eq!(codec.decode(&[0.0]), vec![2.0]);
        assert_eq!(codec.decode(&[2.0]), vec![1.0]);
    }

    #[test]
    fn rejects_bad_variables() {
        let bad = [
            Variable::real("a", 1.0, 0.0),
            Variable::real("b", 0.0, f64::INFINITY),
            Variable::real("c", 0.0, 1.0).log(),
            Variable::integer("d", 0.5, 3.0),
            Variable::categorical("e", 0),
            Variable::integer("f", 0.0, 3.0).ordered(),
            Variable::categorical("g", 3).log(),
            Variable::categorical("h", 3).ordered_by(vec![0, 2, 2]),
            Variable::categorical("i", 2).ordered_by(vec![0]),
        ];
        for v in bad {
            assert!(Codec::new(std::slice::from_ref(&v)).is_err(), "{}", v.name);
        }
    }
}
