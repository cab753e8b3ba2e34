//! Small dense kernels on column-major slices, written for the sizes of a control cycle
//! (tens of rows) and for zero allocation: every routine works in buffers owned by the caller.

use crate::error::{Shape, SolveError};
use nalgebra::{DMatrixView, DVectorView};

/// `aᵀb` over the common length, with four independent partial sums so that the loop pipelines
/// and vectorizes (a single running sum must be added in order and does neither).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// `y += alpha x` over the common length, unrolled by four (the vectors here are short, and
/// the plain loop spends more on its prologue and epilogue than on the arithmetic).
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &mut y[..n]);
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (yy, xx) in (&mut yc).zip(&mut xc) {
        yy[0] += alpha * xx[0];
        yy[1] += alpha * xx[1];
        yy[2] += alpha * xx[2];
        yy[3] += alpha * xx[3];
    }
    for (yi, xi) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *yi += alpha * xi;
    }
}

/// `y += a1 x1 + a2 x2` over the common length: one pass over `y` for two updates.
#[inline]
pub(crate) fn axpy2(a1: f64, x1: &[f64], a2: f64, x2: &[f64], y: &mut [f64]) {
    let n = y.len().min(x1.len()).min(x2.len());
    let (x1, x2, y) = (&x1[..n], &x2[..n], &mut y[..n]);
    for i in 0..n {
        y[i] += a1 * x1[i] + a2 * x2[i];
    }
}

/// In-place Cholesky factorization `M = L Lᵀ` of the leading `n × n` block of the column-major
/// buffer `m` (leading dimension `ld`), overwriting the lower triangle with `L`. The strict upper
/// triangle is neither read nor written.
///
/// Returns `Err(k)` when the k-th pivot (the Schur-complement diagonal) is not above `pivot_min`,
/// which flags a matrix that is singular (or indefinite) at that relative scale; NaN pivots fail
/// as well. Right-looking, two columns at a time, so that every inner loop runs down contiguous
/// columns and each trailing column is read and written once per pair.
pub(crate) fn cholesky_in_place(
    m: &mut [f64],
    n: usize,
    ld: usize,
    pivot_min: f64,
) -> Result<(), usize> {
    let mut j = 0;
    while j < n {
        pivot_column(m, n, ld, j, pivot_min)?;
        if j + 1 == n {
            break;
        }
        // Bring column j+1 up to date with column j, then finish it.
        {
            let l = m[j + 1 + j * ld];
            let (head, tail) = m.split_at_mut((j + 1) * ld);
            axpy(-l, &head[j * ld + j + 1..j * ld + n], &mut tail[j + 1..n]);
        }
        pivot_column(m, n, ld, j + 1, pivot_min)?;
        // Trailing update of columns k ≥ j+2 by the pair (j, j+1).
        for k in j + 2..n {
            let (l0, l1) = (m[k + j * ld], m[k + (j + 1) * ld]);
            let (head, tail) = m.split_at_mut(k * ld);
            axpy2(
                -l0,
                &head[j * ld + k..j * ld + n],
                -l1,
                &head[(j + 1) * ld + k..(j + 1) * ld + n],
                &mut tail[k..n],
            );
        }
        j += 2;
    }
    Ok(())
}

/// Takes the square root of the (updated) pivot of column `j` and scales the column below it.
#[inline]
fn pivot_column(m: &mut [f64], n: usize, ld: usize, j: usize, pivot_min: f64) -> Result<(), usize> {
    let d = m[j + j * ld];
    if d.is_nan() || d <= pivot_min {
        return Err(j);
    }
    let l = d.sqrt();
    m[j + j * ld] = l;
    let inv = 1.0 / l;
    for v in &mut m[j * ld + j + 1..j * ld + n] {
        *v *= inv;
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`x` holds `b` on entry) with the factor from
/// [`cholesky_in_place`].
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, ld: usize, x: &mut [f64]) {
    // Forward substitution L y = b, column oriented.
    for j in 0..n {
        let col = &l[j * ld..j * ld + n];
        let yj = x[j] / col[j];
        x[j] = yj;
        axpy(-yj, &col[j + 1..], &mut x[j + 1..n]);
    }
    // Back substitution Lᵀ x = y, each step a dot product down a column.
    for j in (0..n).rev() {
        let col = &l[j * ld..j * ld + n];
        let s = x[j] - dot(&col[j + 1..], &x[j + 1..n]);
        x[j] = s / col[j];
    }
}

