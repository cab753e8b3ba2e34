//! A level whose rows are joint-space rows on distinct DOFs (`J = P`, a selection of the
//! identity), solved without `Λ⁻¹`.
//!
//! With `S` the level's DOFs and `R` the others, `Λ⁻¹ = P H⁻¹ Pᵀ = (H⁻¹)_SS`, whose inverse is
//! the Schur complement `Λ = H_SS − H_SR H_RR⁻¹ H_RS` (`Λ = H` when the level covers every DOF).
//! When no row has a finite force bound, the level's LCP is the linear solve `Λ⁻¹ f = ẍ − c`,
//! whose solution makes `q̈_S = ẍ` with no force on `R`: `f` and `q̈` then follow from `H`
//! itself in `O(|S| nv)` with one small Cholesky factorization of `H_RR` (not even `c` is
//! needed), instead of forming the dense `Λ⁻¹` (`O(|S|² depth)`) and factorizing it again
//! (`O(|S|³)`). The resulting `q̈ = H⁻¹ (τ − b)` (with this level's forces) is what the next
//! level's `c` needs, so that level skips its own solve.
//!
//! **Same rows kept.** The general path sets rows aside as dependent or weak (see
//! [`Controller`](super::Controller)); here `Λ⁻¹` is positive definite whenever `H` is, and
//! its diagonal (from the packed columns, already computed) bounds the pivoted Cholesky's
//! pivots from below: with `M = S Λ⁻¹ S` scaled to a unit diagonal, the residual pivot of row
//! `i` at any step is at least `1 / (M⁻¹)_ii = 1 / (Λ_ii Λ⁻¹_ii) ≥ 1 / (H_ii Λ⁻¹_ii)` (a
//! principal submatrix's inverse is below the inverse's principal submatrix, and a Schur
//! complement's diagonal below `H`'s). This path is taken only when every row passes both the
//! weak-row and the dependence test by a factor of two, so it keeps exactly the rows the
//! general path keeps, and the forces agree to round-off; otherwise the general path runs.

use gid_rbd::{solve_mass_matrix, Data, Model};
use gid_solve::{ActiveBound, LcpStatus};

use crate::report::LevelReport;
use crate::state::LevelState;

/// Level `lvl` (a joint level, every row unbounded, its packed columns current) by
/// `Λ⁻¹ f = ẍ − c` solved through `H` (see [`JointLevel::solve`]), when every row passes the
/// weak-row and dependence tests with a factor of two to spare; fills `f_v`, `w`, the report,
/// and `qdd = H⁻¹ (τ − b + Pᵀ f)` (`tb = τ − b` with the lower levels' forces). `false`
/// (nothing decided, `qdd` unspecified) sends the level down the general path.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve_joint_level(
    model: &Model,
    data: &Data,
    lvl: &mut LevelState,
    tol: f64,
    weak: f64,
    tb: &[f64],
    qdd: &mut [f64],
    rep: &mut LevelReport,
) -> bool {
    let Some(jl) = lvl.joint.as_mut() else {
        return false;
    };
    let n = lvl.rows;
    let h = &data.mass_matrix;
    let max_diag = (0..n).fold(0.0f64, |m, r| m.max(lvl.os.diagonal(r)));
    for r in 0..n {
        let d = lvl.os.diagonal(r);
        let k = jl.dof(r);
        // Not weak (Λ⁻¹_rr > weak · max), and every pivot of the scaled Λ⁻¹ above tol.
        if !(d > 2.0 * weak * max_diag && h[(k, k)] * d * tol <= 0.5) {
            return false;
        }
    }
    let ok = jl.solve(
        model,
        data,
        lvl.xdd.as_slice(),
        tb,
        lvl.fv.as_mut_slice(),
        lvl.w.as_mut_slice(),
        qdd,
    );
    if !ok {
        return false;
    }
    let mut resid = 0.0f64;
    for r in 0..n {
        lvl.dependent[r] = false;
        lvl.lo_eff[r] = lvl.lower[r];
        lvl.up_eff[r] = lvl.upper[r];
        rep.active[r] = ActiveBound::Free;
        resid = resid.max(lvl.w[r].abs());
    }
    lvl.rank = n;
    rep.status = LcpStatus::Solved;
    rep.iterations = 0;
    rep.bound_rows = 0;
    rep.max_residual = resid;
    rep.dependent_rows = 0;
    true
}

/// The structure of a joint-space level, fixed at build.
#[derive(Clone, Debug)]
pub(crate) struct JointLevel {
    /// The DOF of each row.
    dofs: Vec<usize>,
    /// The DOFs no row of the level moves, ascending.
    rest: Vec<usize>,
    /// `H_RR`, then its Cholesky factor (column-major, lower).
    hrr: Vec<f64>,
    /// `(τ − b)_R − H_RS ẍ`, then `q̈_R`.
    t: Vec<f64>,
}

impl JointLevel {
    /// The level with row `r` on DOF `dofs[r]`, or `None` when two rows share a DOF.
    pub(crate) fn new(nv: usize, dofs: Vec<usize>) -> Option<JointLevel> {
        let mut seen = vec![false; nv];
        for &d in &dofs {
            if d >= nv || seen[d] {
                return None;
            }
            seen[d] = true;
        }
        let rest: Vec<usize> = (0..nv).filter(|&k| !seen[k]).collect();
        let nr = rest.len();
        Some(JointLevel {
            dofs,
            hrr: vec![0.0; nr * nr],
            t: vec![0.0; nr],
            rest,
        })
    }

