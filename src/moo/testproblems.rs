//! Benchmark problems with known Pareto fronts, for tests and benches: ZDT1-3 (Zitzler, Deb
//! and Thiele 2000), DTLZ2 (Deb, Thiele, Laumanns and Zitzler 2002), TNK (Tanaka 1995, as
//! used by Deb et al. 2002) and a mixed-integer variant of ZDT1 with log-scale variables.

use std::f64::consts::{FRAC_PI_2, PI};

use super::config::Bounds;
use super::hypervolume::{front_bounds, normalized_hypervolume};
use super::problem::{Evaluation, Problem, Variable};

/// A problem whose Pareto front is known, so that a run can be scored against it.
pub trait KnownFront: Problem {
    /// Objective vectors sampled on the Pareto front, about `samples` of them.
    fn true_front(&self, samples: usize) -> Vec<Vec<f64>>;

    /// Ideal and nadir of the Pareto front: the normalization for scoring.
    fn front_bounds(&self) -> Bounds {
        front_bounds(&self.true_front(10_000), self.n_objectives())
    }

    /// Normalized hypervolume of the Pareto front under [`KnownFront::front_bounds`].
    fn true_hypervolume(&self) -> f64 {
        normalized_hypervolume(&self.true_front(10_000), Some(&self.front_bounds())).unwrap_or(0.0)
    }
}

/// The three ZDT shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZdtShape {
    /// Convex front f2 = 1 - sqrt(f1).
    Zdt1,
    /// Concave front f2 = 1 - f1^2.
    Zdt2,
    /// Five disconnected pieces of f2 = 1 - sqrt(f1) - f1 sin(10 pi f1).
    Zdt3,
}

/// ZDT1, ZDT2 or ZDT3 with `n` variables in [0, 1]; the front is at x_2..x_n = 0.
#[derive(Debug, Clone)]
pub struct Zdt {
    shape: ZdtShape,
    variables: Vec<Variable>,
}

impl Zdt {
    pub fn new(shape: ZdtShape, n: usize) -> Self {
        Self {
            shape,
            variables: unit_box(n),
        }
    }

    /// The standard 30-variable version.
    pub fn standard(shape: ZdtShape) -> Self {
        Self::new(shape, 30)
    }

    fn h(&self, f1: f64, g: f64) -> f64 {
        let r = f1 / g;
        match self.shape {
            ZdtShape::Zdt1 => 1.0 - r.sqrt(),
            ZdtShape::Zdt2 => 1.0 - r * r,
            ZdtShape::Zdt3 => 1.0 - r.sqrt() - r * (10.0 * PI * f1).sin(),
        }
    }
}

impl Problem for Zdt {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let g = 1.0 + 9.0 * mean(&x[1..]);
        unconstrained(vec![x[0], g * self.h(x[0], g)])
    }
}

impl KnownFront for Zdt {
    fn true_front(&self, samples: usize) -> Vec<Vec<f64>> {
        let curve = grid(samples).map(|f1| (f1, self.h(f1, 1.0)));
        non_dominated_2d(curve.collect())
    }
}

/// DTLZ2 with `n` variables in [0, 1] and `m` objectives: the front is the unit sphere's
/// positive orthant, reached at x_m..x_n = 0.5.
#[derive(Debug, Clone)]
pub struct Dtlz2 {
    m: usize,
    variables: Vec<Variable>,
}

impl Dtlz2 {
    /// Needs `n >= m >= 2`; smaller values are raised to that.
    pub fn new(n: usize, m: usize) -> Self {
        let m = m.max(2);
        Self {
            m,
            variables: unit_box(n.max(m)),
        }
    }

    /// The standard 12-variable, 3-objective version.
    pub fn standard() -> Self {
        Self::new(12, 3)
    }

    /// Objectives of angles `theta` (in units of pi/2) at radius `radius`.
    fn sphere(&self, theta: &[f64], radius: f64) -> Vec<f64> {
        (0..self.m)
            .map(|k| {
                let cosines: f64 = theta[..self.m - 1 - k]
                    .iter()
                    .map(|t| (t * FRAC_PI_2).cos())
                    .product();
                let sine = if k == 0 {
                    1.0
                } else {
                    (theta[self.m - 1 - k] * FRAC_PI_2).sin()
                };
                radius * cosines * sine
            })
            .collect()
    }
}

impl Problem for Dtlz2 {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        self.m
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let g: f64 = x[self.m - 1..].iter().map(|v| (v - 0.5).powi(2)).sum();
        unconstrained(self.sphere(&x[..self.m - 1], 1.0 + g))
    }
}

impl KnownFront for Dtlz2 {
    /// The arc for two objectives; for more, a grid in the first and last angle with the
    /// others at 0 (the whole front for three objectives, a part of it beyond).
    fn true_front(&self, samples: usize) -> Vec<Vec<f64>> {
        if self.m == 2 {
            return grid(samples).map(|t| self.sphere(&[t], 1.0)).collect();
        }
        let side = (samples as f64).sqrt().ceil() as usize;
        let mut theta = vec![0.0; self.m - 1];
        let mut front = Vec::new();
        for a in grid(side) {
            for b in grid(side) {
                theta[0] = a;
                theta[self.m - 2] = b;
                front.push(self.sphere(&theta, 1.0));
            }
        }
        front
    }

    fn front_bounds(&self) -> Bounds {
        Bounds {
            ideal: vec![0.0; self.m],
            nadir: vec![1.0; self.m],
        }
    }

