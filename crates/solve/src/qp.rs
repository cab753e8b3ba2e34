//! Dense strictly convex QP of the paper's eq. 6, solved by the dual active-set method of
//! Goldfarb and Idnani (1983).
//!
//! # The problem
//! ```text
//! min  ½ xᵀ G x + aᵀ x     s.t.   C_eq x = d_eq,   C_in x ≥ d_in
//! ```
//! with `G` symmetric positive definite. Eq. 6 (`min ½εᵀQ₁ε + ½ξᵀQ₂ξ  s.t.  Uξ ≥ v`) takes this
//! form once `ε` is written as an affine function of `ξ`: `G = C₁ᵀQ₁C₁ + Q₂`, `a = C₁ᵀQ₁e₀`,
//! `C_in = U`, `d_in = v`.
//!
//! # The method
//! The dual method starts at the unconstrained minimum `x = −G⁻¹a`, which is dual feasible, and
//! adds violated constraints one at a time; each step keeps the active constraints satisfied and
//! their multipliers non-negative, dropping an active inequality when its multiplier would turn
//! negative. It never needs a feasible starting point, it ends in a finite number of steps, and it
//! proves infeasibility when a violated constraint can be neither reached nor made reachable by
//! dropping others. With `G = L Lᵀ` it keeps `J = L⁻ᵀ Q` and the triangular `R` of
//! `Jᵀ N = [R; 0]` (`N` the active normals), updated by a Householder reflection on every add and
//! by Givens rotations on every drop, so a step costs `O(n²)` (plus `O(n m)` to find the next
//! violated row) and the solve one Cholesky factorization. Equality rows are added first and never
//! dropped; an equality row that depends linearly on earlier ones is skipped when consistent and
//! reported infeasible when not.
//!
//! # Semidefinite `G`
//! The caller should pass a positive definite `G` (GID adds a small weight on the variables when
//! `Q₂` is only semidefinite). If the Cholesky factorization of `G` meets a pivot at or below
//! `δ = regularization · max_i G_ii` (default `regularization = 1e-9`), `G + δI` is used instead
//! and [`QpSolution::regularization`] reports `δ` (it is 0 otherwise). The reported objective
//! uses `G` as given.

use crate::error::SolveError;
use crate::linalg::{
    as_slice, axpy, check_finite_vector, check_len, check_shape, cholesky_in_place, column,
    copy_symmetric, dot, rotate_columns, Givens,
};
use nalgebra::{DMatrixView, DVectorView};

/// Relative size below which the part of a constraint normal outside the span of the active
/// normals (measured in the metric `G⁻¹`) counts as zero: the constraint is linearly dependent.
const DEPENDENCE_TOLERANCE: f64 = 1e-11;

/// Settings of [`DenseQp`]; [`Default`] gives values suited to GID.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSettings {
    /// Maximum number of active-set changes (constraint additions plus drops) per call.
    /// Default 1000; a problem with `m` rows typically needs about `m` or fewer.
    pub max_iterations: usize,
    /// Feasibility tolerance: row `i` counts as satisfied when its slack, divided by the row's
    /// Euclidean norm, is at least `−tolerance · (1 + |d_i| / ‖C_i‖)`. Default `1e-10`, in
    /// `(0, 1e-3]`.
    pub tolerance: f64,
    /// Relative regularization for a semidefinite `G` (see the module documentation). Default
    /// `1e-9`, in `(0, 1)`.
    pub regularization: f64,
    /// When the sizes are unchanged, look for the next row to add among the inequality rows
    /// active at the last answer first, and search all rows only when none of those is
    /// violated. The dual method may add any violated row, so the answer is the same; in a
    /// control loop, where the active set changes little, it saves most of the searching and
    /// some drops (about 15% of the time in the 30-variable bench). Default `true`.
    pub warm_start: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 1000,
            tolerance: 1e-10,
            regularization: 1e-9,
            warm_start: true,
        }
    }
}

