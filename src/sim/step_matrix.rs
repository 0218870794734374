//! The closed loop's step matrix W = c I - J (c = 1/(gamma h)), solved by block elimination
//! onto the joint speeds.
//!
//! # Structure
//! The loop (46)-(49) couples the joints only through the mechanism and the computed torque
//! (44). Per joint i, with j running over all joints, J has the entries
//!
//! ```text
//! row q_i : w_i                               (qdot = w)
//! row zd_i: id_i                              (z_d' = -i_d, eq. 39)
//! row id_i: id_i, iq_i, w_i, zd_i             (d-axis voltage equation, 24-37)
//! row zq_i: iq_i, q_j, w_j                    (z_q' = I_q* - i_q, I_q* from 40 and 44)
//! row iq_i: iq_i, id_i, zq_i, q_j, w_j        (q-axis voltage equation with the PI of 38)
//! row w_i : iq_j, id_j, q_j, w_j              (46)
//! ```
//!
//! Eliminating q, zd, id, zq and iq in that order, each on its own diagonal, leaves an
//! n_a x n_a system in the speeds w (the Schur complement S), after which every other unknown
//! follows by substitution. The pivots never fall below c, whatever the gains (all >= 0):
//! c for q, z_d and z_q; c + (K_p + R)/L + K_I/(L c) for i_d; and for i_q that plus the
//! omega_e^2 term that i_d leaves behind. Only S needs pivoting: it is inverted (by cofactors
//! for n_a = 3, `crate::sim::linalg::invert`).
//!
//! It replaced a general sparse LU over the same elimination order (symbolic update lists,
//! one indirection per operation). The operations are the same; the indirection went.
//! `valgrind --tool=callgrind` over `benches/simulate.rs`'s 32 random designs: 996 -> 925
//! million instructions (factorizations and solves 203 -> 122 M), for 12,401 -> 12,434 steps (the
//! rounding differs).

// The index form mirrors the elimination's formulas.
#![allow(clippy::needless_range_loop)]

use crate::sim::closed_loop::Layout;
use crate::sim::integrate::StepMatrix;
use crate::sim::linalg::invert;

/// One joint's chain q, z_d, i_d, z_q, i_q: its own entries of J and its pivots.
#[derive(Debug, Clone, Copy, Default)]
struct Chain {
    /// J(q_i, w_i), J(zd_i, id_i), J(id_i, zd_i), J(id_i, iq_i), J(id_i, w_i), J(zq_i, iq_i),
    /// J(iq_i, id_i), J(iq_i, zq_i).
    qw: f64,
    zd_id: f64,
    id_zd: f64,
    id_iq: f64,
    id_w: f64,
    zq_iq: f64,
    iq_id: f64,
    iq_zq: f64,
    /// 1/P_d and 1/P_q, the i_d and i_q pivots once the states before them are eliminated.
    inv_pd: f64,
    inv_pq: f64,
}

/// Factors of W for one c, in the closed loop's state layout. `N` is the number of joints
/// when it is known at compile time, and 0 for any number: with it known the small loops
/// unroll, which took the factorizations and solves of `benches/simulate.rs`'s 32 designs
/// from 107 to 44 million instructions (callgrind). [`for_layout`] picks N.
#[derive(Debug, Clone)]
pub struct BlockStep<const N: usize> {
    l: Layout,
    /// 1/c
    c_inv: f64,
    chains: Vec<Chain>,
    /// n x n, row-major: J(zq_i, q_j), J(zq_i, w_j), J(w_i, q_j).
    zq_q: Vec<f64>,
    zq_w: Vec<f64>,
    w_q: Vec<f64>,
    /// J(iq_i, q_j) + J(iq_i, zq_i) J(zq_i, q_j) / c: how i_q's row takes q once z_q is gone.
    iq_q: Vec<f64>,
    /// i_q = (rho + G w) / P_q once q, z_d, i_d and z_q are eliminated.
    g: Vec<f64>,
    /// J(w_i, id_j) / P_d_j and (J(w_i, iq_j) + J(w_i, id_j) J(id_j, iq_j) / P_d_j) / P_q_j.
    w_id: Vec<f64>,
    w_iq: Vec<f64>,
    /// S and S^-1, with the inversion's scratch.
    s: Vec<f64>,
    s_inv: Vec<f64>,
    work: Vec<f64>,
    piv: Vec<usize>,
    /// Per joint, in the solves: r_q / c, i_d's reduced right-hand side, rho, and S's
    /// right-hand side.
    rq: Vec<f64>,
    rid: Vec<f64>,
    rho: Vec<f64>,
    y: Vec<f64>,
}

