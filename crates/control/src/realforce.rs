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
//!
//! The adjustments enter only the equality and the torque limits, both through `J_vᵀ Δf_v`,
//! so with the equality hard and `Q₂ = diag(W_e, W_d)` the optimality conditions put
//! `W_d Δf_v` in the span of the columns of `J_v` at the unactuated DOFs `U` and at the DOFs `K`
//! whose torque limits bind:
//!
//! ```text
//! Δf_v = W_d⁻¹ M y,   M = J_v[:, U ∪ K],   ½ Δf_vᵀ W_d Δf_v = ½ yᵀ (Mᵀ W_d⁻¹ M) y,
//! J_v[:, j]ᵀ Δf_v = (Mᵀ W_d⁻¹ M)[j, :] y   for j ∈ U ∪ K
//! ```
//!
//! The second QP is therefore solved on `[f_e; y]`, and `y_U` then leaves it in closed form: the
//! equality reads `A f_e + G_UU y_U + G_UK y_K = d` (`A = J_e[:, U]ᵀ`, `G = Mᵀ W_d⁻¹ M`), so with
//! `G_UU = L Lᵀ`, `C = L⁻¹ A`, `c = L⁻¹ d`, `E = L⁻¹ G_UK`,
//!
//! ```text
//! y_U = L⁻ᵀ (c − C f_e − E y_K)
//! ½ yᵀ G y = ½ ‖c − C f_e‖² + ½ y_Kᵀ (G_KK − EᵀE) y_K          (the cross terms cancel)
//! torque of k ∈ K:  (A_k − E_kᵀ C) f_e + (G_KK − EᵀE)[k, :] y_K + E_kᵀ c
//! ```
//!
//! a QP on `[f_e; y_K]` (12 + |K| variables for two feet, instead of 12 plus every task row)
//! with no equality rows: `min ½ f_eᵀ (W_e + CᵀC) f_e − cᵀ C f_e + ½ y_Kᵀ S_K y_K` under the
//! contact rows and the limits of `K`. Without binding limits it is the contact forces alone,
//! the base's residual weighted by what adjusting the tasks to absorb it would cost. It starts
//! from the `K` that bound in the last cycle: if its answer breaks another torque limit, that
//! DOF joins `K` and it is solved again. The price of the elimination is conditioning: `CᵀC`
//! carries the base residual's weight (`G_UU⁻¹`, of order 300 with the default weights on the
//! humanoid) in the same block as the contact weight (1e-3), so the answer agrees with the
//! whole QP's to 4e-12 of the largest torque where no limit binds, as before, but only to
//! about 1e-9 where one does (`control/tests/realforce.rs`, 8.2e-10 measured against 3.6e-12);
//! in return the active set starts with no equality rows (half its steps) on two thirds of
//! the variables, a quarter off the real-force stage. An answer that keeps
//! every limit is the optimum of the whole QP (the same strictly convex problem restricted to a
//! subspace that contains its optimum, and its constraints relaxed to rows the answer keeps
//! anyway). Where `G_UU` is singular (an unactuated DOF no level reaches) or a solve does not
//! end cleanly, the whole QP is solved ([`crate::Settings::reduced_qp`]). The first QP (`f_e`
//! alone) carries the torque limits the same way: the contact rows and the limits `K₀` that
//! bound last cycle, then any limit its answer breaks; an infeasible relaxation proves the
//! whole infeasible.

use gid_rbd::{Data, Force, Model, ReferenceFrame};
use gid_solve::{DenseQp, QpProblem, QpStatus};
use nalgebra::{DMatrix, DVector, Matrix3};

use crate::contact::write_contact_rows;
use crate::controller::joint_column_in;
use crate::report::{Output, RealForceMethod, SafeReason};
use crate::settings::Settings;
use crate::state::{ContactState, LevelState};
use crate::ConfigError;

/// Calls `put(var, x)` with row `dof` of ξ's map to generalized forces, `[J_e; J_v][:, dof]`,
/// level by level (each level's Jacobian column is contiguous).
fn map_row(
    je: &DMatrix<f64>,
    level_col: &[usize],
    levels: &[LevelState],
    dof: usize,
    mut put: impl FnMut(usize, f64),
) {
    for var in 0..je.nrows() {
        put(var, je[(var, dof)]);
    }
    for (lvl, &c) in levels.iter().zip(level_col) {
        for (r, &x) in lvl.jac.column(dof).iter().enumerate() {
            put(c + r, x);
        }
    }
}

