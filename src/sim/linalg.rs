//! Dense solves on small, preallocated row-major slices.
//!
//! The simulator solves an n_a x n_a system in every right-hand side and factors a
//! 6 n_a x 6 n_a matrix in every step. nalgebra's decompositions take ownership of a heap
//! matrix, which would mean an allocation per call in the hottest loop of the program; these
//! few lines work in place on buffers the simulator owns.

/// In-place LU factorization with partial pivoting of the n x n matrix `a`.
/// Returns false when a pivot is zero or not finite (the matrix is singular or poisoned).
pub fn lu_factor(a: &mut [f64], n: usize, piv: &mut [usize]) -> bool {
    lu_factor_from(a, n, piv, 0)
}

/// LU factorization that keeps the diagonal pivots of the first `fixed` columns and pivots
/// partially in the rest. For a matrix ordered so that its first columns are sparse with
/// dominant diagonals, this keeps their sparsity: rows are never swapped into them, and the
/// zero entries of a pivot row are skipped, so elimination costs what the fill-in costs.
pub fn lu_factor_from(a: &mut [f64], n: usize, piv: &mut [usize], fixed: usize) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in (k + 1..n).filter(|_| k >= fixed) {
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
        for i in k + 1..n {
            let l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    let u = a[k * n + j];
                    if u != 0.0 {
                        a[i * n + j] -= l * u;
                    }
                }
            }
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
    for i in (0..n).rev() {
        let row = &lu[i * n..(i + 1) * n];
        let s: f64 = row[i + 1..]
            .iter()
            .zip(&b[i + 1..])
            .map(|(u, x)| u * x)
            .sum();
        b[i] = (b[i] - s) / row[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
