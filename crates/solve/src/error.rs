//! Input errors rejected at the boundary of a solver, before any numerical work.

use std::fmt;

/// Rows × columns of a matrix or vector, used in size-mismatch messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns (1 for a vector).
    pub cols: usize,
}

impl Shape {
    /// A `rows × cols` shape.
    pub const fn new(rows: usize, cols: usize) -> Self {
        Self { rows, cols }
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.rows, self.cols)
    }
}

/// Why a problem was refused before solving.
///
/// Numerical outcomes (singular matrix, infeasible constraints, iteration limit) are not errors:
/// they are reported in [`crate::LcpStatus`] and [`crate::QpStatus`]. Every variant is `Copy` and
/// carries only `'static` strings and numbers, so returning one never allocates.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// An input has the wrong shape for the problem size.
    #[error("{what} has shape {found}, expected {expected}")]
    DimensionMismatch {
        /// Which input (for example `"A"`, `"c"`, `"C_in"`).
        what: &'static str,
        /// The shape implied by the other inputs.
        expected: Shape,
        /// The shape given.
        found: Shape,
    },
    /// The problem is larger than the capacity the solver was built with.
    #[error("{what} = {found} exceeds the capacity {capacity} given when the solver was built")]
    TooLarge {
        /// Which dimension (for example `"n"`, `"inequality rows"`).
        what: &'static str,
        /// The maximum given at construction.
        capacity: usize,
        /// The size of this problem.
        found: usize,
    },
    /// A matrix or vector entry is NaN, or infinite where only finite values make sense.
    #[error("{what}[{row}, {col}] = {value} is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
        /// Row of the entry (the index for a vector).
        row: usize,
        /// Column of the entry (0 for a vector).
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A box bound pair is not `lower ≤ upper`, or a bound is NaN, or `lower = +∞` / `upper = -∞`.
    #[error("bounds of variable {index} are invalid: lower = {lower}, upper = {upper}")]
    InvalidBounds {
        /// Index of the variable.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A matrix that must be symmetric is not, beyond a relative tolerance of 1e-8.
    #[error(
        "{what} is not symmetric: entries ({row}, {col}) and ({col}, {row}) differ by {difference}"
    )]
    NotSymmetric {
        /// Which input.
        what: &'static str,
        /// Row of the first entry of the offending pair.
        row: usize,
        /// Column of the first entry of the offending pair.
        col: usize,
        /// `|M[row, col] - M[col, row]|`.
        difference: f64,
    },
    /// A settings field is out of its valid range.
    #[error("invalid setting `{field}`: {reason}")]
    InvalidSettings {
        /// The field name.
        field: &'static str,
        /// What the valid range is.
        reason: &'static str,
    },
}