/// Appends to `k` each limited DOF outside `k[..nk]` whose limit the answer breaks, by the
/// solver's own feasibility test (`QpSettings::tolerance`, row norms `norms`); `value(i)` is
/// `[J_e; J_v][:, dof_i]ᵀ ξ`, the upper limit's row (`cin[cr + 2i]`, the lower one its
/// negative); `in_k` is an all-false scratch of one flag per limit, left all false. Whether
/// any was added.
#[allow(clippy::too_many_arguments)]
fn add_broken_limits(
    k: &mut Vec<usize>,
    nk: usize,
    in_k: &mut [bool],
    din: &DVector<f64>,
    cr: usize,
    norms: &[f64],
    tol: f64,
    value: impl Fn(usize) -> f64,
) -> bool {
    for &i in &k[..nk] {
        in_k[i] = true;
    }
    let mut added = false;
    for i in 0..norms.len() {
        if in_k[i] {
            continue;
        }
        let (x, row) = (value(i), cr + 2 * i);
        let slack = [x - din[row], -x - din[row + 1]];
        if (0..2).any(|side| slack[side] < -tol * (norms[i] + din[row + side].abs())) {
            k.push(i);
            added = true;
        }
    }
    for &i in &k[..nk] {
        in_k[i] = false;
    }
    added
}

/// Keeps in `k` the limits whose rows (`cr + 2j`, `cr + 2j + 1` of the solved QP) are active:
/// the next cycle starts from them.
fn keep_binding_limits(k: &mut Vec<usize>, nk: usize, cr: usize, active: &[usize]) {
    let mut keep = 0;
    for j in 0..nk {
        let (up, lo) = (cr + 2 * j, cr + 2 * j + 1);
        if active.binary_search(&up).is_ok() || active.binary_search(&lo).is_ok() {
            k[keep] = k[j];
            keep += 1;
        }
    }
    k.truncate(keep);
}

/// `out ← β out + α [J_e; J_v]ᵀ ξ`: the generalized force that `ξ = [f_e; Δf_v]` stands for,
/// level by level.
fn map_transpose_product(
    je: &DMatrix<f64>,
    level_col: &[usize],
    levels: &[LevelState],
    xi: &DVector<f64>,
    alpha: f64,
    beta: f64,
    out: &mut DVector<f64>,
) {
    out.gemv_tr(alpha, je, &xi.rows(0, je.nrows()), beta);
    for (lvl, &c) in levels.iter().zip(level_col) {
        out.gemv_tr(alpha, &lvl.jac, &xi.rows(c, lvl.jac.nrows()), 1.0);
    }
}

