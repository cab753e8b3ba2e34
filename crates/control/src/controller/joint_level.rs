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

use crate::opspace::dot;
use crate::report::LevelReport;
use crate::state::LevelState;

/// Whether the armature alone proves that the general path would keep every row of joint
/// level `jl` (so that its packed columns, and their sweep, are not needed for the test).
///
/// `H = H_rb + A` with `H_rb ⪰ 0` (the rigid bodies' kinetic energy) and `A` the diagonal of
/// the assigned inertias. The level's `Λ = H_SS − H_SR H_RR⁻¹ H_RS` is the Schur complement
/// `min_y` of `[x; y]ᵀ H [x; y]`, which is superadditive: `Λ ⪰ Λ(H_rb) + A_S ⪰ A_S`. So
/// `Λ⁻¹_kk ≤ 1 / a_k` on every row with `a_k > 0`, while `Λ⁻¹_kk ≥ 1 / Λ_kk ≥ 1 / H_kk` always.
/// The tests of [`solve_joint_level`] with these bounds in place of `Λ⁻¹_kk` imply them with
/// the exact diagonal: `1 / H_rr > 2 weak max_k (1 / a_k)` and `H_kk tol / a_k ≤ 0.5`.
/// `false` (a row without armature, or a bound too loose) leaves the decision to the exact
/// diagonal.
pub(super) fn armature_proves_rows_kept(
    model: &Model,
    data: &Data,
    lvl: &LevelState,
    tol: f64,
    weak: f64,
) -> bool {
    let Some(jl) = lvl.joint.as_ref() else {
        return false;
    };
    let h = &data.mass_matrix;
    let mut max_upper = 0.0f64;
    for r in 0..lvl.rows {
        let a = model.armature[jl.dof(r)];
        if a.is_nan() || a <= 0.0 {
            return false;
        }
        max_upper = max_upper.max(1.0 / a);
    }
    (0..lvl.rows).all(|r| {
        let k = jl.dof(r);
        let (hkk, a) = (h[(k, k)], model.armature[k]);
        1.0 / hkk > 2.0 * weak * max_upper && hkk * tol / a <= 0.5
    })
}

/// Level `lvl` (a joint level, every row unbounded) by `Λ⁻¹ f = ẍ − c` solved through `H`
/// (see [`JointLevel::solve`]), when every row passes the weak-row and dependence tests with a
/// factor of two to spare: proved by the armature (`proved`, see
/// [`armature_proves_rows_kept`]), else tested on the diagonal of `Λ⁻¹` from the level's packed
/// columns (which must then be current). Fills `f_v`, `w`, the report, and
/// `qdd = H⁻¹ (τ − b + Pᵀ f)` (`tb = τ − b` with the lower levels' forces). `false` (nothing
/// decided, `qdd` unspecified) sends the level down the general path.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve_joint_level(
    model: &Model,
    data: &Data,
    lvl: &mut LevelState,
    proved: bool,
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
    if !proved {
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
    /// `Some(d₀)` when the rows' DOFs are `d₀, d₀ + 1, …` in order (a contiguous run of `H`'s
    /// columns, summed by [`dot`]).
    run: Option<usize>,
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
        let run = dofs
            .first()
            .copied()
            .filter(|&d0| dofs.iter().enumerate().all(|(i, &d)| d == d0 + i));
        Some(JointLevel {
            run,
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

    /// The DOF of each row.
    pub(crate) fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// `Σ_r col[dof(r)] x_r`.
    fn dot_rows(&self, col: &[f64], x: &[f64]) -> f64 {
        match self.run {
            Some(d0) => dot(&col[d0..d0 + self.dofs.len()], x),
            None => {
                let mut acc = 0.0;
                for (&d, &y) in self.dofs.iter().zip(x) {
                    acc += col[d] * y;
                }
                acc
            }
        }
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
                self.t[i] = tb[ri] - self.dot_rows(col, xdd);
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
            let mut acc = self.dot_rows(col, xdd);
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
    use gid_rbd::{
        crba, factorize_mass_matrix, random_configuration, BaseKind, Data, Model, Rng, UrdfOptions,
    };
    use nalgebra::DMatrix;

    #[test]
    fn armature_bounds_the_diagonal_of_the_levels_inverse() {
        // The bounds behind `armature_proves_rows_kept`: 1 / H_kk ≤ (Λ⁻¹)_kk ≤ 1 / a_k for
        // the actuated joints S of a free-base humanoid (R: the base), with Λ⁻¹ = (H⁻¹)_SS
        // from a dense inverse.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/humanoid38.urdf");
        let opts = UrdfOptions {
            base: BaseKind::Free,
            locked_joints: vec![],
        };
        let mut model = Model::from_urdf_file(path, &opts).unwrap();
        let mut rng = Rng::new(3);
        let names: Vec<String> = (1..model.nbodies())
            .filter(|&j| model.parents[j] != 0)
            .map(|j| model.joints[j].name.clone())
            .collect();
        for n in &names {
            let a = rng.uniform(0.001, 0.5);
            model = model.with_joint_dynamics(n, a, 0.0).unwrap();
        }
        let mut data = Data::new(&model);
        let mut tight = 0.0f64;
        for _ in 0..10 {
            let q = random_configuration(&model, &mut rng);
            crba(&model, &mut data, &q);
            assert!(factorize_mass_matrix(&model, &mut data));
            let h: DMatrix<f64> = data.mass_matrix.clone();
            let hinv = h.clone().cholesky().unwrap().inverse();
            for k in 6..model.nv {
                let (d, a) = (hinv[(k, k)], model.armature[k]);
                // Exact bounds; 1e-12 relative allows the round-off of the Cholesky inverse
                // (ε cond(H)). The closest approaches measured are 8e-6 above the lower bound
                // and 6e-4 below the upper, so the allowance decides nothing.
                assert!(
                    d >= (1.0 - 1e-12) / h[(k, k)],
                    "dof {k}: {d} < 1 / {}",
                    h[(k, k)]
                );
                assert!(d <= (1.0 + 1e-12) / a, "dof {k}: {d} > 1 / {a}");
                tight = tight.max(d * a);
            }
        }
        // Not vacuous: on light distal links the armature is most of the inertia.
        assert!(tight > 0.5, "{tight}");
    }

    #[test]
    fn cholesky_solves_a_known_system() {
        // A = [[4, 2, 0], [2, 5, 1], [0, 1, 3]], z = [1, -2, 3]: t = A z = [0, -5, 7].
        let mut a = vec![4.0, 2.0, 0.0, 2.0, 5.0, 1.0, 0.0, 1.0, 3.0];
        let mut t = vec![0.0, -5.0, 7.0];
        assert!(cholesky_solve(&mut a, 3, &mut t));
        // Small integers through a 3×3 Cholesky (two square roots) and two triangular solves:
        // a few roundings on O(1) values.
        for (x, e) in t.iter().zip([1.0, -2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14, "{t:?}");
        }
        let mut b = vec![1.0, 2.0, 2.0, 1.0]; // indefinite
        assert!(!cholesky_solve(&mut b, 2, &mut [1.0, 1.0]));
    }
}