impl QpSettings {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), SolveError> {
        if self.max_iterations == 0 {
            return Err(SolveError::InvalidSettings {
                field: "max_iterations",
                reason: "must be at least 1",
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance <= 1e-3) {
            return Err(SolveError::InvalidSettings {
                field: "tolerance",
                reason: "must be in (0, 1e-3]",
            });
        }
        if !(self.regularization > 0.0 && self.regularization < 1.0) {
            return Err(SolveError::InvalidSettings {
                field: "regularization",
                reason: "must be in (0, 1)",
            });
        }
        Ok(())
    }
}

/// Numerical outcome of [`DenseQp::solve`]. The output vectors are finite in every case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// `x` is the optimum; the multipliers satisfy the KKT conditions.
    Solved,
    /// No `x` satisfies all rows (proved by the dual method: the dual is unbounded). `x` is the
    /// last iterate (the minimizer subject to the rows active when infeasibility was proved),
    /// which violates some row: do not apply it as if it were feasible.
    Infeasible,
    /// The iteration limit was reached; `x` is the last iterate.
    MaxIterations,
    /// `G` is not positive (semi)definite: even `G + δI` has a non-positive pivot. `x` is zero.
    NotConvex,
    /// Round-off produced a non-finite value (badly scaled data). `x` is zero.
    NumericalError,
}

/// The data of one QP, as views into the caller's buffers. Rows of `C_eq` and `C_in` are
/// constraints.
#[derive(Debug, Clone)]
pub struct QpProblem<'a> {
    /// `G`, `n × n`, symmetric positive definite (symmetry checked to a relative 1e-8).
    pub g: DMatrixView<'a, f64>,
    /// Linear term `a` (length `n`).
    pub a: DVectorView<'a, f64>,
    /// `(C_eq, d_eq)`: rows `C_eq x = d_eq` (`m_eq × n` and `m_eq`), or `None`.
    pub equalities: Option<(DMatrixView<'a, f64>, DVectorView<'a, f64>)>,
    /// `(C_in, d_in)`: rows `C_in x ≥ d_in` (`m_in × n` and `m_in`), or `None`.
    pub inequalities: Option<(DMatrixView<'a, f64>, DVectorView<'a, f64>)>,
}

impl<'a> QpProblem<'a> {
    /// An unconstrained QP `min ½ xᵀ G x + aᵀ x`; add rows with the `with_*` methods.
    pub fn new(g: impl Into<DMatrixView<'a, f64>>, a: impl Into<DVectorView<'a, f64>>) -> Self {
        Self {
            g: g.into(),
            a: a.into(),
            equalities: None,
            inequalities: None,
        }
    }

    /// Sets the equality rows `C_eq x = d_eq`.
    pub fn with_equalities(
        self,
        c_eq: impl Into<DMatrixView<'a, f64>>,
        d_eq: impl Into<DVectorView<'a, f64>>,
    ) -> Self {
        Self {
            equalities: Some((c_eq.into(), d_eq.into())),
            ..self
        }
    }

    /// Sets the inequality rows `C_in x ≥ d_in`.
    pub fn with_inequalities(
        self,
        c_in: impl Into<DMatrixView<'a, f64>>,
        d_in: impl Into<DVectorView<'a, f64>>,
    ) -> Self {
        Self {
            inequalities: Some((c_in.into(), d_in.into())),
            ..self
        }
    }

    /// Number of variables `n`.
    pub fn num_variables(&self) -> usize {
        self.g.nrows()
    }

    /// Number of equality rows.
    pub fn num_equalities(&self) -> usize {
        self.equalities.as_ref().map_or(0, |(c, _)| c.nrows())
    }

    /// Number of inequality rows.
    pub fn num_inequalities(&self) -> usize {
        self.inequalities.as_ref().map_or(0, |(c, _)| c.nrows())
    }
}

/// The answer of [`DenseQp::solve`], borrowed from the solver until its next call.
#[derive(Debug, Clone)]
pub struct QpSolution<'a> {
    /// How the solve ended; check it before using `x`.
    pub status: QpStatus,
    /// Active-set changes (additions and drops) made.
    pub iterations: usize,
    /// The minimizer `x` (see [`QpStatus`] for its meaning in the other cases).
    pub x: DVectorView<'a, f64>,
    /// `½ xᵀ G x + aᵀ x` at `x`, with `G` as given.
    pub objective: f64,
    /// Multipliers of the equality rows, with `G x + a = C_eqᵀ λ_eq + C_inᵀ λ_in` at the optimum.
    pub lambda_eq: DVectorView<'a, f64>,
    /// Multipliers of the inequality rows, `λ_in ≥ 0`, zero for inactive rows.
    pub lambda_in: DVectorView<'a, f64>,
    /// Indices of the inequality rows active at the solution, ascending.
    pub active_inequalities: &'a [usize],
    /// The `δ` added to the diagonal of `G` (0 unless `G` was found singular).
    pub regularization: f64,
}

