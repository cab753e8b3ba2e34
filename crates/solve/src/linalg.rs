//! Small dense kernels on column-major slices, written for the sizes of a control cycle
//! (tens of rows) and for zero allocation: every routine works in buffers owned by the caller.

use crate::error::{Shape, SolveError};
use nalgebra::{DMatrixView, DVectorView};

/// In-place Cholesky factorization `M = L Lᵀ` of the leading `n × n` block of the column-major
/// buffer `m` (leading dimension `ld`), overwriting the lower triangle with `L`. The strict upper
/// triangle is neither read nor written.
///
/// Returns `Err(k)` when the k-th pivot (the Schur-complement diagonal) is not above `pivot_min`,
/// which flags a matrix that is singular (or indefinite) at that relative scale; NaN pivots fail
/// as well. Right-looking so that every inner loop runs down a contiguous column.
pub(crate) fn cholesky_in_place(
    m: &mut [f64],
    n: usize,
    ld: usize,
    pivot_min: f64,
) -> Result<(), usize> {
    for j in 0..n {
        let d = m[j + j * ld];
        if d.is_nan() || d <= pivot_min {
            return Err(j);
        }
        let l = d.sqrt();
        m[j + j * ld] = l;
        let inv = 1.0 / l;
        for i in j + 1..n {
            m[i + j * ld] *= inv;
        }
        // Trailing update of the lower triangle: column k -= L[k, j] * column j.
        for k in j + 1..n {
            let lkj = m[k + j * ld];
            if lkj != 0.0 {
                let (head, tail) = m.split_at_mut(k * ld);
                let col_j = &head[j * ld..j * ld + n];
                let col_k = &mut tail[..n];
                for i in k..n {
                    col_k[i] -= lkj * col_j[i];
                }
            }
        }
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
        for i in j + 1..n {
            x[i] -= col[i] * yj;
        }
    }
    // Back substitution Lᵀ x = y, each step a dot product down a column.
    for j in (0..n).rev() {
        let col = &l[j * ld..j * ld + n];
        let mut s = x[j];
        for i in j + 1..n {
            s -= col[i] * x[i];
        }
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
        let r = a.hypot(b);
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

/// Checks that every entry of a matrix view is finite.
pub(crate) fn check_finite_matrix(
    what: &'static str,
    m: &DMatrixView<'_, f64>,
) -> Result<(), SolveError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let value = m[(i, j)];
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
    Ok(())
}

/// Checks that every entry of a vector view is finite.
pub(crate) fn check_finite_vector(
    what: &'static str,
    v: &DVectorView<'_, f64>,
) -> Result<(), SolveError> {
    for (i, &value) in v.iter().enumerate() {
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

/// Copies the symmetric part `(M + Mᵀ)/2` of a finite square view into the column-major buffer
/// `dst` (leading dimension `n`), after checking `|M_ij - M_ji| ≤ 1e-8 max|M|`. Returns
/// `max_i M_ii` (the scale the solvers measure pivots and regularization against).
pub(crate) fn copy_symmetric(
    what: &'static str,
    m: &DMatrixView<'_, f64>,
    dst: &mut [f64],
) -> Result<f64, SolveError> {
    let n = m.nrows();
    let mut max_abs = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            max_abs = max_abs.max(m[(i, j)].abs());
        }
    }
    let tol = SYMMETRY_TOLERANCE * max_abs;
    let mut max_diag = 0.0f64;
    for j in 0..n {
        for i in j..n {
            let (a, b) = (m[(i, j)], m[(j, i)]);
            let difference = (a - b).abs();
            if difference > tol {
                return Err(SolveError::NotSymmetric {
                    what,
                    row: i,
                    col: j,
                    difference,
                });
            }
            let s = 0.5 * (a + b);
            dst[i + j * n] = s;
            dst[j + i * n] = s;
        }
        max_diag = max_diag.max(m[(j, j)]);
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
        assert!((m[0] - 2.0).abs() < 1e-15);
        assert!((m[1] - 1.0).abs() < 1e-15);
        assert!((m[3] - 2.0f64.sqrt()).abs() < 1e-15);
        let mut x = [0.0, -4.0];
        cholesky_solve_in_place(&m, 2, 2, &mut x);
        assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] + 2.0).abs() < 1e-14);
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
    fn givens_zeroes_the_second_entry() {
        let (g, r) = Givens::new(3.0, -4.0);
        let (x, y) = g.apply(3.0, -4.0);
        assert!((r - 5.0).abs() < 1e-15 && (x - 5.0).abs() < 1e-15 && y.abs() < 1e-15);
    }
}
