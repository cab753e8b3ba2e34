//! What one control cycle returns: joint torques, wheel torques, contact wrenches and a report.

use gid_rbd::Force;
use gid_solve::{ActiveBound, LcpStatus, QpStatus};
use nalgebra::DVector;

/// Why a cycle fell back to the safe output (gravity compensation and joint damping only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SafeReason {
    /// The sensed state had the wrong size or a non-finite entry.
    InvalidState,
    /// The mass matrix was not positive definite (a massless subtree without armature).
    SingularMassMatrix,
    /// The real-force QP (eq. 5-6) has no solution under the contact inequalities, even with
    /// virtual-force adjustments `Δf_v`.
    Infeasible,
    /// The real-force QP stopped without a solution (iteration limit, numerical trouble).
    QpFailed(QpStatus),
    /// A computed torque was not finite (badly scaled targets or gains).
    NonFinite,
}

/// The overall outcome of a cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Every level and the real-force stage solved (torques may still be saturated: see
    /// [`Report::saturations`]).
    Ok,
    /// Output computed, but some level's LCP ended without an exact solution (iteration limit,
    /// non-convex data): see [`Report::levels`].
    Degraded,
    /// The output is the safe one: gravity compensation and joint damping only.
    Safe(SafeReason),
}

/// One level's LCP (eq. 2).
#[derive(Clone, Debug)]
pub struct LevelReport {
    /// The level's priority number.
    pub level: i32,
    /// Rows stacked in the level.
    pub rows: usize,
    /// The LCP's outcome.
    pub status: LcpStatus,
    /// Linear solves it took.
    pub iterations: usize,
    /// Rows found linearly dependent on others of the level (singular `Λ⁻¹`): their virtual
    /// force is held at zero and they yield.
    pub dependent_rows: usize,
    /// Rows whose force sits on a finite bound `L` or `U` (eq. 3 binding).
    pub bound_rows: usize,
    /// Largest `|w_i|` (achieved minus target acceleration, eq. 2) over rows with a motion
    /// objective, in the model: non-zero on bound, dependent and conflicting rows.
    pub max_residual: f64,
    /// Where each row's force sits (`Fixed` for dependent and force-only rows).
    pub active: Vec<ActiveBound>,
    /// Wall time of the level \[ns\] (Jacobian stacking excluded).
    pub time_ns: u64,
}

/// How the virtual forces became real ones (eq. 5-7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RealForceMethod {
    /// Eq. 7: fully actuated and no contacts, `τ_a = J_vaᵀ f_v`.
    Direct,
    /// The QP of eq. 5-6 with `Δf_v = 0` (the contacts alone realize the virtual forces).
    Qp,
    /// The QP of eq. 5-6 with virtual-force adjustments `Δf_v` (the contacts alone could not).
    QpAdjusted,
}

/// The real-force stage.
#[derive(Clone, Copy, Debug)]
pub struct RealForceReport {
    /// Which path was taken.
    pub method: RealForceMethod,
    /// The QP's last status, when one was solved.
    pub qp_status: Option<QpStatus>,
    /// Active-set changes of the QP(s).
    pub qp_iterations: usize,
    /// The adjusting QP was solved on `f_e` alone, `Δf_v` in closed form
    /// ([`Settings::reduced_qp`](crate::Settings::reduced_qp)); `false` when the whole QP was
    /// solved or none was.
    pub reduced: bool,
    /// `‖Δf_v‖` (0 unless adjusted).
    pub adjustment_norm: f64,
    /// `‖ε‖`, the unmet part of the upper row of eq. 5 (0 to round-off with the hard equality).
    pub residual_norm: f64,
}

/// A torque limit that the output was clamped to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation {
    /// The DOF (index in `v`); for wheels, [`Saturation::LEFT_WHEEL`] / [`Saturation::RIGHT_WHEEL`].
    pub dof: usize,
    /// The torque GID asked for [N m or N].
    pub requested: f64,
    /// The torque output.
    pub applied: f64,
}

impl Saturation {
    /// `dof` of the left wheel.
    pub const LEFT_WHEEL: usize = usize::MAX - 1;
    /// `dof` of the right wheel.
    pub const RIGHT_WHEEL: usize = usize::MAX;
}

/// Wall times of the cycle's stages \[ns\], measured with `Instant` (about 20 ns each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Timings {
    /// Kinematics, Jacobians, `J̇q̇` and task errors.
    pub kinematics_ns: u64,
    /// CRBA, the `Lᵀ D L` factorization, nonlinear effects and the compensation `τ₀`.
    pub dynamics_ns: u64,
    /// All levels (each also in [`LevelReport::time_ns`]).
    pub levels_ns: u64,
    /// Real-force stage (QP or eq. 7), limits and wheels.
    pub real_force_ns: u64,
    /// The whole call.
    pub total_ns: u64,
}

/// The report of a cycle.
#[derive(Clone, Debug)]
pub struct Report {
    /// Overall outcome.
    pub status: Status,
    /// One entry per level, lowest first.
    pub levels: Vec<LevelReport>,
    /// The real-force stage.
    pub real_force: RealForceReport,
    /// Torques clamped to their limits this cycle (never silent).
    pub saturations: Vec<Saturation>,
    /// Stage timings.
    pub timings: Timings,
}

/// The controller's output for one cycle.
#[derive(Clone, Debug)]
pub struct Output {
    /// Joint forces, one per DOF of `v` (nv): for the wheel-equivalent base joint its
    /// `(m_z, f_x)`; zero on unactuated DOFs (a free floating base).
    pub tau: DVector<f64>,
    /// The virtual generalized force `τ_v = τ₀ + Σ_l J_lᵀ f_v,l` the levels asked for, before
    /// the real-force transformation and the limits (zero in the safe output).
    pub virtual_tau: DVector<f64>,
    /// Wheel torques `[τ_L, τ_R]` by eq. 9, when the controller has a wheel map.
    pub wheel_torques: Option<[f64; 2]>,
    /// Contact wrenches `f_e` exerted on the model at each contact, in the contact frame
    /// (`[M; F]` about the contact point; a point contact has `M = 0`).
    pub contact_wrenches: Vec<Force>,
    /// The same wrenches in world axes, about the contact point.
    pub contact_wrenches_world: Vec<Force>,
    /// The report.
    pub report: Report,
}
