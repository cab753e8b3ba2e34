//! One priority level (eq. 1-2): `Λ⁻¹ = J H⁻¹ Jᵀ` and `c` with the lower levels' forces as
//! known forces, the dependent rows of a singular `Λ⁻¹`, the direct solve or the box LCP, the
//! force objectives, and `τ += Jᵀ f_v`.

use std::time::Instant;

use gid_solve::{ActiveBound, LcpProblem, LcpStatus};

use super::joint_level::{armature_proves_rows_kept, solve_joint_level};
use super::objective::{force_objective, scale_by_mobility};
use super::{elapsed, Controller};
use crate::opspace::dot;
use crate::state::LevelState;

impl Controller {
    /// Level `k`: Λ⁻¹, c with everything chosen so far, dependent rows, the LCP, force
    /// objectives, τ += Jᵀ f_v. Returns whether the LCP solved, or `None` when the level's data
    /// is not finite (absurd gains or targets). `clock` is when the level began (the end of the
    /// stage before, read once for both); it is left at when it ended.
    pub(super) fn solve_level(&mut self, k: usize, clock: &mut Instant) -> Option<bool> {
        let t0 = *clock;
        let nv = self.model.nv;
        let lvl = &mut self.levels[k];
        let rep = &mut self.output.report.levels[k];
        if lvl.rows == 0 {
            *clock = Instant::now();
            rep.time_ns = (*clock - t0).as_nanos() as u64;
            return Some(true);
        }
        // c = J H⁻¹ (τ − b) + J̇q̇: lower levels' forces are known forces here.
        for i in 0..nv {
            self.force_tmp[i] = self.tau[i] - self.b[i];
        }
        // A joint-space level without force bounds may skip Λ⁻¹ (joint_level.rs).
        let joint = lvl.joint.is_some()
            && !self.settings.always_lcp
            && !lvl.stiffness_rows
            && (0..lvl.rows)
                .all(|r| lvl.lower[r] == f64::NEG_INFINITY && lvl.upper[r] == f64::INFINITY);
        let (tol, weak) = (
            self.settings.singular_tolerance,
            self.settings.weak_row_tolerance,
        );
        // q̈ = H⁻¹ (τ − b) with the lower levels' forces, when an earlier level left it.
        let qdd_known = std::mem::replace(&mut self.cache.qdd_current, false);
        let mut direct = false;
        // Whether the packed columns of Yᵀ are current.
        let mut swept = false;
        if joint {
            // The armature may prove what the diagonal of Λ⁻¹ would (joint_level.rs).
            let proved = armature_proves_rows_kept(&self.model, &self.data, lvl, tol, weak);
            if !proved {
                lvl.os
                    .sweep(&self.model, &self.data, &lvl.jac, &self.dinv_sqrt);
                swept = true;
            }
            direct = solve_joint_level(
                &self.model,
                &self.data,
                lvl,
                proved,
                tol,
                weak,
                self.force_tmp.as_slice(),
                self.cache.qdd.as_mut_slice(),
                rep,
            );
            // On `false` the solve may have begun to overwrite q̈: not known any more.
        }
        let ok = if direct {
            true
        } else {
            if swept {
                lvl.os.products();
            } else {
                lvl.os
                    .inverse_inertia(&self.model, &self.data, &lvl.jac, &self.dinv_sqrt);
            }
            if qdd_known && !joint {
                lvl.os
                    .bias_from_acceleration(&lvl.jac, self.cache.qdd.as_slice(), &lvl.jdot);
            } else {
                lvl.os.bias(
                    &self.model,
                    &self.data,
                    &lvl.jac,
                    self.force_tmp.as_slice(),
                    &lvl.jdot,
                );
            }
            scale_by_mobility(lvl);
            self.solve_general(k, t0)?
        };
        let lvl = &mut self.levels[k];
        let rep = &mut self.output.report.levels[k];
        // Force objectives are added to f_v after the LCP (paper III-A).
        let mut objective_force = false;
        for t in self.tasks.iter().filter(|t| t.level == k && t.enabled) {
            for (i, &s) in t.select.iter().enumerate() {
                let f = force_objective(t, s);
                lvl.fv[t.row0 + i] += f;
                objective_force |= f != 0.0;
            }
        }
        match &lvl.joint {
            // J = P: τ_k += f_r on row r's DOF, what the dense product gives bit for bit (its
            // other terms are exact zeros).
            Some(jl) => {
                for (&k, &f) in jl.dofs().iter().zip(lvl.fv.iter()) {
                    self.tau[k] += f;
                }
            }
            None => self.tau.gemv_tr(1.0, &lvl.jac, &lvl.fv, 1.0),
        }
        // The direct joint-space solve left q̈ = H⁻¹ (τ − b) for the τ just formed, unless a
        // force objective has added to it.
        self.cache.qdd_current = direct && !objective_force;
        *clock = Instant::now();
        rep.time_ns = (*clock - t0).as_nanos() as u64;
        if lvl.fv.iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some(ok)
    }

