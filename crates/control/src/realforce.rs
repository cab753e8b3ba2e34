//! The real-force transformation of eq. 5-6: contact forces `f_e` and virtual-force adjustments
//! `Δf_v` by the dense QP of `gid-solve`, when the model has unactuated joints or contacts.
//!
//! With `τ_v = τ₀ + Σ_l J_lᵀ f_v,l` the virtual generalized force of all levels and `ξ = [f_e; Δf_v]`:
//!
//! ```text
//! upper row of eq. 5 (unactuated DOFs u):   J_euᵀ f_e + J_vuᵀ Δf_v = τ_v,u        (ε = 0)
//! lower row (actuated DOFs a):              τ_a = τ_v,a − J_eaᵀ f_e − J_vaᵀ Δf_v
//! eq. 6:  min ½ ξᵀ Q₂ ξ   s.t.  contact rows on f_e (eq. 10, pyramids, unilateral, max force),
//!                              τ_min ≤ τ_a ≤ τ_max on the limited actuated DOFs
//! ```
//!
//! The equality is hard by default (the limit `Q₁ → ∞`, so infeasibility is detected and
//! reported); [`crate::Settings::residual_weight`] gives the paper's soft `½ εᵀ Q₁ ε`. `Q₂` is
//! diagonal: `contact_weight` on `f_e` (minimum-norm contact forces) and on `Δf_v` of level `k` a
//! weight growing by `level_weight_ratio` per level, so the higher levels are adjusted last.
//! The QP is solved first with `f_e` alone (`Δf_v = 0`: the virtual forces are realized
//! exactly whenever the contacts allow it); only if that is infeasible is it solved again with
//! the adjustments. The compensation `τ₀` is never adjusted: gravity must be carried by the
//! contacts, or the problem is reported infeasible.

use gid_rbd::{body_point_jacobian, Data, Force, Model, ReferenceFrame};
use gid_solve::{DenseQp, QpProblem, QpStatus};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX};

use crate::contact::write_contact_rows;
use crate::report::{Output, RealForceMethod, SafeReason};
use crate::settings::Settings;
use crate::state::{ContactState, LevelState};
use crate::ConfigError;

#[derive(Clone, Debug)]
pub(crate) struct RealForce {
    ne: usize,
    nd: usize,
    unact: Vec<usize>,
    contact_col: Vec<usize>,
    contact_dim: Vec<usize>,
    contact_rot: Vec<Matrix3<f64>>,
    je: DMatrix<f64>,
    limited: Vec<(usize, f64)>,
    level_col: Vec<usize>,
    weights: Vec<f64>,
    contact_rows: usize,
    g: DMatrix<f64>,
    a: DVector<f64>,
    ceq: DMatrix<f64>,
    deq: DVector<f64>,
    cin: DMatrix<f64>,
    din: DVector<f64>,
    xi: DVector<f64>,
    qp: DenseQp,
}

