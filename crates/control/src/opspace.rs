//! `Λ⁻¹ = J H⁻¹ Jᵀ` and `c = J H⁻¹ f + J̇q̇` (eq. 1) for one level, exploiting that each task
//! row moves only the DOFs of its body's ancestors.
//!
//! With `H = Lᵀ D L` (gid-rbd's sparse factorization), `Λ⁻¹ = Yᵀᵀ Yᵀ` where
//! `Yᵀ = D^{-1/2} L⁻ᵀ Jᵀ`. Column `r` of `Yᵀ` is non-zero only on the support of row `r` of `J`
//! (an ancestor-closed set of DOFs, fixed when the controller is built: one body's chain to the
//! root, or the union of several for a points task), so both the sweep and
//! the products run over supports only: for the robot's levels about a sixth of the dense
//! product's work.

use gid_rbd::{solve_mass_matrix, Data, Model, NO_DOF};
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Debug)]
pub(crate) struct OpSpace {
    /// `Yᵀ`, nv × rows, zero outside each column's support.
    yt: DMatrix<f64>,
    /// Each row's support, DOFs ascending.
    support: Vec<Vec<usize>>,
    x: DVector<f64>,
    /// `Λ⁻¹`, rows × rows.
    pub(crate) lambda_inv: DMatrix<f64>,
    /// `c`.
    pub(crate) bias: DVector<f64>,
}

impl OpSpace {
    pub(crate) fn new(nv: usize, support: Vec<Vec<usize>>) -> OpSpace {
        let rows = support.len();
        OpSpace {
            yt: DMatrix::zeros(nv, rows),
            support,
            x: DVector::zeros(nv),
            lambda_inv: DMatrix::zeros(rows, rows),
            bias: DVector::zeros(rows),
        }
    }

    /// `Λ⁻¹` from the level's Jacobian `jac` (rows × nv) and `data.ltdl` (factorized);
    /// `dinv_sqrt[k] = 1/√D_k`.
    pub(crate) fn inverse_inertia(
        &mut self,
        model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        dinv_sqrt: &[f64],
    ) {
        let l = &data.ltdl;
        let lambda = &model.dof_parent;
        let rows = self.support.len();
        for r in 0..rows {
            let sup = &self.support[r];
            let mut col = self.yt.column_mut(r);
            for &k in sup {
                col[k] = jac[(r, k)];
            }
            // x ← L⁻ᵀ x: leaves to root, each entry pushed to its ancestors.
            for &i in sup.iter().rev() {
                let xi = col[i];
                if xi == 0.0 {
                    continue;
                }
                let mut j = lambda[i];
                while j != NO_DOF {
                    col[j] -= l[(i, j)] * xi;
                    j = lambda[j];
                }
            }
            for &k in sup {
                col[k] *= dinv_sqrt[k];
            }
        }
        for r in 0..rows {
            for s in 0..=r {
                // Each column is zero outside its support: the shorter support bounds the
                // common part.
                let (a, b) = if self.support[r].len() <= self.support[s].len() {
                    (r, s)
                } else {
                    (s, r)
                };
                let ca = self.yt.column(a);
                let cb = self.yt.column(b);
                let mut acc = 0.0;
                for &k in &self.support[a] {
                    acc += ca[k] * cb[k];
                }
                self.lambda_inv[(r, s)] = acc;
                self.lambda_inv[(s, r)] = acc;
            }
        }
    }

    /// `c = J H⁻¹ f + J̇q̇`.
    pub(crate) fn bias(
        &mut self,
        model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        f: &[f64],
        jdot: &DVector<f64>,
    ) {
        self.x.as_mut_slice().copy_from_slice(f);
        solve_mass_matrix(model, data, self.x.as_mut_slice());
        for (r, sup) in self.support.iter().enumerate() {
            let mut acc = jdot[r];
            for &k in sup {
                acc += jac[(r, k)] * self.x[k];
            }
            self.bias[r] = acc;
        }
    }
}

/// DOFs of body `body` and its ancestors, ascending.
pub(crate) fn body_support(model: &Model, mut body: usize) -> Vec<usize> {
    let mut s = Vec::new();
    while body > 0 {
        let j = &model.joints[body];
        s.extend(j.v_index..j.v_index + j.nv());
        body = model.parents[body];
    }
    s.sort_unstable();
    s
}

/// DOF `k` and its ancestors, ascending.
pub(crate) fn dof_support(model: &Model, k: usize) -> Vec<usize> {
    let mut s = vec![k];
    let mut j = model.dof_parent[k];
    while j != NO_DOF {
        s.push(j);
        j = model.dof_parent[j];
    }
    s.sort_unstable();
    s
}