    /// The general path of level `k` once `Λ⁻¹` and `c` are current: dependent rows, the
    /// direct solve or the box LCP, the report. `Some(ok)` as [`solve_level`](Self::solve_level),
    /// `None` on non-finite data.
    fn solve_general(&mut self, k: usize, t0: Instant) -> Option<bool> {
        let lvl = &mut self.levels[k];
        let rep = &mut self.output.report.levels[k];
        let dependent = find_dependent_rows(
            lvl,
            self.settings.singular_tolerance,
            self.settings.weak_row_tolerance,
        );
        let ok;
        // The linear solve on the kept rows is the LCP's solution whenever it lies inside every
        // bound (all variables free, w = 0): try it first, and pivot only when a bound binds.
        let free_ok = !self.settings.always_lcp && {
            solve_free(lvl);
            !lvl.finite_bounds
                || (0..lvl.rows).all(|r| lvl.fv[r] >= lvl.lo_eff[r] && lvl.fv[r] <= lvl.up_eff[r])
        };
        if free_ok {
            ok = true;
            rep.status = LcpStatus::Solved;
            rep.iterations = 0;
            let mut resid = 0.0f64;
            for r in 0..lvl.rows {
                let free = !lvl.dependent[r] && lvl.lower[r] != lvl.upper[r];
                rep.active[r] = if free {
                    ActiveBound::Free
                } else {
                    ActiveBound::Fixed
                };
                if lvl.motion[r] {
                    resid = resid.max(lvl.w[r].abs());
                }
            }
            rep.bound_rows = 0;
            rep.max_residual = resid;
        } else {
            let problem = LcpProblem::new(&lvl.os.lambda_inv, &lvl.os.bias, &lvl.xdd)
                .with_bounds(&lvl.lo_eff, &lvl.up_eff);
            match lvl.lcp.solve(&problem) {
                Ok(sol) => {
                    ok = sol.status.is_solved();
                    rep.status = sol.status;
                    rep.iterations = sol.iterations;
                    lvl.fv.copy_from(&sol.f);
                    let mut bound = 0;
                    let mut resid = 0.0f64;
                    for r in 0..lvl.rows {
                        rep.active[r] = sol.active[r];
                        if lvl.motion[r] {
                            resid = resid.max(sol.w[r].abs());
                            if !lvl.dependent[r]
                                && matches!(sol.active[r], ActiveBound::Lower | ActiveBound::Upper)
                            {
                                bound += 1;
                            }
                        }
                    }
                    rep.bound_rows = bound;
                    rep.max_residual = resid;
                }
                Err(_) => {
                    // Sizes and bounds are checked at build: a rejection here means
                    // non-finite data (overflowing gains or targets).
                    rep.status = LcpStatus::NotConvex;
                    rep.iterations = 0;
                    rep.time_ns = elapsed(t0);
                    return None;
                }
            }
        }
        rep.dependent_rows = dependent;
        Some(ok)
    }
}