/// A plane rotation `[c s; -s c]` that maps `(a, b)` to `(hypot(a, b), 0)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Givens {
    pub c: f64,
    pub s: f64,
}

impl Givens {
    /// The rotation zeroing `b` against `a`, and the resulting length.
    pub(crate) fn new(a: f64, b: f64) -> (Self, f64) {
        if b == 0.0 {
            return (Self { c: 1.0, s: 0.0 }, a);
        }
        // libm's hypot guards against overflow at a large cost; the plain formula is exact
        // enough and only needs the guard when squaring over- or underflows.
        let mut r = (a * a + b * b).sqrt();
        if !r.is_normal() || r >= 1e150 {
            r = a.hypot(b);
        }
        (Self { c: a / r, s: b / r }, r)
    }

    /// Applies the rotation to the pair `(x, y)`.
    #[inline]
    pub(crate) fn apply(self, x: f64, y: f64) -> (f64, f64) {
        (self.c * x + self.s * y, -self.s * x + self.c * y)
    }
}

/// Applies `g` to columns `i` and `k` of the column-major buffer `m` (rows `0..rows`).
pub(crate) fn rotate_columns(m: &mut [f64], ld: usize, rows: usize, i: usize, k: usize, g: Givens) {
    debug_assert!(i < k);
    let (head, tail) = m.split_at_mut(k * ld);
    let ci = &mut head[i * ld..i * ld + rows];
    let ck = &mut tail[..rows];
    for (x, y) in ci.iter_mut().zip(ck.iter_mut()) {
        let (nx, ny) = g.apply(*x, *y);
        *x = nx;
        *y = ny;
    }
}

/// Column `j` of a column-major view as a contiguous slice (the views' row stride is 1).
#[inline]
pub(crate) fn column<'b>(m: &'b DMatrixView<'_, f64>, j: usize) -> &'b [f64] {
    m.column(j).data.into_slice()
}

/// A vector view as a contiguous slice.
#[inline]
pub(crate) fn as_slice<'b>(v: &'b DVectorView<'_, f64>) -> &'b [f64] {
    v.column(0).data.into_slice()
}

