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

use gid_rbd::{
    body_point_jacobian, body_point_velocity, crba, factorize_mass_matrix,
    forward_kinematics_velocity, integrate, normalize, rnea_with_forces, solve_mass_matrix,
    update_frame_placements, BaseKind, Data, Force, Inertia, JointKind, Model, ModelBuilder,
    Motion, OperationalSpace, ReferenceFrame, Se3, Shape, UrdfOptions,
};
use gid_solve::{DenseQp, QpProblem, QpStatus};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

use crate::actuator::{Actuator, TorqueSensor};
use crate::robot::actuator_params;
use crate::scene::{
    box_corners, normal_force, penetration, tangents, ContactParams, Scene, OCTAGON,
    OCTAGON_APOTHEM,
};
use gid_robot::{Base, RobotFile};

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

/// A time profile: zero before `start`, ramping linearly to one over `ramp`, held, and ramping
/// back to zero so that it ends at `start + duration`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// Start time [s].
    pub start: f64,
    /// Total duration [s].
    pub duration: f64,
    /// Ramp time at each end [s].
    pub ramp: f64,
}

impl Profile {
    /// The profile's value at time `t`, in `[0, 1]`.
    pub fn at(&self, t: f64) -> f64 {
        let end = self.start + self.duration;
        if t <= self.start || t >= end {
            return 0.0;
        }
        let r = self.ramp.max(1e-9).min(0.5 * self.duration);
        ((t - self.start) / r).min((end - t) / r).min(1.0)
    }
}

/// What a human does to the robot.
#[derive(Clone, Debug, PartialEq)]
pub enum Push {
    /// A force and a moment (world axes) applied at the point.
    Wrench {
        /// Force [N], world axes.
        force: Vector3<f64>,
        /// Moment [N·m], world axes.
        torque: Vector3<f64>,
    },
    /// A spring-damper pulling the point toward a target that starts where the point was at the
    /// start plus `offset` and moves at `velocity` (a person holding the hand and walking off):
    /// `f = s(t) (k (p̄(t) − p) + c (v̄ − ṗ))`, `p̄(t) = p₀ + offset + v̄ (t − t₀)`.
    Spring {
        /// Target offset from the point's position at the start [m], world axes.
        offset: Vector3<f64>,
        /// Target velocity `v̄` [m/s], world axes.
        velocity: Vector3<f64>,
        /// Stiffness [N/m].
        stiffness: f64,
        /// Damping [N·s/m].
        damping: f64,
    },
}

/// A scripted human interaction on a link.
#[derive(Clone, Debug)]
pub struct Interaction {
    /// The link pushed.
    pub link: String,
    /// The point of application, in the link's frame.
    pub point: Vector3<f64>,
    /// What is applied.
    pub push: Push,
    /// When.
    pub profile: Profile,
}

struct ResolvedInteraction {
    body: usize,
    point_in_body: Vector3<f64>,
    push: Push,
    profile: Profile,
    /// Where the point was, and when, as the interaction began.
    anchor: Option<(Vector3<f64>, f64)>,
    /// Force and moment (world axes, moment about the point) of the last step.
    applied: (Vector3<f64>, Vector3<f64>),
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

/// A ground contact of the plant.
#[derive(Clone, Copy)]
enum Contact {
    /// A wheel (body, radius): a rolling contact with friction.
    Wheel { body: usize, radius: f64 },
}

/// The object on its free joint.
struct ObjectGeom {
    body: usize,
    q_index: usize,
    v_index: usize,
    half: Vector3<f64>,
}

/// A pad's contact points.
struct PadGeom {
    body: usize,
    /// The four corners in the body frame.
    points: [Vector3<f64>; 4],
    /// The pad's centre in the body frame.
    centre: Vector3<f64>,
}

/// A point contact touching this step, with its normal force already applied.
#[derive(Clone, Copy)]
struct ActivePoint {
    /// The body the normal force `+n f_n` acts on.
    a: usize,
    /// The other body (`None`: the static world), which receives `−n f_n`.
    b: Option<usize>,
    /// The contact point (world).
    p: Vector3<f64>,
    /// The normal (world), pointing into `a`'s side.
    n: Vector3<f64>,
    /// Tangents (world).
    t1: Vector3<f64>,
    t2: Vector3<f64>,
    f_n: f64,
    mu: f64,
    /// The pad it belongs to, if any.
    pad: Option<usize>,
}

/// The force a pad exerts on the object, summed over its points [N], world axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PadForce {
    /// Normal part (along the pad's normals, pushing the object).
    pub normal: f64,
    /// The whole force on the object (normal + friction) [N], world axes.
    pub force: Vector3<f64>,
    /// The tangential (friction) part of `force` [N], world axes.
    pub tangential: Vector3<f64>,
    /// Moment of the pad's forces on the object about the pad's centre [N·m], world axes.
    pub moment: Vector3<f64>,
    /// Points of the pad touching the object.
    pub points: usize,
    /// Points whose friction is on the cone's edge (sliding).
    pub sliding_points: usize,
}

