//! The GID controller: tasks stacked by priority level, one box LCP per level (eq. 1-4), the
//! real-force transformation (eq. 5-7) and the wheel map (eq. 9), in one allocation-free call.

use std::time::Instant;

use gid_rbd::{
    body_point_bias_acceleration, body_point_jacobian, body_point_velocity,
    centroidal_momentum_bias, centroidal_momentum_matrix, check_state, crba, factorize_mass_matrix,
    fill_joint_jacobians, forward_kinematics, forward_kinematics_with, gravity,
    jacobian_center_of_mass, nonlinear_effects, Data, Force, JointKind, Model, ReferenceFrame, Se3,
};
use gid_solve::{ActiveBound, BoxLcp, LcpProblem, LcpSettings, LcpStatus, QpSettings};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, UnitQuaternion, Vector3};

use crate::contact::Contact;
use crate::error::{check_task_vector, ConfigError, CycleError};
use crate::opspace::{body_support, dof_support, OpSpace};
use crate::realforce::RealForce;
use crate::report::{
    LevelReport, Output, RealForceMethod, RealForceReport, Report, SafeReason, Saturation, Status,
    Timings,
};
use crate::task::{Axes, FramePart, JointSet, Objective, Space, Task, TaskId};
use crate::wheels::WheelConfig;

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

/// Settings of a [`Controller`]; [`Default`] gives values suited to the robot at 1 kHz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The lowest-priority compensation.
    pub compensation: Compensation,
    /// A row of a level whose part independent of the level's other rows (the pivot of a
    /// diagonally pivoted Cholesky factorization of the row-scaled `Λ⁻¹`) is at or below this
    /// fraction of its own norm is treated as dependent: its force is held at zero and it
    /// yields (see [`Controller`]). Default `1e-8`.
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
    /// Settings of the real-force QP.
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
            safe_damping_rate: 10.0,
        }
    }
}

/// A task's space resolved against the model.
#[derive(Clone, Debug)]
enum Resolved {
    Frame {
        body: usize,
        placement: Se3,
        part: FramePart,
        axes: Axes,
    },
    Joints {
        joints: Vec<usize>,
    },
    /// `(body, placement, weight)` per point.
    Points(Vec<(usize, Se3, f64)>),
    Com,
    Momentum,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ObjKind {
    None,
    Acceleration,
    Velocity,
    Gains,
}

/// A task, resolved, with its targets and per-cycle values (all in the full dimension).
#[derive(Clone, Debug)]
pub(crate) struct TaskState {
    pub(crate) name: String,
    level: usize,
    row0: usize,
    select: Vec<usize>,
    dim: usize,
    space: Resolved,
    objective: ObjKind,
    kp: Vec<f64>,
    kd: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    target_pos: Vector3<f64>,
    target_rot: Matrix3<f64>,
    target_q: Vec<f64>,
    target_vel: Vec<f64>,
    target_acc: Vec<f64>,
    force: Vec<f64>,
    /// A disabled task's rows carry no force (its LCP bounds are fixed at zero) and its force
    /// objective is not applied.
    enabled: bool,
    err: Vec<f64>,
    xd: Vec<f64>,
    bias: Vec<f64>,
}

/// One priority level: its stacked rows and solver.
#[derive(Clone, Debug)]
pub(crate) struct LevelState {
    level: i32,
    pub(crate) rows: usize,
    /// Stacked task Jacobian `J_v` of the level (rows × nv).
    pub(crate) jac: DMatrix<f64>,
    jdot: DVector<f64>,
    xdd: DVector<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    lo_eff: DVector<f64>,
    up_eff: DVector<f64>,
    motion: Vec<bool>,
    finite_bounds: bool,
    os: OpSpace,
    lcp: BoxLcp,
    /// The level's virtual force `f_v` (LCP force plus force objectives).
    pub(crate) fv: DVector<f64>,
    chol: Vec<f64>,
    resid: Vec<f64>,
    order: Vec<usize>,
    dependent: Vec<bool>,
    scale: Vec<f64>,
    y: Vec<f64>,
    w: DVector<f64>,
    rank: usize,
}

#[derive(Clone, Debug)]
pub(crate) struct ContactState {
    pub(crate) spec: Contact,
    pub(crate) body: usize,
    pub(crate) frame_placement: Se3,
    pub(crate) placement: Se3,
}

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
    scratch6: Matrix6xX<f64>,
    dinv_sqrt: Vec<f64>,
    safe_damping: DVector<f64>,
    last_gravity: DVector<f64>,
    output: Output,
}

fn frame_resolve(model: &Model, owner: &str, frame: &str) -> Result<usize, ConfigError> {
    model
        .frame_id(frame)
        .ok_or_else(|| ConfigError::UnknownName {
            owner: owner.into(),
            what: "frame",
            name: frame.into(),
            model: model.name.clone(),
        })
}

/// The body and placement of the point `offset` (frame coordinates) on frame `frame`.
fn point_resolve(
    model: &Model,
    owner: &str,
    frame: &str,
    offset: &Vector3<f64>,
) -> Result<(usize, Se3), ConfigError> {
    let f = frame_resolve(model, owner, frame)?;
    if !offset.iter().all(|x| x.is_finite()) {
        return Err(ConfigError::invalid(
            owner,
            format!("the offset on '{frame}' is not finite"),
        ));
    }
    let fr = &model.frames[f];
    Ok((
        fr.body,
        fr.placement.compose(&Se3::from_translation(*offset)),
    ))
}

fn joint_resolve(model: &Model, owner: &str, name: &str) -> Result<usize, ConfigError> {
    model
        .joint_id(name)
        .ok_or_else(|| ConfigError::UnknownName {
            owner: owner.into(),
            what: "joint",
            name: name.into(),
            model: model.name.clone(),
        })
}

/// `log(R)` of SO(3) as a rotation vector (axis × angle), robust at 0 and π.
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*r));
    q.scaled_axis()
}

