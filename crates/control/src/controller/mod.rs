//! The GID controller: tasks stacked by priority level, one box LCP per level (eq. 1-4), the
//! real-force transformation (eq. 5-7) and the wheel map (eq. 9), in one allocation-free call.
//!
//! This module holds the [`Controller`] itself, its read-only accessors, the cycle
//! ([`Controller::compute`]: the stages in order) and the safe output. The stages live in
//! submodules: [`builder`] (validation, resolution, buffers), [`kinematics`] (each level's
//! stacked `J`, `J̇q̇`, errors and velocities), [`objective`] (eq. 3-4: bounds and target
//! accelerations), [`level`] (eq. 1-2: `Λ⁻¹`, `c`, dependent rows, the box LCP) and [`targets`]
//! (the setters used between cycles).

use std::time::Instant;

use gid_rbd::{
    check_state, crba_from_kinematics, factorize_mass_matrix, gravity, Data, Force, Model,
};
use nalgebra::DVector;

use crate::contact::Contact;
use crate::error::CycleError;
use crate::realforce::RealForce;
use crate::report::{Output, RealForceMethod, RealForceReport, SafeReason, Saturation, Status};
use crate::state::{ContactState, LevelState, TaskState};
use crate::task::TaskId;
use crate::wheels::WheelConfig;

mod builder;
mod dynamics;
mod joint_level;
mod kinematics;
mod level;
mod objective;
mod targets;

pub use crate::settings::{Compensation, Settings};
pub use builder::ControllerBuilder;
pub(crate) use joint_level::JointLevel;
pub(crate) use kinematics::joint_column_in;
pub use kinematics::log3;

/// A whole-body controller by Generalized Inverse Dynamics (paper III).
///
/// Each [`compute`](Self::compute) call, given the sensed `q, q̇`:
/// 1. kinematics and dynamics of the controller's model: `H` with the assigned inertias on its
///    diagonal, `b` with the assigned viscosities, each task's `J`, `J̇q̇`, error and velocity;
/// 2. the lowest priority: `τ = τ₀` ([`Compensation`], Newton-Euler);
/// 3. each level from the lowest: the level's rows stacked into one operational space,
///    `Λ⁻¹ = J H⁻¹ Jᵀ`, `c = J H⁻¹ (τ − b) + J̇q̇` with `τ` everything chosen so far (lower
///    levels' forces act as known forces), the motion objectives as target accelerations, the
///    box LCP of eq. 2 for `f_v` within the bounds of eq. 3, then the force objectives added to
///    `f_v`, and `τ += Jᵀ f_v`;
/// 4. the real forces: eq. 7 (`τ_a = τ`) when fully actuated without contacts, else the QP of
///    eq. 5-6;
/// 5. torque limits (clamp, reported as saturation) and the wheel torques of eq. 9.
///
/// **Singular `Λ⁻¹`.** Rows of one level that are linearly dependent (a 6D task on a point
/// with fewer than 6 DOFs, two tasks asking the same thing) make `Λ⁻¹` singular. Before the LCP,
/// the level's `Λ⁻¹`, scaled to a unit diagonal, is factorized by Cholesky with diagonal
/// pivoting (best-conditioned rows first); rows whose remaining pivot is at or below
/// [`Settings::singular_tolerance`] are dependent on the rows kept, and rows whose own
/// `Λ⁻¹_ii` is negligible ([`Settings::weak_row_tolerance`]: an apparent mass so large that any
/// acceleration would take an unbounded force) are set aside the same way. Their force is fixed at zero
/// (`L = U = 0`), so the LCP's free block is regular; a consistent dependent row is met anyway
/// through the others, a conflicting one yields (its `w ≠ 0` in the report). The LCP's own
/// Tikhonov fallback stays as a last resort.
///
/// **Joint-space levels.** A level whose rows are all joint-space rows on distinct DOFs, with
/// no finite force bound, is solved as `f = Λ (ẍ − c)` with `Λ = H` or its Schur complement over
/// the other DOFs, without forming `Λ⁻¹` (submodule `joint_level`), whenever the diagonal of
/// `Λ⁻¹` shows that the general path would keep every row; the forces agree to round-off.
#[derive(Clone, Debug)]
pub struct Controller {
    pub(crate) model: Model,
    pub(crate) data: Data,
    pub(crate) settings: Settings,
    pub(crate) tasks: Vec<TaskState>,
    pub(crate) levels: Vec<LevelState>,
    pub(crate) contacts: Vec<ContactState>,
    pub(crate) actuated: Vec<bool>,
    effort: Vec<Option<f64>>,
    wheels: Option<(WheelConfig, usize)>,
    need_com: bool,
    need_momentum: bool,
    pub(crate) realforce: Option<RealForce>,
    zeros: DVector<f64>,
    pub(crate) b: DVector<f64>,
    pub(crate) tau: DVector<f64>,
    force_tmp: DVector<f64>,
    dinv_sqrt: Vec<f64>,
    safe_damping: DVector<f64>,
    /// The last valid configuration given to [`compute`](Self::compute), whose gravity
    /// compensation is the output for a state that is not valid, and whether there was one.
    last_q: DVector<f64>,
    has_last_q: bool,
    pub(crate) cache: CycleCache,
    output: Output,
}

