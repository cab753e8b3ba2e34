//! The whole robot as the world has it: a 6-DOF base on the ground, carried by two driven wheels
//! that roll without slipping while friction allows and two ball casters, every joint behind its
//! actuator plant, scripted human forces, and sensors as the only outputs.
//!
//! # The step (`dt`, 250 µs by default: one IJU period)
//! 1. **Actuation**: each drive advances over `dt` (its own 25 µs substeps) against its link held
//!    at the step's start; the mean spring (gear + sensor) torque `τ̄` acts on the link, and is
//!    what the joint torque sensor and [`RobotPlant::drive_torques`] report (the link's own
//!    velocity change within the step corrects it by `−(c + dt k) Δv`, step 2).
//! 2. **Smooth dynamics**: `v* = v + dt M⁻¹ (τ − b + Σ Jᵢᵀ fᵢ)` with `M = H + dt C + dt² K`:
//!    `H` by CRBA and its sparse factorization, `K` and `C` the drives' gear spring stiffness and
//!    damping on the diagonal (the link side of each spring taken implicitly in the velocity
//!    change, so that light modes on stiff springs stay stable in any posture), the human forces
//!    `fᵢ` included.
//!    The ball casters are sprung (a stiff suspension, `caster_stiffness`, `caster_damping`) and
//!    frictionless: their push on the base is one of these forces. A rigid four-point support
//!    would leave the load split between wheels and casters undetermined (and with it the
//!    wheels' traction); the suspension fixes it as on a real base.
//! 3. **Wheel contacts** (velocity level, as in Anitescu's time-stepping): the contact impulses
//!    `λ` solve the convex QP `min ½ λᵀ(G + εI)λ + λᵀ b`, with `G = J_c M⁻¹ J_cᵀ` and `b` the
//!    contact velocities of `v*` plus the gap over `dt`, under `λ_n ≥ 0` and the friction
//!    pyramid `|λ_t| ≤ μ λ_n` (longitudinal and lateral). Where friction holds, the wheel's
//!    contact point ends the step at rest: rolling without slipping. `v = v* + M⁻¹ J_cᵀ λ`.
//! 4. **Positions**: `q ← q ⊕ dt v` (semi-implicit Euler), quaternion renormalized.

/// A speed no part of a robot reaches [rad/s, m/s]: beyond it [`RobotPlant::has_diverged`].
pub const DIVERGED_SPEED: f64 = 1e3;

mod build;
mod ground;
mod interaction;
mod scene_contacts;
mod step;

pub use interaction::{Interaction, Profile, Push};
pub use scene_contacts::PadForce;

use ground::SoleGeom;

use gid_rbd::{
    body_point_velocity, forward_kinematics_velocity, rnea_with_forces, Data, Force, Model,
    OperationalSpace, ReferenceFrame, Se3,
};
use gid_solve::DenseQp;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Rotation3, Vector3};

use crate::actuator::{Actuator, Rng, TorqueSensor};
use crate::scene::{ContactParams, Scene};
use ground::Contact;
use interaction::ResolvedInteraction;
use scene_contacts::{ActivePoint, ObjectGeom, PadGeom};

/// Settings of the plant, all with a default.
#[derive(Clone, Debug)]
pub struct PlantSettings {
    /// Multibody step [s].
    pub dt: f64,
    /// Friction coefficient between the wheels and the floor.
    pub wheel_friction: f64,
    /// Scale of every link's mass and inertia (the plant's truth; the controller keeps its own).
    pub mass_scale: f64,
    /// Scale of every drive's friction.
    pub friction_scale: f64,
    /// Fraction of a penetration removed per step.
    pub baumgarte: f64,
    /// Contact softness ε added to the Delassus diagonal [m/(N·s²)·s].
    pub softness: f64,
    /// Seed of the sensors' noise.
    pub seed: u64,
    /// Stiffness of each caster's suspension [N/m].
    pub caster_stiffness: f64,
    /// Damping of each caster's suspension [N·s/m].
    pub caster_damping: f64,
    /// An object to handle, its supports and the robot's pads (none by default).
    pub scene: Option<Scene>,
}