    /// Exact: the reference box minus the unit ball's positive orthant.
    fn true_hypervolume(&self) -> f64 {
        let m = self.m as i32;
        let half = 0.5 * self.m as f64;
        // Volume of the unit m-ball is pi^(m/2) / Gamma(m/2 + 1); an orthant is 2^-m of it.
        let ball = PI.powf(half) / gamma_half_integer(half + 1.0);
        super::hypervolume::REFERENCE.powi(m) - ball / 2f64.powi(m)
    }
}

/// Gamma at a positive multiple of 1/2, by the recurrence from Gamma(1) = 1 or
/// Gamma(1/2) = sqrt(pi).
fn gamma_half_integer(z: f64) -> f64 {
    let mut value = if z.fract() == 0.0 { 1.0 } else { PI.sqrt() };
    let mut t = if z.fract() == 0.0 { 1.0 } else { 0.5 };
    while t < z - 0.25 {
        value *= t;
        t += 1.0;
    }
    value
}

/// TNK: two variables in [0, pi], f = x, feasible outside a wavy unit circle and inside a
/// circle about (0.5, 0.5). The front is made of pieces of the wavy circle.
#[derive(Debug, Clone)]
pub struct Tnk {
    variables: Vec<Variable>,
}

impl Default for Tnk {
    fn default() -> Self {
        Self {
            variables: vec![Variable::real("x1", 0.0, PI), Variable::real("x2", 0.0, PI)],
        }
    }
}

impl Tnk {
    fn margins(x1: f64, x2: f64) -> Vec<f64> {
        vec![
            x1 * x1 + x2 * x2 - 1.0 - 0.1 * (16.0 * x1.atan2(x2)).cos(),
            0.5 - (x1 - 0.5).powi(2) - (x2 - 0.5).powi(2),
        ]
    }
}

impl Problem for Tnk {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        Evaluation::new(x.to_vec(), Self::margins(x[0], x[1]))
    }
}

impl KnownFront for Tnk {
    /// The wavy circle in polar form, r^2 = 1 + 0.1 cos(16 phi) with phi = atan(x1 / x2),
    /// kept where the second constraint holds and no other point dominates.
    fn true_front(&self, samples: usize) -> Vec<Vec<f64>> {
        let boundary = grid(samples).filter_map(|t| {
            let phi = t * FRAC_PI_2;
            let r = (1.0 + 0.1 * (16.0 * phi).cos()).sqrt();
            let (x1, x2) = (r * phi.sin(), r * phi.cos());
            (Self::margins(x1, x2)[1] >= 0.0).then_some((x1, x2))
        });
        non_dominated_2d(boundary.collect())
    }
}

/// ZDT1 with a mixed-integer, log-scale distance function. Variables: `f1` in [0, 1]; four
/// integers in [-5, 5] whose optimum is [`MixedZdt::INTEGERS`]; a log-scale real in
/// [1e-3, 1e3] with optimum 10; a log-scale integer in [1, 1000] with optimum 37; five reals
/// in [0, 1] with optimum 0. On the front g = 1 and f2 = 1 - sqrt(f1).
#[derive(Debug, Clone)]
pub struct MixedZdt {
    variables: Vec<Variable>,
}

impl MixedZdt {
    pub const INTEGERS: [f64; 4] = [2.0, -3.0, 0.0, 4.0];
    pub const LOG_REAL: f64 = 10.0;
    pub const LOG_INTEGER: f64 = 37.0;

    fn g(x: &[f64]) -> f64 {
        let integers: f64 = x[1..5]
            .iter()
            .zip(Self::INTEGERS)
            .map(|(k, t)| (k - t).powi(2))
            .sum();
        let log_real = 10.0 * (x[5].log10() - Self::LOG_REAL.log10()).powi(2);
        let log_integer = 100.0 * (x[6] / Self::LOG_INTEGER).ln().powi(2);
        1.0 + integers + log_real + log_integer + 9.0 * mean(&x[7..])
    }
}

impl Default for MixedZdt {
    fn default() -> Self {
        let mut variables = vec![Variable::real("f1", 0.0, 1.0)];
        variables.extend((1..=4).map(|i| Variable::integer(&format!("k{i}"), -5.0, 5.0)));
        variables.push(Variable::real("z", 1e-3, 1e3).log());
        variables.push(Variable::integer("n", 1.0, 1000.0).log());
        variables.extend((1..=5).map(|i| Variable::real(&format!("t{i}"), 0.0, 1.0)));
        Self { variables }
    }
}

impl Problem for MixedZdt {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn n_constraints(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let g = Self::g(x);
        unconstrained(vec![x[0], g * (1.0 - (x[0] / g).sqrt())])
    }
}

impl KnownFront for MixedZdt {
    fn true_front(&self, samples: usize) -> Vec<Vec<f64>> {
        Zdt::new(ZdtShape::Zdt1, 2).true_front(samples)
    }
}

fn unit_box(n: usize) -> Vec<Variable> {
    (0..n)
        .map(|i| Variable::real(&format!("x{}", i + 1), 0.0, 1.0))
        .collect()
}

fn unconstrained(objectives: Vec<f64>) -> Evaluation {
    Evaluation::new(objectives, Vec::new())
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// `samples` evenly spaced values covering [0, 1], both ends included.
fn grid(samples: usize) -> impl Iterator<Item = f64> {
    let last = samples.max(2) - 1;
    (0..=last).map(move |i| i as f64 / last as f64)
}

/// The non-dominated points of a 2-D set, as vectors.
fn non_dominated_2d(mut points: Vec<(f64, f64)>) -> Vec<Vec<f64>> {
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut best = f64::INFINITY;
    let mut front = Vec::new();
    for (f1, f2) in points {
        if f2 < best {
            best = f2;
            front.push(vec![f1, f2]);
        }
    }
    front
}