/// Builds a [`Controller`] from a model, tasks and contacts.
#[derive(Clone, Debug)]
pub struct ControllerBuilder {
    model: Model,
    tasks: Vec<Task>,
    contacts: Vec<Contact>,
    passive: Vec<String>,
    wheels: Option<WheelConfig>,
    settings: Settings,
}

impl ControllerBuilder {
    /// A builder for the controller of `model` (its armature and damping are the assigned
    /// inertia and viscosity of eq. 11).
    pub fn new(model: Model) -> Self {
        ControllerBuilder {
            model,
            tasks: Vec::new(),
            contacts: Vec::new(),
            passive: Vec::new(),
            wheels: None,
            settings: Settings::default(),
        }
    }
    /// Adds a task; the handle is its index in the order added.
    pub fn add_task(&mut self, task: Task) -> TaskId {
        self.tasks.push(task);
        TaskId(self.tasks.len() - 1)
    }
    /// Adds a contact; the handle is its index in the order added.
    pub fn add_contact(&mut self, contact: Contact) -> usize {
        self.contacts.push(contact);
        self.contacts.len() - 1
    }
    /// Declares a joint unactuated (free joints are unactuated already).
    pub fn passive_joint(&mut self, name: &str) -> &mut Self {
        self.passive.push(name.into());
        self
    }
    /// The wheel map of eq. 9 for the model's wheel-equivalent root joint.
    pub fn wheels(&mut self, wheels: WheelConfig) -> &mut Self {
        self.wheels = Some(wheels);
        self
    }
    /// Replaces the settings.
    pub fn settings(&mut self, settings: Settings) -> &mut Self {
        self.settings = settings;
        self
    }
    /// Checks everything and preallocates every buffer.
    pub fn build(self) -> Result<Controller, ConfigError> {
        Controller::build(self)
    }
}

impl Controller {
    /// Builds from a model and tasks with default settings (see [`ControllerBuilder`] for more).
    pub fn new(model: Model, tasks: Vec<Task>) -> Result<Controller, ConfigError> {
        let mut b = ControllerBuilder::new(model);
        for t in tasks {
            b.add_task(t);
        }
        b.build()
    }