/// Dense QP solver with preallocated workspace (Goldfarb-Idnani dual active set).
///
/// Build it once with the largest sizes it will see; [`solve`](Self::solve) then never
/// allocates.
///
/// ```
/// use gid_solve::{DenseQp, QpProblem, QpStatus};
/// use nalgebra::{dmatrix, dvector};
///
/// // min ½|x|² − x₀ − x₁  s.t.  x₀ + x₁ ≤ 1 (written −x₀ − x₁ ≥ −1): optimum (½, ½).
/// let g = dmatrix![1.0, 0.0; 0.0, 1.0];
/// let a = dvector![-1.0, -1.0];
/// let c_in = dmatrix![-1.0, -1.0];
/// let d_in = dvector![-1.0];
/// let mut qp = DenseQp::new(2, 0, 1);
/// let sol = qp.solve(&QpProblem::new(&g, &a).with_inequalities(&c_in, &d_in))?;
/// assert_eq!(sol.status, QpStatus::Solved);
/// assert!((sol.x[0] - 0.5).abs() < 1e-12 && (sol.x[1] - 0.5).abs() < 1e-12);
/// assert!((sol.lambda_in[0] - 0.5).abs() < 1e-12);
/// # Ok::<(), gid_solve::SolveError>(())
/// ```
#[derive(Debug, Clone)]
pub struct DenseQp {
    max_n: usize,
    max_eq: usize,
    max_in: usize,
    settings: QpSettings,
    n: usize,
    meq: usize,
    min: usize,
    /// Cholesky factor of G (lower), `n × n`, leading dimension `n`.
    l: Vec<f64>,
    /// `J = L⁻ᵀ Q`, `n × n`, leading dimension `n`.
    j: Vec<f64>,
    /// Upper triangular `R` (`q × q` used), leading dimension `n`.
    r: Vec<f64>,
    /// Constraint normals as columns (equalities first), leading dimension `n`.
    cn: Vec<f64>,
    /// Right-hand sides of the rows, in the same order.
    cb: Vec<f64>,
    /// Euclidean norms of the rows (1 for zero rows).
    norms: Vec<f64>,
    /// Active constraints (indices into `cn`), in the order of `R`'s columns.
    active: Vec<usize>,
    /// Their multipliers.
    u: Vec<f64>,
    is_active: Vec<bool>,
    x: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// Householder scratch `J₂ v`.
    hw: Vec<f64>,
    lambda: Vec<f64>,
    active_in: Vec<usize>,
    /// Rows (indices into `cn`) active at the last `Solved` answer, for the warm start.
    warm_rows: Vec<usize>,
    /// Sizes `(n, meq, min)` the warm rows belong to, if any.
    warm_sizes: Option<(usize, usize, usize)>,
}

/// Which inequality rows a search for the most violated one covers.
#[derive(Clone, Copy)]
enum Rows {
    /// Those active at the last answer.
    Warm,
    /// All of them.
    All,
}

/// Why the active-set loop stopped.
enum Exit {
    Optimal,
    Infeasible,
    MaxIterations,
}

impl DenseQp {
    /// A solver for up to `max_n` variables, `max_eq` equality rows and `max_in` inequality rows,
    /// with default settings.
    pub fn new(max_n: usize, max_eq: usize, max_in: usize) -> Self {
        Self::build(max_n, max_eq, max_in, QpSettings::default())
    }

    /// As [`new`](Self::new), with the given settings (validated).
    pub fn with_settings(
        max_n: usize,
        max_eq: usize,
        max_in: usize,
        settings: QpSettings,
    ) -> Result<Self, SolveError> {
        settings.validate()?;
        Ok(Self::build(max_n, max_eq, max_in, settings))
    }

