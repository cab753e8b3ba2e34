//! Grasp-force determination (paper III-C): a small GID of the grasped object alone.
//!
//! The object is a one-body model on a 6-DOF unactuated free joint. Its own motion objective (a
//! weak impedance of its pose toward a target) and gravity compensation give its virtual force;
//! the hands are contacts on it (contact frames with z along the normal, into the object) under
//! eq. 10, and the QP of eq. 5-6 finds the contact wrenches that realize the virtual force. A
//! friction too small for the weight makes the QP infeasible, reported as
//! `Status::Safe(SafeReason::Infeasible)` with zero wrenches, never a wrench that breaks eq. 10.
//! The reaction on each hand is minus the wrench on the object; to balance it, set the
//! force objective of the hand's pose task: the hand must push the object with the object's wrench
//! ([`GraspGid::hand_force_objective`]).

use gid_rbd::{Force, Inertia, JointKind, Model, ModelBuilder, Motion, Se3};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::contact::Contact;
use crate::controller::{Controller, ControllerBuilder, Settings};
use crate::error::{ConfigError, CycleError};
use crate::report::{Output, Status};
use crate::task::{Objective, Space, Task, TaskId};

/// The grasped object's inertial properties (paper: known to the controller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectSpec {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass in the object frame \[m\].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, object axes [kg m²].
    pub inertia: Matrix3<f64>,
}

impl ObjectSpec {
    /// A uniform box of mass `mass` and edge lengths `size`, its frame at the centre.
    pub fn uniform_box(mass: f64, size: [f64; 3]) -> ObjectSpec {
        let i = Inertia::solid_box(mass, size);
        ObjectSpec {
            mass,
            com: i.com,
            inertia: i.rot,
        }
    }
}

/// The object's GID: its model, pose task, contacts and QP.
#[derive(Clone, Debug)]
pub struct GraspGid {
    ctrl: Controller,
    pose: TaskId,
    q: [f64; 7],
    v: [f64; 6],
}

/// Name of the object's body and frame in its model.
pub const OBJECT_FRAME: &str = "object";

impl GraspGid {
    /// An object GID with a 6D impedance (eq. 4) of the object's pose, world axes, stiffness
    /// `k` [1/s²] and damping `d` [1/s], and the given contacts (their `frame` must be
    /// [`OBJECT_FRAME`]; placements in the object frame, z into the object).
    pub fn new(
        object: &ObjectSpec,
        contacts: Vec<Contact>,
        k: f64,
        d: f64,
    ) -> Result<GraspGid, ConfigError> {
        Self::with_settings(object, contacts, k, d, Settings::default())
    }

    /// [`new`](Self::new) with other controller settings (`allow_adjustment` is forced off: the
    /// object's wrench must be realized by the hands exactly, or the grasp is infeasible).
    pub fn with_settings(
        object: &ObjectSpec,
        contacts: Vec<Contact>,
        k: f64,
        d: f64,
        settings: Settings,
    ) -> Result<GraspGid, ConfigError> {
        let mut mb = ModelBuilder::new("grasped object", "world");
        mb.add_body(
            0,
            "object_joint",
            JointKind::Free,
            Se3::identity(),
            OBJECT_FRAME,
            Inertia::new(object.mass, object.com, object.inertia),
        )?;
        let model: Model = mb.build()?;
        if contacts.is_empty() {
            return Err(ConfigError::invalid("grasp", "no contact on the object"));
        }
        let mut b = ControllerBuilder::new(model);
        let pose = b.add_task(
            Task::new("object", Space::pose(OBJECT_FRAME)).objective(Objective::impedance(k, d)),
        );
        for c in contacts {
            b.add_contact(c);
        }
        b.settings(Settings {
            allow_adjustment: false,
            ..settings
        });
        let ctrl = b.build()?;
        let mut q = [0.0; 7];
        q[6] = 1.0;
        Ok(GraspGid {
            ctrl,
            pose,
            q,
            v: [0.0; 6],
        })
    }

    /// The object's controller (its model, tasks and contacts).
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    /// Sets the object's target pose (world).
    pub fn set_target(&mut self, pose: &Se3) -> Result<(), CycleError> {
        self.ctrl.set_pose_target(self.pose, pose)
    }

    /// Sets the object's target pose (world) with its velocity `[ω; v]` and acceleration
    /// `[ω̇; a]` (world axes, of the object frame's origin): a moving target's feedforward, so
    /// that the object's virtual force carries `m a` as well as the weight.
    pub fn set_target_motion(
        &mut self,
        pose: &Se3,
        velocity: &[f64; 6],
        acceleration: &[f64; 6],
    ) -> Result<(), CycleError> {
        self.ctrl.set_pose_target(self.pose, pose)?;
        self.ctrl.set_velocity_target(self.pose, velocity)?;
        self.ctrl.set_acceleration_target(self.pose, acceleration)
    }

    /// Moves contact `c` (in the order given): its frame in the object frame.
    pub fn set_contact_placement(&mut self, c: usize, placement: &Se3) -> Result<(), CycleError> {
        self.ctrl.set_contact_placement(c, placement)
    }

    /// Solves the object's GID for its estimated pose (world) and velocity (`[ω; ṗ]` of the
    /// object frame's origin, world axes). Never allocates.
    pub fn solve(&mut self, pose: &Se3, velocity: &Motion) -> Result<&Output, CycleError> {
        let quat = UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(pose.rot),
        );
        let c = quat.coords;
        self.q = [
            pose.trans.x,
            pose.trans.y,
            pose.trans.z,
            c[0],
            c[1],
            c[2],
            c[3],
        ];
        // The free joint's velocity is the body twist in body axes.
        let w = pose.rot.tr_mul(&velocity.ang);
        let p = pose.rot.tr_mul(&velocity.lin);
        self.v = [w.x, w.y, w.z, p.x, p.y, p.z];
        self.ctrl.compute(&self.q, &self.v)
    }

    /// Whether the last [`solve`](Self::solve) found admissible wrenches.
    pub fn feasible(&self) -> bool {
        !matches!(self.ctrl.output().report.status, Status::Safe(_))
    }

    /// The wrench the object receives at contact `c` (world axes, about the contact point).
    pub fn object_wrench(&self, c: usize) -> Option<Force> {
        self.ctrl.output().contact_wrenches_world.get(c).copied()
    }

    /// The force objective for the hand at contact `c`: the wrench the hand must exert on the
    /// object, i.e. the wrench on the object (world axes, about the contact point). Set it as
    /// the force objective `[moment; force]` of the hand's pose task taken at that point in world
    /// axes: `τ = Jᵀ f` then balances the reaction the hand feels, which is minus this wrench.
    /// `None` when the last solve was infeasible.
    pub fn hand_force_objective(&self, c: usize) -> Option<Force> {
        if !self.feasible() {
            return None;
        }
        self.object_wrench(c)
    }
}