    fn build(spec: ControllerBuilder) -> Result<Controller, ConfigError> {
        let ControllerBuilder {
            model,
            tasks,
            contacts,
            passive,
            wheels,
            settings,
        } = spec;
        validate_settings(&settings)?;
        let nv = model.nv;
        let mut data = Data::new(&model);

        // Actuation: free joints and the joints declared passive are unactuated.
        let mut actuated = vec![true; nv];
        for j in model.joints.iter().skip(1) {
            if matches!(j.kind, JointKind::Free) {
                actuated[j.v_index..j.v_index + j.nv()].fill(false);
            }
        }
        for name in &passive {
            let j = joint_resolve(&model, "passive joints", name)?;
            let jt = &model.joints[j];
            actuated[jt.v_index..jt.v_index + jt.nv()].fill(false);
        }
        let mut effort = vec![None; nv];
        for j in model.joints.iter().skip(1) {
            if j.nv() == 1 {
                effort[j.v_index] = j.effort.filter(|e| e.is_finite() && *e > 0.0);
            }
        }
        let wheels = match wheels {
            None => None,
            Some(w) => {
                let root = model
                    .joints
                    .iter()
                    .position(|j| matches!(j.kind, JointKind::Planar) && j.v_index == 0);
                let Some(root) = root else {
                    return Err(ConfigError::invalid(
                        "wheels",
                        "the model has no wheel-equivalent (planar) root joint",
                    ));
                };
                let g = w.geometry;
                if !(g.radius > 0.0
                    && g.half_track > 0.0
                    && g.radius.is_finite()
                    && g.half_track.is_finite())
                {
                    return Err(ConfigError::invalid(
                        "wheels",
                        format!(
                            "radius {} and half track {} must be positive",
                            g.radius, g.half_track
                        ),
                    ));
                }
                Some((w, model.joints[root].v_index))
            }
        };

        // Levels, lowest first.
        let mut numbers: Vec<i32> = tasks.iter().map(|t| t.level).collect();
        numbers.sort_unstable();
        numbers.dedup();
        let mut task_states = Vec::with_capacity(tasks.len());
        let mut level_rows = vec![0usize; numbers.len()];
        let mut need_com = false;
        let mut need_momentum = false;
        for t in &tasks {
            if tasks.iter().filter(|o| o.name == t.name).count() > 1 {
                return Err(ConfigError::invalid(&t.name, "task name used twice"));
            }
            let level = numbers.binary_search(&t.level).unwrap_or(0);
            let st = resolve_task(&model, &actuated, t, level, level_rows[level])?;
            level_rows[level] += st.select.len();
            need_com |= matches!(st.space, Resolved::Com);
            need_momentum |= matches!(st.space, Resolved::Momentum);
            task_states.push(st);
        }
        let mut levels = Vec::with_capacity(numbers.len());
        for (k, &num) in numbers.iter().enumerate() {
            let rows = level_rows[k];
            let mut lvl = LevelState {
                level: num,
                rows,
                jac: DMatrix::zeros(rows, nv),
                jdot: DVector::zeros(rows),
                xdd: DVector::zeros(rows),
                lower: DVector::from_element(rows, f64::NEG_INFINITY),
                upper: DVector::from_element(rows, f64::INFINITY),
                lo_eff: DVector::zeros(rows),
                up_eff: DVector::zeros(rows),
                motion: vec![false; rows],
                finite_bounds: false,
                os: OpSpace::new(nv, vec![Vec::new(); rows]),
                lcp: BoxLcp::with_settings(rows, settings.lcp)?,
                fv: DVector::zeros(rows),
                chol: vec![0.0; rows * rows],
                resid: vec![0.0; rows],
                order: Vec::with_capacity(rows),
                dependent: vec![false; rows],
                scale: vec![0.0; rows],
                y: vec![0.0; rows],
                w: DVector::zeros(rows),
                rank: 0,
            };
            let mut support = vec![Vec::new(); rows];
            for t in task_states.iter().filter(|t| t.level == k) {
                for (i, &s) in t.select.iter().enumerate() {
                    let r = t.row0 + i;
                    lvl.motion[r] = t.objective != ObjKind::None;
                    lvl.lower[r] = if lvl.motion[r] { t.lower[s] } else { 0.0 };
                    lvl.upper[r] = if lvl.motion[r] { t.upper[s] } else { 0.0 };
                    lvl.finite_bounds |=
                        lvl.motion[r] && (lvl.lower[r].is_finite() || lvl.upper[r].is_finite());
                    support[r] = match &t.space {
                        Resolved::Frame { body, .. } => body_support(&model, *body),
                        Resolved::Joints { .. } => dof_support(&model, row_dof(&model, t, s)),
                        Resolved::Points(points) => {
                            let mut sup: Vec<usize> = points
                                .iter()
                                .flat_map(|(body, _, _)| body_support(&model, *body))
                                .collect();
                            sup.sort_unstable();
                            sup.dedup();
                            sup
                        }
                        Resolved::Com | Resolved::Momentum => (0..nv).collect(),
                    };
                }
            }
            lvl.os = OpSpace::new(nv, support);
            levels.push(lvl);
        }

        let mut contact_states = Vec::with_capacity(contacts.len());
        for c in contacts {
            c.model.validate(&c.name)?;
            if !(c.min_normal_force.is_finite() && c.min_normal_force >= 0.0) {
                return Err(ConfigError::invalid(
                    &c.name,
                    format!(
                        "min normal force {} must be finite and non-negative",
                        c.min_normal_force
                    ),
                ));
            }
            if let Some(m) = c.max_normal_force {
                if !(m.is_finite() && m >= c.min_normal_force) {
                    return Err(ConfigError::invalid(
                        &c.name,
                        format!("max normal force {m} must be finite and at least the minimum"),
                    ));
                }
            }
            if contact_states
                .iter()
                .any(|s: &ContactState| s.spec.name == c.name)
            {
                return Err(ConfigError::invalid(&c.name, "contact name used twice"));
            }
            let f = frame_resolve(&model, &c.name, &c.frame)?;
            let fr = &model.frames[f];
            contact_states.push(ContactState {
                body: fr.body,
                frame_placement: fr.placement,
                placement: fr.placement.compose(&c.placement),
                spec: c,
            });
        }

        let fully_actuated = actuated.iter().all(|&a| a);
        let realforce = if fully_actuated && contact_states.is_empty() {
            None
        } else {
            Some(RealForce::new(
                &model,
                &settings,
                &actuated,
                &effort,
                &contact_states,
                &levels,
            )?)
        };

        // Safe-output damping from the mass matrix at the neutral configuration.
        let q0 = gid_rbd::neutral(&model);
        crba(&model, &mut data, &q0);
        let safe_damping = DVector::from_fn(nv, |k, _| {
            settings.safe_damping_rate * data.mass_matrix[(k, k)]
        });

        let output = Output {
            tau: DVector::zeros(nv),
            virtual_tau: DVector::zeros(nv),
            wheel_torques: wheels.map(|_| [0.0; 2]),
            contact_wrenches: vec![Force::zero(); contact_states.len()],
            contact_wrenches_world: vec![Force::zero(); contact_states.len()],
            report: Report {
                status: Status::Ok,
                levels: levels
                    .iter()
                    .map(|l| LevelReport {
                        level: l.level,
                        rows: l.rows,
                        status: LcpStatus::Solved,
                        iterations: 0,
                        dependent_rows: 0,
                        bound_rows: 0,
                        max_residual: 0.0,
                        active: vec![ActiveBound::Free; l.rows],
                        time_ns: 0,
                    })
                    .collect(),
                real_force: RealForceReport {
                    method: RealForceMethod::Direct,
                    qp_status: None,
                    qp_iterations: 0,
                    adjustment_norm: 0.0,
                    residual_norm: 0.0,
                },
                saturations: Vec::with_capacity(nv + 2),
                timings: Timings::default(),
            },
        };

        let mut ctrl = Controller {
            data,
            settings,
            tasks: task_states,
            levels,
            contacts: contact_states,
            actuated,
            effort,
            wheels,
            need_com,
            need_momentum,
            realforce,
            zeros: DVector::zeros(nv),
            b: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            force_tmp: DVector::zeros(nv),
            scratch6: Matrix6xX::zeros(nv),
            dinv_sqrt: vec![0.0; nv],
            safe_damping,
            last_gravity: DVector::zeros(nv),
            output,
            model,
        };
        ctrl.set_targets_from_state(&q0)
            .map_err(|e| ConfigError::invalid("initial targets", e.to_string()))?;
        Ok(ctrl)
    }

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
    /// The handle of the task called `name`.
    pub fn task(&self, name: &str) -> Option<TaskId> {
        self.tasks.iter().position(|t| t.name == name).map(TaskId)
    }
    /// The handle of the contact called `name`.
    pub fn contact(&self, name: &str) -> Option<usize> {
        self.contacts.iter().position(|c| c.spec.name == name)
    }
    /// The task names, in handle order.
    pub fn task_names(&self) -> impl Iterator<Item = &str> {
        self.tasks.iter().map(|t| t.name.as_str())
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

    /// Sets the pose target (world) of a frame task: position part, orientation part, or both.
    pub fn set_pose_target(&mut self, id: TaskId, pose: &Se3) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(t.space, Resolved::Frame { .. }) {
            return Err(CycleError::WrongKind {
                task: id,
                what: "pose",
            });
        }
        check_task_vector(id, "pose translation", pose.trans.as_slice(), 3)?;
        check_task_vector(id, "pose rotation", pose.rot.as_slice(), 9)?;
        t.target_pos = pose.trans;
        // Re-orthonormalize so that the log map sees a rotation.
        let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            pose.rot,
        ));
        t.target_rot = *q.to_rotation_matrix().matrix();
        Ok(())
    }
    /// Sets the position target (world) of a frame-position, pose, points or centre-of-mass
    /// task (for points, the target of `Σ wᵢ pᵢ`).
    pub fn set_position_target(&mut self, id: TaskId, p: &Vector3<f64>) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(
            t.space,
            Resolved::Frame { .. } | Resolved::Points(_) | Resolved::Com
        ) {
            return Err(CycleError::WrongKind {
                task: id,
                what: "position",
            });
        }
        check_task_vector(id, "position", p.as_slice(), 3)?;
        t.target_pos = *p;
        Ok(())
    }
    /// Sets the joint-position target of a joint-space task: the joints' configurations
    /// concatenated (`nq` entries each).
    pub fn set_joint_target(&mut self, id: TaskId, q: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(t.space, Resolved::Joints { .. }) {
            return Err(CycleError::WrongKind {
                task: id,
                what: "joint",
            });
        }
        check_task_vector(id, "joint target", q, t.target_q.len())?;
        t.target_q.copy_from_slice(q);
        Ok(())
    }
    /// Sets the velocity target `v̄` (full dimension of the space).
    pub fn set_velocity_target(&mut self, id: TaskId, v: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(id, "velocity target", v, t.dim)?;
        t.target_vel.copy_from_slice(v);
        Ok(())
    }
    /// Sets the acceleration target `ā` (full dimension of the space).
    pub fn set_acceleration_target(&mut self, id: TaskId, a: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(id, "acceleration target", a, t.dim)?;
        t.target_acc.copy_from_slice(a);
        Ok(())
    }
    /// Sets the force objective added to the task's virtual force after its LCP (full
    /// dimension; `[moment; force]` for a pose, in the task's axes, about the task point).
    pub fn set_force(&mut self, id: TaskId, f: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(id, "force", f, t.dim)?;
        t.force.copy_from_slice(f);
        Ok(())
    }
    /// Sets the stiffness `K_p` and damping `K_v` of a task's position or impedance objective
    /// (the velocity objective's gain is `damping`), full dimension.
    pub fn set_gains(
        &mut self,
        id: TaskId,
        stiffness: &[f64],
        damping: &[f64],
    ) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(id, "stiffness", stiffness, t.dim)?;
        check_task_vector(id, "damping", damping, t.dim)?;
        for (what, x) in [("stiffness", stiffness), ("damping", damping)] {
            if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| **v < 0.0) {
                return Err(CycleError::Negative {
                    task: id,
                    what,
                    index,
                    value,
                });
            }
        }
        t.kp.copy_from_slice(stiffness);
        t.kd.copy_from_slice(damping);
        Ok(())
    }
    /// Switches a task on or off while running (e.g. no base objective during an approach, one
    /// afterwards). A disabled task stays in its level, but its rows' forces are fixed at zero
    /// (as rows that no force may act on) and its force objective is ignored: the rest of the
    /// level and the levels above behave as if it were not there.
    pub fn set_enabled(&mut self, id: TaskId, enabled: bool) -> Result<(), CycleError> {
        let t = self
            .tasks
            .get_mut(id.0)
            .ok_or(CycleError::UnknownTask(id))?;
        t.enabled = enabled;
        let lvl = &mut self.levels[t.level];
        let moving = t.objective != ObjKind::None && enabled;
        for (i, &s) in t.select.iter().enumerate() {
            let r = t.row0 + i;
            lvl.motion[r] = moving;
            lvl.lower[r] = if moving { t.lower[s] } else { 0.0 };
            lvl.upper[r] = if moving { t.upper[s] } else { 0.0 };
        }
        lvl.finite_bounds = (0..lvl.rows)
            .any(|r| lvl.motion[r] && (lvl.lower[r].is_finite() || lvl.upper[r].is_finite()));
        Ok(())
    }

    /// Whether a task is enabled (see [`set_enabled`](Self::set_enabled)).
    pub fn enabled(&self, id: TaskId) -> Result<bool, CycleError> {
        Ok(self.task_ref(id)?.enabled)
    }

    /// Moves a contact frame: its pose in the frame it is attached to.
    pub fn set_contact_placement(
        &mut self,
        contact: usize,
        placement: &Se3,
    ) -> Result<(), CycleError> {
        let c = self
            .contacts
            .get_mut(contact)
            .ok_or(CycleError::UnknownContact(contact))?;
        if !(placement
            .rot
            .iter()
            .chain(placement.trans.iter())
            .all(|x| x.is_finite()))
        {
            return Err(CycleError::ContactNotFinite(contact));
        }
        c.placement = c.frame_placement.compose(placement);
        Ok(())
    }

    /// The current value of a task's space for configuration `q`, as its position targets take
    /// it: `(position, rotation)` for frames (world), `Σ wᵢ pᵢ` for points, the CoM for a CoM
    /// task (the last two as translations).
    pub fn task_pose(&mut self, id: TaskId, q: &[f64]) -> Result<Se3, CycleError> {
        check_state(&self.model, q, &self.zeros.as_slice()[..self.model.nv])?;
        forward_kinematics(&self.model, &mut self.data, q);
        let t = self.task_ref(id)?;
        match &t.space {
            Resolved::Frame {
                body, placement, ..
            } => Ok(self.data.o_m_i[*body].compose(placement)),
            Resolved::Points(points) => {
                Ok(Se3::from_translation(points_position(&self.data, points)))
            }
            Resolved::Com => {
                let c = gid_rbd::center_of_mass(&self.model, &mut self.data, q);
                Ok(Se3::from_translation(c))
            }
            _ => Err(CycleError::WrongKind {
                task: id,
                what: "pose",
            }),
        }
    }

    /// Sets every position target to the value its task has at configuration `q` (frames: their
    /// pose, joints: `q`, CoM: its position), and the velocity and acceleration targets and
    /// force objectives to zero. Call once with the initial state so that nothing jumps.
    pub fn set_targets_from_state(&mut self, q: &[f64]) -> Result<(), CycleError> {
        check_state(&self.model, q, &self.zeros.as_slice()[..self.model.nv])?;
        forward_kinematics(&self.model, &mut self.data, q);
        let com = if self.need_com {
            gid_rbd::center_of_mass(&self.model, &mut self.data, q)
        } else {
            Vector3::zeros()
        };
        for t in &mut self.tasks {
            match &t.space {
                Resolved::Frame {
                    body, placement, ..
                } => {
                    let m = self.data.o_m_i[*body].compose(placement);
                    t.target_pos = m.trans;
                    t.target_rot = m.rot;
                }
                Resolved::Joints { joints } => {
                    let mut k = 0;
                    for &j in joints {
                        let jt = &self.model.joints[j];
                        t.target_q[k..k + jt.nq()]
                            .copy_from_slice(&q[jt.q_index..jt.q_index + jt.nq()]);
                        k += jt.nq();
                    }
                }
                Resolved::Points(points) => t.target_pos = points_position(&self.data, points),
                Resolved::Com => t.target_pos = com,
                Resolved::Momentum => {}
            }
            t.target_vel.fill(0.0);
            t.target_acc.fill(0.0);
            t.force.fill(0.0);
        }
        Ok(())
    }

    /// One control cycle from the sensed state `q` (nq), `q̇` (nv) to joint torques, wheel
    /// torques and a report. Never allocates; never panics on data; never outputs NaN.
    ///
    /// An invalid state (wrong size, NaN or infinite entry) is an `Err`; [`output`](Self::output)
    /// then holds the safe output: the last valid gravity compensation, with damping if `q̇` is
    /// usable. Numerical failures (singular mass matrix, an infeasible real-force QP, non-finite
    /// results) return `Ok` with the safe output `τ = g(q) − d ⊙ q̇` and
    /// [`Status::Safe`] saying why.
    pub fn compute(&mut self, q: &[f64], v: &[f64]) -> Result<&Output, CycleError> {
        let t_start = Instant::now();
        if let Err(e) = check_state(&self.model, q, v) {
            self.safe_without_state(v);
            self.output.report.timings.total_ns = elapsed(t_start);
            return Err(e.into());
        }
        self.output.report.status = Status::Ok;
        self.output.report.saturations.clear();
        self.output.report.real_force = RealForceReport {
            method: RealForceMethod::Direct,
            qp_status: None,
            qp_iterations: 0,
            adjustment_norm: 0.0,
            residual_norm: 0.0,
        };

        // 1. Kinematics: placements, velocities, J̇q̇ (accelerations with q̈ = 0), Jacobians.
        self.kinematics(q, v);
        let t_kin = Instant::now();
        self.output.report.timings.kinematics_ns = (t_kin - t_start).as_nanos() as u64;

        // 2. Dynamics: H (armature on the diagonal), its Lᵀ D L factors, b, τ₀.
        crba(&self.model, &mut self.data, q);
        if !factorize_mass_matrix(&self.model, &mut self.data) {
            self.safe_output(q, v, SafeReason::SingularMassMatrix);
            self.output.report.timings.total_ns = elapsed(t_start);
            return Ok(&self.output);
        }
        for k in 0..self.model.nv {
            self.dinv_sqrt[k] = 1.0 / self.data.ltdl[(k, k)].sqrt();
        }
        self.b
            .copy_from(nonlinear_effects(&self.model, &mut self.data, q, v));
        match self.settings.compensation {
            Compensation::None => self.tau.fill(0.0),
            Compensation::Full => self.tau.copy_from(&self.b),
            Compensation::GravityCoriolis => {
                for k in 0..self.model.nv {
                    self.tau[k] = self.b[k] - self.model.damping[k] * v[k];
                }
            }
            Compensation::Gravity => {
                self.tau.copy_from(gravity(&self.model, &mut self.data, q));
            }
        }
        let t_dyn = Instant::now();
        self.output.report.timings.dynamics_ns = (t_dyn - t_kin).as_nanos() as u64;

        // 3. Levels, lowest first.
        let mut degraded = false;
        for k in 0..self.levels.len() {
            match self.solve_level(k) {
                Some(ok) => degraded |= !ok,
                None => {
                    self.safe_output(q, v, SafeReason::NonFinite);
                    self.output.report.timings.total_ns = elapsed(t_start);
                    return Ok(&self.output);
                }
            }
        }
        let t_lev = Instant::now();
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

    fn kinematics(&mut self, q: &[f64], v: &[f64]) {
        let model = &self.model;
        let data = &mut self.data;
        forward_kinematics_with(model, data, q, v, self.zeros.as_slice());
        fill_joint_jacobians(model, data);
        for t in self.tasks.iter_mut() {
            let lvl = &mut self.levels[t.level];
            match t.space {
                Resolved::Frame { .. } => frame_task(model, data, t, &mut self.scratch6, lvl),
                Resolved::Joints { .. } => joint_task(model, t, q, v, lvl),
                Resolved::Points(_) => points_task(model, data, t, &mut self.scratch6, lvl),
                _ => {}
            }
        }
        for (c, contact) in self.contacts.iter().enumerate() {
            if let Some(rf) = self.realforce.as_mut() {
                rf.contact_jacobian(model, data, c, contact, &mut self.scratch6);
            }
        }
        if self.need_com || self.need_momentum {
            // Both read the subtree centres of mass and overwrite data.v / data.a: after the
            // frame tasks.
            if self.need_com {
                jacobian_center_of_mass(model, data, q);
            }
            if self.need_momentum {
                centroidal_momentum_matrix(model, data, q);
            }
            let hb = centroidal_momentum_bias(model, data, q, v);
            for t in self.tasks.iter_mut() {
                let lvl = &mut self.levels[t.level];
                match t.space {
                    Resolved::Com => com_task(model, data, t, v, &hb, lvl),
                    Resolved::Momentum => momentum_task(model, data, t, v, &hb, lvl),
                    _ => {}
                }
            }
        }
        for t in self.tasks.iter_mut() {
            let lvl = &mut self.levels[t.level];
            target_acceleration(t, lvl);
        }
    }

    /// Level `k`: Λ⁻¹, c with everything chosen so far, dependent rows, the LCP, force
    /// objectives, τ += Jᵀ f_v. Returns whether the LCP solved, or `None` when the level's data
    /// is not finite (absurd gains or targets).
    fn solve_level(&mut self, k: usize) -> Option<bool> {
        let t0 = Instant::now();
        let nv = self.model.nv;
        let lvl = &mut self.levels[k];
        let rep = &mut self.output.report.levels[k];
        if lvl.rows == 0 {
            rep.time_ns = elapsed(t0);
            return Some(true);
        }
        // c = J H⁻¹ (τ − b) + J̇q̇: lower levels' forces are known forces here.
        for i in 0..nv {
            self.force_tmp[i] = self.tau[i] - self.b[i];
        }
        lvl.os
            .inverse_inertia(&self.model, &self.data, &lvl.jac, &self.dinv_sqrt);
        lvl.os.bias(
            &self.model,
            &self.data,
            &lvl.jac,
            self.force_tmp.as_slice(),
            &lvl.jdot,
        );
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
        // Force objectives are added to f_v after the LCP (paper III-A).
        for t in self.tasks.iter().filter(|t| t.level == k && t.enabled) {
            for (i, &s) in t.select.iter().enumerate() {
                lvl.fv[t.row0 + i] += t.force[s];
            }
        }
        self.tau.gemv_tr(1.0, &lvl.jac, &lvl.fv, 1.0);
        rep.time_ns = elapsed(t0);
        if lvl.fv.iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some(ok)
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
        let g = gravity(&self.model, &mut self.data, q);
        self.last_gravity.copy_from(g);
        for k in 0..self.model.nv {
            self.output.tau[k] = if self.actuated[k] {
                self.last_gravity[k] - self.safe_damping[k] * v[k]
            } else {
                0.0
            };
        }
        self.finish_safe(reason);
    }

    /// The safe output when the state itself is unusable.
    fn safe_without_state(&mut self, v: &[f64]) {
        let nv = self.model.nv;
        let v_ok = v.len() == nv && v.iter().all(|x| x.is_finite());
        for k in 0..nv {
            let damp = if v_ok {
                self.safe_damping[k] * v[k]
            } else {
                0.0
            };
            self.output.tau[k] = if self.actuated[k] {
                self.last_gravity[k] - damp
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

fn validate_settings(s: &Settings) -> Result<(), ConfigError> {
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

fn resolve_task(
    model: &Model,
    actuated: &[bool],
    t: &Task,
    level: usize,
    row0: usize,
) -> Result<TaskState, ConfigError> {
    let owner = t.name.as_str();
    let (space, dim, nq) = match &t.space {
        Space::Frame {
            frame,
            offset,
            part,
            axes,
        } => {
            let (body, placement) = point_resolve(model, owner, frame, offset)?;
            (
                Resolved::Frame {
                    body,
                    placement,
                    part: *part,
                    axes: *axes,
                },
                part.dim(),
                0,
            )
        }
        Space::Joints(set) => {
            let joints: Vec<usize> = match set {
                JointSet::All => (1..model.nbodies())
                    .filter(|&j| model.joints[j].nv() > 0)
                    .collect(),
                JointSet::Actuated | JointSet::Body => (1..model.nbodies())
                    .filter(|&j| {
                        let jt = &model.joints[j];
                        let act = (jt.v_index..jt.v_index + jt.nv()).all(|k| actuated[k]);
                        let root = model.parents[j] == 0;
                        act && !(matches!(set, JointSet::Body) && root)
                    })
                    .collect(),
                JointSet::Named(names) => names
                    .iter()
                    .map(|n| joint_resolve(model, owner, n))
                    .collect::<Result<_, _>>()?,
            };
            if joints.is_empty() {
                return Err(ConfigError::invalid(owner, "the joint set is empty"));
            }
            for (i, a) in joints.iter().enumerate() {
                if joints[..i].contains(a) {
                    return Err(ConfigError::invalid(
                        owner,
                        format!("joint '{}' listed twice", model.joints[*a].name),
                    ));
                }
            }
            let dim = joints.iter().map(|&j| model.joints[j].nv()).sum();
            let nq = joints.iter().map(|&j| model.joints[j].nq()).sum();
            (Resolved::Joints { joints }, dim, nq)
        }
        Space::Points(terms) => {
            if terms.is_empty() {
                return Err(ConfigError::invalid(owner, "a points space needs a point"));
            }
            let mut points = Vec::with_capacity(terms.len());
            for p in terms {
                let (body, placement) = point_resolve(model, owner, &p.frame, &p.offset)?;
                if !(p.weight.is_finite() && p.weight != 0.0) {
                    return Err(ConfigError::invalid(
                        owner,
                        format!(
                            "the weight {} on '{}' must be finite and non-zero",
                            p.weight, p.frame
                        ),
                    ));
                }
                points.push((body, placement, p.weight));
            }
            (Resolved::Points(points), 3, 0)
        }
        Space::CenterOfMass => (Resolved::Com, 3, 0),
        Space::Momentum => (Resolved::Momentum, 6, 0),
    };
    let select = match &t.select {
        None => (0..dim).collect::<Vec<_>>(),
        Some(s) => {
            if s.is_empty() {
                return Err(ConfigError::invalid(owner, "select names no row"));
            }
            for (i, &r) in s.iter().enumerate() {
                if r >= dim {
                    return Err(ConfigError::invalid(
                        owner,
                        format!("select row {r} is outside the space's {dim} rows"),
                    ));
                }
                if s[..i].contains(&r) {
                    return Err(ConfigError::invalid(owner, format!("select row {r} twice")));
                }
            }
            s.clone()
        }
    };
    let expand = |what: &'static str, p: &crate::task::PerAxis| {
        p.expand(dim).map_err(|found| ConfigError::Size {
            owner: owner.into(),
            what,
            expected: dim,
            found,
        })
    };
    let (objective, kp, kd) = match &t.objective {
        Objective::None => (ObjKind::None, vec![0.0; dim], vec![0.0; dim]),
        Objective::Acceleration => (ObjKind::Acceleration, vec![0.0; dim], vec![0.0; dim]),
        Objective::Velocity { gain } => (ObjKind::Velocity, vec![0.0; dim], expand("gain", gain)?),
        Objective::Position { bandwidth } => {
            if !(bandwidth.is_finite() && *bandwidth >= 0.0) {
                return Err(ConfigError::invalid(
                    owner,
                    format!("bandwidth {bandwidth} must be finite and non-negative"),
                ));
            }
            (
                ObjKind::Gains,
                vec![bandwidth * bandwidth; dim],
                vec![2.0 * bandwidth; dim],
            )
        }
        Objective::Impedance { stiffness, damping } => (
            ObjKind::Gains,
            expand("stiffness", stiffness)?,
            expand("damping", damping)?,
        ),
    };
    for (what, g) in [("gain", &kp), ("damping", &kd)] {
        if g.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(ConfigError::invalid(
                owner,
                format!("{what} values {g:?} must be finite and non-negative"),
            ));
        }
    }
    if matches!(space, Resolved::Momentum) && objective == ObjKind::Gains {
        return Err(ConfigError::invalid(
            owner,
            "momentum has no position: use a velocity or acceleration objective (or the centre of mass)",
        ));
    }
    let lower = match &t.lower {
        None => vec![f64::NEG_INFINITY; dim],
        Some(p) => expand("lower", p)?,
    };
    let upper = match &t.upper {
        None => vec![f64::INFINITY; dim],
        Some(p) => expand("upper", p)?,
    };
    for i in 0..dim {
        let (l, u) = (lower[i], upper[i]);
        if l.is_nan() || u.is_nan() || l > 0.0 || u < 0.0 {
            return Err(ConfigError::invalid(
                owner,
                format!(
                    "force bounds of axis {i} must satisfy L ≤ 0 ≤ U (eq. 2-3): L = {l}, U = {u}"
                ),
            ));
        }
    }
    Ok(TaskState {
        name: t.name.clone(),
        level,
        row0,
        dim,
        select,
        space,
        objective,
        kp,
        kd,
        lower,
        upper,
        target_pos: Vector3::zeros(),
        target_rot: Matrix3::identity(),
        target_q: vec![0.0; nq],
        target_vel: vec![0.0; dim],
        target_acc: vec![0.0; dim],
        force: vec![0.0; dim],
        enabled: true,
        err: vec![0.0; dim],
        xd: vec![0.0; dim],
        bias: vec![0.0; dim],
    })
}

/// Copies the task's selected rows of a full-dimension Jacobian block into the level.
fn copy_rows<F: Fn(usize, usize) -> f64>(t: &TaskState, lvl: &mut LevelState, nv: usize, get: F) {
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        for k in 0..nv {
            lvl.jac[(r, k)] = get(s, k);
        }
        lvl.jdot[r] = t.bias[s];
    }
}

fn frame_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    scratch: &mut Matrix6xX<f64>,
    lvl: &mut LevelState,
) {
    let Resolved::Frame {
        body,
        placement,
        part,
        axes,
    } = &t.space
    else {
        return;
    };
    let rf = match axes {
        Axes::World => ReferenceFrame::LocalWorldAligned,
        Axes::Local => ReferenceFrame::Local,
    };
    body_point_jacobian(model, data, *body, placement, rf, scratch);
    let bias = body_point_bias_acceleration(data, *body, placement, rf);
    let vel = body_point_velocity(data, *body, placement, rf);
    let m = data.o_m_i[*body].compose(placement);
    let (e_pos, e_rot) = match axes {
        Axes::World => (
            t.target_pos - m.trans,
            log3(&(t.target_rot * m.rot.transpose())),
        ),
        Axes::Local => (
            m.rot.tr_mul(&(t.target_pos - m.trans)),
            log3(&(m.rot.transpose() * t.target_rot)),
        ),
    };
    // Rows of the 6D quantities used by this part: [angular; linear].
    let first = match part {
        FramePart::Position => 3,
        FramePart::Orientation | FramePart::Pose => 0,
    };
    for i in 0..t.dim {
        let r6 = first + i;
        t.bias[i] = bias.get(r6);
        t.xd[i] = vel.get(r6);
        t.err[i] = if r6 < 3 { e_rot[r6] } else { e_pos[r6 - 3] };
    }
    copy_rows(t, lvl, model.nv, |s, k| scratch[(first + s, k)]);
}

/// `Σ wᵢ pᵢ` (world) from `data.o_m_i`.
fn points_position(data: &Data, points: &[(usize, Se3, f64)]) -> Vector3<f64> {
    points
        .iter()
        .map(|(body, placement, w)| *w * data.o_m_i[*body].compose(placement).trans)
        .sum()
}

/// A points task: `J = Σ wᵢ Jᵢ`, `J̇q̇ = Σ wᵢ J̇ᵢq̇`, `ẋ = Σ wᵢ ṗᵢ` from each point's
/// world-aligned linear rows.
fn points_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    scratch: &mut Matrix6xX<f64>,
    lvl: &mut LevelState,
) {
    let Resolved::Points(points) = &t.space else {
        return;
    };
    let rf = ReferenceFrame::LocalWorldAligned;
    t.bias.fill(0.0);
    t.xd.fill(0.0);
    for i in 0..t.select.len() {
        lvl.jac.row_mut(t.row0 + i).fill(0.0);
    }
    for (body, placement, w) in points {
        body_point_jacobian(model, data, *body, placement, rf, scratch);
        let bias = body_point_bias_acceleration(data, *body, placement, rf);
        let vel = body_point_velocity(data, *body, placement, rf);
        for i in 0..3 {
            t.bias[i] += w * bias.lin[i];
            t.xd[i] += w * vel.lin[i];
        }
        for (i, &s) in t.select.iter().enumerate() {
            let r = t.row0 + i;
            for k in 0..model.nv {
                lvl.jac[(r, k)] += w * scratch[(3 + s, k)];
            }
        }
    }
    let x = points_position(data, points);
    for i in 0..3 {
        t.err[i] = t.target_pos[i] - x[i];
    }
    for (i, &s) in t.select.iter().enumerate() {
        lvl.jdot[t.row0 + i] = t.bias[s];
    }
}

