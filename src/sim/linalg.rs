//! Dense solves on small, preallocated row-major slices.
//!
//! The simulator solves an n_a x n_a system in every right-hand side and factors a
//! 6 n_a x 6 n_a matrix in every step. nalgebra's decompositions take ownership of a heap
//! matrix, which would mean an allocation per call in the hottest loop of the program; these
//! few lines work in place on buffers the simulator owns.

/// In-place LU factorization with partial pivoting of the n x n matrix `a`.
/// Returns false when a pivot is zero or not finite (the matrix is singular or poisoned).
pub fn lu_factor(a: &mut [f64], n: usize, piv: &mut [usize]) -> bool {
    dense_factor(a, n, piv, 0)
}

/// Partial-pivoting elimination of columns `from..n`, the earlier ones being done already.
/// Rows are swapped whole, so L ends up in the permuted order that [`lu_solve`] expects.
fn dense_factor(a: &mut [f64], n: usize, piv: &mut [usize], from: usize) -> bool {
    for k in from..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let inv = 1.0 / a[k * n + k];
        let (top, rest) = a.split_at_mut((k + 1) * n);
        let pivot_row = &top[k * n + k + 1..];
        for row in rest.chunks_exact_mut(n) {
            let l = row[k] * inv;
            row[k] = l;
            row[k + 1..]
                .iter_mut()
                .zip(pivot_row)
                .for_each(|(x, u)| *x -= l * u);
        }
    }
    true
}