impl RealForce {
    pub(crate) fn new(
        model: &Model,
        settings: &Settings,
        actuated: &[bool],
        effort: &[Option<f64>],
        contacts: &[ContactState],
        levels: &[LevelState],
    ) -> Result<RealForce, ConfigError> {
        let nv = model.nv;
        let unact: Vec<usize> = (0..nv).filter(|&k| !actuated[k]).collect();
        let mut contact_col = Vec::new();
        let mut contact_dim = Vec::new();
        let mut ne = 0;
        let mut contact_rows = 0;
        for c in contacts {
            contact_col.push(ne);
            contact_dim.push(c.spec.model.dim());
            ne += c.spec.model.dim();
            contact_rows += c.spec.rows();
        }
        let mut level_col = Vec::new();
        let mut nd = 0;
        let mut weights = vec![settings.contact_weight; ne];
        let mut w = settings.adjustment_weight;
        for l in levels {
            level_col.push(ne + nd);
            nd += l.rows;
            weights.extend(std::iter::repeat_n(w, l.rows));
            w *= settings.level_weight_ratio;
        }
        let limited: Vec<(usize, f64)> = if settings.torque_limits_in_qp {
            (0..nv)
                .filter(|&k| actuated[k])
                .filter_map(|k| effort[k].map(|e| (k, e)))
                .collect()
        } else {
            Vec::new()
        };
        let n = ne + nd;
        let m_in = contact_rows + 2 * limited.len();
        let mut cin = DMatrix::zeros(m_in, n);
        let mut din = DVector::zeros(m_in);
        let mut row = 0;
        for (c, &col) in contacts.iter().zip(&contact_col) {
            row += write_contact_rows(
                &c.spec.model,
                c.spec.min_normal_force,
                c.spec.max_normal_force,
                &mut cin,
                &mut din,
                row,
                col,
            );
        }
        let nu = unact.len();
        let qp = DenseQp::with_settings(n, nu, m_in, settings.qp)?;
        Ok(RealForce {
            ne,
            nd,
            contact_col,
            contact_dim,
            contact_rot: vec![Matrix3::identity(); contacts.len()],
            je: DMatrix::zeros(ne, nv),
            unact,
            limited,
            level_col,
            weights,
            contact_rows,
            g: DMatrix::zeros(n, n),
            a: DVector::zeros(n),
            ceq: DMatrix::zeros(nu, n),
            deq: DVector::zeros(nu),
            cin,
            din,
            xi: DVector::zeros(n),
            qp,
        })
    }

    /// The contact's Jacobian in its own frame (rows of `f_e`), from the current kinematics.
    pub(crate) fn contact_jacobian(
        &mut self,
        model: &Model,
        data: &Data,
        c: usize,
        contact: &ContactState,
        scratch: &mut Matrix6xX<f64>,
    ) {
        body_point_jacobian(
            model,
            data,
            contact.body,
            &contact.placement,
            ReferenceFrame::Local,
            scratch,
        );
        self.contact_rot[c] = data.o_m_i[contact.body].rot * contact.placement.rot;
        let (col, dim) = (self.contact_col[c], self.contact_dim[c]);
        let first = 6 - dim; // a point contact takes the linear rows only
        for r in 0..dim {
            for k in 0..model.nv {
                self.je[(col + r, k)] = scratch[(first + r, k)];
            }
        }
    }