/// The step matrix for `l`: compiled for its number of joints up to 7, the general one beyond.
pub fn for_layout(l: Layout) -> Box<dyn StepMatrix> {
    match l.n {
        1 => Box::new(BlockStep::<1>::new(l)),
        2 => Box::new(BlockStep::<2>::new(l)),
        3 => Box::new(BlockStep::<3>::new(l)),
        4 => Box::new(BlockStep::<4>::new(l)),
        5 => Box::new(BlockStep::<5>::new(l)),
        6 => Box::new(BlockStep::<6>::new(l)),
        7 => Box::new(BlockStep::<7>::new(l)),
        _ => Box::new(BlockStep::<0>::new(l)),
    }
}

/// Whether J may hold an entry at (row, col) of the core states: the structure above.
pub fn covers(l: Layout, row: usize, col: usize) -> bool {
    let n = l.n;
    let (block, i) = (row / n, row % n);
    let (to, j) = (col / n, col % n);
    let own = i == j;
    // blocks in layout order: q, w, iq, id, zq, zd
    match block {
        0 => own && to == 1,
        1 => matches!(to, 0..=3),
        2 => matches!(to, 0 | 1) || (own && matches!(to, 2..=4)),
        3 => own && matches!(to, 1 | 2 | 3 | 5),
        4 => matches!(to, 0 | 1) || (own && to == 2),
        5 => own && to == 3,
        _ => false,
    }
}

impl<const N: usize> BlockStep<N> {
    /// Panics if `N` is neither 0 nor the layout's number of joints (a programming error).
    pub fn new(l: Layout) -> Self {
        assert!(N == 0 || N == l.n, "BlockStep::<{N}> for {} joints", l.n);
        let n = l.n;
        let z = |len: usize| vec![0.0; len];
        BlockStep {
            l,
            c_inv: f64::NAN,
            chains: vec![Chain::default(); n],
            zq_q: z(n * n),
            zq_w: z(n * n),
            w_q: z(n * n),
            iq_q: z(n * n),
            g: z(n * n),
            w_id: z(n * n),
            w_iq: z(n * n),
            s: z(n * n),
            s_inv: z(n * n),
            work: z(n * (n + 1)),
            piv: vec![0; n],
            rq: z(n),
            rid: z(n),
            rho: z(n),
            y: z(n),
        }
    }

    /// The layout, with its number of joints a constant when N is one.
    fn layout(&self) -> Layout {
        Layout {
            n: if N == 0 { self.l.n } else { N },
            ..self.l
        }
    }

    /// Reads joint i's chain from J and eliminates it; `None` when a pivot is not usable.
    fn chain(l: Layout, i: usize, c: f64, jac: &[f64]) -> Option<Chain> {
        let j = |r: usize, col: usize| jac[r * l.core() + col];
        let mut ch = Chain {
            qw: j(l.q(i), l.w(i)),
            zd_id: j(l.zd(i), l.id(i)),
            id_zd: j(l.id(i), l.zd(i)),
            id_iq: j(l.id(i), l.iq(i)),
            id_w: j(l.id(i), l.w(i)),
            zq_iq: j(l.zq(i), l.iq(i)),
            iq_id: j(l.iq(i), l.id(i)),
            iq_zq: j(l.iq(i), l.zq(i)),
            inv_pd: 0.0,
            inv_pq: 0.0,
        };
        let pd = c - j(l.id(i), l.id(i)) - ch.id_zd * ch.zd_id / c;
        let pq = c - j(l.iq(i), l.iq(i)) - ch.iq_zq * ch.zq_iq / c - ch.iq_id * ch.id_iq / pd;
        let usable = |p: f64| p != 0.0 && p.is_finite();
        if !(usable(pd) && usable(pq)) {
            return None;
        }
        ch.inv_pd = 1.0 / pd;
        ch.inv_pq = 1.0 / pq;
        Some(ch)
    }
}

