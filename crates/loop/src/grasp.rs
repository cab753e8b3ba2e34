//! The grasp supervisor (paper III-C): grasp forces from a small GID of the object alone, fed to
//! the hands' force objectives. A controller-side supervisor, generic over the robot: it is
//! given the hands' pose tasks and pads (links of the controller's model), and what the robot is
//! told about the object (mass, size, where it rests).
//!
//! When the grasp closes, each pad's place on the object is fixed where the pad is. From then
//! on, every GID cycle:
//! - the object's pose is estimated from the controller's own kinematics and the estimated
//!   state, as the middle of the pads (as in the paper), oriented as the first pad was relative
//!   to the object when it closed; its velocity likewise;
//! - the object's GID ([`GraspGid`]: a weak impedance of the object toward its target, its
//!   weight and the target's acceleration) gives each pad's wrench on the object under eq. 10
//!   (friction cone with the assumed friction times a margin, torsion, the pad's support
//!   polygon, the smallest and largest squeeze);
//! - each hand's impedance follows the object's target carried to its pad (the hands move as
//!   the object would), and the hand's force objective is that wrench, ramped in over the
//!   squeeze time.
//!
//! A grasp found infeasible before the object was ever moved is aborted: the squeeze is let go
//! and the hands back off their pads' normals; the object is then never lifted.

use gid_control::grasp::{GraspGid, ObjectSpec, OBJECT_FRAME};
use gid_control::{Contact, ContactModel, Controller, TaskId};
use gid_rbd::{forward_kinematics_velocity, Data, Model, Motion, ReferenceFrame, Se3};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use crate::trajectory::Segment;
use crate::LoopError;

/// One hand of a grasp: the pose task that carries it and its contact pad.
#[derive(Clone, Debug)]
pub struct GraspHand {
    /// The hand's pose task, taken about the pad's centre (world axes).
    pub task: TaskId,
    /// The pad's link in the controller's model.
    pub link: String,
    /// The pad's centre in the link frame [m].
    pub centre: Vector3<f64>,
    /// The pad's outward normal (toward the object) in the link frame.
    pub normal: Vector3<f64>,
}

/// How a grasp squeezes and lets go: the `[grasp]` keys of a scenario beside its hands and
/// object.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspLimits {
    /// Friction coefficient assumed between the pads and the object.
    pub friction: f64,
    /// Fraction of `friction` the object's GID may use (the rest is margin).
    pub friction_margin: f64,
    /// Torsional friction `μ_r` of eq. 10 [m].
    pub torsional_friction: f64,
    /// Smallest normal force per pad [N].
    pub min_normal_force: f64,
    /// Largest normal force per pad [N].
    pub max_normal_force: f64,
    /// Object impedance stiffness [1/s²] (eq. 4, per unit object inertia).
    pub stiffness: f64,
    /// Object impedance damping [1/s].
    pub damping: f64,
    /// Time the grasp wrenches ramp in over after closing [s].
    pub squeeze: f64,
    /// How far the hands back off along their pads' normals when a grasp is aborted [m].
    pub release_distance: f64,
    /// Over how long [s].
    pub release_time: f64,
}

/// What the grasp plans with.
#[derive(Clone, Debug)]
pub struct GraspSettings {
    /// The object's inertia, as the robot is told it.
    pub object: ObjectSpec,
    /// Where the robot is told the object rests (controller world).
    pub pose: Se3,
    /// Half the side of each square pad [m] (its support polygon).
    pub pad_half_side: f64,
    /// How it squeezes and lets go.
    pub limits: GraspLimits,
}

impl GraspSettings {
    /// Checks every value (finite, in range), naming the key.
    pub fn validate(&self) -> Result<(), LoopError> {
        let bad = |k: &str, why: String| Err(LoopError::invalid(format!("grasp.{k}"), why));
        let m = &self.object;
        if !(m.mass.is_finite() && m.mass > 0.0) {
            return bad("mass", format!("{} kg must be positive", m.mass));
        }
        for (k, x) in [
            ("friction", self.limits.friction),
            ("pad_half_side", self.pad_half_side),
            ("max_normal_force", self.limits.max_normal_force),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return bad(k, format!("{x} must be finite and > 0"));
            }
        }
        for (k, x) in [
            ("torsional_friction", self.limits.torsional_friction),
            ("min_normal_force", self.limits.min_normal_force),
            ("stiffness", self.limits.stiffness),
            ("damping", self.limits.damping),
            ("squeeze", self.limits.squeeze),
            ("release_distance", self.limits.release_distance),
            ("release_time", self.limits.release_time),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return bad(k, format!("{x} must be finite and >= 0"));
            }
        }
        if !(self.limits.friction_margin > 0.0 && self.limits.friction_margin <= 1.0) {
            return bad(
                "friction_margin",
                format!("{} must be in (0, 1]", self.limits.friction_margin),
            );
        }
        if self.limits.min_normal_force > self.limits.max_normal_force {
            return bad(
                "min_normal_force",
                format!(
                    "{} N is above max_normal_force {} N",
                    self.limits.min_normal_force, self.limits.max_normal_force
                ),
            );
        }
        Ok(())
    }
}