impl Default for PlantSettings {
    fn default() -> Self {
        PlantSettings {
            dt: 250e-6,
            wheel_friction: 0.9,
            mass_scale: 1.0,
            friction_scale: 1.0,
            baumgarte: 0.2,
            softness: 1e-4,
            seed: 1,
            caster_stiffness: 3e5,
            caster_damping: 3000.0,
            scene: None,
        }
    }
}

/// An error building the plant.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The URDF failed to load.
    #[error(transparent)]
    Model(#[from] gid_rbd::ModelError),
    /// The robot file's URDF failed to load.
    #[error(transparent)]
    Robot(#[from] gid_robot::RobotError),
    /// An actuator's parameters are invalid.
    #[error("joint '{joint}': {source}")]
    Actuator {
        /// The joint.
        joint: String,
        /// Why.
        source: crate::actuator::ActuatorError,
    },
    /// Something the plant needs is missing or inconsistent.
    #[error("{0}")]
    Setup(String),
}

/// One actuated joint of the plant.
struct Drive {
    name: String,
    q_index: usize,
    v_index: usize,
    actuator: Actuator,
    sensor: Option<TorqueSensor>,
    /// Mean spring torque over the last step.
    tau: f64,
}

/// What the sensors read this step: the only output the controllers get.
#[derive(Clone, Debug, Default)]
pub struct Sensors {
    /// Motor encoder counters, one per drive in [`RobotPlant::drive_names`] order.
    pub encoder_counts: Vec<i32>,
    /// Joint torque sensor readings [N·m], NaN for drives without one.
    pub joint_torque: Vec<f64>,
    /// The inertial unit's reading, if the robot file has an `[imu]`.
    pub imu: Option<ImuReading>,
}

/// What an inertial unit on a link reads: its orientation (as its onboard attitude filter
/// gives it, gravity-aligned with the world's yaw) and its gyro, both with noise; the gyro
/// with a constant bias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReading {
    /// Orientation of the link's frame in the world (link axes to world axes).
    pub orientation: Matrix3<f64>,
    /// Angular velocity of the link in its own axes [rad/s].
    pub angular_velocity: Vector3<f64>,
}

/// The plant's inertial unit.
struct ImuGeom {
    body: usize,
    /// The IMU frame's axes in the body frame.
    rot: Matrix3<f64>,
    gyro_noise: f64,
    orientation_noise: f64,
    bias: Vector3<f64>,
    rng: Rng,
}

/// What touches what in a [`ContactForce`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactKind {
    /// A driven wheel rolling on the floor (index 0: left, 1: right).
    Wheel,
    /// A sprung ball caster on the floor (index: its place in the robot file's `casters`).
    Caster,
    /// A corner of a robot file's `[[sole]]` on the floor (index: the sole's place there).
    Sole,
    /// A corner of one of the scene's pads on the object (index: the pad's place in the scene).
    Pad,
    /// A corner of the scene's object on a support (index: the support's place in the scene).
    Support,
}

/// The force one contact point transmitted in the last step, as the plant applied it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// What kind of contact it is.
    pub kind: ContactKind,
    /// Which one of its kind.
    pub index: usize,
    /// The body the force acts on (its link: [`RobotPlant::contact_link`]): the wheel, the
    /// caster's or sole's link, the pad's link, or the object for a support.
    pub body: usize,
    /// Where it acts (world) [m].
    pub point: Vector3<f64>,
    /// The force on `body` (world axes) [N]: normal and friction.
    pub force: Vector3<f64>,
}

