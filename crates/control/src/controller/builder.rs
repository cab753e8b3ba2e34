//! Building a [`Controller`]: settings, tasks and contacts checked and resolved against the
//! model, levels numbered, every per-cycle buffer allocated once.

use gid_rbd::{crba, Data, Force, JointKind, Model, Se3};
use gid_solve::{ActiveBound, BoxLcp, LcpStatus};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::kinematics::row_dof;
use super::objective::{set_row_bounds, update_finite_bounds};
use super::Controller;
use super::JointLevel;
use crate::contact::Contact;
use crate::error::ConfigError;
use crate::opspace::{body_support, dof_support, OpSpace};
use crate::realforce::RealForce;
use crate::report::{
    LevelReport, Output, RealForceMethod, RealForceReport, Report, Status, Timings,
};
use crate::settings::{validate_settings, Settings};
use crate::state::{ContactState, LevelState, ObjKind, Resolved, TaskState};
use crate::task::{JointSet, Objective, Space, Task, TaskId};
use crate::wheels::WheelConfig;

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
            if let Some(block) = &t.stiffness_block {
                let other = tasks
                    .iter()
                    .find(|o| o.stiffness_block.as_ref() == Some(block) && o.level != t.level);
                if let Some(o) = other {
                    return Err(ConfigError::invalid(
                        &t.name,
                        format!(
                            "stiffness_block '{block}' is at level {}, and at level {} in task \
                             '{}': a block is the rows of one level",
                            t.level, o.level, o.name
                        ),
                    ));
                }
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
                xdd_per_mobility: DVector::zeros(rows),
                stiffness_rows: task_states
                    .iter()
                    .any(|t| t.level == k && t.objective == ObjKind::Stiffness),
                lower: DVector::from_element(rows, f64::NEG_INFINITY),
                upper: DVector::from_element(rows, f64::INFINITY),
                lo_eff: DVector::zeros(rows),
                up_eff: DVector::zeros(rows),
                motion: vec![false; rows],
                finite_bounds: false,
                os: OpSpace::new(&model, Vec::new()),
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
                joint: None,
                blocks: Vec::new(),
                in_block: vec![false; rows],
            };
            let mut support = vec![Vec::new(); rows];
            for t in task_states.iter().filter(|t| t.level == k) {
                set_row_bounds(t, &mut lvl);
                for (i, &s) in t.select.iter().enumerate() {
                    let r = t.row0 + i;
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
            update_finite_bounds(&mut lvl);
            lvl.os = OpSpace::new(&model, support);
            // The level's stiffness blocks, in the order their names first appear.
            let mut names: Vec<&str> = Vec::new();
            for (t, st) in tasks
                .iter()
                .zip(&task_states)
                .filter(|(_, st)| st.level == k)
            {
                let Some(name) = t.stiffness_block.as_deref() else {
                    continue;
                };
                let b = match names.iter().position(|n| *n == name) {
                    Some(b) => b,
                    None => {
                        names.push(name);
                        lvl.blocks.push(Vec::new());
                        names.len() - 1
                    }
                };
                for i in 0..st.select.len() {
                    lvl.blocks[b].push(st.row0 + i);
                    lvl.in_block[st.row0 + i] = true;
                }
            }
            // Every row a joint row: the level may be solved without Λ⁻¹ (joint_level.rs).
            let mut dofs = vec![usize::MAX; rows];
            let mut all_joints = rows > 0;
            for t in task_states.iter().filter(|t| t.level == k) {
                all_joints &= matches!(t.space, Resolved::Joints { .. });
                for (i, &s) in t.select.iter().enumerate() {
                    dofs[t.row0 + i] = row_dof(&model, t, s);
                }
            }
            if all_joints {
                lvl.joint = JointLevel::new(nv, dofs);
            }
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
                    reduced: false,
                    adjustment_norm: 0.0,
                    residual_norm: 0.0,
                },
                saturations: Vec::with_capacity(nv + 2),
                timings: Timings::default(),
            },
        };

        let mut ctrl = Controller {
            cache: super::CycleCache::new(&model, &task_states),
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
            dinv_sqrt: vec![0.0; nv],
            safe_damping,
            last_q: DVector::zeros(model.nq),
            has_last_q: false,
            output,
            model,
        };
        ctrl.set_targets_from_state(&q0)
            .map_err(|e| ConfigError::invalid("initial targets", e.to_string()))?;
        Ok(ctrl)
    }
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
        Objective::Stiffness { stiffness, damping } => (
            ObjKind::Stiffness,
            expand("stiffness", stiffness)?,
            expand("damping", damping)?,
        ),
        Objective::Spring { stiffness, damping } => (
            ObjKind::Spring,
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
    if let Some(block) = &t.stiffness_block {
        if block.is_empty() {
            return Err(ConfigError::invalid(
                owner,
                "stiffness_block names no block (an empty name)",
            ));
        }
        if objective != ObjKind::Stiffness {
            return Err(ConfigError::invalid(
                owner,
                format!(
                    "stiffness_block '{block}' is for a `stiffness` objective, not '{}' (its \
                     gains are scaled by the block's mobility)",
                    match &t.objective {
                        Objective::None => "none",
                        Objective::Acceleration => "acceleration",
                        Objective::Velocity { .. } => "velocity",
                        Objective::Position { .. } => "position",
                        Objective::Impedance { .. } => "impedance",
                        Objective::Stiffness { .. } => "stiffness",
                        Objective::Spring { .. } => "spring",
                    }
                ),
            ));
        }
        if t.lower.is_some() || t.upper.is_some() {
            return Err(ConfigError::invalid(
                owner,
                format!(
                    "stiffness_block '{block}' with force bounds: the block's rows pass each \
                     other's spring forces, which a bound on one row would be bypassed \
                     through; drop the bounds or the block"
                ),
            ));
        }
    }
    if matches!(space, Resolved::Momentum)
        && matches!(
            objective,
            ObjKind::Gains | ObjKind::Stiffness | ObjKind::Spring
        )
    {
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
        name: t.name.as_str().into(),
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
