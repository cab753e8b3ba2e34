//! Real-time solvers for whole-body force control: the box-constrained LCP of the paper's eq. 2
//! and the dense convex QP of eq. 6. The crate knows nothing of robots: it takes matrices and
//! vectors (nalgebra views into the caller's buffers) and returns numbers and a status.
//!
//! - [`BoxLcp`]: `w + ẍ = A f + c`, `L ≤ f ≤ U`, complementarity (eq. 2), for symmetric positive
//!   semidefinite `A = Λ⁻¹`, by block principal pivoting with warm start. Singular `A` is
//!   handled by a Tikhonov `δI` reported in [`LcpStatus::SolvedRegularized`].
//! - [`DenseQp`]: `min ½ xᵀGx + aᵀx` s.t. `C_eq x = d_eq`, `C_in x ≥ d_in`, by the
//!   Goldfarb-Idnani dual active-set method; infeasibility is a status, never NaN.
//!
//! Both follow the same shape: build once with the largest sizes (`new` preallocates every
//! buffer), then call `solve` every control cycle without heap allocation. Bad input (wrong
//! sizes, NaN, crossed bounds, asymmetric matrices) is a typed [`SolveError`] before any work;
//! the numerical outcome is a status enum in the returned solution, which borrows the solver's
//! buffers until the next call.
//!
//! ```
//! use gid_solve::{BoxLcp, LcpProblem};
//! use nalgebra::{DMatrix, DVector};
//!
//! let mut lcp = BoxLcp::new(40); // once, at start-up
//! let a = DMatrix::<f64>::identity(3, 3);
//! let c = DVector::zeros(3);
//! let xdd = DVector::from_vec(vec![1.0, -2.0, 0.5]);
//! let upper = DVector::from_element(3, 1.0);
//! let sol = lcp.solve(&LcpProblem::new(&a, &c, &xdd).with_upper(&upper))?; // every cycle
//! assert!(sol.status.is_solved());
//! assert_eq!(sol.f.as_slice(), &[1.0, -2.0, 0.5]);
//! # Ok::<(), gid_solve::SolveError>(())
//! ```
#![warn(missing_docs)]
// Index loops mirror the textbook formulas (rows, columns, pivots) and are kept on purpose.
#![allow(clippy::needless_range_loop)]

mod error;
mod lcp;
mod linalg;
mod qp;

pub use error::{Shape, SolveError};
pub use lcp::{ActiveBound, BoxLcp, LcpProblem, LcpSettings, LcpSolution, LcpStatus};
pub use qp::{DenseQp, QpProblem, QpSettings, QpSolution, QpStatus};