/// Solves A x = b in place with the factors from [`lu_factor`].
pub fn lu_solve(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    // Row slices and zipped iterators instead of indexing: no bounds checks in the dot
    // products, which the simulator runs a few thousand times per evaluation.
    for i in 1..n {
        let row = &lu[i * n..i * n + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
        b[i] -= s;
    }
    back_substitute(lu, n, 0, b);
}

/// inv = A^-1 for the n x n matrix `a`; `work` (n (n + 1)) and `piv` (n) are scratch. Returns
/// false when A is singular or not finite. For n = 3 (the paper's arms) by cofactors: a third
/// of the operations of LU and three solves, and no pivoting branches; the simulator inverts
/// the 3 x 3 H of (46) in every right-hand side.
pub fn invert(a: &[f64], n: usize, inv: &mut [f64], work: &mut [f64], piv: &mut [usize]) -> bool {
    if n == 3 {
        return invert3(a, inv);
    }
    let (lu, col) = work.split_at_mut(n * n);
    lu.copy_from_slice(a);
    if !lu_factor(lu, n, piv) {
        return false;
    }
    for j in 0..n {
        col.fill(0.0);
        col[j] = 1.0;
        lu_solve(lu, n, piv, col);
        for (i, c) in col.iter().enumerate() {
            inv[i * n + j] = *c;
        }
    }
    true
}

/// The 3 x 3 inverse as adjugate / determinant.
fn invert3(a: &[f64], inv: &mut [f64]) -> bool {
    let m = |i: usize, j: usize| a[i * 3 + j];
    let cof =
        |i0: usize, i1: usize, j0: usize, j1: usize| m(i0, j0) * m(i1, j1) - m(i0, j1) * m(i1, j0);
    // adjugate: inv_ij = cofactor_ji
    let adj = [
        cof(1, 2, 1, 2),
        -cof(0, 2, 1, 2),
        cof(0, 1, 1, 2),
        -cof(1, 2, 0, 2),
        cof(0, 2, 0, 2),
        -cof(0, 1, 0, 2),
        cof(1, 2, 0, 1),
        -cof(0, 2, 0, 1),
        cof(0, 1, 0, 1),
    ];
    let det = m(0, 0) * adj[0] + m(0, 1) * adj[3] + m(0, 2) * adj[6];
    let scale = a.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    // relative to the entries' size: a determinant lost in rounding means singular
    if !(det.abs() > 1e-14 * scale.powi(3) && det.is_finite()) {
        return false;
    }
    let r = 1.0 / det;
    for (o, c) in inv.iter_mut().zip(adj) {
        *o = c * r;
    }
    true
}

/// The back substitution of rows `from..n` of a dense U, last row first.
fn back_substitute(lu: &[f64], n: usize, from: usize, b: &mut [f64]) {
    for i in (from..n).rev() {
        let row = &lu[i * n..(i + 1) * n];
        let s: f64 = row[i + 1..]
            .iter()
            .zip(&b[i + 1..])
            .map(|(u, x)| u * x)
            .sum();
        b[i] = (b[i] - s) / row[i];
    }
}

/// Index lists, one per row or column, stored flat.
#[derive(Debug, Clone, Default)]
struct Lists {
    start: Vec<usize>,
    index: Vec<usize>,
}

impl Lists {
    fn push(&mut self, items: impl IntoIterator<Item = usize>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        self.index.extend(items);
        self.start.push(self.index.len());
    }

    fn get(&self, k: usize) -> &[usize] {
        &self.index[self.start[k]..self.start[k + 1]]
    }
}

/// LU factors of a matrix with a fixed sparsity pattern, for the step matrix of the stiff
/// integrator: 6 n_a x 6 n_a, about a third nonzero, factored every step.
///
/// The first `fixed` columns are eliminated on their own diagonals in the pattern's symbolic
/// order (no pivoting, so their fill-in is known in advance and the loops visit only
/// entries that can be nonzero); the trailing block, dense after fill-in, is factored with
/// partial pivoting. On the closed loop (n_a = 3) this took a full evaluation from 1.57 to
/// about 1.2 ms against the dense loops it replaced (`cargo bench --bench simulate`, same
/// steps). Hand-written: nalgebra's LU is dense and allocates per call.
#[derive(Debug, Clone)]
pub struct SparseLu {
    n: usize,
    fixed: usize,
    /// Per leading column k: the rows below k where L may be nonzero.
    lower: Lists,
    /// Per leading row k: the columns right of k where U may be nonzero.
    upper: Lists,
    /// The substitutions, column by column: forward through L, then back through U.
    forward: Vec<Update>,
    backward: Vec<Update>,
    /// Where each column's updates end in `backward` (columns from last to first).
    backward_end: Vec<usize>,
    /// Where unknown k sits in the vectors given to [`SparseLu::solve`].
    slot: Vec<usize>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    /// Every entry the matrix or its factors may hold: the pattern, its fill-in and the
    /// trailing rows whole (row swaps move entries along them).
    live: Vec<usize>,
    /// 1 / U_kk.
    inv_diag: Vec<f64>,
}

/// One step of a substitution: b[dst] -= lu[at] * b[src].
#[derive(Debug, Clone, Copy)]
struct Update {
    dst: usize,
    src: usize,
    at: usize,
}

impl SparseLu {
    /// `pattern` lists the (row, col) entries that may be nonzero; the diagonal always may.
    pub fn new(n: usize, fixed: usize, pattern: &[(usize, usize)]) -> Self {
        let fixed = fixed.min(n);
        let mut nz = vec![false; n * n];
        for &(i, j) in pattern {
            nz[i * n + j] = true;
        }
        for i in 0..n {
            nz[i * n + i] = true;
        }
        let (mut lower, mut upper) = (Lists::default(), Lists::default());
        for k in 0..fixed {
            let rows: Vec<usize> = (k + 1..n).filter(|&i| nz[i * n + k]).collect();
            let cols: Vec<usize> = (k + 1..n).filter(|&j| nz[k * n + j]).collect();
            for &i in &rows {
                for &j in &cols {
                    nz[i * n + j] = true;
                }
            }
            lower.push(rows);
            upper.push(cols);
        }
        // Trailing rows get swapped by the pivoting: any of them may hold what one did.
        let trailing = |k: usize| (fixed..n).any(|i| nz[i * n + k]);
        let update = |dst: usize, src: usize, at: usize| Update { dst, src, at };
        let mut forward = Vec::new();
        for k in 0..n {
            let rows: Vec<usize> = if k < fixed {
                let lead = lower.get(k).iter().copied().filter(|&i| i < fixed);
                let trail = (fixed..n).filter(|_| trailing(k));
                lead.chain(trail).collect()
            } else {
                (k + 1..n).collect()
            };
            forward.extend(rows.into_iter().map(|i| update(i, k, i * n + k)));
        }
        let (mut backward, mut backward_end) = (Vec::new(), Vec::new());
        for k in (0..n).rev() {
            let lead = (0..k.min(fixed)).filter(|&i| nz[i * n + k]);
            let trail = (fixed..k).filter(|_| k >= fixed);
            backward.extend(lead.chain(trail).map(|i| update(i, k, i * n + k)));
            backward_end.push(backward.len());
        }
        let live = (0..n * n).filter(|&k| nz[k] || k / n >= fixed).collect();
        SparseLu {
            live,
            n,
            fixed,
            inv_diag: vec![0.0; n],
            lower,
            upper,
            forward,
            backward,
            backward_end,
            slot: (0..n).collect(),
            lu: vec![0.0; n * n],
            piv: (0..n).collect(),
        }
    }

    /// Makes [`SparseLu::solve`] take its vectors in another order: unknown k of the matrix
    /// (row and column k) at `slots[k]`. Saves gathering and scattering around each solve.
    pub fn with_slots(mut self, slots: &[usize]) -> Self {
        assert_eq!(slots.len(), self.n, "one slot per unknown");
        for u in self.forward.iter_mut().chain(self.backward.iter_mut()) {
            u.dst = slots[u.dst];
            u.src = slots[u.src];
        }
        self.slot = slots.to_vec();
        self
    }

    /// The row-major matrix to fill before [`SparseLu::factor`]; entries outside the
    /// pattern must be zero.
    pub fn matrix_mut(&mut self) -> &mut [f64] {
        &mut self.lu
    }

    /// Zeroes the matrix for the next fill: only where it or its factors can be nonzero (the
    /// rest is zero already), which is under half of it for the step matrix.
    pub fn clear(&mut self) {
        for &k in &self.live {
            self.lu[k] = 0.0;
        }
    }

    /// Factors the matrix in place. Returns false when a pivot is zero or not finite.
    pub fn factor(&mut self) -> bool {
        let (n, a) = (self.n, &mut self.lu);
        for k in 0..self.fixed {
            let pivot = a[k * n + k];
            if !(pivot != 0.0 && pivot.is_finite()) {
                return false;
            }
            let inv = 1.0 / pivot;
            self.inv_diag[k] = inv;
            for &i in self.lower.get(k) {
                let l = a[i * n + k] * inv;
                a[i * n + k] = l;
                for &j in self.upper.get(k) {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
        if !dense_factor(a, n, &mut self.piv, self.fixed) {
            return false;
        }
        for k in self.fixed..n {
            self.inv_diag[k] = 1.0 / a[k * n + k];
        }
        true
    }

    /// Solves A x = b in place with the factors. Column by column (each column's updates
    /// are independent of each other) rather than row by row: a row's dot product is one
    /// chain of dependent additions. On the step matrix (`perf record` of the bench's
    /// median-steps design) the solves went from 15 % of the time to 10 %.
    pub fn solve(&self, b: &mut [f64]) {
        let slot = &self.slot;
        for k in self.fixed..self.n {
            b.swap(slot[k], slot[self.piv[k]]);
        }
        for u in &self.forward {
            b[u.dst] -= self.lu[u.at] * b[u.src];
        }
        let mut start = 0;
        for (k, &end) in (0..self.n).rev().zip(&self.backward_end) {
            let x = b[slot[k]] * self.inv_diag[k];
            b[slot[k]] = x;
            for u in &self.backward[start..end] {
                b[u.dst] -= self.lu[u.at] * x;
            }
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverts_small_matrices() {
        for n in [2, 3, 4] {
            let (a, _) = patterned(n + 4, 11);
            // the leading n x n block, made well conditioned
            let mut m: Vec<f64> = (0..n * n).map(|k| a[(k / n) * (n + 4) + k % n]).collect();
            for i in 0..n {
                m[i * n + i] += 4.0;
            }
            let (mut inv, mut work, mut piv) =
                (vec![0.0; n * n], vec![0.0; n * (n + 1)], vec![0; n]);
            assert!(invert(&m, n, &mut inv, &mut work, &mut piv));
            for i in 0..n {
                for j in 0..n {
                    let p: f64 = (0..n).map(|k| m[i * n + k] * inv[k * n + j]).sum();
                    let expected = if i == j { 1.0 } else { 0.0 };
                    assert!((p - expected).abs() < 1e-12, "n={n} ({i},{j}): {p}");
                }
            }
        }
        let singular = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 5.0];
        assert!(!invert(
            &singular,
            3,
            &mut [0.0; 9],
            &mut [0.0; 12],
            &mut [0; 3]
        ));
    }

    #[test]
    fn solves_a_pivoting_system() {
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 4.0];
        let x_true = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (0..3).map(|j| a0[i * 3 + j] * x_true[j]).sum();
        }
        let mut a = a0;
        let mut piv = [0; 3];
        assert!(lu_factor(&mut a, 3, &mut piv));
        lu_solve(&a, 3, &piv, &mut b);
        for i in 0..3 {
            assert!((b[i] - x_true[i]).abs() < 1e-12);
        }
        let mut singular = [1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(&mut singular, 2, &mut [0; 2]));
    }

    /// A pseudo-random matrix on a pattern: a chain, a few dense rows and columns at the end
    /// (like the step matrix) and a diagonal that the leading columns may pivot on.
    fn patterned(n: usize, seed: u64) -> (Vec<f64>, Vec<(usize, usize)>) {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut pattern = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if i == j || (i + 1 == j) || (j + 3 == i) || i >= n - 4 || j >= n - 4 {
                    pattern.push((i, j));
                }
            }
        }
        let mut a = vec![0.0; n * n];
        for &(i, j) in &pattern {
            a[i * n + j] = next() + if i == j { 3.0 } else { 0.0 };
        }
        // a trailing block that needs row swaps
        a[(n - 4) * n + n - 4] = 1e-3;
        (a, pattern)
    }

    #[test]
    fn sparse_factors_solve_like_dense_ones() {
        for (n, fixed) in [(12, 8), (18, 12), (5, 0), (6, 6)] {
            let (a0, pattern) = patterned(n, n as u64);
            let b0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut sparse = SparseLu::new(n, fixed, &pattern);
            sparse.matrix_mut().copy_from_slice(&a0);
            assert!(sparse.factor());
            let mut x = b0.clone();
            sparse.solve(&mut x);
            for i in 0..n {
                let r: f64 = (0..n).map(|j| a0[i * n + j] * x[j]).sum::<f64>() - b0[i];
                assert!(r.abs() < 1e-12, "n={n} fixed={fixed} row {i}: residual {r}");
            }
        }
        // the same system with its unknowns stored in reverse order
        let (n, fixed) = (12, 8);
        let (a0, pattern) = patterned(n, n as u64);
        let slots: Vec<usize> = (0..n).rev().collect();
        let mut placed = SparseLu::new(n, fixed, &pattern).with_slots(&slots);
        placed.matrix_mut().copy_from_slice(&a0);
        assert!(placed.factor());
        let b0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut x: Vec<f64> = b0.iter().rev().copied().collect();
        placed.solve(&mut x);
        for i in 0..n {
            let r: f64 = (0..n).map(|j| a0[i * n + j] * x[n - 1 - j]).sum::<f64>() - b0[i];
            assert!(r.abs() < 1e-12, "slotted row {i}: residual {r}");
        }
        let mut zero_pivot = SparseLu::new(2, 1, &[(1, 0)]);
        zero_pivot
            .matrix_mut()
            .copy_from_slice(&[0.0, 0.0, 1.0, 1.0]);
        assert!(!zero_pivot.factor());
    }
}