impl<const N: usize> StepMatrix for BlockStep<N> {
    fn factor(&mut self, c: f64, jac: &[f64]) -> bool {
        let l = self.layout();
        let (n, nc) = (l.n, l.core());
        self.c_inv = 1.0 / c;
        for i in 0..n {
            match Self::chain(l, i, c, jac) {
                Some(ch) => self.chains[i] = ch,
                None => return false,
            }
        }
        let j = |r: usize, col: usize| jac[r * nc + col];
        let ch = &self.chains;
        for i in 0..n {
            let kq_c = ch[i].iq_zq / c;
            for k in 0..n {
                let ik = i * n + k;
                self.zq_q[ik] = j(l.zq(i), l.q(k));
                self.zq_w[ik] = j(l.zq(i), l.w(k));
                self.w_q[ik] = j(l.w(i), l.q(k));
                self.iq_q[ik] = j(l.iq(i), l.q(k)) + kq_c * self.zq_q[ik];
                self.g[ik] =
                    self.iq_q[ik] * ch[k].qw / c + j(l.iq(i), l.w(k)) + kq_c * self.zq_w[ik];
                self.w_id[ik] = j(l.w(i), l.id(k)) * ch[k].inv_pd;
                self.w_iq[ik] = (j(l.w(i), l.iq(k)) + self.w_id[ik] * ch[k].id_iq) * ch[k].inv_pq;
            }
            self.g[i * n + i] += ch[i].iq_id * ch[i].id_w * ch[i].inv_pd;
        }
        // S = c I - J(w, w) - J(w, id) J(id, w) / P_d - J(w, q) J(q, w) / c - W_iq G
        for i in 0..n {
            for k in 0..n {
                let ik = i * n + k;
                let mut v =
                    -j(l.w(i), l.w(k)) - self.w_id[ik] * ch[k].id_w - self.w_q[ik] * ch[k].qw / c;
                for m in 0..n {
                    v -= self.w_iq[i * n + m] * self.g[m * n + k];
                }
                self.s[ik] = v + if i == k { c } else { 0.0 };
            }
        }
        invert(&self.s, n, &mut self.s_inv, &mut self.work, &mut self.piv)
    }

    fn solve(&mut self, b: &mut [f64]) {
        let l = self.layout();
        let n = l.n;
        if n == 0 {
            return;
        }
        let ci = self.c_inv;
        // every per-joint slice cut to n once, so the loops below index without checks
        let [q, w, iq, id, zq, zd] = blocks(l, b);
        let ch = &self.chains[..n];
        let (rq, rid) = (&mut self.rq[..n], &mut self.rid[..n]);
        let (rho, y) = (&mut self.rho[..n], &mut self.y[..n]);
        for i in 0..n {
            rq[i] = q[i] * ci;
            rid[i] = id[i] + ch[i].id_zd * zd[i] * ci;
        }
        let row = row_of(n);
        for i in 0..n {
            rho[i] = iq[i]
                + ch[i].iq_zq * ci * zq[i]
                + ch[i].iq_id * rid[i] * ch[i].inv_pd
                + dot(row(&self.iq_q, i), rq);
        }
        // the speeds, from S w = y
        for i in 0..n {
            y[i] = w[i]
                + dot(row(&self.w_q, i), rq)
                + dot(row(&self.w_id, i), rid)
                + dot(row(&self.w_iq, i), rho);
        }
        for i in 0..n {
            w[i] = dot(row(&self.s_inv, i), y);
        }
        // the rest by substitution, in the reverse of the elimination order
        for i in 0..n {
            iq[i] = (rho[i] + dot(row(&self.g, i), w)) * ch[i].inv_pq;
            q[i] = rq[i] + ch[i].qw * w[i] * ci;
        }
        for i in 0..n {
            let c = &ch[i];
            zq[i] =
                (zq[i] + c.zq_iq * iq[i] + dot(row(&self.zq_q, i), q) + dot(row(&self.zq_w, i), w))
                    * ci;
            id[i] = (rid[i] + c.id_iq * iq[i] + c.id_w * w[i]) * c.inv_pd;
            zd[i] = (zd[i] + c.zd_id * id[i]) * ci;
        }
    }
}