/// Checks that a matrix view has the expected shape.
pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrixView<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), SolveError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(SolveError::DimensionMismatch {
            what,
            expected: Shape::new(rows, cols),
            found: Shape::new(m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// Checks that a vector view has the expected length.
pub(crate) fn check_len(
    what: &'static str,
    v: &DVectorView<'_, f64>,
    len: usize,
) -> Result<(), SolveError> {
    if v.nrows() != len {
        return Err(SolveError::DimensionMismatch {
            what,
            expected: Shape::new(len, 1),
            found: Shape::new(v.nrows(), 1),
        });
    }
    Ok(())
}

/// Checks that every entry of a vector view is finite.
pub(crate) fn check_finite_vector(
    what: &'static str,
    v: &DVectorView<'_, f64>,
) -> Result<(), SolveError> {
    for (i, &value) in as_slice(v).iter().enumerate() {
        if !value.is_finite() {
            return Err(SolveError::NotFinite {
                what,
                row: i,
                col: 0,
                value,
            });
        }
    }
    Ok(())
}

/// Relative tolerance of the symmetry check on the matrices the solvers take.
pub(crate) const SYMMETRY_TOLERANCE: f64 = 1e-8;

/// Copies the symmetric part `(M + Mᵀ)/2` of a square view into the column-major buffer `dst`
/// (leading dimension `n`), after checking that every entry is finite and that
/// `|M_ij - M_ji| ≤ 1e-8 max|M|`. Returns `max_i M_ii` (the scale the solvers measure pivots and
/// regularization against). The checks run in the same passes as the copy; only a failing
/// check takes a second look to name the offending entry.
pub(crate) fn copy_symmetric(
    what: &'static str,
    m: &DMatrixView<'_, f64>,
    dst: &mut [f64],
) -> Result<f64, SolveError> {
    let n = m.nrows();
    // ±∞ and NaN are the values whose exponent bits are all ones: an integer test whose
    // or-reduction vectorizes (a floating-point reduction would have to run in order).
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let mut any_non_finite = false;
    for j in 0..n {
        let col = &mut dst[j * n..(j + 1) * n];
        col.copy_from_slice(column(m, j));
        for &v in col.iter() {
            any_non_finite |= v.to_bits() & EXPONENT == EXPONENT;
        }
    }
    if any_non_finite {
        for j in 0..n {
            for (i, &value) in column(m, j).iter().enumerate() {
                if !value.is_finite() {
                    return Err(SolveError::NotFinite {
                        what,
                        row: i,
                        col: j,
                        value,
                    });
                }
            }
        }
    }
    let mut max_diag = 0.0f64;
    let mut max_abs = 0.0f64;
    let mut max_diff = 0.0f64;
    for j in 0..n {
        let d = dst[j + j * n];
        max_diag = max_diag.max(d);
        max_abs = max_abs.max(d.abs());
        for i in j + 1..n {
            let (a, b) = (dst[i + j * n], dst[j + i * n]);
            max_diff = max_diff.max((a - b).abs());
            max_abs = max_abs.max(a.abs());
            let s = 0.5 * (a + b);
            dst[i + j * n] = s;
            dst[j + i * n] = s;
        }
    }
    let tol = SYMMETRY_TOLERANCE * max_abs;
    if max_diff > tol {
        for j in 0..n {
            for i in j + 1..n {
                let difference = (m[(i, j)] - m[(j, i)]).abs();
                if difference > tol {
                    return Err(SolveError::NotSymmetric {
                        what,
                        row: i,
                        col: j,
                        difference,
                    });
                }
            }
        }
    }
    Ok(max_diag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        // M = [[4, 2], [2, 3]], b = M * [1, -2] = [0, -4].
        let mut m = [4.0, 2.0, 2.0, 3.0];
        cholesky_in_place(&mut m, 2, 2, 0.0).expect("positive definite");
        // L = [[2, 0], [1, √2]]: exact in binary but for √2, which is one correctly rounded
        // square root; x = [1, −2] through two triangular solves, a few roundings on O(1).
        assert!((m[0] - 2.0).abs() < 1e-15);
        assert!((m[1] - 1.0).abs() < 1e-15);
        assert!((m[3] - 2.0f64.sqrt()).abs() < 1e-15);
        let mut x = [0.0, -4.0];
        cholesky_solve_in_place(&m, 2, 2, &mut x);
        assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] + 2.0).abs() < 1e-14);
    }

    #[test]
    fn cholesky_reproduces_odd_and_even_sizes() {
        // M = B Bᵀ + I for a fixed B; L Lᵀ must give M back for both parities of n.
        for n in [1usize, 2, 3, 6, 7] {
            let b: Vec<f64> = (0..n * n)
                .map(|k| ((k * 7 + 3) % 11) as f64 / 11.0 - 0.4)
                .collect();
            let mut m = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..n).map(|k| b[i + k * n] * b[j + k * n]).sum();
                    m[i + j * n] = s + if i == j { 1.0 } else { 0.0 };
                }
            }
            let mut l = m.clone();
            cholesky_in_place(&mut l, n, n, 0.0).expect("positive definite");
            for i in 0..n {
                for j in 0..=i {
                    let s: f64 = (0..=j).map(|k| l[i + k * n] * l[j + k * n]).sum();
                    // Cholesky is backward stable: L Lᵀ = M + E with |E| ≲ n ε |L|² (n ≤ 7,
                    // entries of M ≤ 3): ~5e-15; 1e-13 leaves margin.
                    assert!((s - m[i + j * n]).abs() < 1e-13, "n {n} entry ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn cholesky_flags_the_singular_pivot() {
        // Rank one: the second pivot is exactly zero.
        let mut m = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(cholesky_in_place(&mut m, 2, 2, 1e-12), Err(1));
        let mut nan = [f64::NAN];
        assert_eq!(cholesky_in_place(&mut nan, 1, 1, 0.0), Err(0));
    }

    #[test]
    fn dot_matches_the_plain_sum_for_every_tail_length() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
            let b: Vec<f64> = (0..n).map(|i| 2.0 - i as f64).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            // Halves times small integers: every product and partial sum is exact in binary,
            // so the interleaved sums equal the plain one in any order.
            assert_eq!(dot(&a, &b), plain, "n = {n}");
        }
    }

    #[test]
    fn givens_zeroes_the_second_entry() {
        let (g, r) = Givens::new(3.0, -4.0);
        let (x, y) = g.apply(3.0, -4.0);
        // The 3-4-5 triangle: r = 5 and c = 0.6, s = −0.8 to a rounding each, so x and y are
        // within a few roundings on O(1).
        assert!((r - 5.0).abs() < 1e-15 && (x - 5.0).abs() < 1e-15 && y.abs() < 1e-15);
    }
}
