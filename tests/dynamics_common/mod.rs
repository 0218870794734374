//! Shared fixtures of the dynamics tests and bench: the paper's Nachi robot (Section V, Table 1,
//! eqs. 82-89, docs/model.md section 1), a seeded random source and small dense linear algebra.
#![allow(dead_code)]

use std::f64::consts::PI;

use servopt::scenario::{
    Coupling, Inertial, Joint, JointKind, Link, LoopClosure, Motor, Robot, Tcp,
};

pub fn inertial(mass: f64, com: [f64; 3], inertia: [[f64; 3]; 3]) -> Inertial {
    Inertial { mass, com, inertia }
}

pub fn diag(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]
}

pub fn link(
    name: &str,
    parent: Option<usize>,
    joint: &str,
    kind: JointKind,
    xyz: [f64; 3],
    axis: [f64; 3],
    inertial: Inertial,
) -> Link {
    Link {
        name: name.to_string(),
        parent,
        joint: Joint {
            name: joint.to_string(),
            kind,
            origin_xyz: xyz,
            origin_rpy: [0.0; 3],
            axis,
            limits: None,
        },
        inertial,
    }
}

/// A catalog motor with mass and size as given and plausible other ratings.
pub fn motor(mass: f64, size: [f64; 3]) -> Motor {
    Motor {
        id: "test-motor".into(),
        index: 1,
        brand: "Test".into(),
        model: "T1".into(),
        rated_torque: 10.0,
        max_torque: 30.0,
        rated_speed: 300.0,
        max_speed: 400.0,
        rated_power: 3000.0,
        bus_voltage: 320.0,
        rated_current: 8.0,
        max_current: 24.0,
        rotor_inertia: 1e-3,
        size,
        shaft_diameter: 0.024,
        mass,
        inductance_q: 5e-3,
        inductance_d: 5e-3,
        flux_linkage: 0.2,
        resistance: 0.5,
        pole_pairs: 4,
        back_emf_constant: 1.0,
    }
}

/// The Nachi arm of Section V as a tree, the parallelogram cut between rod and forearm.
pub fn nachi_robot() -> Robot {
    use JointKind::{Fixed, Revolute};
    let y_neg = [0.0, -1.0, 0.0];
    let links = vec![
        link(
            "base",
            None,
            "base_fixed",
            Fixed,
            [0.0; 3],
            [0.0, 0.0, 1.0],
            inertial(
                413.6813,
                [0.0, 0.0, 0.1569],
                diag(46.5451, 46.5451, 66.9080),
            ),
        ),
        link(
            "turret",
            Some(0),
            "waist",
            Revolute,
            [0.0, 0.0, 0.265],
            [0.0, 0.0, 1.0],
            inertial(
                818.8935,
                [0.106276, 0.0, 0.436926],
                [
                    [264.2562, 0.0006, -60.3371],
                    [0.0006, 272.8590, 0.0018],
                    [-60.3371, 0.0018, 85.7910],
                ],
            ),
        ),
        link(
            "upper_arm",
            Some(1),
            "shoulder",
            Revolute,
            [0.25, 0.0, 0.71],
            y_neg,
            inertial(
                316.6365,
                [0.453425, 0.0, 0.001040],
                [
                    [7.2241, 0.0, -0.1493],
                    [0.0, 125.5378, 0.0],
                    [-0.1493, 0.0, 123.6983],
                ],
            ),
        ),
        link(
            "crank",
            Some(1),
            "crank",
            Revolute,
            [0.25, 0.0, 0.71],
            y_neg,
            inertial(46.2946, [0.199324, 0.0, 0.0], diag(0.1510, 2.9732, 2.9976)),
        ),
        link(
            "rod",
            Some(3),
            "rod",
            Revolute,
            [0.41, 0.0, 0.0],
            y_neg,
            inertial(
                196.8490,
                [0.483409, 0.068096, -0.006479],
                [
                    [4.1378, -4.8865, 1.0589],
                    [-4.8865, 62.4879, 0.0957],
                    [1.0589, 0.0957, 63.7890],
                ],
            ),
        ),
        link(
            "forearm",
            Some(2),
            "elbow",
            Revolute,
            [1.045, 0.0, 0.0],
            y_neg,
            inertial(
                498.6857,
                [0.577954, 0.163186, 0.002786],
                [
                    [23.0635, -44.4309, -0.3522],
                    [-44.4309, 323.2139, -0.2103],
                    [-0.3522, -0.2103, 334.9734],
                ],
            ),
        ),
        link(
            "wrist",
            Some(5),
            "wrist_fixed",
            Fixed,
            [1.70, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            inertial(
                72.0539,
                [0.063614, 0.0, 0.039218],
                [
                    [0.9341, 0.0, 0.0375],
                    [0.0, 1.6148, 0.0],
                    [0.0375, 0.0, 1.2826],
                ],
            ),
        ),
        link(
            "load",
            Some(6),
            "load_fixed",
            Fixed,
            [0.0, 0.0, -0.235],
            [0.0, 0.0, 1.0],
            inertial(24.2856, [0.05, 0.0, 0.0], diag(0.3643, 0.2024, 0.2024)),
        ),
    ];
    let psi = vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
        vec![0.0, 1.0, -1.0],
        vec![0.0, -1.0, 1.0],
    ];
    Robot {
        gravity: [0.0, 0.0, -9.81],
        links,
        coupling: Coupling {
            actuated: vec!["q1".into(), "theta2".into(), "theta3".into()],
            psi,
            offset: vec![0.0, 0.0, 0.0, 0.0, -PI],
        },
        tcp: Tcp {
            link: 7,
            offset: [0.0; 3],
        },
        loop_closures: vec![LoopClosure {
            link_a: 4,
            point_a: [1.045, 0.0, 0.0],
            link_b: 5,
            point_b: [-0.41, 0.0, 0.0],
        }],
    }
}