    fn build(max_n: usize, max_eq: usize, max_in: usize, settings: QpSettings) -> Self {
        let m = max_eq + max_in;
        Self {
            max_n,
            max_eq,
            max_in,
            settings,
            n: 0,
            meq: 0,
            min: 0,
            l: vec![0.0; max_n * max_n],
            j: vec![0.0; max_n * max_n],
            r: vec![0.0; max_n * max_n],
            cn: vec![0.0; max_n * m],
            cb: vec![0.0; m],
            norms: vec![0.0; m],
            active: vec![0; max_n + 1],
            u: vec![0.0; max_n + 1],
            is_active: vec![false; m],
            x: vec![0.0; max_n],
            d: vec![0.0; max_n],
            z: vec![0.0; max_n],
            rv: vec![0.0; max_n],
            hw: vec![0.0; max_n],
            lambda: vec![0.0; m],
            active_in: Vec::with_capacity(max_in),
            warm_rows: Vec::with_capacity(max_in),
            warm_sizes: None,
        }
    }

    /// Capacity `(max_n, max_eq, max_in)` given at construction.
    pub fn capacity(&self) -> (usize, usize, usize) {
        (self.max_n, self.max_eq, self.max_in)
    }

    /// The settings in use.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Forgets the rows remembered for the warm start.
    pub fn reset_warm_start(&mut self) {
        self.warm_sizes = None;
    }