/// What one stage of a cycle leaves for a later one instead of recomputing it.
#[derive(Clone, Debug)]
pub(crate) struct CycleCache {
    /// `H⁻¹ (τ − b)` for the current `τ`, when `qdd_current`: left by a joint-space level
    /// (whose own solve computes it), so that the next level's `c` needs no solve.
    pub(crate) qdd: DVector<f64>,
    pub(crate) qdd_current: bool,
    /// Each distinct task point's Jacobian, `J̇q̇` and velocity (kinematics.rs).
    pub(crate) points: kinematics::PointCache,
}

impl CycleCache {
    /// The buffers for `model` and its resolved tasks.
    pub(crate) fn new(model: &Model, tasks: &[TaskState]) -> CycleCache {
        CycleCache {
            qdd: DVector::zeros(model.nv),
            qdd_current: false,
            points: kinematics::PointCache::new(model, tasks),
        }
    }
}

impl Controller {
    /// The controller's model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// The last cycle's output (after an `Err` from [`compute`](Self::compute), the safe output).
    pub fn output(&self) -> &Output {
        &self.output
    }
    /// gid-rbd's buffers as the last cycle left them, for code beside the controller that
    /// needs the same rigid-body terms (an observer on the control PC) without computing them
    /// again. After a cycle whose status is [`Status::Ok`] or [`Status::Degraded`], and until
    /// the next call of [`compute`](Self::compute), [`task_pose`](Self::task_pose) or
    /// [`set_targets_from_state`](Self::set_targets_from_state) (which run kinematics of their
    /// own), these hold at the state it was given: the placements `o_m_i` and `li_m_i`, the
    /// joint Jacobians `joint_jacobian` (what `compute_joint_jacobians` gives), `H` in
    /// `mass_matrix` (armature included) and `b(q, q̇)` in `nle` (viscosity included). The
    /// other fields are scratch.
    pub fn data(&self) -> &Data {
        &self.data
    }
    /// The handle of the task called `name`.
    pub fn task(&self, name: &str) -> Option<TaskId> {
        self.tasks.iter().position(|t| &*t.name == name).map(TaskId)
    }
    /// The handle of the contact called `name`.
    pub fn contact(&self, name: &str) -> Option<usize> {
        self.contacts.iter().position(|c| c.spec.name == name)
    }
    /// The contacts, in handle order.
    pub fn contacts(&self) -> impl Iterator<Item = &Contact> {
        self.contacts.iter().map(|c| &c.spec)
    }
    /// The task names, in handle order.
    pub fn task_names(&self) -> impl Iterator<Item = &str> {
        self.tasks.iter().map(|t| &*t.name)
    }
    /// Whether each DOF is actuated.
    pub fn actuated(&self) -> &[bool] {
        &self.actuated
    }
    /// The full dimension of a task's space (the length of its target, gain and force vectors).
    pub fn task_dim(&self, id: TaskId) -> Result<usize, CycleError> {
        Ok(self.task_ref(id)?.dim)
    }

    fn task_ref(&self, id: TaskId) -> Result<&TaskState, CycleError> {
        self.tasks.get(id.0).ok_or(CycleError::UnknownTask(id))
    }
    fn task_mut(&mut self, id: TaskId) -> Result<&mut TaskState, CycleError> {
        self.tasks.get_mut(id.0).ok_or(CycleError::UnknownTask(id))
    }