    /// Solves eq. 5-6 for the virtual generalized force `tau_v`; writes the actuated forces into
    /// `tau_out` and the contact wrenches and report into `out`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        model: &Model,
        settings: &Settings,
        _data: &Data,
        contacts: &[ContactState],
        levels: &[LevelState],
        tau_v: &DVector<f64>,
        tau_out: &mut DVector<f64>,
        out: &mut Output,
    ) -> Result<(), SafeReason> {
        let nv = model.nv;
        let (ne, nd) = (self.ne, self.nd);
        let n = ne + nd;
        // Column k of ξ's map to generalized forces: J_e and the levels' J_v.
        let col_entry = |this: &Self, var: usize, dof: usize| -> f64 {
            if var < ne {
                this.je[(var, dof)]
            } else {
                let l = this.level_col.iter().rposition(|&c| c <= var).unwrap_or(0);
                levels[l].jac[(var - this.level_col[l], dof)]
            }
        };
        for (r, &u) in self.unact.iter().enumerate() {
            for var in 0..n {
                let x = col_entry(self, var, u);
                self.ceq[(r, var)] = x;
            }
            self.deq[r] = tau_v[u];
        }
        let mut row = self.contact_rows;
        for idx in 0..self.limited.len() {
            let (k, e) = self.limited[idx];
            for var in 0..n {
                let x = col_entry(self, var, k);
                self.cin[(row, var)] = x;
                self.cin[(row + 1, var)] = -x;
            }
            self.din[row] = tau_v[k] - e;
            self.din[row + 1] = -e - tau_v[k];
            row += 2;
        }
        self.g.fill(0.0);
        self.a.fill(0.0);
        for i in 0..n {
            self.g[(i, i)] = self.weights[i];
        }
        if let Some(w1) = settings.residual_weight {
            // ½ w₁ ‖C ξ − d‖²: G += w₁ CᵀC, a = −w₁ Cᵀ d.
            self.g.gemm_tr(w1, &self.ceq, &self.ceq, 1.0);
            self.a.gemv_tr(-w1, &self.ceq, &self.deq, 0.0);
        }

        let mut iterations = 0;
        let mut method = RealForceMethod::Qp;
        let mut status = QpStatus::Infeasible;
        let hard = settings.residual_weight.is_none();
        for (stage, m) in [(0, ne), (1, n)] {
            if stage == 1 && (nd == 0 || status == QpStatus::Solved || !settings.allow_adjustment) {
                break;
            }
            if m == 0 {
                // No variables: feasible only if nothing is asked of the unactuated DOFs.
                let need = self.deq.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                status = if !hard || need <= 1e-9 * (1.0 + tau_v.amax()) {
                    self.xi.fill(0.0);
                    QpStatus::Solved
                } else {
                    QpStatus::Infeasible
                };
                continue;
            }
            let g = self.g.view((0, 0), (m, m));
            let a = self.a.rows(0, m);
            let cin = self.cin.view((0, 0), (self.cin.nrows(), m));
            let mut problem = QpProblem::new(g, a);
            if self.cin.nrows() > 0 {
                problem = problem.with_inequalities(cin, &self.din);
            }
            if hard && !self.unact.is_empty() {
                problem = problem
                    .with_equalities(self.ceq.view((0, 0), (self.unact.len(), m)), &self.deq);
            }
            match self.qp.solve(&problem) {
                Ok(sol) => {
                    status = sol.status;
                    iterations += sol.iterations;
                    if status == QpStatus::Solved {
                        self.xi.fill(0.0);
                        self.xi.rows_mut(0, m).copy_from(&sol.x);
                        method = if stage == 0 {
                            RealForceMethod::Qp
                        } else {
                            RealForceMethod::QpAdjusted
                        };
                    }
                }
                Err(_) => status = QpStatus::NumericalError,
            }
        }
        let rep = &mut out.report.real_force;
        rep.qp_status = Some(status);
        rep.qp_iterations = iterations;
        rep.method = method;
        match status {
            QpStatus::Solved => {}
            QpStatus::Infeasible => return Err(SafeReason::Infeasible),
            s => return Err(SafeReason::QpFailed(s)),
        }
        // τ_a = τ_v − J_eᵀ f_e − Σ J_lᵀ Δf_v,l.
        tau_out.copy_from(tau_v);
        tau_out.gemv_tr(-1.0, &self.je, &self.xi.rows(0, ne), 1.0);
        for (l, lvl) in levels.iter().enumerate() {
            let c = self.level_col[l];
            tau_out.gemv_tr(-1.0, &lvl.jac, &self.xi.rows(c, lvl.rows), 1.0);
        }
        rep.adjustment_norm = self.xi.rows(ne, nd).norm();
        rep.residual_norm = self
            .unact
            .iter()
            .map(|&u| tau_out[u] * tau_out[u])
            .sum::<f64>()
            .sqrt();
        for (c, _) in contacts.iter().enumerate() {
            let (col, dim) = (self.contact_col[c], self.contact_dim[c]);
            let w = if dim == 6 {
                Force::new(
                    nalgebra::Vector3::new(self.xi[col], self.xi[col + 1], self.xi[col + 2]),
                    nalgebra::Vector3::new(self.xi[col + 3], self.xi[col + 4], self.xi[col + 5]),
                )
            } else {
                Force::new(
                    nalgebra::Vector3::zeros(),
                    nalgebra::Vector3::new(self.xi[col], self.xi[col + 1], self.xi[col + 2]),
                )
            };
            let r = &self.contact_rot[c];
            out.contact_wrenches[c] = w;
            out.contact_wrenches_world[c] = Force::new(r * w.ang, r * w.lin);
        }
        let _ = nv;
        Ok(())
    }
}