    /// The DOF of row `r`.
    pub(crate) fn dof(&self, r: usize) -> usize {
        self.dofs[r]
    }

    /// The level's forces from `H` itself, without `c = (H⁻¹ (τ − b))_S`: the rows ask
    /// `q̈_S = ẍ` and no force acts on the other DOFs, so `H_RS ẍ + H_RR q̈_R = (τ − b)_R` gives
    /// `q̈_R` (one small Cholesky factorization of `H_RR`), and the rows of `S` give
    /// `f = H_SS ẍ + H_SR q̈_R − (τ − b)_S`: the solution of `Λ⁻¹ f = ẍ − c` with
    /// `Λ = H_SS − H_SR H_RR⁻¹ H_RS` (`Λ = H` when the level covers every DOF), by other
    /// arithmetic. Then `qdd = H⁻¹ (τ − b + Pᵀ f)` (one sparse solve: what the next level's `c`
    /// needs) and `w = qdd_S − ẍ` (zero to round-off). Returns `false`, leaving `f`, `w` and
    /// `qdd` unspecified, when `H_RR` is not positive definite (non-finite data).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        model: &Model,
        data: &Data,
        xdd: &[f64],
        tb: &[f64],
        f: &mut [f64],
        w: &mut [f64],
        qdd: &mut [f64],
    ) -> bool {
        let nv = model.nv;
        let h = data.mass_matrix.as_slice();
        let rows = self.dofs.len();
        let nr = self.rest.len();
        if nr > 0 {
            // H_RR q̈_R = (τ − b)_R − H_RS ẍ (H symmetric: row d is column d, contiguous).
            for (i, &ri) in self.rest.iter().enumerate() {
                let col = &h[ri * nv..(ri + 1) * nv];
                let mut acc = 0.0;
                for (&d, &y) in self.dofs.iter().zip(xdd) {
                    acc += col[d] * y;
                }
                self.t[i] = tb[ri] - acc;
                for (j, &rj) in self.rest.iter().enumerate() {
                    self.hrr[i + j * nr] = col[rj];
                }
            }
            if !cholesky_solve(&mut self.hrr, nr, &mut self.t) {
                return false;
            }
        }
        // f = H_SS ẍ + H_SR q̈_R − (τ − b)_S.
        for r in 0..rows {
            let d = self.dofs[r];
            let col = &h[d * nv..(d + 1) * nv];
            let mut acc = 0.0;
            for (&e, &y) in self.dofs.iter().zip(xdd) {
                acc += col[e] * y;
            }
            for (&ri, &t) in self.rest.iter().zip(&self.t) {
                acc += col[ri] * t;
            }
            f[r] = acc - tb[d];
        }
        // qdd = H⁻¹ (τ − b + Pᵀ f), w = qdd_S − ẍ.
        qdd.copy_from_slice(tb);
        for (&d, &fr) in self.dofs.iter().zip(f.iter()) {
            qdd[d] += fr;
        }
        solve_mass_matrix(model, data, qdd);
        for r in 0..rows {
            w[r] = qdd[self.dofs[r]] - xdd[r];
        }
        true
    }
}

/// Solves `A z = t` in place (`A` n × n symmetric positive definite, column-major, overwritten
/// by its Cholesky factor). `false` on a pivot that is not positive (or NaN).
fn cholesky_solve(a: &mut [f64], n: usize, t: &mut [f64]) -> bool {
    for k in 0..n {
        let mut d = a[k + k * n];
        for j in 0..k {
            d -= a[k + j * n] * a[k + j * n];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[k + k * n] = d;
        for i in k + 1..n {
            let mut x = a[i + k * n];
            for j in 0..k {
                x -= a[i + j * n] * a[k + j * n];
            }
            a[i + k * n] = x / d;
        }
    }
    for k in 0..n {
        let mut x = t[k];
        for j in 0..k {
            x -= a[k + j * n] * t[j];
        }
        t[k] = x / a[k + k * n];
    }
    for k in (0..n).rev() {
        let mut x = t[k];
        for j in k + 1..n {
            x -= a[j + k * n] * t[j];
        }
        t[k] = x / a[k + k * n];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::cholesky_solve;

    #[test]
    fn cholesky_solves_a_known_system() {
        // A = [[4, 2, 0], [2, 5, 1], [0, 1, 3]], z = [1, -2, 3]: t = A z = [0, -5, 7].
        let mut a = vec![4.0, 2.0, 0.0, 2.0, 5.0, 1.0, 0.0, 1.0, 3.0];
        let mut t = vec![0.0, -5.0, 7.0];
        assert!(cholesky_solve(&mut a, 3, &mut t));
        for (x, e) in t.iter().zip([1.0, -2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14, "{t:?}");
        }
        let mut b = vec![1.0, 2.0, 2.0, 1.0]; // indefinite
        assert!(!cholesky_solve(&mut b, 2, &mut [1.0, 1.0]));
    }
}