    /// One control cycle from the sensed state `q` (nq), `q̇` (nv) to joint torques, wheel
    /// torques and a report. Never allocates; never panics on data; never outputs NaN.
    ///
    /// An invalid state (wrong size, NaN or infinite entry) is an `Err`; [`output`](Self::output)
    /// then holds the safe output: the gravity compensation of the last valid configuration
    /// (zero before the first), with damping if `q̇` is usable. Numerical failures (singular
    /// mass matrix, an infeasible real-force QP, non-finite results) return `Ok` with the safe
    /// output `τ = g(q) − d ⊙ q̇` and [`Status::Safe`] saying why.
    pub fn compute(&mut self, q: &[f64], v: &[f64]) -> Result<&Output, CycleError> {
        let t_start = Instant::now();
        if let Err(e) = check_state(&self.model, q, v) {
            self.safe_without_state(v);
            self.output.report.timings.total_ns = elapsed(t_start);
            return Err(e.into());
        }
        self.last_q.copy_from_slice(q);
        self.has_last_q = true;
        self.output.report.status = Status::Ok;
        self.output.report.saturations.clear();
        self.output.report.real_force = RealForceReport {
            method: RealForceMethod::Direct,
            qp_status: None,
            qp_iterations: 0,
            reduced: false,
            adjustment_norm: 0.0,
            residual_norm: 0.0,
        };

        // 1. Kinematics: placements, velocities, J̇q̇ (accelerations with q̈ = 0), Jacobians.
        self.kinematics(q, v);
        let t_kin = Instant::now();
        self.output.report.timings.kinematics_ns = (t_kin - t_start).as_nanos() as u64;

        // 2. Dynamics: H (armature on the diagonal), its Lᵀ D L factors, b, τ₀.
        // The placements and joint Jacobian columns are those the kinematics just computed.
        crba_from_kinematics(&self.model, &mut self.data);
        if !factorize_mass_matrix(&self.model, &mut self.data) {
            self.safe_output(q, v, SafeReason::SingularMassMatrix);
            self.output.report.timings.total_ns = elapsed(t_start);
            return Ok(&self.output);
        }
        for k in 0..self.model.nv {
            self.dinv_sqrt[k] = 1.0 / self.data.ltdl[(k, k)].sqrt();
        }
        // b from the kinematics' velocities and velocity-product accelerations (dynamics.rs).
        dynamics::nonlinear_effects_from_motion(&self.model, &mut self.data, v);
        self.b.copy_from(&self.data.nle);
        match self.settings.compensation {
            Compensation::None => self.tau.fill(0.0),
            Compensation::Full => self.tau.copy_from(&self.b),
            Compensation::GravityCoriolis => {
                for k in 0..self.model.nv {
                    self.tau[k] = self.b[k] - self.model.damping[k] * v[k];
                }
            }
            Compensation::Gravity => {
                dynamics::gravity_from_placements(&self.model, &mut self.data);
                self.tau.copy_from(&self.data.g);
            }
        }
        let t_dyn = Instant::now();
        self.output.report.timings.dynamics_ns = (t_dyn - t_kin).as_nanos() as u64;

        // 3. Levels, lowest first.
        self.cache.qdd_current = false;
        let mut degraded = false;
        let mut clock = t_dyn;
        for k in 0..self.levels.len() {
            match self.solve_level(k, &mut clock) {
                Some(ok) => degraded |= !ok,
                None => {
                    self.safe_output(q, v, SafeReason::NonFinite);
                    self.output.report.timings.total_ns = elapsed(t_start);
                    return Ok(&self.output);
                }
            }
        }
        // The last level's end (or the dynamics' end without levels).
        let t_lev = clock;
        self.output.report.timings.levels_ns = (t_lev - t_dyn).as_nanos() as u64;

        // 4. Real forces.
        self.output.virtual_tau.copy_from(&self.tau);
        if let Some(rf) = self.realforce.as_mut() {
            let res = rf.solve(
                &self.model,
                &self.settings,
                &self.data,
                &self.contacts,
                &self.levels,
                &self.tau,
                &mut self.force_tmp,
                &mut self.output,
            );
            match res {
                Ok(()) => self.tau.copy_from(&self.force_tmp),
                Err(reason) => {
                    self.safe_output(q, v, reason);
                    self.output.report.timings.total_ns = elapsed(t_start);
                    return Ok(&self.output);
                }
            }
        }
        for k in 0..self.model.nv {
            if !self.actuated[k] {
                self.tau[k] = 0.0;
            }
        }
        if self.tau.iter().any(|x| !x.is_finite()) {
            self.safe_output(q, v, SafeReason::NonFinite);
            self.output.report.timings.total_ns = elapsed(t_start);
            return Ok(&self.output);
        }

        // 5. Limits and wheels.
        self.output.tau.copy_from(&self.tau);
        self.apply_limits();
        if degraded {
            self.output.report.status = Status::Degraded;
        }
        let t_end = Instant::now();
        self.output.report.timings.real_force_ns = (t_end - t_lev).as_nanos() as u64;
        self.output.report.timings.total_ns = (t_end - t_start).as_nanos() as u64;
        Ok(&self.output)
    }