/// The whole robot with its wheels on the ground.
pub struct RobotPlant {
    model: Model,
    data: Data,
    settings: PlantSettings,
    q: Vec<f64>,
    v: Vec<f64>,
    t: f64,
    drives: Vec<Drive>,
    contacts: Vec<Contact>,
    /// Suspended ball casters: (frame at the ball centre, ball radius).
    casters: Vec<(usize, f64)>,
    interactions: Vec<ResolvedInteraction>,
    fext: Vec<Force>,
    tau: Vec<f64>,
    object: Option<ObjectGeom>,
    /// Static supports: (centre, half extents), world axes.
    supports: Vec<(Vector3<f64>, Vector3<f64>)>,
    pads: Vec<PadGeom>,
    contact_params: ContactParams,
    active: Vec<ActivePoint>,
    pad_forces: Vec<PadForce>,
    support_force: Vector3<f64>,
    /// Rows and inequality rows of the wheels in the contact QP.
    wheel_rows: usize,
    wheel_in: usize,
    // Contact solve buffers (sized for every point touching at once).
    jc: DMatrix<f64>,
    j6: Matrix6xX<f64>,
    j6b: Matrix6xX<f64>,
    /// Operational spaces by number of rows (made the first time a count occurs).
    os_cache: Vec<Option<OperationalSpace>>,
    g: DMatrix<f64>,
    b: DVector<f64>,
    cin: DMatrix<f64>,
    din: DVector<f64>,
    qp: DenseQp,
    lambda: DVector<f64>,
    x: Vec<f64>,
    zero: Vec<f64>,
    q_prev: Vec<f64>,
    /// Velocity at the start of the last step, and the mean acceleration over it.
    v_prev: Vec<f64>,
    acc: Vec<f64>,
    contact_forces: Vec<Vector3<f64>>,
    /// Every contact point's force of the last step.
    contact_list: Vec<ContactForce>,
    /// Per wheel: its body, contact point and axes (normal, longitudinal, lateral) this step.
    wheel_geom: Vec<(usize, Vector3<f64>, [Vector3<f64>; 3])>,
    /// Per caster: its body, contact point and force this step.
    caster_points: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    /// The soles, and their names.
    soles: Vec<SoleGeom>,
    sole_names: Vec<String>,
    imu: Option<ImuGeom>,
    contact_failures: u64,
    sensors: Sensors,
}

impl RobotPlant {
    /// Names of the drives, in the order of commands and sensors.
    pub fn drive_names(&self) -> Vec<&str> {
        self.drives.iter().map(|d| d.name.as_str()).collect()
    }

    /// Sets the torque command of every drive [N·m at the joint], in [`drive_names`](Self::drive_names) order.
    pub fn set_commands(&mut self, torques: &[f64]) {
        for (d, &t) in self.drives.iter_mut().zip(torques) {
            d.actuator.set_command(t);
        }
    }

    /// The sensors as of the end of the last step.
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The step [s].
    pub fn dt(&self) -> f64 {
        self.settings.dt
    }

    /// What a 6-axis force/torque sensor at the frame `frame` reads (evaluation only, as the
    /// paper's wrist sensors): the wrench that the part of the robot beyond the frame's joint
    /// receives through it, in the frame's axes about its origin, from the last step's mean
    /// accelerations and the human forces of that step (Newton-Euler over the subtree).
    pub fn force_sensor(&mut self, frame: usize) -> Force {
        let m = &self.model;
        rnea_with_forces(
            m,
            &mut self.data,
            &self.q_prev,
            &self.v_prev,
            &self.acc,
            &self.fext,
        );
        let f = &m.frames[frame];
        f.placement.inv_act_force(&self.data.f[f.body])
    }