/// Row i of an n x n row-major matrix.
fn row_of(n: usize) -> impl Fn(&[f64], usize) -> &[f64] {
    move |m, i| &m[i * n..(i + 1) * n]
}

/// a . b over the shorter length (n for every caller: unrolled when N is compiled).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// The core states' blocks [q, w, iq, id, zq, zd], each n long, as [`Layout`] places them.
fn blocks(l: Layout, b: &mut [f64]) -> [&mut [f64]; 6] {
    debug_assert!(l.w(0) == l.n && l.zd(0) == 5 * l.n && l.core() == 6 * l.n);
    let (q, rest) = b.split_at_mut(l.n);
    let (w, rest) = rest.split_at_mut(l.n);
    let (iq, rest) = rest.split_at_mut(l.n);
    let (id, rest) = rest.split_at_mut(l.n);
    let (zq, rest) = rest.split_at_mut(l.n);
    [q, w, iq, id, zq, &mut rest[..l.n]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::linalg::{lu_factor, lu_solve};

    /// A pseudo-random J on the structure, with signs like the loop's (damped currents) and
    /// some entries large, as stiff current loops make them.
    fn random_jacobian(l: Layout, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let nc = l.core();
        let mut jac = vec![0.0; nc * nc];
        for r in 0..nc {
            for col in 0..nc {
                if covers(l, r, col) {
                    jac[r * nc + col] = next() * if r == col { 1e4 } else { 50.0 };
                }
            }
        }
        for i in 0..l.n {
            for k in [l.iq(i), l.id(i)] {
                jac[k * nc + k] = -jac[k * nc + k].abs();
            }
        }
        jac
    }

    #[test]
    fn solves_like_a_dense_lu() {
        for (n, seed) in [(3, 1), (3, 2), (1, 3), (2, 4), (5, 5), (9, 6)] {
            let l = Layout::new(n);
            let nc = l.core();
            let jac = random_jacobian(l, seed);
            for c in [1e2, 1e5] {
                let mut w: Vec<f64> = jac.iter().map(|v| -v).collect();
                for i in 0..nc {
                    w[i * nc + i] += c;
                }
                let b0: Vec<f64> = (0..nc).map(|i| (i as f64 * 0.7).sin()).collect();
                let mut dense = b0.clone();
                let mut lu = w.clone();
                let mut piv = vec![0; nc];
                assert!(lu_factor(&mut lu, nc, &mut piv));
                lu_solve(&lu, nc, &piv, &mut dense);
                // the one compiled for n, and the general one
                let general: Box<dyn StepMatrix> = Box::new(BlockStep::<0>::new(l));
                for mut block in [for_layout(l), general] {
                    assert!(block.factor(c, &jac));
                    let mut x = b0.clone();
                    block.solve(&mut x);
                    for i in 0..nc {
                        let r: f64 = (0..nc).map(|k| w[i * nc + k] * x[k]).sum::<f64>() - b0[i];
                        assert!(r.abs() < 1e-9, "n={n} c={c} row {i}: residual {r}");
                        let scale = dense[i].abs().max(1e-12).max(1.0);
                        assert!((x[i] - dense[i]).abs() <= 1e-8 * scale, "n={n} c={c} {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_poisoned_matrix_does_not_factor() {
        let l = Layout::new(3);
        let mut jac = random_jacobian(l, 9);
        let nc = l.core();
        jac[l.iq(1) * nc + l.iq(1)] = f64::NAN;
        assert!(!for_layout(l).factor(1e3, &jac));
        assert!(!BlockStep::<0>::new(l).factor(1e3, &jac));
    }
}
