//! Variation operators on the encoded space, following Deb's reference NSGA-II code
//! (nsga2-v1.1, `crossover.c` and `mutation.c`), which Deb et al. (2002) used for their results.
//! Categorical genes have operators of their own (uniform crossover; resampling or a step
//! to a neighbour), since SBX between two choices would make up a third.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::encoding::{GeneKind, Interval};

/// Parents closer than this in one gene are copied rather than crossed: SBX's spread
/// factor divides by their distance.
const SBX_MIN_GAP: f64 = 1e-14;

/// Bounded simulated binary crossover (Deb and Agrawal 1995) applied gene by gene. As in
/// Deb's code, each gene is crossed with probability 0.5 and the two children then swap it
/// with probability 0.5, so that a child is not biased towards the smaller parent value.
/// A categorical gene gets uniform crossover instead: the children swap it with
/// probability 0.5, so each takes one parent's choice.
pub(crate) fn sbx(
    p1: &[f64],
    p2: &[f64],
    bounds: &[Interval],
    eta: f64,
    rng: &mut ChaCha8Rng,
) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = p1.to_vec();
    let mut c2 = p2.to_vec();
    for (i, b) in bounds.iter().enumerate() {
        if b.kind != GeneKind::Continuous {
            if rng.random::<f64>() < 0.5 {
                (c1[i], c2[i]) = (p2[i], p1[i]);
            }
            continue;
        }
        if rng.random::<f64>() > 0.5 || (p1[i] - p2[i]).abs() <= SBX_MIN_GAP {
            continue;
        }
        let (lo_child, hi_child) = sbx_gene(p1[i].min(p2[i]), p1[i].max(p2[i]), *b, eta, rng);
        if rng.random::<f64>() <= 0.5 {
            (c1[i], c2[i]) = (hi_child, lo_child);
        } else {
            (c1[i], c2[i]) = (lo_child, hi_child);
        }
    }
    (c1, c2)
}