fn joint_task(model: &Model, t: &mut TaskState, q: &[f64], v: &[f64], lvl: &mut LevelState) {
    let Resolved::Joints { joints } = &t.space else {
        return;
    };
    let (mut iq, mut iv) = (0, 0);
    for &j in joints {
        let jt = &model.joints[j];
        let (nq, nv) = (jt.nq(), jt.nv());
        // e = q̄ ⊖ q, in the joint's velocity space.
        jt.kind.difference(
            &q[jt.q_index..jt.q_index + nq],
            &t.target_q[iq..iq + nq],
            &mut t.err[iv..iv + nv],
        );
        for d in 0..nv {
            t.xd[iv + d] = v[jt.v_index + d];
            t.bias[iv + d] = 0.0;
        }
        iq += nq;
        iv += nv;
    }
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        let dof = row_dof(model, t, s);
        for k in 0..model.nv {
            lvl.jac[(r, k)] = 0.0;
        }
        lvl.jac[(r, dof)] = 1.0;
        lvl.jdot[r] = 0.0;
    }
}

fn com_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    v: &[f64],
    hb: &Force,
    lvl: &mut LevelState,
) {
    let j = &data.com_jacobian;
    let m = if data.mass > 0.0 { data.mass } else { 1.0 };
    for i in 0..3 {
        t.err[i] = t.target_pos[i] - data.com[i];
        t.xd[i] = (0..model.nv).map(|k| j[(i, k)] * v[k]).sum();
        // c̈ at q̈ = 0: the rate of change of linear momentum over the mass.
        t.bias[i] = hb.lin[i] / m;
    }
    copy_rows(t, lvl, model.nv, |s, k| j[(s, k)]);
}