/// Finds the level's rows that depend linearly on others (singular Λ⁻¹) by a diagonally
/// pivoted Cholesky factorization of the row-scaled Λ⁻¹, and sets the effective bounds: the
/// task bounds, or `L = U = 0` for dependent rows. Returns the number of dependent rows.
fn find_dependent_rows(lvl: &mut LevelState, tol: f64, weak: f64) -> usize {
    let n = lvl.rows;
    // Column-major n × n (symmetric).
    let a = lvl.os.lambda_inv.as_slice();
    let max_diag = (0..n).fold(0.0f64, |m, i| m.max(a[i + i * n]));
    lvl.order.clear();
    for i in 0..n {
        lvl.dependent[i] = false;
        let fixed = lvl.lower[i] == lvl.upper[i];
        if fixed {
            continue;
        }
        if a[i + i * n].is_nan() || a[i + i * n] <= weak * max_diag {
            // A row of J that moves nothing (or nearly): no force can act on it.
            lvl.dependent[i] = true;
            continue;
        }
        lvl.order.push(i);
        lvl.resid[i] = 1.0;
    }
    // Pivoted Cholesky on M = D^{-1/2} Λ⁻¹ D^{-1/2}, with the row scales 1/√Λ⁻¹_ii in `scale`;
    // L[i, step] (row i of M, pivot step) stored at chol[i*n + step], so that each update is a
    // contiguous dot product.
    let m = lvl.order.len();
    for &i in &lvl.order {
        lvl.scale[i] = 1.0 / a[i + i * n].sqrt();
    }
    let mut step = 0;
    while step < m {
        // Largest residual pivot among the rows not yet chosen (order[step..]).
        let (mut best, mut best_r) = (step, -1.0);
        for (pos, &i) in lvl.order.iter().enumerate().skip(step) {
            if lvl.resid[i] > best_r {
                best_r = lvl.resid[i];
                best = pos;
            }
        }
        if best_r <= tol {
            for &i in &lvl.order[step..] {
                lvl.dependent[i] = true;
            }
            break;
        }
        lvl.order.swap(step, best);
        let p = lvl.order[step];
        let sp = lvl.scale[p];
        let inv_lpp = 1.0 / best_r.sqrt();
        for pos in step + 1..m {
            let i = lvl.order[pos];
            let (li, lp) = (
                &lvl.chol[i * n..i * n + step],
                &lvl.chol[p * n..p * n + step],
            );
            let x = a[i + p * n] * lvl.scale[i] * sp - dot(li, lp);
            let l = x * inv_lpp;
            lvl.chol[i * n + step] = l;
            lvl.resid[i] -= l * l;
        }
        lvl.chol[p * n + step] = 1.0 / inv_lpp;
        step += 1;
    }
    lvl.rank = step;
    let mut count = 0;
    for i in 0..n {
        if lvl.dependent[i] {
            lvl.lo_eff[i] = 0.0;
            lvl.up_eff[i] = 0.0;
            count += 1;
        } else {
            lvl.lo_eff[i] = lvl.lower[i];
            lvl.up_eff[i] = lvl.upper[i];
        }
    }
    count
}

/// Solves `Λ⁻¹ f = ẍ − c` on the kept rows with the pivoted factors of
/// [`find_dependent_rows`] (`M = S Λ⁻¹ S = L Lᵀ`, `f = S z`, `M z = S (ẍ − c)`), the other rows'
/// force zero; then `w = Λ⁻¹ f + c − ẍ`.
fn solve_free(lvl: &mut LevelState) {
    let n = lvl.rows;
    let m = lvl.rank;
    lvl.fv.fill(0.0);
    for s in 0..m {
        let p = lvl.order[s];
        let y = lvl.scale[p] * (lvl.xdd[p] - lvl.os.bias[p])
            - dot(&lvl.chol[p * n..p * n + s], &lvl.y[..s]);
        lvl.y[s] = y / lvl.chol[p * n + s];
    }
    // Lᵀ z = y by columns of Lᵀ (rows of L, contiguous): z_s is final once the later pivots
    // have been subtracted from it.
    for s in (0..m).rev() {
        let p = lvl.order[s];
        let lp = &lvl.chol[p * n..p * n + s + 1];
        let z = lvl.y[s] / lp[s];
        lvl.y[s] = z;
        lvl.fv[p] = lvl.scale[p] * z;
        for (yt, l) in lvl.y[..s].iter_mut().zip(&lp[..s]) {
            *yt -= l * z;
        }
    }
    // Row r of the symmetric Λ⁻¹ is its column r, contiguous.
    let lam = lvl.os.lambda_inv.as_slice();
    for r in 0..n {
        lvl.w[r] = lvl.os.bias[r] - lvl.xdd[r] + dot(&lam[r * n..(r + 1) * n], lvl.fv.as_slice());
    }
}