/// The lower Cholesky factor of the leading `n × n` block of `g` into `l`; `false` when a
/// pivot is not above `1e-12` of the largest diagonal entry (the block is singular, or too
/// near it for the elimination to be trusted).
fn cholesky_lower(g: &DMatrix<f64>, n: usize, l: &mut DMatrix<f64>) -> bool {
    let scale = (0..n).fold(0.0f64, |m, i| m.max(g[(i, i)]));
    for j in 0..n {
        let mut d = g[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        // Also false for a NaN pivot.
        if d.is_nan() || d <= 1e-12 * scale {
            return false;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in j + 1..n {
            let mut x = g[(i, j)];
            for k in 0..j {
                x -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = x / d;
        }
    }
    true
}

/// `x ← L⁻¹ x` for the lower triangular leading `n × n` block of `l`.
fn forward_substitute(l: &DMatrix<f64>, n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut v = x[i];
        for k in 0..i {
            v -= l[(i, k)] * x[k];
        }
        x[i] = v / l[(i, i)];
    }
}

/// `x ← L⁻ᵀ x` for the lower triangular leading `n × n` block of `l`.
fn backward_substitute(l: &DMatrix<f64>, n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let mut v = x[i];
        for k in i + 1..n {
            v -= l[(k, i)] * x[k];
        }
        x[i] = v / l[(i, i)];
    }
}

#[derive(Clone, Debug)]
pub(crate) struct RealForce {
    ne: usize,
    nd: usize,
    unact: Vec<usize>,
    contact_col: Vec<usize>,
    contact_dim: Vec<usize>,
    contact_rot: Vec<Matrix3<f64>>,
    /// The DOFs that move each contact's body, ascending: the only non-zero columns of its
    /// rows of `J_e`.
    contact_support: Vec<Vec<usize>>,
    je: DMatrix<f64>,
    limited: Vec<(usize, f64)>,
    /// Euclidean norm of each limited DOF's torque row (both sides), this cycle: its `f_e`
    /// part, and the whole row (filled only when the second QP runs).
    lim_norm0: Vec<f64>,
    lim_norm: Vec<f64>,
    /// The first QP's generated limits `K₀` (indices into `limited`), its rows and solver.
    k0: Vec<usize>,
    cin0: DMatrix<f64>,
    din0: DVector<f64>,
    qp0: DenseQp,
    level_col: Vec<usize>,
    weights: Vec<f64>,
    /// Scratch flags, one per limited DOF (all false between uses).
    in_k: Vec<bool>,
    /// `1 / weights`, for `W_d⁻¹ M`.
    inv_weights: Vec<f64>,
    contact_rows: usize,
    g: DMatrix<f64>,
    a: DVector<f64>,
    ceq: DMatrix<f64>,
    deq: DVector<f64>,
    cin: DMatrix<f64>,
    din: DVector<f64>,
    xi: DVector<f64>,
    qp: DenseQp,
    /// The reduced second QP (module documentation).
    red: Reduced,
}

/// Workspace of the reduced second QP (module documentation), sized for `K` = every limited
/// DOF.
#[derive(Clone, Debug)]
struct Reduced {
    /// `K`: indices into `RealForce::limited` whose limits the reduced QP carries.
    k: Vec<usize>,
    /// Columns `m_t` of `M = J_v[:, U ∪ K]` (task rows × |T|), and `W_d⁻¹ m_t`.
    m: DMatrix<f64>,
    wm: DMatrix<f64>,
    /// `G_y = Mᵀ W_d⁻¹ M` over `U ∪ K`.
    gy: DMatrix<f64>,
    /// `L`, the Cholesky factor of `G_UU` (lower, `|U| × |U|`), and with it `C = L⁻¹ A`
    /// (`A = J_e[:, U]ᵀ`), `c = L⁻¹ d` and the columns `E = L⁻¹ G_UK`.
    l: DMatrix<f64>,
    c_mat: DMatrix<f64>,
    c_vec: DVector<f64>,
    e_mat: DMatrix<f64>,
    /// The QP on `[f_e; y_K]`: `G`, `a`, its rows and bounds.
    g: DMatrix<f64>,
    a: DVector<f64>,
    cin: DMatrix<f64>,
    din: DVector<f64>,
    /// `y = [y_U; y_K]`.
    y: DVector<f64>,
    /// `[J_e; J_v]ᵀ ξ` (nv), what the answer takes off the virtual generalized force.
    adj: DVector<f64>,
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
        // Q₂ is positive definite: keep the solver's regularization below its weights' spread
        // (Settings::qp).
        let (wmin, wmax) = weights
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &w| {
                (lo.min(w), hi.max(w))
            });
        let mut qp_settings = settings.qp;
        if wmax > 0.0 {
            qp_settings.regularization = qp_settings.regularization.min(0.5 * wmin / wmax);
        }
        let qp = DenseQp::with_settings(n, nu, m_in, qp_settings)?;
        let g_diag = weights.clone();
        let nt = nu + limited.len();
        let nl = limited.len();
        let red = Reduced {
            k: Vec::with_capacity(nl),
            m: DMatrix::zeros(nd, nt),
            wm: DMatrix::zeros(nd, nt),
            gy: DMatrix::zeros(nt, nt),
            l: DMatrix::zeros(nu, nu),
            c_mat: DMatrix::zeros(nu, ne),
            c_vec: DVector::zeros(nu),
            e_mat: DMatrix::zeros(nu, nl),
            g: DMatrix::zeros(ne + nl, ne + nl),
            a: DVector::zeros(ne + nl),
            cin: DMatrix::zeros(m_in, ne + nl),
            din: DVector::zeros(m_in),
            y: DVector::zeros(nt),
            adj: DVector::zeros(nv),
            qp: DenseQp::with_settings(ne + nl, 0, m_in, qp_settings)?,
        };
        Ok(RealForce {
            ne,
            nd,
            contact_col,
            contact_dim,
            contact_rot: vec![Matrix3::identity(); contacts.len()],
            contact_support: contacts
                .iter()
                .map(|c| crate::opspace::body_support(model, c.body))
                .collect(),
            je: DMatrix::zeros(ne, nv),
            unact,
            in_k: vec![false; limited.len()],
            lim_norm0: vec![0.0; limited.len()],
            lim_norm: vec![0.0; limited.len()],
            k0: Vec::with_capacity(limited.len()),
            cin0: DMatrix::zeros(m_in, ne),
            din0: DVector::zeros(m_in),
            qp0: DenseQp::with_settings(ne, nu, m_in, qp_settings)?,
            limited,
            level_col,
            inv_weights: weights.iter().map(|w| 1.0 / w).collect(),
            weights,
            contact_rows,
            g: DMatrix::from_diagonal(&DVector::from_column_slice(&g_diag)),
            a: DVector::zeros(n),
            ceq: DMatrix::zeros(nu, n),
            deq: DVector::zeros(nu),
            cin,
            din,
            xi: DVector::zeros(n),
            qp,
            red,
        })
    }

    /// The contact's Jacobian in its own frame (rows of `f_e`), from the current kinematics.
    pub(crate) fn contact_jacobian(&mut self, data: &Data, c: usize, contact: &ContactState) {
        // gid-rbd's `body_point_jacobian` in the contact's frame, column by column on the
        // contact body's support only (by the same operations): `J_e`'s other columns are zero
        // from the build and nothing writes them.
        let o_m_f = data.o_m_i[contact.body].compose(&contact.placement);
        self.contact_rot[c] = data.o_m_i[contact.body].rot * contact.placement.rot;
        let (col, dim) = (self.contact_col[c], self.contact_dim[c]);
        let first = 6 - dim; // a point contact takes the linear rows only
        for &k in &self.contact_support[c] {
            let x = joint_column_in(data, k, &o_m_f, ReferenceFrame::Local);
            for r in 0..dim {
                self.je[(col + r, k)] = x.get(first + r);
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
        for r in 0..self.unact.len() {
            let u = self.unact[r];
            let ceq = &mut self.ceq;
            map_row(&self.je, &self.level_col, levels, u, |var, x| {
                ceq[(r, var)] = x
            });
            self.deq[r] = tau_v[u];
        }
        // The torque rows' f_e part and bounds; their Δf_v part only if the second QP runs.
        let mut row = self.contact_rows;
        for idx in 0..self.limited.len() {
            let (k, e) = self.limited[idx];
            let mut sq = 0.0;
            for var in 0..ne {
                let x = self.je[(var, k)];
                self.cin[(row, var)] = x;
                self.cin[(row + 1, var)] = -x;
                sq += x * x;
            }
            self.lim_norm0[idx] = sq.sqrt();
            self.din[row] = tau_v[k] - e;
            self.din[row + 1] = -e - tau_v[k];
            row += 2;
        }
        if let Some(w1) = settings.residual_weight {
            // ½ w₁ ‖C ξ − d‖²: G = Q₂ + w₁ CᵀC, a = −w₁ Cᵀ d (with the hard equality G = Q₂
            // and a = 0, as built).
            self.g.fill(0.0);
            for i in 0..n {
                self.g[(i, i)] = self.weights[i];
            }
            self.g.gemm_tr(w1, &self.ceq, &self.ceq, 1.0);
            self.a.gemv_tr(-w1, &self.ceq, &self.deq, 0.0);
        }

        let mut iterations = 0;
        let mut method = RealForceMethod::Qp;
        let mut reduced = false;
        let mut status = QpStatus::Infeasible;
        let hard = settings.residual_weight.is_none();
        for (stage, m) in [(0, ne), (1, n)] {
            if stage == 1 && (nd == 0 || status == QpStatus::Solved || !settings.allow_adjustment) {
                break;
            }
            if stage == 1 && hard && settings.reduced_qp && ne > 0 && !self.unact.is_empty() {
                self.adjustment_columns(levels, false);
                if let Some(it) = self.solve_reduced(settings, levels) {
                    iterations += it;
                    status = QpStatus::Solved;
                    method = RealForceMethod::QpAdjusted;
                    reduced = true;
                    break;
                }
            }
            if stage == 1 {
                self.adjustment_columns(levels, true);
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
            if stage == 0 && settings.reduced_qp {
                let (st, it) = self.solve_contacts_only(settings);
                status = st;
                iterations += it;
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
                        if stage == 1 {
                            method = RealForceMethod::QpAdjusted;
                        }
                    }
                }
                Err(_) => status = QpStatus::NumericalError,
            }
        }
        let rep = &mut out.report.real_force;
        rep.qp_status = Some(status);
        rep.qp_iterations = iterations;
        rep.method = method;
        rep.reduced = reduced;
        match status {
            QpStatus::Solved => {}
            QpStatus::Infeasible => return Err(SafeReason::Infeasible),
            s => return Err(SafeReason::QpFailed(s)),
        }
        // τ_a = τ_v − J_eᵀ f_e − Σ J_lᵀ Δf_v,l.
        tau_out.copy_from(tau_v);
        map_transpose_product(
            &self.je,
            &self.level_col,
            levels,
            &self.xi,
            -1.0,
            1.0,
            tau_out,
        );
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

    /// Each torque row's whole norm (its `f_e` part and `J_v[:, k]`), and with `write` the
    /// `Δf_v` part into `cin` (the whole QP's rows; the reduced QP reads `J_v` directly).
    fn adjustment_columns(&mut self, levels: &[LevelState], write: bool) {
        let mut row = self.contact_rows;
        for idx in 0..self.limited.len() {
            let k = self.limited[idx].0;
            let (cin, mut sq) = (&mut self.cin, self.lim_norm0[idx].powi(2));
            for (lvl, &c) in levels.iter().zip(&self.level_col) {
                for (r, &x) in lvl.jac.column(k).iter().enumerate() {
                    if write {
                        cin[(row, c + r)] = x;
                        cin[(row + 1, c + r)] = -x;
                    }
                    sq += x * x;
                }
            }
            self.lim_norm[idx] = sq.sqrt();
            row += 2;
        }
    }

    /// The first QP, on `f_e` alone (`Δf_v = 0`), with the torque limits generated as the
    /// second QP's are (module documentation): the contact rows and the limits of `K₀` (those
    /// that bound last cycle), then any limit the answer breaks, until it keeps them all. The
    /// optimum of a relaxation that is feasible for every row is the optimum; an infeasible
    /// relaxation proves the whole infeasible. On `Solved` writes `xi` (`Δf_v = 0`).
    fn solve_contacts_only(&mut self, settings: &Settings) -> (QpStatus, usize) {
        let ne = self.ne;
        let nlim = self.limited.len();
        let cr = self.contact_rows;
        let tol = settings.qp.tolerance;
        let hard = settings.residual_weight.is_none();
        let nu = self.unact.len();
        for r in 0..cr {
            for c in 0..ne {
                self.cin0[(r, c)] = self.cin[(r, c)];
            }
            self.din0[r] = self.din[r];
        }
        let mut iterations = 0;
        for _round in 0..=nlim {
            let nk = self.k0.len();
            for (j, &i) in self.k0.iter().enumerate() {
                for side in 0..2 {
                    let (src, dst) = (cr + 2 * i + side, cr + 2 * j + side);
                    for c in 0..ne {
                        self.cin0[(dst, c)] = self.cin[(src, c)];
                    }
                    self.din0[dst] = self.din[src];
                }
            }
            let rows = cr + 2 * nk;
            let mut problem = QpProblem::new(self.g.view((0, 0), (ne, ne)), self.a.rows(0, ne));
            if rows > 0 {
                problem = problem
                    .with_inequalities(self.cin0.view((0, 0), (rows, ne)), self.din0.rows(0, rows));
            }
            if hard && nu > 0 {
                problem = problem.with_equalities(self.ceq.view((0, 0), (nu, ne)), &self.deq);
            }
            let sol = match self.qp0.solve(&problem) {
                Ok(sol) => sol,
                Err(_) => return (QpStatus::NumericalError, iterations),
            };
            iterations += sol.iterations;
            if sol.status != QpStatus::Solved {
                return (sol.status, iterations);
            }
            self.xi.fill(0.0);
            self.xi.rows_mut(0, ne).copy_from(&sol.x);
            let (cin, xi) = (&self.cin, &self.xi);
            let added = add_broken_limits(
                &mut self.k0,
                nk,
                &mut self.in_k,
                &self.din,
                cr,
                &self.lim_norm0,
                tol,
                |i| (0..ne).map(|c| cin[(cr + 2 * i, c)] * xi[c]).sum(),
            );
            if !added {
                keep_binding_limits(&mut self.k0, nk, cr, sol.active_inequalities);
                return (QpStatus::Solved, iterations);
            }
        }
        (QpStatus::MaxIterations, iterations)
    }

    /// The second QP on `[f_e; y_K]` (module documentation), from `ceq`, `deq`, `cin`, `din`
    /// and `weights` as [`solve`](Self::solve) filled them. On success writes
    /// `ξ = [f_e; Δf_v]` into `xi`, keeps the binding limits as the next cycle's `K`, and
    /// returns the active-set changes; `None` when the whole QP must be solved instead.
    fn solve_reduced(&mut self, settings: &Settings, levels: &[LevelState]) -> Option<usize> {
        let (ne, nd, nu) = (self.ne, self.nd, self.unact.len());
        let nlim = self.limited.len();
        let cr = self.contact_rows;
        let tol = settings.qp.tolerance;
        let red = &mut self.red;
        // Columns of M, entries of G_y and columns of E already computed this cycle: K only
        // grows within it.
        let mut done = 0;
        let mut iterations = 0;
        for _round in 0..=nlim {
            let nk = red.k.len();
            let nt = nu + nk;
            let n = ne + nk;
            // M's new columns m_t = J_v[:, dof_t], and W_d⁻¹ m_t.
            for t in done..nt {
                let dof = if t < nu {
                    self.unact[t]
                } else {
                    self.limited[red.k[t - nu]].0
                };
                for (lvl, &c) in levels.iter().zip(&self.level_col) {
                    for (r, &x) in lvl.jac.column(dof).iter().enumerate() {
                        let v = c - ne + r;
                        red.m[(v, t)] = x;
                        red.wm[(v, t)] = x * self.inv_weights[c + r];
                    }
                }
            }
            // G_y's new entries, each computed once (so exactly symmetric).
            for t in done..nt {
                for s_ in 0..=t {
                    let x = red.m.column(s_).dot(&red.wm.column(t));
                    red.gy[(s_, t)] = x;
                    red.gy[(t, s_)] = x;
                }
            }
            if done == 0 {
                // G_UU = L Lᵀ; C = L⁻¹ A, c = L⁻¹ d; G's f_e block W_e + CᵀC, a = −Cᵀ c.
                if !cholesky_lower(&red.gy, nu, &mut red.l) {
                    return None;
                }
                for i in 0..ne {
                    for r in 0..nu {
                        red.c_mat[(r, i)] = self.ceq[(r, i)];
                    }
                    forward_substitute(&red.l, nu, red.c_mat.column_mut(i).as_mut_slice());
                }
                red.c_vec.copy_from(&self.deq.rows(0, nu));
                forward_substitute(&red.l, nu, red.c_vec.as_mut_slice());
                for i in 0..ne {
                    for j in 0..=i {
                        let mut x = red.c_mat.column(i).dot(&red.c_mat.column(j));
                        if i == j {
                            x += self.weights[i];
                        }
                        red.g[(i, j)] = x;
                        red.g[(j, i)] = x;
                    }
                    red.a[i] = -red.c_mat.column(i).dot(&red.c_vec);
                }
            }
            // E's new columns, E_j = L⁻¹ G_U,k.
            for t in done.max(nu)..nt {
                let j = t - nu;
                for r in 0..nu {
                    red.e_mat[(r, j)] = red.gy[(r, t)];
                }
                forward_substitute(&red.l, nu, red.e_mat.column_mut(j).as_mut_slice());
            }
            // G's y_K block, the Schur complement S_K = G_KK − EᵀE (no f_e–y_K coupling): the
            // rows and columns of K's new DOFs (the others are unchanged since last round).
            for j in done.max(nu) - nu..nk {
                for i in 0..ne {
                    red.g[(i, ne + j)] = 0.0;
                    red.g[(ne + j, i)] = 0.0;
                }
                for l in 0..=j {
                    let x =
                        red.gy[(nu + j, nu + l)] - red.e_mat.column(j).dot(&red.e_mat.column(l));
                    red.g[(ne + j, ne + l)] = x;
                    red.g[(ne + l, ne + j)] = x;
                }
                red.a[ne + j] = 0.0;
            }
            if done == 0 {
                // The contact rows, on f_e only (zero on every y_K column).
                for r in 0..cr {
                    for c in 0..ne {
                        red.cin[(r, c)] = self.cin[(r, c)];
                    }
                    for j in 0..nlim {
                        red.cin[(r, ne + j)] = 0.0;
                    }
                    red.din[r] = self.din[r];
                }
            }
            done = nt;
            // Both limits of each DOF in K. With y_U eliminated, DOF k's torque is
            // (A_k − E_kᵀ C) f_e + S_K[k, :] y_K + E_kᵀ c; the stored rows are ±A_k.
            for (j, &i) in red.k.iter().enumerate() {
                let ej = red.e_mat.column(j);
                let offset = ej.dot(&red.c_vec);
                let (up, lo) = (cr + 2 * j, cr + 2 * j + 1);
                for c in 0..ne {
                    let coupled = ej.dot(&red.c_mat.column(c));
                    red.cin[(up, c)] = self.cin[(cr + 2 * i, c)] - coupled;
                    red.cin[(lo, c)] = self.cin[(cr + 2 * i + 1, c)] + coupled;
                }
                for l in 0..nk {
                    let x = red.g[(ne + j, ne + l)];
                    red.cin[(up, ne + l)] = x;
                    red.cin[(lo, ne + l)] = -x;
                }
                red.din[up] = self.din[cr + 2 * i] - offset;
                red.din[lo] = self.din[cr + 2 * i + 1] + offset;
            }
            let rows = cr + 2 * nk;
            let mut problem = QpProblem::new(red.g.view((0, 0), (n, n)), red.a.rows(0, n));
            if rows > 0 {
                problem = problem
                    .with_inequalities(red.cin.view((0, 0), (rows, n)), red.din.rows(0, rows));
            }
            let sol = match red.qp.solve(&problem) {
                // A regularized answer is another problem's: leave it to the whole QP.
                Ok(sol) if sol.status == QpStatus::Solved && sol.regularization == 0.0 => sol,
                _ => return None,
            };
            iterations += sol.iterations;
            // y_K from the answer, y_U = L⁻ᵀ (c − C f_e − E y_K); ξ = [f_e; W_d⁻¹ M y].
            let (fe, yk) = (sol.x.rows(0, ne), sol.x.rows(ne, nk));
            self.xi.rows_mut(0, ne).copy_from(&fe);
            let mut yu = red.y.rows_mut(0, nu);
            yu.copy_from(&red.c_vec);
            yu.gemv(-1.0, &red.c_mat, &fe, 1.0);
            yu.gemv(-1.0, &red.e_mat.columns(0, nk), &yk, 1.0);
            backward_substitute(&red.l, nu, red.y.rows_mut(0, nu).as_mut_slice());
            red.y.rows_mut(nu, nk).copy_from(&yk);
            self.xi
                .rows_mut(ne, nd)
                .gemv(1.0, &red.wm.columns(0, nt), &red.y.rows(0, nt), 0.0);
            map_transpose_product(
                &self.je,
                &self.level_col,
                levels,
                &self.xi,
                1.0,
                0.0,
                &mut red.adj,
            );
            // Every limit outside K, with the solver's own feasibility test
            // (QpSettings::tolerance); a broken one joins K.
            let (adj, limited) = (&red.adj, &self.limited);
            let added = add_broken_limits(
                &mut red.k,
                nk,
                &mut self.in_k,
                &self.din,
                cr,
                &self.lim_norm,
                tol,
                |i| adj[limited[i].0],
            );
            if !added {
                keep_binding_limits(&mut red.k, nk, cr, sol.active_inequalities);
                return Some(iterations);
            }
        }
        None
    }
}