fn momentum_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    v: &[f64],
    hb: &Force,
    lvl: &mut LevelState,
) {
    let a = &data.centroidal_matrix;
    for i in 0..6 {
        t.err[i] = 0.0;
        t.xd[i] = (0..model.nv).map(|k| a[(i, k)] * v[k]).sum();
        t.bias[i] = hb.to_vector()[i];
    }
    copy_rows(t, lvl, model.nv, |s, k| a[(s, k)]);
}

/// Eq. 3-4: the motion objective as target accelerations of the selected rows.
fn target_acceleration(t: &TaskState, lvl: &mut LevelState) {
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        lvl.xdd[r] = match t.objective {
            ObjKind::None => 0.0,
            ObjKind::Acceleration => t.target_acc[s],
            ObjKind::Velocity => t.target_acc[s] + t.kd[s] * (t.target_vel[s] - t.xd[s]),
            ObjKind::Gains => {
                t.target_acc[s] + t.kp[s] * t.err[s] + t.kd[s] * (t.target_vel[s] - t.xd[s])
            }
        };
    }
}

/// Finds the level's rows that depend linearly on others (singular Λ⁻¹) by a diagonally
/// pivoted Cholesky factorization of the row-scaled Λ⁻¹, and sets the effective bounds: the
/// task bounds, or `L = U = 0` for dependent rows. Returns the number of dependent rows.
fn find_dependent_rows(lvl: &mut LevelState, tol: f64, weak: f64) -> usize {
    let n = lvl.rows;
    let a = &lvl.os.lambda_inv;
    let max_diag = (0..n).fold(0.0f64, |m, i| m.max(a[(i, i)]));
    lvl.order.clear();
    for i in 0..n {
        lvl.dependent[i] = false;
        let fixed = lvl.lower[i] == lvl.upper[i];
        if fixed {
            continue;
        }
        if a[(i, i)].is_nan() || a[(i, i)] <= weak * max_diag {
            // A row of J that moves nothing (or nearly): no force can act on it.
            lvl.dependent[i] = true;
            continue;
        }
        lvl.order.push(i);
        lvl.resid[i] = 1.0;
    }
    // Pivoted Cholesky on M = D^{-1/2} Λ⁻¹ D^{-1/2}; column `step` of L stored at chol[step*n..],
    // the row scales 1/√Λ⁻¹_ii in lo_eff (overwritten below).
    let m = lvl.order.len();
    for &i in &lvl.order {
        lvl.scale[i] = 1.0 / a[(i, i)].sqrt();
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
            let mut x = a[(i, p)] * lvl.scale[i] * sp;
            for s in 0..step {
                x -= lvl.chol[s * n + i] * lvl.chol[s * n + p];
            }
            let l = x * inv_lpp;
            lvl.chol[step * n + i] = l;
            lvl.resid[i] -= l * l;
        }
        lvl.chol[step * n + p] = 1.0 / inv_lpp;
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
        let mut y = lvl.scale[p] * (lvl.xdd[p] - lvl.os.bias[p]);
        for t in 0..s {
            y -= lvl.chol[t * n + p] * lvl.y[t];
        }
        lvl.y[s] = y / lvl.chol[s * n + p];
    }
    for s in (0..m).rev() {
        let p = lvl.order[s];
        let mut z = lvl.y[s];
        for t in s + 1..m {
            z -= lvl.chol[s * n + lvl.order[t]] * lvl.y[t];
        }
        lvl.y[s] = z / lvl.chol[s * n + p];
        lvl.fv[p] = lvl.scale[p] * lvl.y[s];
    }
    for r in 0..n {
        let mut w = lvl.os.bias[r] - lvl.xdd[r];
        for k in 0..n {
            w += lvl.os.lambda_inv[(r, k)] * lvl.fv[k];
        }
        lvl.w[r] = w;
    }
}

/// The DOF of row `s` (full dimension) of a joint-space task.
fn row_dof(model: &Model, t: &TaskState, s: usize) -> usize {
    let Resolved::Joints { joints } = &t.space else {
        return 0;
    };
    let mut off = 0;
    for &j in joints {
        let jt = &model.joints[j];
        if s < off + jt.nv() {
            return jt.v_index + (s - off);
        }
        off += jt.nv();
    }
    0
}