    /// Clamps actuated DOFs to their effort limits and maps the base to the wheels.
    fn apply_limits(&mut self) {
        let out = &mut self.output;
        for k in 0..self.model.nv {
            if let Some(e) = self.effort[k] {
                let t = out.tau[k];
                let c = t.clamp(-e, e);
                if c != t {
                    out.tau[k] = c;
                    out.report.saturations.push(Saturation {
                        dof: k,
                        requested: t,
                        applied: c,
                    });
                }
            }
        }
        if let Some((w, iv)) = self.wheels {
            let base = [out.tau[iv], out.tau[iv + 1]];
            let mut wt = w.geometry.wheel_torques(base);
            if let Some(e) = w.max_torque {
                // Scale both wheels alike, keeping the direction of (m_z, f_x).
                let m = wt[0].abs().max(wt[1].abs());
                if m > e {
                    let s = e / m;
                    for (i, dof) in [Saturation::LEFT_WHEEL, Saturation::RIGHT_WHEEL]
                        .into_iter()
                        .enumerate()
                    {
                        out.report.saturations.push(Saturation {
                            dof,
                            requested: wt[i],
                            applied: wt[i] * s,
                        });
                    }
                    wt = [wt[0] * s, wt[1] * s];
                    let bf = w.geometry.base_force(wt);
                    out.tau[iv] = bf[0];
                    out.tau[iv + 1] = bf[1];
                }
            }
            out.wheel_torques = Some(wt);
        }
    }

    /// The safe output for a valid state: gravity compensation and damping.
    fn safe_output(&mut self, q: &[f64], v: &[f64], reason: SafeReason) {
        gravity(&self.model, &mut self.data, q);
        for k in 0..self.model.nv {
            self.output.tau[k] = if self.actuated[k] {
                self.data.g[k] - self.safe_damping[k] * v[k]
            } else {
                0.0
            };
        }
        self.finish_safe(reason);
    }

    /// The safe output when the state itself is unusable: the gravity compensation of the
    /// last valid configuration (zero before any), with damping if `v` is usable.
    fn safe_without_state(&mut self, v: &[f64]) {
        let nv = self.model.nv;
        if self.has_last_q {
            gravity(&self.model, &mut self.data, self.last_q.as_slice());
        } else {
            self.data.g.fill(0.0);
        }
        let v_ok = v.len() == nv && v.iter().all(|x| x.is_finite());
        for k in 0..nv {
            let damp = if v_ok {
                self.safe_damping[k] * v[k]
            } else {
                0.0
            };
            self.output.tau[k] = if self.actuated[k] {
                self.data.g[k] - damp
            } else {
                0.0
            };
        }
        self.finish_safe(SafeReason::InvalidState);
    }

    fn finish_safe(&mut self, reason: SafeReason) {
        self.output.report.status = Status::Safe(reason);
        self.output.virtual_tau.fill(0.0);
        self.output.report.saturations.clear();
        for w in self
            .output
            .contact_wrenches
            .iter_mut()
            .chain(self.output.contact_wrenches_world.iter_mut())
        {
            *w = Force::zero();
        }
        self.apply_limits();
    }
}

fn elapsed(t: Instant) -> u64 {
    t.elapsed().as_nanos() as u64
}