/// The two children of parent values `y1 < y2`, with the spread distribution truncated so
/// that children stay inside `b` (bounded SBX, one random number for both children).
fn sbx_gene(y1: f64, y2: f64, b: Interval, eta: f64, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let u = rng.random::<f64>();
    let gap = y2 - y1;
    let spread = |beta: f64| {
        let alpha = 2.0 - power(beta, -(eta + 1.0));
        if u <= 1.0 / alpha {
            (u * alpha).powf(1.0 / (eta + 1.0))
        } else {
            (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
        }
    };
    let beta_lo = spread(1.0 + 2.0 * (y1 - b.lo) / gap);
    let beta_hi = spread(1.0 + 2.0 * (b.hi - y2) / gap);
    let c1 = 0.5 * ((y1 + y2) - beta_lo * gap);
    let c2 = 0.5 * ((y1 + y2) + beta_hi * gap);
    (clamp(c1, b), clamp(c2, b))
}

/// Mutation of each gene with probability `probability` (see [`mutate_gene`]).
pub(crate) fn mutate(
    genome: &mut [f64],
    bounds: &[Interval],
    probability: f64,
    eta: f64,
    rng: &mut ChaCha8Rng,
) {
    for (y, b) in genome.iter_mut().zip(bounds) {
        if rng.random::<f64>() < probability {
            *y = mutate_gene(*y, *b, eta, rng);
        }
    }
}

/// Mutates one gene chosen uniformly at random: used to push a duplicate child away.
pub(crate) fn mutate_one(genome: &mut [f64], bounds: &[Interval], eta: f64, rng: &mut ChaCha8Rng) {
    let i = rng.random_range(0..genome.len());
    genome[i] = mutate_gene(genome[i], bounds[i], eta, rng);
}

/// A mutated value of one gene, always another value when the gene has one: polynomial
/// mutation for a continuous gene, a different choice drawn uniformly for an unordered
/// categorical one, an adjacent index (up or down by a coin, the only one at an end) for an
/// ordered one.
fn mutate_gene(y: f64, b: Interval, eta: f64, rng: &mut ChaCha8Rng) -> f64 {
    if b.kind == GeneKind::Continuous {
        return polynomial_gene(y, b, eta, rng);
    }
    let last = b.choices() - 1;
    if last == 0 {
        return y;
    }
    let i = y as usize;
    if b.kind == GeneKind::Ordered {
        let up = i == 0 || (i < last && rng.random::<bool>());
        return (if up { i + 1 } else { i - 1 }) as f64;
    }
    // Draw among the other choices: a mutation that keeps the value is wasted.
    let k = rng.random_range(0..last);
    (if k >= i { k + 1 } else { k }) as f64
}

/// Bounded polynomial mutation (Deb's code): the perturbation's distribution is scaled to
/// each side's distance to the bound, so the result never needs clipping in exact arithmetic.
fn polynomial_gene(y: f64, b: Interval, eta: f64, rng: &mut ChaCha8Rng) -> f64 {
    let width = b.hi - b.lo;
    if width <= 0.0 {
        return y;
    }
    let u = rng.random::<f64>();
    let root = 1.0 / (eta + 1.0);
    let delta = if u <= 0.5 {
        let rest = 1.0 - (y - b.lo) / width;
        let val = 2.0 * u + (1.0 - 2.0 * u) * power(rest, eta + 1.0);
        val.powf(root) - 1.0
    } else {
        let rest = 1.0 - (b.hi - y) / width;
        let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * power(rest, eta + 1.0);
        1.0 - val.powf(root)
    };
    clamp(y + delta * width, b)
}

/// `x^e`, by multiplication when `e` is a small whole number, as distribution indices
/// usually are: several times faster than `powf` on the operators' hot path.
fn power(x: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && e.abs() <= 64.0 {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
}

fn clamp(y: f64, b: Interval) -> f64 {
    y.clamp(b.lo, b.hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn unit(n: usize) -> Vec<Interval> {
        vec![Interval::continuous(0.0, 1.0); n]
    }

    #[test]
    fn operators_stay_in_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let b = unit(3);
        for _ in 0..10_000 {
            let (mut c1, c2) = sbx(&[0.0, 1.0, 0.3], &[1.0, 0.0, 0.99], &b, 2.0, &mut rng);
            mutate(&mut c1, &b, 1.0, 0.5, &mut rng);
            assert!(c1.iter().chain(&c2).all(|y| (0.0..=1.0).contains(y)));
        }
    }

    #[test]
    fn sbx_children_centre_on_parents() {
        // SBX preserves the parents' mean in expectation when bounds are far.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let b = vec![Interval::continuous(-100.0, 100.0)];
        let mut sum = 0.0;
        let trials = 20_000;
        for _ in 0..trials {
            let (c1, c2) = sbx(&[1.0], &[2.0], &b, 20.0, &mut rng);
            sum += c1[0] + c2[0];
        }
        assert!((sum / trials as f64 - 3.0).abs() < 0.01);
    }

    fn categorical(count: usize, kind: GeneKind) -> Interval {
        Interval {
            lo: 0.0,
            hi: (count - 1) as f64,
            kind,
        }
    }

    proptest::proptest! {
        /// Uniform crossover gives each child one parent's choice, the pair between them;
        /// mutation keeps a whole index in range and, when there is another choice, moves:
        /// to a neighbour when ordered.
        #[test]
        fn categorical_operators_keep_valid_choices(
            count in 1usize..40,
            a in 0usize..40,
            b in 0usize..40,
            ordered: bool,
            seed: u64,
        ) {
            let kind = if ordered { GeneKind::Ordered } else { GeneKind::Unordered };
            let bounds = [categorical(count, kind), Interval::continuous(0.0, 1.0)];
            let (a, b) = ((a % count) as f64, (b % count) as f64);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (c1, c2) = sbx(&[a, 0.2], &[b, 0.9], &bounds, 20.0, &mut rng);
            proptest::prop_assert!((c1[0], c2[0]) == (a, b) || (c1[0], c2[0]) == (b, a));
            let mut m = c1.clone();
            mutate(&mut m, &bounds, 1.0, 20.0, &mut rng);
            proptest::prop_assert!(m[0].fract() == 0.0 && (m[0] as usize) < count);
            let step = (m[0] - c1[0]).abs();
            match (count, ordered) {
                (1, _) => proptest::prop_assert_eq!(step, 0.0),
                (_, true) => proptest::prop_assert_eq!(step, 1.0),
                (_, false) => proptest::prop_assert!(step >= 1.0),
            }
            mutate_one(&mut m, &bounds, 20.0, &mut rng);
            proptest::prop_assert!(m[0].fract() == 0.0 && (m[0] as usize) < count);
        }
    }

    #[test]
    fn unordered_mutation_draws_every_other_choice_alike() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let b = [categorical(5, GeneKind::Unordered)];
        let mut counts = [0usize; 5];
        for _ in 0..40_000 {
            let mut g = [2.0];
            mutate(&mut g, &b, 1.0, 20.0, &mut rng);
            counts[g[0] as usize] += 1;
        }
        assert_eq!(counts[2], 0);
        for c in [counts[0], counts[1], counts[3], counts[4]] {
            assert!((c as f64 / 10_000.0 - 1.0).abs() < 0.05, "{counts:?}");
        }
    }
}
