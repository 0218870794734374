//! Dense solves on small, preallocated row-major slices.
//!
//! The simulator inverts the n_a x n_a H of (46) in every right-hand side, and the
//! n_a x n_a Schur complement of its step matrix in every step (`crate::sim::step_matrix`).
//! nalgebra's decompositions take ownership of a heap
//! matrix, which would mean an allocation per call in the hottest loop of the program; these
//! few lines work in place on buffers the simulator owns.

/// In-place LU factorization with partial pivoting of the n x n matrix `a`.
/// Returns false when a pivot is zero or not finite (the matrix is singular or poisoned).
/// Rows are swapped whole, so L ends up in the permuted order that [`lu_solve`] expects.
pub fn lu_factor(a: &mut [f64], n: usize, piv: &mut [usize]) -> bool {
    for k in 0..n {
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
    back_substitute(lu, n, b);
}

/// inv = A^-1 for the n x n matrix `a`; `work` (n (n + 1)) and `piv` (n) are scratch. Returns
/// false when A is singular or not finite. For n = 3 (the paper's arms) by cofactors: a third
/// of the operations of LU and three solves, and no pivoting branches; the simulator inverts
/// the 3 x 3 H of (46) in every right-hand side. Other sizes up to 7 go through
/// [`invert_fixed`], Gauss-Jordan compiled for their size.
pub fn invert(a: &[f64], n: usize, inv: &mut [f64], work: &mut [f64], piv: &mut [usize]) -> bool {
    match n {
        1 => return invert_fixed::<1>(a, inv),
        2 => return invert_fixed::<2>(a, inv),
        3 => return invert3(a, inv),
        4 => return invert_fixed::<4>(a, inv),
        5 => return invert_fixed::<5>(a, inv),
        6 => return invert_fixed::<6>(a, inv),
        7 => return invert_fixed::<7>(a, inv),
        _ => {}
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

/// Gauss-Jordan elimination with partial pivoting, in place on a stack copy, for a size known
/// at compile time (so the loops unroll and nothing is bounds-checked): n^3 multiply-adds,
/// against n^3 / 3 + n^3 for [`lu_factor`] and one [`lu_solve`] per unit column, whose
/// forward substitutions mostly multiply zeros. The pivots are LU's (the largest remaining
/// entry of the column), and so is the singularity test; the result agrees with the LU path
/// to rounding, not to the bit.
///
/// The six-axis arm inverts a 6 x 6 H (and, with the power-flow reducer, 2-4 Newton matrices)
/// in every right-hand side. Callgrind over `tests/six_axis_instructions.rs` (the first 5
/// designs): 7,000 instructions a call on the slice path, 2,400 for the same LU compiled for
/// n = 6, and 1,350 this way.
fn invert_fixed<const N: usize>(a: &[f64], inv: &mut [f64]) -> bool {
    let mut m = [[0.0; N]; N];
    for (row, from) in m.iter_mut().zip(a.chunks_exact(N)) {
        row.copy_from_slice(from);
    }
    let mut swaps = [0; N];
    for k in 0..N {
        let mut p = k;
        let mut best = m[k][k].abs();
        for i in k + 1..N {
            let v = m[i][k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        swaps[k] = p;
        m.swap(k, p);
        // row k becomes the pivot row of the inverse: its column k turns into 1 / pivot
        let d = 1.0 / m[k][k];
        m[k][k] = 1.0;
        m[k].iter_mut().for_each(|x| *x *= d);
        let pivot_row = m[k];
        for (i, row) in m.iter_mut().enumerate() {
            if i == k {
                continue;
            }
            let f = row[k];
            row[k] = 0.0;
            row.iter_mut()
                .zip(&pivot_row)
                .for_each(|(x, u)| *x -= f * u);
        }
    }
    // the row swaps of A are column swaps of its inverse, undone last first
    for k in (0..N).rev() {
        if swaps[k] != k {
            for row in &mut m {
                row.swap(k, swaps[k]);
            }
        }
    }
    for (to, row) in inv.chunks_exact_mut(N).zip(&m) {
        to.copy_from_slice(row);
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

/// Solves (diag(s) A + diag(c)) x = b, for a symmetric positive definite `a` (its
/// lower triangle is read) and every s_i > 0: the matrix is diag(s) (A + diag(c / s)), whose
/// second factor is SPD when every c_i / s_i >= 0, so one Cholesky factorization (n^3 / 6
/// multiply-adds, no pivoting) of it and b / s solve the system. `work` (n x n) holds the
/// factor. False when a factor's pivot is not positive and finite (s, c or A not as assumed). `N` is n when known at compile time (0: `a.len() = n^2`), so
/// that the loops unroll.
///
/// The power-flow reducer's Newton matrix has this form (`crate::sim::closed_loop`): A = M_A,
/// s = dT_in/dtau, c = J_eq n_r.
pub fn solve_scaled_spd<const N: usize>(
    a: &[f64],
    s: &[f64],
    c: &[f64],
    b: &[f64],
    x: &mut [f64],
    work: &mut [f64],
) -> bool {
    if N > 0 {
        let mut l = [[0.0; N]; N];
        return scaled_cholesky(N, a, s, c, b, x, l.as_flattened_mut());
    }
    scaled_cholesky(s.len(), a, s, c, b, x, work)
}

/// [`solve_scaled_spd`] with the factor L (row-major n x n) in `l`: a stack array when n is
/// known at compile time (callgrind over 5 of the UR10 bench designs: 1,160 instructions a
/// 6 x 6 solve on a heap slice, 910 on a stack array), a slice otherwise.
#[inline(always)]
fn scaled_cholesky(
    n: usize,
    a: &[f64],
    s: &[f64],
    c: &[f64],
    b: &[f64],
    x: &mut [f64],
    l: &mut [f64],
) -> bool {
    let (a, s, c, b, x, l) = (
        &a[..n * n],
        &s[..n],
        &c[..n],
        &b[..n],
        &mut x[..n],
        &mut l[..n * n],
    );
    for i in 0..n {
        if !(s[i] > 0.0) {
            return false;
        }
        for j in 0..=i {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                v += c[i] / s[i];
                if !(v > 0.0 && v.is_finite()) {
                    return false;
                }
                l[i * n + i] = v.sqrt();
            } else {
                l[i * n + j] = v / l[j * n + j];
            }
        }
    }
    for i in 0..n {
        let mut v = b[i] / s[i];
        for k in 0..i {
            v -= l[i * n + k] * x[k];
        }
        x[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = x[i];
        for k in i + 1..n {
            v -= l[k * n + i] * x[k];
        }
        x[i] = v / l[i * n + i];
    }
    true
}

/// The back substitution of a dense U, last row first.
fn back_substitute(lu: &[f64], n: usize, b: &mut [f64]) {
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
    fn inverts_small_matrices() {
        for n in [1, 2, 3, 4, 6, 7, 8] {
            // a pseudo-random matrix, made well conditioned
            let mut m: Vec<f64> = (0..n * n).map(|k| (k as f64 * 2.3 + 0.4).sin()).collect();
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

    /// The compiled sizes agree with the slice path's LU to rounding, pivoting included.
    #[test]
    fn fixed_sizes_match_the_slice_path() {
        for n in [1, 2, 4, 5, 6, 7] {
            // rows in an order that makes every column pivot
            let m: Vec<f64> = (0..n * n)
                .map(|k| {
                    let (i, j) = (k / n, k % n);
                    let near = if (i + 1) % n == j { 5.0 } else { 0.0 };
                    near + (k as f64 * 1.7 + 0.3).sin()
                })
                .collect();
            let mut fixed = vec![0.0; n * n];
            assert!(invert(
                &m,
                n,
                &mut fixed,
                &mut vec![0.0; n * (n + 1)],
                &mut vec![0; n]
            ));
            let (mut lu, mut piv) = (m.clone(), vec![0; n]);
            assert!(lu_factor(&mut lu, n, &mut piv));
            let size = fixed.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
            for j in 0..n {
                let mut col = vec![0.0; n];
                col[j] = 1.0;
                lu_solve(&lu, n, &piv, &mut col);
                for i in 0..n {
                    let diff = (fixed[i * n + j] - col[i]).abs();
                    assert!(diff <= 1e-14 * size, "n={n} ({i},{j}): {diff:e}");
                }
            }
        }
        let mut singular = [0.0; 36];
        singular[0] = 1.0;
        assert!(!invert(
            &singular,
            6,
            &mut [0.0; 36],
            &mut [0.0; 42],
            &mut [0; 6]
        ));
        let mut poisoned = [0.0; 36];
        (0..6).for_each(|i| poisoned[i * 7] = 1.0);
        poisoned[35] = f64::NAN;
        assert!(!invert(
            &poisoned,
            6,
            &mut [0.0; 36],
            &mut [0.0; 42],
            &mut [0; 6]
        ));
    }

    #[test]
    fn solves_a_scaled_spd_system() {
        // A SPD (a Gram matrix plus the identity), s and c positive
        let n = 6;
        let g: Vec<f64> = (0..n * n)
            .map(|i| ((i * 7 + 3) % 11) as f64 - 5.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum::<f64>();
            }
            a[i * n + i] += 1.0;
        }
        let s: Vec<f64> = (0..n).map(|i| 0.5 + 0.3 * i as f64).collect();
        let c: Vec<f64> = (0..n).map(|i| 2.0 - 0.2 * i as f64).collect();
        let x: Vec<f64> = (0..n).map(|i| 1.0 - 0.4 * i as f64).collect();
        let m = |i: usize, j: usize| s[i] * a[i * n + j] + if i == j { c[i] } else { 0.0 };
        let b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| m(i, j) * x[j]).sum())
            .collect();
        let mut work = vec![0.0; n * n];
        let (mut fixed, mut general) = (vec![0.0; n], vec![0.0; n]);
        assert!(solve_scaled_spd::<6>(&a, &s, &c, &b, &mut fixed, &mut work));
        assert!(solve_scaled_spd::<0>(
            &a,
            &s,
            &c,
            &b,
            &mut general,
            &mut work
        ));
        for i in 0..n {
            assert!((fixed[i] - x[i]).abs() < 1e-12, "{} vs {}", fixed[i], x[i]);
            assert_eq!(fixed[i], general[i]);
        }
        let mut out = vec![0.0; n];
        // not as assumed: a scale that is not positive, a matrix that is not definite
        let mut bad = s.clone();
        bad[2] = 0.0;
        assert!(!solve_scaled_spd::<6>(
            &a, &bad, &c, &b, &mut out, &mut work
        ));
        let minus: Vec<f64> = a.iter().map(|v| -v).collect();
        let zero = vec![0.0; n];
        assert!(!solve_scaled_spd::<6>(
            &minus, &s, &zero, &b, &mut out, &mut work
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
}
