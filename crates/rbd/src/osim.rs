//! Operational-space quantities for a stack of task Jacobians (eq. 1):
//! `Λ⁻¹ = J H⁻¹ Jᵀ` and `c = J H⁻¹ (τ − b) + J̇ q̇`, computed from the sparse `Lᵀ D L`
//! factorization of `H` (RBDA section 6.5) without forming `H⁻¹`:
//! `Λ⁻¹ = Y D⁻¹ Yᵀ` with `Yᵀ = L⁻ᵀ Jᵀ`, each row of `J` swept once towards the root.

use nalgebra::{DMatrix, DVector};

use crate::crba::{apply_l_inv_transpose, solve_mass_matrix};
use crate::data::Data;
use crate::model::Model;

/// Preallocated workspace and results for an operational space of a fixed number of rows.
#[derive(Clone, Debug)]
pub struct OperationalSpace {
    /// `Yᵀ = L⁻ᵀ Jᵀ`, nv × rows.
    yt: DMatrix<f64>,
    /// Scratch of nv.
    x: DVector<f64>,
    /// `Λ⁻¹ = J H⁻¹ Jᵀ`, rows × rows, symmetric positive semidefinite.
    pub lambda_inv: DMatrix<f64>,
    /// The bias acceleration `c = J H⁻¹ (τ − b) + J̇ q̇`.
    pub bias: DVector<f64>,
}

impl OperationalSpace {
    /// A workspace for `rows` task rows of `model`.
    pub fn new(model: &Model, rows: usize) -> Self {
        OperationalSpace {
            yt: DMatrix::zeros(model.nv, rows),
            x: DVector::zeros(model.nv),
            lambda_inv: DMatrix::zeros(rows, rows),
            bias: DVector::zeros(rows),
        }
    }

    /// The number of task rows.
    pub fn rows(&self) -> usize {
        self.bias.len()
    }

    /// Computes `Λ⁻¹` from the task Jacobian `jac` (rows × nv) and the factorization in `data`
    /// (call `crba` then `factorize_mass_matrix` first).
    pub fn compute_inverse_inertia(&mut self, model: &Model, data: &Data, jac: &DMatrix<f64>) {
        let rows = self.rows();
        let nv = model.nv;
        for r in 0..rows {
            let mut col = self.yt.column_mut(r);
            for k in 0..nv {
                col[k] = jac[(r, k)];
            }
            apply_l_inv_transpose(model, &data.ltdl, col.as_mut_slice());
        }
        // Scale row k of Yᵀ by 1/√D_k, then Λ⁻¹ = (Yᵀ)ᵀ Yᵀ as one dense product.
        for k in 0..nv {
            let s = 1.0 / data.ltdl[(k, k)].sqrt();
            self.yt.row_mut(k).scale_mut(s);
        }
        self.lambda_inv.gemm_tr(1.0, &self.yt, &self.yt, 0.0);
    }

    /// Computes the bias acceleration `c = J H⁻¹ f + J̇ q̇`, with `f = τ − b` the generalized
    /// force already known at this level, using the factorization in `data`.
    pub fn compute_bias(
        &mut self,
        model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        f: &[f64],
        jdot_qdot: &[f64],
    ) {
        self.x.as_mut_slice().copy_from_slice(&f[..model.nv]);
        solve_mass_matrix(model, data, self.x.as_mut_slice());
        for r in 0..self.rows() {
            let mut acc = jdot_qdot[r];
            for k in 0..model.nv {
                acc += jac[(r, k)] * self.x[k];
            }
            self.bias[r] = acc;
        }
    }
}