    /// Whether the whole state is finite (a diverging run shows here before anything else).
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.v.iter()).all(|x| x.is_finite())
    }

    /// Whether the run has left physics: a non-finite state, or a velocity beyond
    /// [`DIVERGED_SPEED`] (no joint, wheel or base of a robot gets near it, while an unstable
    /// integration passes it within milliseconds, long before anything overflows).
    pub fn has_diverged(&self) -> bool {
        !self.is_finite() || self.v.iter().any(|x| x.abs() > DIVERGED_SPEED)
    }

    /// The plant's model (the truth: for evaluation and logging, never for the controller).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// True configuration (free base first: position, quaternion; then the joints).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// True velocity (base spatial velocity in base coordinates, then the joints).
    pub fn v(&self) -> &[f64] {
        &self.v
    }

    /// World pose of a frame (link) of the true robot.
    pub fn frame_pose(&mut self, frame: usize) -> Se3 {
        gid_rbd::forward_kinematics(&self.model, &mut self.data, &self.q);
        let f = &self.model.frames[frame];
        self.data.o_m_i[f.body].compose(&f.placement)
    }

    /// The world pose of body `body` (truth, for evaluation).
    pub fn body_pose(&mut self, body: usize) -> Se3 {
        gid_rbd::forward_kinematics(&self.model, &mut self.data, &self.q);
        self.data.o_m_i[body]
    }

    /// The true robot's centre of mass in the world [m] (the links under its base; a scene's
    /// object is left out), for evaluation.
    pub fn center_of_mass(&mut self) -> Vector3<f64> {
        gid_rbd::center_of_mass(&self.model, &mut self.data, &self.q);
        self.data.subtree_com[1]
    }

    /// Kinetic energy of the links (drives' rotors excluded) [J].
    pub fn kinetic_energy(&mut self) -> f64 {
        forward_kinematics_velocity(&self.model, &mut self.data, &self.q, &self.v);
        gid_rbd::kinetic_energy(&self.model, &self.data)
    }

    /// Every contact point's force in the last step: wheels, casters, sole corners, pad
    /// corners, the object's corners on supports (truth, for evaluation, logs and the replay).
    pub fn contacts(&self) -> &[ContactForce] {
        &self.contact_list
    }

    /// The link a contact's force acts on.
    pub fn contact_link(&self, c: &ContactForce) -> &str {
        &self.model.body_names[c.body]
    }

    /// A contact's name: the sole's for a sole corner, its link's otherwise.
    pub fn contact_name(&self, c: &ContactForce) -> &str {
        match c.kind {
            ContactKind::Sole => &self.sole_names[c.index],
            _ => self.contact_link(c),
        }
    }

    /// The soles' names, in the robot file's order.
    pub fn sole_names(&self) -> &[String] {
        &self.sole_names
    }

    /// Steps whose contact problem failed to solve (impulses then zero).
    pub fn contact_failures(&self) -> u64 {
        self.contact_failures
    }

    /// Torque each drive's spring transmitted to its link over the last step [N·m].
    pub fn drive_torques(&self) -> impl Iterator<Item = f64> + '_ {
        self.drives.iter().map(|d| d.tau)
    }

    fn read_sensors(&mut self) {
        self.sensors.encoder_counts.clear();
        self.sensors.joint_torque.clear();
        for d in &mut self.drives {
            self.sensors
                .encoder_counts
                .push(d.actuator.encoder_counts());
            let t = match &mut d.sensor {
                Some(s) => s.read(d.tau),
                None => f64::NAN,
            };
            self.sensors.joint_torque.push(t);
        }
        if let Some(imu) = &mut self.imu {
            forward_kinematics_velocity(&self.model, &mut self.data, &self.q, &self.v);
            let w = body_point_velocity(
                &self.data,
                imu.body,
                &Se3::identity(),
                ReferenceFrame::Local,
            )
            .ang;
            let mut noise = |s: f64| {
                Vector3::new(
                    s * imu.rng.normal(),
                    s * imu.rng.normal(),
                    s * imu.rng.normal(),
                )
            };
            let gyro = imu.rot.transpose() * w + imu.bias + noise(imu.gyro_noise);
            let tilt = Rotation3::new(noise(imu.orientation_noise));
            self.sensors.imu = Some(ImuReading {
                orientation: self.data.o_m_i[imu.body].rot * imu.rot * tilt.matrix(),
                angular_velocity: gyro,
            });
        }
    }
}