/// Where a grasp is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GraspState {
    /// Not closed yet.
    Open,
    /// Closed at this time [s]: the object's GID drives the hands.
    Closed(f64),
    /// Found infeasible at this time [s] before the object was moved: let go.
    Aborted(f64),
}

/// A pad resolved in the controller's model.
#[derive(Clone, Copy, Debug)]
struct Pad {
    task: TaskId,
    body: usize,
    /// The pad centre in the body, with the link's axes.
    at: Se3,
    normal: Vector3<f64>,
}

/// The grasp supervisor: see the module's documentation.
#[derive(Clone, Debug)]
pub struct GraspSupervisor {
    model: Model,
    data: Data,
    pads: Vec<Pad>,
    object: GraspGid,
    told: Se3,
    settings: GraspSettings,
    state: GraspState,
    close_requested: bool,
    moved: bool,
    /// The object's target trajectory (controller world).
    target: Segment,
    /// Each pad's pose in the object frame, fixed when the grasp closes.
    grip: Vec<Se3>,
    /// The object's pose in the first pad's frame, fixed with `grip`.
    object_in_first: Se3,
    /// The hands' back-off after an abort.
    retreat: Vec<Segment>,
    wrench: Vec<[f64; 6]>,
    commanded: Vec<[f64; 6]>,
    estimate: Se3,
    current_target: Se3,
    infeasible_cycles: u64,
}

impl GraspSupervisor {
    /// A grasp of the hands `hands` (at least one) of `ctrl`'s robot. Each hand's task must be
    /// a pose task about its pad's centre; checked at `q0` (controller configuration).
    pub fn new(
        ctrl: &mut Controller,
        q0: &[f64],
        hands: &[GraspHand],
        settings: GraspSettings,
    ) -> Result<GraspSupervisor, LoopError> {
        settings.validate()?;
        if hands.is_empty() {
            return Err(LoopError::invalid("grasp.hands", "names no hand"));
        }
        let model = ctrl.model().clone();
        let mut pads = Vec::with_capacity(hands.len());
        let mut data = Data::new(&model);
        gid_rbd::forward_kinematics(&model, &mut data, q0);
        for h in hands {
            let key = format!("grasp.hands ({})", h.link);
            let f = model.frame_id(&h.link).ok_or_else(|| {
                LoopError::invalid(&key, "no such link in the controller's model")
            })?;
            let fr = &model.frames[f];
            let normal = h
                .normal
                .try_normalize(1e-9)
                .ok_or_else(|| LoopError::invalid(&key, "the pad's normal is zero"))?;
            let at = fr.placement.compose(&Se3::from_translation(h.centre));
            let pad_pose = data.o_m_i[fr.body].compose(&at);
            let task_pose = ctrl
                .task_pose(h.task, q0)
                .map_err(|e| LoopError::invalid(&key, e))?;
            if (task_pose.trans - pad_pose.trans).norm() > 1e-9
                || (task_pose.rot - pad_pose.rot).norm() > 1e-9
            {
                return Err(LoopError::invalid(
                    &key,
                    "the hand's task is not a pose task about the pad's centre with the link's axes (give the task `frame` = the pad's link and `offset` = its centre)",
                ));
            }
            pads.push(Pad {
                task: h.task,
                body: fr.body,
                at,
                normal,
            });
        }
        let mu = settings.limits.friction * settings.limits.friction_margin;
        let contacts = (0..hands.len())
            .map(|k| Contact {
                max_normal_force: Some(settings.limits.max_normal_force),
                min_normal_force: settings.limits.min_normal_force,
                ..Contact::new(
                    &format!("pad_{k}"),
                    OBJECT_FRAME,
                    ContactModel::Surface {
                        mu_t: mu,
                        mu_r: settings.limits.torsional_friction,
                        dx: settings.pad_half_side,
                        dy: settings.pad_half_side,
                    },
                )
            })
            .collect();
        let object = GraspGid::new(
            &settings.object,
            contacts,
            settings.limits.stiffness,
            settings.limits.damping,
        )
        .map_err(|e| LoopError::invalid("grasp", e))?;
        let n = hands.len();
        let told = settings.pose;
        Ok(GraspSupervisor {
            model,
            data,
            pads,
            object,
            told,
            state: GraspState::Open,
            close_requested: false,
            moved: false,
            target: Segment::rest(told),
            grip: vec![Se3::identity(); n],
            object_in_first: Se3::identity(),
            retreat: vec![Segment::rest(told); n],
            wrench: vec![[0.0; 6]; n],
            commanded: vec![[0.0; 6]; n],
            estimate: told,
            current_target: told,
            infeasible_cycles: 0,
            settings,
        })
    }