/// Seeds of the elbow-up branch for P1 and P2 (rad), as in the shipped scenario.
pub const SEED_P1: [f64; 3] = [-1.57, 1.6, 2.2];
pub const SEED_P2: [f64; 3] = [0.0, 1.7, 3.4];
pub const P1: [f64; 3] = [0.0, -1.0, 0.5];
pub const P2: [f64; 3] = [1.825, 0.0, 2.17];

/// SplitMix64: a seeded, dependency-free source of reproducible random states.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// Solves the symmetric positive definite system a x = b (row-major a) by Cholesky;
/// `None` if a is not positive definite.
pub fn solve_spd(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = a[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l[i * n + k] * y[k]).sum::<f64>()) / l[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k * n + i] * x[k]).sum::<f64>()) / l[i * n + i];
    }
    Some(x)
}

pub fn mat_vec(a: &[f64], x: &[f64]) -> Vec<f64> {
    a.chunks_exact(x.len())
        .map(|row| row.iter().zip(x).map(|(p, q)| p * q).sum())
        .collect()
}

pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// max |a - b| / (1 + max |b|).
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    max_abs(&d) / (1.0 + max_abs(b))
}

/// Solves a x = b (row-major, square) by Gaussian elimination with partial pivoting.
pub fn solve_dense(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = a[i * n..(i + 1) * n].to_vec();
            row.push(b[i]);
            row
        })
        .collect();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap();
        m.swap(col, pivot);
        let pivot_row = m[col].clone();
        for row in &mut m[col + 1..] {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                *x -= f * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (m[i][n] - (i + 1..n).map(|k| m[i][k] * x[k]).sum::<f64>()) / m[i][i];
    }
    x
}

/// Row-major `cols^T a cols`-style projection: out = p^T a p for a (n x n), p (n x k).
pub fn congruence(a: &[f64], p: &[f64], n: usize) -> Vec<f64> {
    let k = p.len() / n;
    let mut out = vec![0.0; k * k];
    for r in 0..k {
        for c in 0..k {
            out[r * k + c] = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| p[i * k + r] * a[i * n + j] * p[j * k + c])
                .sum();
        }
    }
    out
}

/// out = p^T v for p (n x k).
pub fn transpose_mul(p: &[f64], v: &[f64]) -> Vec<f64> {
    let k = p.len() / v.len();
    (0..k)
        .map(|c| v.iter().enumerate().map(|(i, x)| p[i * k + c] * x).sum())
        .collect()
}
