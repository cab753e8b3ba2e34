//! Shared helpers of the integration tests: a seeded generator, random problems, the Clarabel
//! reference and the optimality checks. Not every test file uses every helper.
#![allow(dead_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in [lo, hi].
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }

    pub fn matrix(&mut self, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| self.uniform(-1.0, 1.0))
    }

    pub fn vector(&mut self, n: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(-scale, scale))
    }

    /// `M Mᵀ / r` with `M` of size `n × r`: PSD of rank `min(n, r)`, entries O(1).
    pub fn psd(&mut self, n: usize, r: usize) -> DMatrix<f64> {
        let m = self.matrix(n, r);
        let a = &m * m.transpose() / r.max(1) as f64;
        // Exactly symmetric.
        (&a + a.transpose()) * 0.5
    }

    /// A well-conditioned SPD matrix: `M Mᵀ / n + 0.2 I`.
    pub fn spd(&mut self, n: usize) -> DMatrix<f64> {
        let mut a = self.psd(n, n);
        for i in 0..n {
            a[(i, i)] += 0.2;
        }
        a
    }
}

/// Dense to CSC, keeping only the upper triangle when `upper` is set.
pub fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if (!upper || i <= j) && m[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(m[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
}

/// Clarabel's answer to `min ½xᵀGx + aᵀx s.t. C_eq x = d_eq, C_in x ≥ d_in`.
pub struct Reference {
    pub status: SolverStatus,
    pub x: DVector<f64>,
    pub objective: f64,
}

pub fn clarabel_qp(
    g: &DMatrix<f64>,
    a: &DVector<f64>,
    c_eq: &DMatrix<f64>,
    d_eq: &DVector<f64>,
    c_in: &DMatrix<f64>,
    d_in: &DVector<f64>,
) -> Reference {
    let n = g.nrows();
    let (meq, min) = (c_eq.nrows(), c_in.nrows());
    // Clarabel: A x + s = b with s in the cones. Equalities: s = 0. C_in x ≥ d_in becomes
    // −C_in x + s = −d_in with s ≥ 0.
    let mut big = DMatrix::zeros(meq + min, n);
    let mut b = vec![0.0; meq + min];
    for i in 0..meq {
        big.set_row(i, &c_eq.row(i));
        b[i] = d_eq[i];
    }
    for i in 0..min {
        big.set_row(meq + i, &(-c_in.row(i)));
        b[meq + i] = -d_in[i];
    }
    let mut cones = Vec::new();
    if meq > 0 {
        cones.push(SupportedConeT::ZeroConeT(meq));
    }
    if min > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(min));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        // Clarabel's stopping tolerances: tighter than its default 1e-8 so that the reference is
        // good to ~1e-9, far below the 1e-6 the comparisons allow (an interior point method stops
        // short of the exact optimum).
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .max_iter(400)
        .build()
        .expect("settings");
    let p = csc(g, true);
    let amat = csc(&big, false);
    let mut solver =
        DefaultSolver::new(&p, a.as_slice(), &amat, &b, &cones, settings).expect("clarabel setup");
    solver.solve();
    let x = DVector::from_column_slice(&solver.solution.x);
    let objective = 0.5 * x.dot(&(g * &x)) + a.dot(&x);
    Reference {
        status: solver.solution.status,
        x,
        objective,
    }
}

/// The box QP `min ½fᵀAf + bᵀf, L ≤ f ≤ U` (finite bounds only become rows), by Clarabel.
pub fn clarabel_box(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
) -> Reference {
    let n = a.nrows();
    let mut rows: Vec<(usize, f64, f64)> = Vec::new(); // (index, sign, rhs) of sign·f ≥ rhs
    for i in 0..n {
        if lower[i].is_finite() {
            rows.push((i, 1.0, lower[i]));
        }
        if upper[i].is_finite() {
            rows.push((i, -1.0, -upper[i]));
        }
    }
    let mut c_in = DMatrix::zeros(rows.len(), n);
    let mut d_in = DVector::zeros(rows.len());
    for (k, &(i, s, r)) in rows.iter().enumerate() {
        c_in[(k, i)] = s;
        d_in[k] = r;
    }
    clarabel_qp(
        a,
        b,
        &DMatrix::zeros(0, n),
        &DVector::zeros(0),
        &c_in,
        &d_in,
    )
}

/// Checks eq. 2 for `(A + δI, b)`: bounds exactly, `w = A f + b` as reported, and
/// complementarity of `w + δ f` to `tol · (1 + |b|∞ + max A_ii |f|∞)`. Returns the worst
/// complementarity violation, scaled.
#[allow(clippy::too_many_arguments)]
pub fn check_lcp(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    f: &DVector<f64>,
    w: &DVector<f64>,
    delta: f64,
    tol: f64,
) -> Result<f64, String> {
    let n = a.nrows();
    let f_max = f.amax();
    let scale = 1.0 + b.amax() + a.diagonal().max().max(0.0) * f_max;
    let w_true = a * f + b;
    for i in 0..n {
        if !f[i].is_finite() || !w[i].is_finite() {
            return Err(format!("non-finite output at {i}: f {} w {}", f[i], w[i]));
        }
        if f[i] < lower[i] || f[i] > upper[i] {
            return Err(format!(
                "f[{i}] = {} outside [{}, {}]",
                f[i], lower[i], upper[i]
            ));
        }
        // w as reported vs recomputed from A f + b: the same products, round-off only (relative to
        // the data's scale).
        if (w[i] - w_true[i]).abs() > 1e-12 * scale {
            return Err(format!(
                "reported w[{i}] = {} but A f + b = {}",
                w[i], w_true[i]
            ));
        }
    }
    let mut worst = 0.0f64;
    for i in 0..n {
        let wi = w_true[i] + delta * f[i];
        let v = if lower[i] == upper[i] {
            0.0
        } else if f[i] == lower[i] {
            (-wi).max(0.0)
        } else if f[i] == upper[i] {
            wi.max(0.0)
        } else {
            wi.abs()
        };
        worst = worst.max(v / scale);
        if v > tol * scale {
            return Err(format!(
                "complementarity fails at {i}: f = {} in [{}, {}], w + δf = {wi}",
                f[i], lower[i], upper[i]
            ));
        }
    }
    Ok(worst)
}

/// KKT residuals of a QP answer: (stationarity, primal infeasibility, dual infeasibility,
/// complementarity), each scaled by the data size.
#[allow(clippy::too_many_arguments)]
pub fn kkt(
    g: &DMatrix<f64>,
    a: &DVector<f64>,
    c_eq: &DMatrix<f64>,
    d_eq: &DVector<f64>,
    c_in: &DMatrix<f64>,
    d_in: &DVector<f64>,
    x: &DVector<f64>,
    lambda_eq: &DVector<f64>,
    lambda_in: &DVector<f64>,
) -> [f64; 4] {
    let scale = 1.0 + a.amax() + g.amax() * x.amax();
    let grad = g * x + a - c_eq.transpose() * lambda_eq - c_in.transpose() * lambda_in;
    let r_eq = c_eq * x - d_eq;
    let s_in = c_in * x - d_in;
    let primal = r_eq
        .iter()
        .map(|v| v.abs())
        .chain(s_in.iter().map(|v| (-v).max(0.0)))
        .fold(0.0, f64::max);
    let dual = lambda_in.iter().map(|v| (-v).max(0.0)).fold(0.0, f64::max);
    let comp = lambda_in
        .iter()
        .zip(s_in.iter())
        .map(|(l, s)| (l * s).abs())
        .fold(0.0, f64::max);
    [grad.amax() / scale, primal / scale, dual, comp / scale]
}