    /// Solves `problem`. Never allocates.
    ///
    /// Errors (checked before any work): sizes above capacity, shape mismatches, a non-finite
    /// or asymmetric `G`, non-finite entries of `a`, `C_eq`, `d_eq`, `C_in`, `d_in`. After an
    /// error the solver is unchanged and usable.
    pub fn solve(&mut self, problem: &QpProblem<'_>) -> Result<QpSolution<'_>, SolveError> {
        self.load(problem)?;
        let (n, meq, min) = (self.n, self.meq, self.min);
        if !(self.settings.warm_start && self.warm_sizes == Some((n, meq, min))) {
            self.warm_rows.clear();
        }
        let m = meq + min;

        let mut regularization = 0.0;
        let mut iterations = 0;
        let status = match self.factor(problem, &mut regularization) {
            Err(status) => status,
            Ok(()) => match self.active_set(&mut iterations) {
                Exit::Optimal => QpStatus::Solved,
                Exit::Infeasible => QpStatus::Infeasible,
                Exit::MaxIterations => QpStatus::MaxIterations,
            },
        };

        // Multipliers per row, and a guard so that no NaN ever leaves the solver.
        self.lambda[..m].fill(0.0);
        if status == QpStatus::Solved {
            for k in 0..self.q() {
                self.lambda[self.active[k]] = self.u[k];
            }
        }
        // ½ xᵀGx + aᵀx with G as given, one contiguous column of G at a time.
        let objective = |x: &[f64]| {
            let a = as_slice(&problem.a);
            (0..n)
                .map(|jj| x[jj] * (0.5 * dot(column(&problem.g, jj), x) + a[jj]))
                .sum::<f64>()
        };
        let mut value = objective(&self.x[..n]);
        let finite = value.is_finite()
            && self.x[..n].iter().all(|v| v.is_finite())
            && self.lambda[..m].iter().all(|v| v.is_finite());
        let status = if finite || status == QpStatus::NotConvex {
            status
        } else {
            QpStatus::NumericalError
        };
        if matches!(status, QpStatus::NotConvex | QpStatus::NumericalError) {
            self.x[..n].fill(0.0);
            self.lambda[..m].fill(0.0);
            value = 0.0;
        }
        self.active_in.clear();
        self.warm_rows.clear();
        for k in 0..min {
            if status == QpStatus::Solved && self.is_active[meq + k] {
                self.active_in.push(k);
                self.warm_rows.push(meq + k);
            }
        }
        self.warm_sizes = (status == QpStatus::Solved).then_some((n, meq, min));

        Ok(QpSolution {
            status,
            iterations,
            x: DVectorView::from_slice(&self.x[..n], n),
            objective: value,
            lambda_eq: DVectorView::from_slice(&self.lambda[..meq], meq),
            lambda_in: DVectorView::from_slice(&self.lambda[meq..m], min),
            active_inequalities: &self.active_in,
            regularization,
        })
    }

    /// Number of active constraints.
    fn q(&self) -> usize {
        self.is_active[..self.meq + self.min]
            .iter()
            .filter(|&&b| b)
            .count()
    }

    /// Validates the problem and copies the rows into the workspace.
    fn load(&mut self, p: &QpProblem<'_>) -> Result<(), SolveError> {
        let n = p.g.nrows();
        let meq = p.num_equalities();
        let min = p.num_inequalities();
        for (what, capacity, found) in [
            ("n", self.max_n, n),
            ("equality rows", self.max_eq, meq),
            ("inequality rows", self.max_in, min),
        ] {
            if found > capacity {
                return Err(SolveError::TooLarge {
                    what,
                    capacity,
                    found,
                });
            }
        }
        check_shape("G", &p.g, n, n)?;
        check_len("a", &p.a, n)?;
        if let Some((c, d)) = &p.equalities {
            check_shape("C_eq", c, meq, n)?;
            check_len("d_eq", d, meq)?;
        }
        if let Some((c, d)) = &p.inequalities {
            check_shape("C_in", c, min, n)?;
            check_len("d_in", d, min)?;
        }
        // Checks finiteness and symmetry; the factorization recopies G.
        copy_symmetric("G", &p.g, &mut self.l[..n * n])?;
        check_finite_vector("a", &p.a)?;

        // Rows become columns of `cn` (each normal contiguous), read column by column from the
        // caller's column-major views.
        let blocks = [
            p.equalities
                .as_ref()
                .map(|(c, d)| ("C_eq", "d_eq", c, d, 0)),
            p.inequalities
                .as_ref()
                .map(|(c, d)| ("C_in", "d_in", c, d, meq)),
        ];
        for (what_c, what_d, c, d, offset) in blocks.into_iter().flatten() {
            check_finite_vector(what_d, d)?;
            for i in 0..n {
                for (k, &v) in column(c, i).iter().enumerate() {
                    if !v.is_finite() {
                        return Err(SolveError::NotFinite {
                            what: what_c,
                            row: k,
                            col: i,
                            value: v,
                        });
                    }
                    self.cn[(offset + k) * n + i] = v;
                }
            }
            for k in 0..c.nrows() {
                let col = offset + k;
                let normal = &self.cn[col * n..(col + 1) * n];
                let norm2 = dot(normal, normal);
                self.cb[col] = d[k];
                self.norms[col] = if norm2 > 0.0 { norm2.sqrt() } else { 1.0 };
            }
        }
        self.n = n;
        self.meq = meq;
        self.min = min;
        Ok(())
    }

    /// Factors `G` (regularizing if singular), sets `J = L⁻ᵀ` and the unconstrained minimum.
    fn factor(&mut self, p: &QpProblem<'_>, regularization: &mut f64) -> Result<(), QpStatus> {
        let n = self.n;
        let scale = {
            let max_diag = (0..n).fold(0.0f64, |m, i| m.max(self.l[i + i * n]));
            if max_diag > 0.0 {
                max_diag
            } else {
                1.0
            }
        };
        let delta = self.settings.regularization * scale;
        if cholesky_in_place(&mut self.l[..n * n], n, n, delta).is_err() {
            // Symmetry was checked in `load`; this cannot fail.
            let _ = copy_symmetric("G", &p.g, &mut self.l[..n * n]);
            for i in 0..n {
                self.l[i + i * n] += delta;
            }
            *regularization = delta;
            // Pivots of G + δI are at least δ when G is PSD; far below means G is indefinite.
            if cholesky_in_place(&mut self.l[..n * n], n, n, 0.1 * delta).is_err() {
                self.x[..n].fill(0.0);
                return Err(QpStatus::NotConvex);
            }
        }
        // J = L⁻ᵀ (upper triangular): column k solves Lᵀ y = e_k by back substitution, in
        // column-oriented (axpy) form over a transposed copy of L held in `r` (still empty).
        for jj in 0..n {
            for i in jj..n {
                self.r[jj + i * n] = self.l[i + jj * n];
            }
            self.hw[jj] = 1.0 / self.l[jj + jj * n];
        }
        self.j[..n * n].fill(0.0);
        for k in 0..n {
            let col = &mut self.j[k * n..(k + 1) * n];
            col[k] = 1.0;
            for jj in (0..=k).rev() {
                let yj = col[jj] * self.hw[jj];
                col[jj] = yj;
                // Column jj of Lᵀ above the diagonal is row jj of L.
                axpy(-yj, &self.r[jj * n..jj * n + jj], &mut col[..jj]);
            }
        }
        // x = −G⁻¹ a = −J Jᵀ a.
        for k in 0..n {
            let col = &self.j[k * n..(k + 1) * n];
            self.d[k] = dot(col, as_slice(&p.a));
        }
        self.x[..n].fill(0.0);
        for k in 0..n {
            let dk = self.d[k];
            let col = &self.j[k * n..(k + 1) * n];
            for (xi, jik) in self.x[..n].iter_mut().zip(col) {
                *xi -= jik * dk;
            }
        }
        Ok(())
    }

    /// Slack `C_i x − d_i` of row `i`.
    fn slack(&self, i: usize) -> f64 {
        let n = self.n;
        dot(&self.cn[i * n..(i + 1) * n], &self.x[..n]) - self.cb[i]
    }

    /// Whether a slack counts as satisfied for row `i` (see [`QpSettings::tolerance`]).
    fn tolerance(&self, i: usize) -> f64 {
        self.settings.tolerance * (self.norms[i] + self.cb[i].abs())
    }

    /// The inactive inequality row (among `rows`) violated the most, measured as a distance to
    /// its hyperplane, or `usize::MAX` if none is violated beyond the tolerance.
    fn most_violated_among(&self, rows: Rows) -> usize {
        let mut p = usize::MAX;
        let mut worst = 0.0;
        let mut consider = |i: usize| {
            if self.is_active[i] {
                return;
            }
            let s = self.slack(i);
            if s < -self.tolerance(i) {
                let v = -s / self.norms[i];
                if v > worst {
                    worst = v;
                    p = i;
                }
            }
        };
        match rows {
            Rows::Warm => self.warm_rows.iter().for_each(|&i| consider(i)),
            Rows::All => (self.meq..self.meq + self.min).for_each(consider),
        }
        p
    }

    /// For row `p` and `q` active rows: `d = Jᵀ n_p`, the primal step `z = J₂ d₂`, the dual step
    /// `r = R⁻¹ d₁`. Returns `‖d₂‖²` (`= n_pᵀ z`), or `None` when `n_p` depends linearly on the
    /// active normals.
    fn directions(&mut self, p: usize, q: usize) -> Option<f64> {
        let n = self.n;
        let np = &self.cn[p * n..(p + 1) * n];
        let mut d_norm2 = 0.0;
        let mut d2_norm2 = 0.0;
        for k in 0..n {
            let col = &self.j[k * n..(k + 1) * n];
            let dk = dot(col, np);
            self.d[k] = dk;
            d_norm2 += dk * dk;
            if k >= q {
                d2_norm2 += dk * dk;
            }
        }
        self.z[..n].fill(0.0);
        for k in q..n {
            axpy(self.d[k], &self.j[k * n..(k + 1) * n], &mut self.z[..n]);
        }
        // r = R⁻¹ d₁, column-oriented back substitution.
        self.rv[..q].copy_from_slice(&self.d[..q]);
        for k in (0..q).rev() {
            let col = &self.r[k * n..k * n + q];
            let rk = self.rv[k] / col[k];
            self.rv[k] = rk;
            axpy(-rk, &col[..k], &mut self.rv[..k]);
        }
        let dependent =
            d2_norm2 <= DEPENDENCE_TOLERANCE * DEPENDENCE_TOLERANCE * d_norm2 || d2_norm2 == 0.0;
        (!dependent).then_some(d2_norm2)
    }

    /// Appends row `p` with multiplier `up` to the active set (`d` from [`Self::directions`]).
    ///
    /// One Householder reflection `H` maps `d₂` onto `α e₁` (`|α| = ‖d₂‖`) and `J₂ ← J₂ H`
    /// keeps `Jᵀ N = [R; 0]`; `J₁` and the old columns of `R` are untouched. A rank-one update
    /// of `J₂`, cheaper than a chain of `n − q − 1` Givens rotations.
    fn add(&mut self, p: usize, q: usize, up: f64) {
        let n = self.n;
        if q + 1 < n {
            let d2 = &mut self.d[q..n];
            let norm = dot(d2, d2).sqrt();
            if norm > 0.0 {
                // Sign opposite to d₂[0] so that v₀ = d₂[0] − α does not cancel.
                let alpha = if d2[0] >= 0.0 { -norm } else { norm };
                d2[0] -= alpha; // d₂ now holds v
                let beta = 2.0 / dot(d2, d2);
                let w = &mut self.hw[..n];
                w.fill(0.0);
                for (k, &vk) in d2.iter().enumerate() {
                    axpy(vk, &self.j[(q + k) * n..(q + k + 1) * n], w);
                }
                for (k, &vk) in d2.iter().enumerate() {
                    axpy(-beta * vk, w, &mut self.j[(q + k) * n..(q + k + 1) * n]);
                }
                d2.fill(0.0);
                d2[0] = alpha;
            }
        }
        self.r[q * n..q * n + q + 1].copy_from_slice(&self.d[..q + 1]);
        self.active[q] = p;
        self.u[q] = up;
        self.is_active[p] = true;
    }

    /// Removes the active row at position `k` of `q`, re-triangularizing `R`.
    fn drop_at(&mut self, k: usize, q: usize) {
        let n = self.n;
        self.is_active[self.active[k]] = false;
        for col in k..q - 1 {
            self.active[col] = self.active[col + 1];
            self.u[col] = self.u[col + 1];
            // Column col+1 has entries in rows 0..=col+1.
            self.r
                .copy_within((col + 1) * n..(col + 1) * n + col + 2, col * n);
        }
        // R is now upper Hessenberg from column k: zero the subdiagonal with row rotations.
        for col in k..q - 1 {
            let (g, len) = Givens::new(self.r[col + col * n], self.r[col + 1 + col * n]);
            self.r[col + col * n] = len;
            self.r[col + 1 + col * n] = 0.0;
            for c2 in col + 1..q - 1 {
                let (a, b) = (self.r[col + c2 * n], self.r[col + 1 + c2 * n]);
                let (na, nb) = g.apply(a, b);
                self.r[col + c2 * n] = na;
                self.r[col + 1 + c2 * n] = nb;
            }
            rotate_columns(&mut self.j, n, n, col, col + 1, g);
        }
    }

    /// The dual active-set iterations. Returns why they stopped.
    fn active_set(&mut self, iterations: &mut usize) -> Exit {
        let (n, meq, min) = (self.n, self.meq, self.min);
        let max_iterations = self.settings.max_iterations;
        self.is_active[..meq + min].fill(false);
        let mut q = 0;

        // Equality rows first: a full step onto each, never dropped afterwards (only equalities
        // are active here, so no multiplier sign limits the step).
        for i in 0..meq {
            let s = self.slack(i);
            let Some(znp) = self.directions(i, q) else {
                if s.abs() <= self.tolerance(i) {
                    continue; // consistent and redundant
                }
                return Exit::Infeasible;
            };
            if q >= n {
                return Exit::Infeasible;
            }
            let t = -s / znp;
            axpy(t, &self.z[..n], &mut self.x[..n]);
            for k in 0..q {
                self.u[k] -= t * self.rv[k];
            }
            self.add(i, q, t);
            q += 1;
            *iterations += 1;
        }

        // Rows active at the last answer are searched first; the full search runs only when
        // none of them is violated.
        loop {
            let mut p = self.most_violated_among(Rows::Warm);
            if p == usize::MAX {
                p = self.most_violated_among(Rows::All);
            }
            if p == usize::MAX {
                return Exit::Optimal;
            }

            let mut up = 0.0;
            loop {
                if *iterations >= max_iterations {
                    return Exit::MaxIterations;
                }
                *iterations += 1;
                let full = self.directions(p, q);
                // Largest dual step keeping active inequality multipliers non-negative.
                let mut t1 = f64::INFINITY;
                let mut k_drop = usize::MAX;
                for k in 0..q {
                    if self.active[k] >= meq && self.rv[k] > 0.0 {
                        let t = self.u[k] / self.rv[k];
                        if t < t1 {
                            t1 = t;
                            k_drop = k;
                        }
                    }
                }
                // Round-off may leave p's slack a hair positive after partial steps: no backward
                // step then, just make it active.
                let t2 = match full {
                    Some(znp) => (-self.slack(p) / znp).max(0.0),
                    None => f64::INFINITY,
                };
                if t1 == f64::INFINITY && t2 == f64::INFINITY {
                    return Exit::Infeasible;
                }
                let t = t1.min(t2);
                if t2 < f64::INFINITY {
                    axpy(t, &self.z[..n], &mut self.x[..n]);
                }
                for k in 0..q {
                    self.u[k] -= t * self.rv[k];
                }
                up += t;
                if t2 <= t1 {
                    self.add(p, q, up);
                    q += 1;
                    break;
                }
                self.u[k_drop] = 0.0;
                self.drop_at(k_drop, q);
                q -= 1;
            }
        }
    }
}