/// What the sensors read this step: the only output the controllers get.
#[derive(Clone, Debug, Default)]
pub struct Sensors {
    /// Motor encoder counters, one per drive in [`RobotPlant::drive_names`] order.
    pub encoder_counts: Vec<i32>,
    /// Joint torque sensor readings [N·m], NaN for drives without one.
    pub joint_torque: Vec<f64>,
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
    contact_failures: u64,
    sensors: Sensors,
}

/// Rows of the contact problem per contact.
fn rows_of(c: &Contact) -> usize {
    match c {
        Contact::Wheel { .. } => 3,
    }
}

impl RobotPlant {
    /// Builds the plant from the robot file (read once by the caller, e.g. the closed loop), at
    /// the posture `initial` (joint name, value; others zero). A wheeled base stands on the
    /// floor at the origin, on its wheels and casters; a fixed base is bolted to the world at
    /// its URDF root. A free base is refused: the plant has no ground contacts for feet yet.
    pub fn new(
        rf: &RobotFile,
        settings: PlantSettings,
        initial: &[(String, f64)],
    ) -> Result<Self, PlantError> {
        let file = rf.path.display().to_string();
        let base = match &rf.base {
            Base::Wheeled(_) => BaseKind::Free,
            Base::Fixed(_) => BaseKind::Fixed,
            Base::Free(_) => {
                return Err(PlantError::Setup(format!(
                    "{file}: [base] kind = \"free\": the plant models no ground contacts for a free base yet"
                )))
            }
        };
        let um = rf.urdf_model(&UrdfOptions {
            base,
            locked_joints: vec![],
        })?;
        let mut model = um.model;
        for (key, x) in [
            ("mass_scale", settings.mass_scale),
            ("friction_scale", settings.friction_scale),
            ("dt", settings.dt),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(PlantError::Setup(format!(
                    "plant {key} = {x} must be finite and > 0"
                )));
            }
        }
        for inertia in model.inertias.iter_mut() {
            inertia.mass *= settings.mass_scale;
            inertia.rot *= settings.mass_scale;
        }
        // Drives for every movable joint but the base.
        let mut drives = Vec::new();
        for (k, j) in model.joints.iter().enumerate().skip(1) {
            if matches!(j.kind, JointKind::Free | JointKind::Planar) {
                continue;
            }
            let class = rf.actuator_of(&j.name).ok_or_else(|| {
                PlantError::Setup(format!(
                    "{file}: joint '{}' has no entry in [joints]",
                    j.name
                ))
            })?;
            let params = actuator_params(class, settings.friction_scale);
            let actuator = Actuator::new(params).map_err(|source| PlantError::Actuator {
                joint: j.name.clone(),
                source,
            })?;
            let sensor = class.torque_sensor.then(|| {
                TorqueSensor::new(
                    &params,
                    settings.seed.wrapping_mul(7919).wrapping_add(k as u64),
                )
            });
            drives.push(Drive {
                name: j.name.clone(),
                q_index: j.q_index,
                v_index: j.v_index,
                actuator,
                sensor,
                tau: 0.0,
            });
        }
        // Contacts from the collision primitives: the wheels' cylinders, the casters' spheres.
        let mut contacts = Vec::new();
        let mut casters = Vec::new();
        if let Some(w) = rf.wheels() {
            for wheel in [&w.left_joint, &w.right_joint] {
                let body = model.joint_id(wheel).ok_or_else(|| {
                    PlantError::Setup(format!("wheel joint '{wheel}' is not in the URDF"))
                })?;
                let radius = um
                    .collisions
                    .iter()
                    .find_map(|c| match (c.link == model.body_names[body], &c.shape) {
                        (true, Shape::Cylinder { radius, .. }) => Some(*radius),
                        _ => None,
                    })
                    .unwrap_or(w.radius);
                contacts.push(Contact::Wheel { body, radius });
            }
            for name in &w.casters {
                let radius = um
                    .collisions
                    .iter()
                    .find_map(|c| match (&c.shape, c.link == *name) {
                        (Shape::Sphere { radius }, true) => Some(*radius),
                        _ => None,
                    })
                    .ok_or_else(|| {
                        PlantError::Setup(format!("caster '{name}' has no collision sphere"))
                    })?;
                let frame = model
                    .frame_id(name)
                    .ok_or_else(|| PlantError::Setup(format!("caster '{name}' has no frame")))?;
                casters.push((frame, radius));
            }
        }
        let wheel_rows: usize = contacts.iter().map(rows_of).sum();
        let wheels = contacts
            .iter()
            .filter(|c| matches!(c, Contact::Wheel { .. }))
            .count();
        let wheel_in = contacts.len() + 4 * wheels;
        // The scene: the object appended on its own free joint, pads resolved on their links.
        let mut object = None;
        let mut supports = Vec::new();
        let mut pads = Vec::new();
        let mut contact_params = ContactParams::default();
        if let Some(scene) = &settings.scene {
            let o = &scene.object;
            contact_params = scene.contact;
            contact_params.validate().map_err(PlantError::Setup)?;
            if !(o.mass.is_finite()
                && o.mass > 0.0
                && o.size.iter().all(|x| x.is_finite() && *x > 0.0))
            {
                return Err(PlantError::Setup(format!(
                    "object '{}': mass {} and size {:?} must be positive",
                    o.name,
                    o.mass,
                    o.size.as_slice()
                )));
            }
            for p in &scene.pads {
                let f = model.require_frame(&p.link)?;
                let frame = &model.frames[f];
                let n = p.normal.try_normalize(1e-9);
                let u = n.map(|n| p.axis - n * n.dot(&p.axis));
                let (n, u) = match (n, u.and_then(|u| u.try_normalize(1e-9))) {
                    (Some(n), Some(u)) => (n, u),
                    _ => {
                        return Err(PlantError::Setup(format!(
                        "pad on '{}': normal {:?} and axis {:?} must be non-zero and not parallel",
                        p.link,
                        p.normal.as_slice(),
                        p.axis.as_slice()
                    )))
                    }
                };
                if !(p.half_side.is_finite() && p.half_side > 0.0) {
                    return Err(PlantError::Setup(format!(
                        "pad on '{}': half side {} must be positive",
                        p.link, p.half_side
                    )));
                }
                let w = n.cross(&u);
                let mut points = [Vector3::zeros(); 4];
                for (k, pt) in points.iter_mut().enumerate() {
                    let (a, b) = (
                        if k & 1 == 1 { 1.0 } else { -1.0 },
                        if k & 2 == 2 { 1.0 } else { -1.0 },
                    );
                    let local = p.centre + (u * a + w * b) * p.half_side;
                    *pt = frame.placement.act_point(&local);
                }
                pads.push(PadGeom {
                    body: frame.body,
                    points,
                    centre: frame.placement.act_point(&p.centre),
                });
            }
            for s in &scene.supports {
                if !s.size.iter().all(|x| x.is_finite() && *x > 0.0) {
                    return Err(PlantError::Setup(format!(
                        "support '{}': size {:?} must be positive",
                        s.name,
                        s.size.as_slice()
                    )));
                }
                supports.push((s.centre, s.size * 0.5));
            }
            let inertia = Inertia::solid_box(o.mass, [o.size.x, o.size.y, o.size.z]);
            let mut mb = ModelBuilder::from_model(model);
            let body = mb.add_body(
                0,
                &format!("{}_joint", o.name),
                JointKind::Free,
                Se3::identity(),
                &o.name,
                inertia,
            )?;
            model = mb.build()?;
            let j = &model.joints[body];
            object = Some(ObjectGeom {
                body,
                q_index: j.q_index,
                v_index: j.v_index,
                half: o.size * 0.5,
            });
        }
        let max_points = 4 * pads.len()
            + if object.is_some() {
                8 * supports.len()
            } else {
                0
            };
        let rows = wheel_rows + 2 * max_points;
        let n_in = wheel_in + 8 * max_points;
        let data = Data::new(&model);
        let mut q = gid_rbd::neutral(&model);
        if let Some(w) = rf.wheels() {
            q[2] = w.radius;
        }
        for (name, angle) in initial {
            let j = model.require_joint(name)?;
            q[model.joints[j].q_index] = *angle;
        }
        if let (Some(o), Some(scene)) = (&object, &settings.scene) {
            let pose = &scene.object.pose;
            let quat = gid_rbd::quaternion_from_rotation(&pose.rot);
            q[o.q_index..o.q_index + 3].copy_from_slice(pose.trans.as_slice());
            q[o.q_index + 3..o.q_index + 7].copy_from_slice(quat.as_slice());
        }
        let nv = model.nv;
        let nb = model.nbodies();
        let mut plant = RobotPlant {
            data,
            settings,
            v: vec![0.0; nv],
            q,
            t: 0.0,
            drives,
            contacts,
            casters,
            interactions: Vec::new(),
            fext: vec![Force::zero(); nb],
            tau: vec![0.0; nv],
            object,
            supports,
            active: Vec::with_capacity(max_points),
            pad_forces: vec![PadForce::default(); pads.len()],
            pads,
            contact_params,
            support_force: Vector3::zeros(),
            wheel_rows,
            wheel_in,
            jc: DMatrix::zeros(rows, nv),
            j6: Matrix6xX::zeros(nv),
            j6b: Matrix6xX::zeros(nv),
            os_cache: vec![None; rows + 1],
            g: DMatrix::zeros(rows, rows),
            b: DVector::zeros(rows),
            cin: DMatrix::zeros(n_in, rows),
            din: DVector::zeros(n_in),
            qp: DenseQp::new(rows, 0, n_in),
            lambda: DVector::zeros(rows),
            x: vec![0.0; nv],
            zero: vec![0.0; nv],
            q_prev: vec![0.0; 0],
            v_prev: vec![0.0; nv],
            acc: vec![0.0; nv],
            contact_forces: vec![Vector3::zeros(); 4],
            contact_failures: 0,
            sensors: Sensors::default(),
            model,
        };
        plant.q_prev = plant.q.clone();
        plant.build_friction_rows();
        plant.preload_drives();
        plant.read_sensors();
        Ok(plant)
    }

    /// The inequality rows `C λ ≥ 0`: normal impulses non-negative, wheel friction pyramids.
    fn build_friction_rows(&mut self) {
        let mu = self.settings.wheel_friction;
        let (mut row, mut col) = (0, 0);
        for c in &self.contacts {
            self.cin[(row, col)] = 1.0;
            row += 1;
            for k in 1..3 {
                for s in [1.0, -1.0] {
                    self.cin[(row, col)] = mu;
                    self.cin[(row, col + k)] = -s;
                    row += 1;
                }
            }
            col += rows_of(c);
        }
    }

    /// Winds each drive's spring to hold its link against gravity at the initial posture, so the
    /// run starts at rest instead of with a jolt.
    fn preload_drives(&mut self) {
        let g = gid_rbd::gravity(&self.model, &mut self.data, &self.q).clone();
        for d in &mut self.drives {
            let k = d.actuator.params().sensor_stiffness;
            let q = self.q[d.q_index];
            d.actuator
                .set_state(q + g[d.v_index] / k, 0.0, g[d.v_index]);
        }
    }

    /// Adds a scripted interaction. The link must exist, every value be finite, stiffness,
    /// damping, duration and ramp non-negative.
    pub fn add_interaction(&mut self, i: &Interaction) -> Result<(), PlantError> {
        let f = self.model.require_frame(&i.link)?;
        let bad = |what: &str| {
            Err(PlantError::Setup(format!(
                "the interaction on '{}': {what}",
                i.link
            )))
        };
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(&i.point) {
            return bad("its point is not finite");
        }
        match &i.push {
            Push::Wrench { force, torque } => {
                if !(finite(force) && finite(torque)) {
                    return bad("its force or torque is not finite");
                }
            }
            Push::Spring {
                offset,
                velocity,
                stiffness,
                damping,
            } => {
                if !(finite(offset) && finite(velocity)) {
                    return bad("its spring's offset or velocity is not finite");
                }
                if !(stiffness.is_finite() && *stiffness >= 0.0) {
                    return bad("its spring's stiffness must be finite and non-negative");
                }
                if !(damping.is_finite() && *damping >= 0.0) {
                    return bad("its spring's damping must be finite and non-negative");
                }
            }
        }
        let pr = &i.profile;
        if ![pr.start, pr.duration, pr.ramp]
            .iter()
            .all(|x| x.is_finite())
            || pr.duration < 0.0
            || pr.ramp < 0.0
        {
            return bad(
                "its start, duration and ramp must be finite, duration and ramp non-negative",
            );
        }
        let frame = &self.model.frames[f];
        let point_in_body = frame.placement.act_point(&i.point);
        self.interactions.push(ResolvedInteraction {
            body: frame.body,
            point_in_body,
            push: i.push.clone(),
            profile: i.profile,
            anchor: None,
            applied: (Vector3::zeros(), Vector3::zeros()),
        });
        Ok(())
    }

    /// The force and moment [N, N·m] (world axes, the moment about the point of application)
    /// that interaction `k` (in the order added) applied in the last step: the truth, for
    /// evaluation and logs.
    pub fn interaction_wrench(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.interactions.get(k).map(|i| i.applied)
    }

    /// Removes interaction `k` (in the order added; later ones move up by one). `false` if there
    /// is no such interaction.
    pub fn remove_interaction(&mut self, k: usize) -> bool {
        if k < self.interactions.len() {
            self.interactions.remove(k);
            true
        } else {
            false
        }
    }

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

    /// Advances the plant by one step.
    pub fn step(&mut self) {
        let h = self.settings.dt;
        let m = &self.model;
        // 1. Drives against their links held at the step's start.
        self.tau.iter_mut().for_each(|t| *t = 0.0);
        for d in &mut self.drives {
            let (q, qd) = (self.q[d.q_index], self.v[d.v_index]);
            let sub = d.actuator.params().substep;
            let n = (h / sub).round().max(1.0) as usize;
            let mut acc = 0.0;
            for _ in 0..n {
                acc += d.actuator.substep(q, qd, h / n as f64);
            }
            d.tau = acc / n as f64;
            self.tau[d.v_index] = d.tau;
        }
        // Human forces, body frames.
        forward_kinematics_velocity(m, &mut self.data, &self.q, &self.v);
        self.fext.iter_mut().for_each(|f| *f = Force::zero());
        for i in &mut self.interactions {
            let s = i.profile.at(self.t);
            let x = self.data.o_m_i[i.body];
            let p = x.act_point(&i.point_in_body);
            if i.anchor.is_none() && s > 0.0 {
                // The target starts moving at the profile's start.
                i.anchor = Some((p, i.profile.start));
            }
            if s == 0.0 {
                i.applied = (Vector3::zeros(), Vector3::zeros());
                continue;
            }
            let (force, torque) = match &i.push {
                Push::Wrench { force, torque } => (force * s, torque * s),
                Push::Spring {
                    offset,
                    velocity,
                    stiffness,
                    damping,
                } => {
                    let (p0, t0) = i.anchor.unwrap_or((p, self.t));
                    let target = p0 + offset + velocity * (self.t - t0);
                    let at = Se3::from_translation(i.point_in_body);
                    let vel = body_point_velocity(
                        &self.data,
                        i.body,
                        &at,
                        ReferenceFrame::LocalWorldAligned,
                    )
                    .lin;
                    (
                        (target - p) * (stiffness * s) + (velocity - vel) * (damping * s),
                        Vector3::zeros(),
                    )
                }
            };
            i.applied = (force, torque);
            let w = Force::new(p.cross(&force) + torque, force);
            let wb = x.inv_act_force(&w);
            self.fext[i.body] += wb;
        }
        // Casters: a sprung ball pressed on the floor pushes the base up at its contact point.
        for (n, &(frame, radius)) in self.casters.iter().enumerate() {
            let f = &m.frames[frame];
            let x = self.data.o_m_i[f.body];
            let p = x.act_point(&f.placement.trans) - Vector3::z() * radius;
            let depth = -p.z;
            let at = Se3::from_translation(x.inv_act_point(&p));
            let vz =
                body_point_velocity(&self.data, f.body, &at, ReferenceFrame::LocalWorldAligned)
                    .lin
                    .z;
            let fz = if depth > 0.0 {
                (self.settings.caster_stiffness * depth - self.settings.caster_damping * vz)
                    .max(0.0)
            } else {
                0.0
            };
            let force = Vector3::new(0.0, 0.0, fz);
            self.fext[f.body] += x.inv_act_force(&Force::new(p.cross(&force), force));
            if let Some(slot) = self.contact_forces.get_mut(self.contacts.len() + n) {
                *slot = Vector3::new(fz, 0.0, 0.0);
            }
        }
        self.scene_contacts();
        let m = &self.model;
        self.v_prev.copy_from_slice(&self.v);
        // 2. Smooth dynamics. Each drive's spring-damper acts on its link implicitly in the
        // step's velocity change: `(H + h c + h² k) Δv = h (τ̄ − b)`, with τ̄ the spring torque
        // the drive delivered with the link held (the link receives `τ̄ − (c + h k) Δv`).
        // Explicitly (`H Δv`), a mode of tiny inertia on stiff springs is unstable once
        // `h² k / m > 4` (or `h c / m > 2`), and the body makes such modes itself: with an arm
        // stretched, shoulder yaw and elbow yaw turn nearly the same axis, and their difference
        // moves only the upper arm about its length. Implicitly every mode is stable. Within one
        // step a light link then answers a force as if heavier by `h c + h² k` (at 250 µs up to
        // 2.8× for an elbow yaw link at the reaching posture, a few % for the wrists), which
        // is still small against the rotor inertia its spring ties it to over a few steps:
        // the interaction checks move by under 0.5 mm.
        crba(m, &mut self.data, &self.q);
        for d in &self.drives {
            let p = d.actuator.params();
            self.data.mass_matrix[(d.v_index, d.v_index)] +=
                h * p.sensor_damping + h * h * p.sensor_stiffness;
        }
        factorize_mass_matrix(m, &mut self.data);
        let b = rnea_with_forces(m, &mut self.data, &self.q, &self.v, &self.zero, &self.fext);
        for k in 0..m.nv {
            self.x[k] = self.tau[k] - b[k];
        }
        solve_mass_matrix(m, &self.data, &mut self.x);
        for k in 0..m.nv {
            self.v[k] += h * self.x[k];
        }
        // 3. Contacts.
        self.solve_contacts();
        // 4. Positions.
        for k in 0..self.model.nv {
            self.x[k] = self.v[k] * h;
        }
        self.q_prev.copy_from_slice(&self.q);
        integrate(&self.model, &self.q_prev, &self.x, &mut self.q);
        normalize(&self.model, &mut self.q);
        for k in 0..self.model.nv {
            self.acc[k] = (self.v[k] - self.v_prev[k]) / h;
        }
        self.t += h;
        self.read_sensors();
    }

    /// The scene's touching points at the step's start (kinematics with velocities up to date):
    /// their spring-damper normal forces go into `fext`, the points into `active` for the
    /// friction rows of the contact QP.
    fn scene_contacts(&mut self) {
        self.active.clear();
        let Some(obj) = &self.object else {
            return;
        };
        let cp = self.contact_params;
        let xo = self.data.o_m_i[obj.body];
        let velocity = |data: &Data, body: usize, p: &Vector3<f64>| -> Vector3<f64> {
            let at = Se3::from_translation(data.o_m_i[body].inv_act_point(p));
            body_point_velocity(data, body, &at, ReferenceFrame::LocalWorldAligned).lin
        };
        // Pads on the object: the object's face normal pushes the pad out.
        for (k, pad) in self.pads.iter().enumerate() {
            let xp = self.data.o_m_i[pad.body];
            for local in &pad.points {
                let p = xp.act_point(local);
                let Some((depth, n_obj)) = penetration(&xo.inv_act_point(&p), &obj.half) else {
                    continue;
                };
                let n = xo.rot * n_obj;
                let rel = velocity(&self.data, pad.body, &p) - velocity(&self.data, obj.body, &p);
                let f_n = normal_force(depth, -rel.dot(&n), cp.pad_stiffness, cp.pad_damping);
                if f_n > 0.0 {
                    let (t1, t2) = tangents(&n);
                    self.active.push(ActivePoint {
                        a: pad.body,
                        b: Some(obj.body),
                        p,
                        n,
                        t1,
                        t2,
                        f_n,
                        mu: cp.pad_friction,
                        pad: Some(k),
                    });
                }
            }
        }
        // The object's corners on the supports: the support's face normal pushes the object.
        for corner in box_corners(&obj.half) {
            let p = xo.act_point(&corner);
            for (centre, half) in &self.supports {
                let Some((depth, n)) = penetration(&(p - centre), half) else {
                    continue;
                };
                let rel = velocity(&self.data, obj.body, &p);
                let f_n = normal_force(
                    depth,
                    -rel.dot(&n),
                    cp.support_stiffness,
                    cp.support_damping,
                );
                if f_n > 0.0 {
                    let (t1, t2) = tangents(&n);
                    self.active.push(ActivePoint {
                        a: obj.body,
                        b: None,
                        p,
                        n,
                        t1,
                        t2,
                        f_n,
                        mu: cp.support_friction,
                        pad: None,
                    });
                }
            }
        }
        for c in &self.active {
            let force = c.n * c.f_n;
            let w = Force::new(c.p.cross(&force), force);
            self.fext[c.a] += self.data.o_m_i[c.a].inv_act_force(&w);
            if let Some(b) = c.b {
                self.fext[b] -= self.data.o_m_i[b].inv_act_force(&w);
            }
        }
    }

    fn solve_contacts(&mut self) {
        let h = self.settings.dt;
        let m = &self.model;
        gid_rbd::fill_joint_jacobians(m, &mut self.data);
        update_frame_placements(m, &mut self.data);
        let mut row = 0;
        for c in &self.contacts {
            match *c {
                Contact::Wheel { body, radius } => {
                    let x = self.data.o_m_i[body];
                    // The wheel's axis is its joint axis in the body frame.
                    let axis = match m.joints[body].kind {
                        gid_rbd::JointKind::Revolute { axis } => x.rot * axis,
                        _ => x.rot * Vector3::y(),
                    };
                    let z = Vector3::z();
                    let down = -(z - axis * z.dot(&axis));
                    let down = if down.norm() > 1e-9 {
                        down.normalize()
                    } else {
                        -z
                    };
                    let p = x.trans + down * radius;
                    let t1 = axis.cross(&z);
                    let t1 = if t1.norm() > 1e-9 {
                        t1.normalize()
                    } else {
                        Vector3::x()
                    };
                    let t2 = z.cross(&t1);
                    let local = Se3::from_translation(x.inv_act_point(&p));
                    body_point_jacobian(
                        m,
                        &self.data,
                        body,
                        &local,
                        ReferenceFrame::LocalWorldAligned,
                        &mut self.j6,
                    );
                    for (k, dir) in [z, t1, t2].iter().enumerate() {
                        for col in 0..m.nv {
                            self.jc[(row + k, col)] = dir.x * self.j6[(3, col)]
                                + dir.y * self.j6[(4, col)]
                                + dir.z * self.j6[(5, col)];
                        }
                    }
                    let gap = p.z;
                    self.b[row] = gap_term(gap, h, self.settings.baumgarte);
                    self.b[row + 1] = 0.0;
                    self.b[row + 2] = 0.0;
                    row += 3;
                }
            }
        }
        // Friction rows of the scene's points: relative sliding velocity along each tangent.
        for c in &self.active {
            let local = Se3::from_translation(self.data.o_m_i[c.a].inv_act_point(&c.p));
            body_point_jacobian(
                m,
                &self.data,
                c.a,
                &local,
                ReferenceFrame::LocalWorldAligned,
                &mut self.j6,
            );
            match c.b {
                Some(b) => {
                    let local = Se3::from_translation(self.data.o_m_i[b].inv_act_point(&c.p));
                    body_point_jacobian(
                        m,
                        &self.data,
                        b,
                        &local,
                        ReferenceFrame::LocalWorldAligned,
                        &mut self.j6b,
                    );
                }
                None => self.j6b.fill(0.0),
            }
            for (k, dir) in [c.t1, c.t2].iter().enumerate() {
                for col in 0..m.nv {
                    let mut acc = 0.0;
                    for i in 0..3 {
                        acc += dir[i] * (self.j6[(3 + i, col)] - self.j6b[(3 + i, col)]);
                    }
                    self.jc[(row + k, col)] = acc;
                }
                self.b[row + k] = 0.0;
            }
            row += 2;
        }
        let n = row;
        if n == 0 {
            // Nothing touches (a fixed base with no scene): v* stands.
            return;
        }
        // Inequalities: the wheels' rows are fixed; each point's octagon bounds its impulse by
        // its normal force, `|d · λ_t| ≤ μ f_n h cos(π/8)`.
        let mut r_in = self.wheel_in;
        for (i, c) in self.active.iter().enumerate() {
            let col = self.wheel_rows + 2 * i;
            let bound = c.mu * c.f_n * h * OCTAGON_APOTHEM;
            for &(dx, dy) in &OCTAGON {
                for s in [1.0, -1.0] {
                    for k in 0..n {
                        self.cin[(r_in, k)] = 0.0;
                    }
                    self.cin[(r_in, col)] = -s * dx;
                    self.cin[(r_in, col + 1)] = -s * dy;
                    self.din[r_in] = -bound;
                    r_in += 1;
                }
            }
        }
        // b += J_c v*.
        for r in 0..n {
            let mut acc = 0.0;
            for col in 0..m.nv {
                acc += self.jc[(r, col)] * self.v[col];
            }
            self.b[r] += acc;
        }
        let os = self.os_cache[n].get_or_insert_with(|| OperationalSpace::new(m, n));
        os.compute_inverse_inertia(m, &self.data, &self.jc);
        for i in 0..n {
            for k in 0..n {
                self.g[(i, k)] = os.lambda_inv[(i, k)];
            }
            self.g[(i, i)] += self.settings.softness;
        }
        let problem = QpProblem::new(self.g.view((0, 0), (n, n)), self.b.rows(0, n))
            .with_inequalities(self.cin.view((0, 0), (r_in, n)), self.din.rows(0, r_in));
        let ok = match self.qp.solve(&problem) {
            Ok(sol) if sol.status == QpStatus::Solved => {
                self.lambda.rows_mut(0, n).copy_from(&sol.x);
                true
            }
            _ => false,
        };
        if !ok {
            self.contact_failures += 1;
            self.lambda.fill(0.0);
        }
        // v += H⁻¹ J_cᵀ λ.
        for col in 0..m.nv {
            let mut acc = 0.0;
            for r in 0..n {
                acc += self.jc[(r, col)] * self.lambda[r];
            }
            self.x[col] = acc;
        }
        solve_mass_matrix(m, &self.data, &mut self.x);
        for k in 0..m.nv {
            self.v[k] += self.x[k];
        }
        // Contact forces for the record.
        let mut r = 0;
        for (i, c) in self.contacts.iter().enumerate() {
            let nr = rows_of(c);
            let mut f = Vector3::zeros();
            for k in 0..nr {
                f[k] = self.lambda[r + k] / h;
            }
            if i < self.contact_forces.len() {
                self.contact_forces[i] = f;
            }
            r += nr;
        }
        self.pad_forces
            .iter_mut()
            .for_each(|f| *f = PadForce::default());
        self.support_force = Vector3::zeros();
        for c in &self.active {
            let (l1, l2) = (self.lambda[r] / h, self.lambda[r + 1] / h);
            r += 2;
            // On `a`: normal + friction; the object receives the opposite from a pad.
            let on_a = c.n * c.f_n + c.t1 * l1 + c.t2 * l2;
            let sliding = (l1 * l1 + l2 * l2).sqrt() >= 0.999 * c.mu * c.f_n * OCTAGON_APOTHEM;
            match c.pad {
                Some(k) => {
                    let pf = &mut self.pad_forces[k];
                    let centre = self.data.o_m_i[self.pads[k].body].act_point(&self.pads[k].centre);
                    pf.normal += c.f_n;
                    pf.force -= on_a;
                    pf.tangential -= c.t1 * l1 + c.t2 * l2;
                    pf.moment -= (c.p - centre).cross(&on_a);
                    pf.points += 1;
                    pf.sliding_points += usize::from(sliding);
                }
                None => self.support_force += on_a,
            }
        }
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

    /// Kinetic energy of the links (drives' rotors excluded) [J].
    pub fn kinetic_energy(&mut self) -> f64 {
        forward_kinematics_velocity(&self.model, &mut self.data, &self.q, &self.v);
        gid_rbd::kinetic_energy(&self.model, &self.data)
    }

    /// Ground contact forces of the last step [N], in contact axes (normal, longitudinal,
    /// lateral for wheels; normal for casters): left wheel, right wheel, then the casters.
    pub fn contact_forces(&self) -> &[Vector3<f64>] {
        &self.contact_forces
    }

    /// The force each pad of the scene exerted on the object in the last step (pads in the
    /// scene's order; empty without a scene).
    pub fn pad_forces(&self) -> &[PadForce] {
        &self.pad_forces
    }

    /// The total force the supports exerted on the object in the last step [N], world axes.
    pub fn support_force(&self) -> Vector3<f64> {
        self.support_force
    }

    /// The object's true pose (world), if the scene has one.
    pub fn object_pose(&self) -> Option<Se3> {
        let o = self.object.as_ref()?;
        let q = &self.q[o.q_index..o.q_index + 7];
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        Some(Se3::new(
            *quat.to_rotation_matrix().matrix(),
            Vector3::new(q[0], q[1], q[2]),
        ))
    }

    /// The object's true velocity: `[ω; v]` of its centre, world axes.
    pub fn object_velocity(&self) -> Option<Motion> {
        let o = self.object.as_ref()?;
        let pose = self.object_pose()?;
        let v = &self.v[o.v_index..o.v_index + 6];
        Some(Motion::new(
            pose.rot * Vector3::new(v[0], v[1], v[2]),
            pose.rot * Vector3::new(v[3], v[4], v[5]),
        ))
    }

    /// The pads' centres (world), in the scene's order, into `out` (one kinematics pass for
    /// all). Returns how many were written: the fewer of the pads and `out`'s length.
    pub fn pad_centres(&mut self, out: &mut [Vector3<f64>]) -> usize {
        gid_rbd::forward_kinematics(&self.model, &mut self.data, &self.q);
        let n = self.pads.len().min(out.len());
        for (o, p) in out.iter_mut().zip(&self.pads) {
            *o = self.data.o_m_i[p.body].act_point(&p.centre);
        }
        n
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
    }
}

/// The normal velocity bias of a contact with signed gap `gap`: a gap may close within one step,
/// a penetration is removed at the Baumgarte rate.
fn gap_term(gap: f64, h: f64, beta: f64) -> f64 {
    if gap >= 0.0 {
        gap / h
    } else {
        beta * gap / h
    }
}
