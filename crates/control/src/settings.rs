//! The controller's settings: the lowest-priority compensation, the singular-row tolerances,
//! the LCP and QP settings and the real-force weights, and their validation at build.

use gid_solve::{LcpSettings, QpSettings};

use crate::error::ConfigError;

/// What the lowest priority applies before any level (paper III-A: Newton-Euler at the lowest).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Compensation {
    /// Nothing: `τ₀ = 0`.
    None,
    /// Gravity only: `τ₀ = g(q)`.
    Gravity,
    /// Gravity, Coriolis and centrifugal forces of the rigid bodies, `τ₀ = RNEA(q, q̇, 0)`
    /// without the assigned viscosity: the joints keep the damping `ν_a q̇` of eq. 11 that the
    /// IJUs were given (the passivity the paper relies on). The default.
    #[default]
    GravityCoriolis,
    /// `τ₀ = b(q, q̇)` including the assigned viscosity: `q̈ = 0` exactly with no task.
    Full,
}

/// Settings of a [`Controller`](crate::Controller); [`Default`] gives values suited to the robot at 1 kHz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The lowest-priority compensation.
    pub compensation: Compensation,
    /// A row of a level whose part independent of the level's other rows (the pivot of a
    /// diagonally pivoted Cholesky factorization of the row-scaled `Λ⁻¹`) is at or below this
    /// fraction of its own norm is treated as dependent: its force is held at zero and it
    /// yields (see [`Controller`](crate::Controller)). Default `1e-8`.
    pub singular_tolerance: f64,
    /// A row whose `Λ⁻¹_ii` is at or below this fraction of the level's largest diagonal entry
    /// moves (almost) nothing: an acceleration along it would take an unbounded force, so it
    /// is treated as dependent too. Default `1e-6`.
    pub weak_row_tolerance: f64,
    /// Settings of every level's LCP.
    pub lcp: LcpSettings,
    /// Solve every level by its box LCP. When `false` (default), each level is first solved
    /// directly with the Cholesky factors already computed for the dependent-row test; if that
    /// force lies within every bound it is exactly the LCP's solution (every variable free,
    /// `w = 0`: eq. 2 holds), else the box LCP is solved. Same answer, a fraction of the cost
    /// when no bound binds.
    pub always_lcp: bool,
    /// Settings of the real-force QP. Its `G` is positive definite by construction (`Q₂` is
    /// diagonal and positive), so the regularization meant for a semidefinite `G` must not fire
    /// on the spread of the weights (`1e-3 … 1e6` by default, whose ratio is at the default
    /// threshold): the real-force solvers use `min(regularization, ½ w_min / w_max)` over the
    /// weights of `Q₂`.
    pub qp: QpSettings,
    /// Weight of the contact forces `f_e` in `Q₂` of eq. 6 (minimum-norm distribution).
    /// Default `1e-3`.
    pub contact_weight: f64,
    /// Weight of the adjustments `Δf_v` of the lowest level in `Q₂`; level `k` (0-based from
    /// the lowest) gets `adjustment_weight · level_weight_ratio^k`, so higher levels yield
    /// last. Defaults `1` and `1e3`.
    pub adjustment_weight: f64,
    /// See [`adjustment_weight`](Self::adjustment_weight).
    pub level_weight_ratio: f64,
    /// Allow the virtual-force adjustments `Δf_v` of eq. 5 when the contacts alone cannot
    /// realize the virtual forces. Default `true`. With `false` that case is reported
    /// infeasible (the object GID of grasping uses this: its task spans all 6 DOFs, so an
    /// adjustment could cancel even its weight).
    pub allow_adjustment: bool,
    /// `Q₁` of eq. 6: `None` (default) makes the upper row of eq. 5 a hard equality
    /// (`ε = 0`, infeasibility reported); `Some(w)` the paper's soft form with weight `w`.
    pub residual_weight: Option<f64>,
    /// Put the joint torque limits into the real-force QP as inequalities (when a QP is
    /// solved). The final clamp runs in every case. Default `true`.
    pub torque_limits_in_qp: bool,
    /// Solve the real-force QPs on the rows and variables their optimum can use
    /// (`realforce` module documentation: the same optimum, a fraction of the cost): the
    /// first QP with the torque limits that bind only (generated until its answer keeps every
    /// limit), and, with the equality of eq. 5 hard, the adjusting one on `f_e` and the span
    /// its optimality conditions give `Δf_v`, the whole QP only where that fails. `false`
    /// solves both with every row and variable. Default `true`.
    pub reduced_qp: bool,
    /// Damping of the safe output: `τ = g(q) − d ⊙ q̇` with `d_k = rate · H_kk(neutral)`
    /// [1/s]. Default `10`.
    pub safe_damping_rate: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            compensation: Compensation::GravityCoriolis,
            singular_tolerance: 1e-8,
            weak_row_tolerance: 1e-6,
            lcp: LcpSettings::default(),
            always_lcp: false,
            qp: QpSettings::default(),
            contact_weight: 1e-3,
            adjustment_weight: 1.0,
            level_weight_ratio: 1e3,
            allow_adjustment: true,
            residual_weight: None,
            torque_limits_in_qp: true,
            reduced_qp: true,
            safe_damping_rate: 10.0,
        }
    }
}

/// Checks the settings at build.
pub(crate) fn validate_settings(s: &Settings) -> Result<(), ConfigError> {
    let pos = |x: f64| x.is_finite() && x > 0.0;
    if !(pos(s.weak_row_tolerance) && s.weak_row_tolerance < 1.0) {
        return Err(ConfigError::invalid(
            "settings",
            "weak_row_tolerance must be in (0, 1)",
        ));
    }
    if !(pos(s.singular_tolerance) && s.singular_tolerance < 1.0) {
        return Err(ConfigError::invalid(
            "settings",
            "singular_tolerance must be in (0, 1)",
        ));
    }
    if !(pos(s.contact_weight) && pos(s.adjustment_weight) && pos(s.level_weight_ratio)) {
        return Err(ConfigError::invalid(
            "settings",
            "contact_weight, adjustment_weight and level_weight_ratio must be positive",
        ));
    }
    if let Some(w) = s.residual_weight {
        if !pos(w) {
            return Err(ConfigError::invalid(
                "settings",
                "residual_weight must be positive",
            ));
        }
    }
    if !(s.safe_damping_rate.is_finite() && s.safe_damping_rate >= 0.0) {
        return Err(ConfigError::invalid(
            "settings",
            "safe_damping_rate must be non-negative",
        ));
    }
    s.lcp.validate()?;
    s.qp.validate()?;
    Ok(())
}