    /// Closes the grasp at the next [`update`](Self::update): the pads' places on the object
    /// are fixed where they are then.
    pub fn close(&mut self) {
        if self.state == GraspState::Open {
            self.close_requested = true;
        }
    }

    /// Moves the object's target by `offset` (world axes) from where its target is at `t`, by
    /// a minimum-jerk motion over `duration`. Ignored unless the grasp is closed (an aborted
    /// grasp never moves the object).
    pub fn move_object(&mut self, offset: Vector3<f64>, duration: f64, t: f64) {
        if !matches!(self.state, GraspState::Closed(_)) {
            return;
        }
        let (from, _, _) = self.target.at(t);
        self.target = Segment {
            a: from,
            b: Se3::new(from.rot, from.trans + offset),
            t0: t,
            duration,
        };
        self.moved = true;
    }

    /// Where the robot is told the object rests (controller world).
    pub fn told(&self) -> Se3 {
        self.told
    }

    /// The object's GID (its last solve: wrenches, feasibility).
    pub fn object(&self) -> &GraspGid {
        &self.object
    }

    /// Where the grasp is.
    pub fn state(&self) -> GraspState {
        self.state
    }

    /// The hands' pose tasks, in order.
    pub fn hand_tasks(&self) -> impl Iterator<Item = TaskId> + '_ {
        self.pads.iter().map(|p| p.task)
    }

    /// GID cycles in which the object's GID found no admissible wrenches.
    pub fn infeasible_cycles(&self) -> u64 {
        self.infeasible_cycles
    }

    /// The object's estimated pose (controller world): the middle of the pads.
    pub fn estimate(&self) -> Se3 {
        self.estimate
    }

    /// The object's target (controller world): where it was told the object rests until the
    /// grasp closes.
    pub fn target(&self) -> Se3 {
        self.current_target
    }

    /// Hand `k`'s commanded force on the object, split into its normal part (along the pad's
    /// normal) and the size of the rest [N].
    pub fn commanded_force(&self, k: usize) -> (f64, f64) {
        let (Some(c), Some(g), Some(p)) =
            (self.commanded.get(k), self.grip.get(k), self.pads.get(k))
        else {
            return (0.0, 0.0);
        };
        let f = Vector3::new(c[3], c[4], c[5]);
        let n = self.current_target.rot * g.rot * p.normal;
        let fn_ = f.dot(&n);
        (fn_, (f.norm_squared() - fn_ * fn_).max(0.0).sqrt())
    }

    fn pad_pose(&self, k: usize) -> Se3 {
        let p = &self.pads[k];
        self.data.o_m_i[p.body].compose(&p.at)
    }

    fn pad_velocity(&self, k: usize) -> Motion {
        let p = &self.pads[k];
        gid_rbd::body_point_velocity(&self.data, p.body, &p.at, ReferenceFrame::LocalWorldAligned)
    }

    fn estimate_object(&self) -> (Se3, Motion) {
        let n = self.pads.len() as f64;
        let (mut c, mut w, mut v) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for k in 0..self.pads.len() {
            c += self.pad_pose(k).trans / n;
            let m = self.pad_velocity(k);
            w += m.ang / n;
            v += m.lin / n;
        }
        let rot = self.pad_pose(0).rot * self.object_in_first.rot;
        (Se3::new(rot, c), Motion::new(w, v))
    }

    fn fix_grip(&mut self) {
        let n = self.pads.len() as f64;
        let centre: Vector3<f64> = (0..self.pads.len())
            .map(|k| self.pad_pose(k).trans / n)
            .sum();
        let obj = Se3::new(self.told.rot, centre);
        let inv = obj.inverse();
        for k in 0..self.pads.len() {
            let g = inv.compose(&self.pad_pose(k));
            // Contact frame: at the pad centre, z along the pad's normal (into the object), x
            // along the object's x (or y, were the normal along x).
            let z = g.rot * self.pads[k].normal;
            let a = if z.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let x = (a - z * z.dot(&a)).normalize();
            let y = z.cross(&x);
            let placement = Se3::new(Matrix3::from_columns(&[x, y, z]), g.trans);
            // The placement is finite (a unit frame at a finite point).
            let _ = self.object.set_contact_placement(k, &placement);
            self.grip[k] = g;
        }
        self.object_in_first = self.pad_pose(0).inverse().compose(&obj);
        self.target = Segment::rest(obj);
    }

    /// One GID cycle's supervision at time `t`, from the estimated `q` and `v`: sets the
    /// hands' targets and force objectives once the grasp is closed. Never allocates.
    pub fn update(&mut self, ctrl: &mut Controller, q: &[f64], v: &[f64], t: f64) {
        forward_kinematics_velocity(&self.model, &mut self.data, q, v);
        if self.state == GraspState::Open {
            if !self.close_requested {
                let n = self.pads.len() as f64;
                self.estimate = Se3::from_translation(
                    (0..self.pads.len())
                        .map(|k| self.pad_pose(k).trans / n)
                        .sum(),
                );
                return;
            }
            self.fix_grip();
            self.state = GraspState::Closed(t);
        }
        if let GraspState::Aborted(_) = self.state {
            self.hold_retreat(ctrl, t);
            return;
        }
        let (est, vel) = self.estimate_object();
        self.estimate = est;
        let (target, tv, ta) = self.target.at(t);
        self.current_target = target;
        let solved = self.object.set_target_motion(&target, &tv, &ta).is_ok()
            && self.object.solve(&est, &vel).is_ok()
            && self.object.feasible();
        if solved {
            for (k, w) in self.wrench.iter_mut().enumerate() {
                if let Some(f) = self.object.hand_force_objective(k) {
                    *w = [f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z];
                }
            }
        } else {
            self.infeasible_cycles += 1;
            if !self.moved {
                self.abort(t);
                self.hold_retreat(ctrl, t);
                return;
            }
        }
        let closed_at = match self.state {
            GraspState::Closed(t0) => t0,
            _ => t,
        };
        let ramp = if self.settings.limits.squeeze > 0.0 {
            ((t - closed_at) / self.settings.limits.squeeze).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (om, al) = (
            Vector3::new(tv[0], tv[1], tv[2]),
            Vector3::new(ta[0], ta[1], ta[2]),
        );
        for k in 0..self.pads.len() {
            let pose = target.compose(&self.grip[k]);
            // The pad moves with the object's target as a point of the same rigid body.
            let r = pose.trans - target.trans;
            let vp = Vector3::new(tv[3], tv[4], tv[5]) + om.cross(&r);
            let ap = Vector3::new(ta[3], ta[4], ta[5]) + al.cross(&r) + om.cross(&om.cross(&r));
            let vel = [om.x, om.y, om.z, vp.x, vp.y, vp.z];
            let acc = [al.x, al.y, al.z, ap.x, ap.y, ap.z];
            let task = self.pads[k].task;
            let f = self.wrench[k].map(|x| x * ramp);
            self.commanded[k] = f;
            // The hands' tasks are pose tasks (checked in `new`): these cannot fail but on a
            // non-finite value, which the controller's own cycle then reports.
            let _ = ctrl.set_pose_target(task, &pose);
            let _ = ctrl.set_velocity_target(task, &vel);
            let _ = ctrl.set_acceleration_target(task, &acc);
            let _ = ctrl.set_force(task, &f);
        }
    }

    fn abort(&mut self, t: f64) {
        self.state = GraspState::Aborted(t);
        let (target, _, _) = self.target.at(t);
        for k in 0..self.pads.len() {
            let at = target.compose(&self.grip[k]);
            let back = at.rot * self.pads[k].normal * (-self.settings.limits.release_distance);
            self.retreat[k] = Segment {
                a: at,
                b: Se3::new(at.rot, at.trans + back),
                t0: t,
                duration: self.settings.limits.release_time,
            };
            self.commanded[k] = [0.0; 6];
        }
    }

    fn hold_retreat(&mut self, ctrl: &mut Controller, t: f64) {
        for k in 0..self.pads.len() {
            let (pose, vel, acc) = self.retreat[k].at(t);
            let task = self.pads[k].task;
            let _ = ctrl.set_pose_target(task, &pose);
            let _ = ctrl.set_velocity_target(task, &vel);
            let _ = ctrl.set_acceleration_target(task, &acc);
            let _ = ctrl.set_force(task, &[0.0; 6]);
        }
    }
}
