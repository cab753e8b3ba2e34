//! A robot is a URDF plus one robot file. This crate owns the robot file: its schema (serde,
//! unknown keys refused with the key named), its one parser and validation, and what follows
//! from it for the controller (its model, with each joint's dynamics of eq. 11). The plant
//! (`gid-sim`) and the closed loop (`gid-loop`) take the same parsed [`RobotFile`], so the file is
//! read once per run and every value in it has one reader.
//!
//! ```toml
//! urdf = "panda.urdf"                   # relative to this file
//!
//! [base]
//! kind = "fixed"                        # fixed | free | wheeled
//! # wheeled: left_joint, right_joint, radius, half_track, casters = ["link", ...]
//!
//! [rates]                               # optional
//! board_hz = 4000.0                     # joint boards (IJU or current drive), paper V-B
//! control_hz = 1000.0                   # GID
//!
//! [iju]                                 # optional: the IJU's own loop (paper IV)
//! dob_cutoff = 630.0                    # g [rad/s], the observer's low-pass
//!
//! [estimator]                           # optional: state estimation from the encoders
//! velocity_cutoff = 300.0               # [rad/s]
//!
//! [joints]                              # every movable joint of the URDF, none else
//! panda_joint1 = { actuator = "large", iju = true, inertia = 0.05, viscosity = 0.3 }
//! panda_finger_joint1 = { actuator = "finger" }          # current-driven
//!
//! [actuators.large]                     # what the plant models; the controller never sees it
//! gear_ratio = 100.0
//! rotor_inertia = 2.0e-5
//! max_effort = 87.0
//! max_velocity = 2.0
//! coulomb_friction = 1.0
//! viscous_friction = 0.5
//! stiffness = 8000.0
//! torque_sensor = true
//! encoder_counts = 8000
//! ```
//!
//! An IJU joint must give its assigned inertia `I_a` and viscosity `ν_a` (eq. 11) and sit on an
//! actuator with a torque sensor (the IJU closes its loop on it, paper IV). A current-driven
//! joint's controller model carries the reflected rotor inertia `N² J_m` of its actuator as
//! armature and no viscosity (its friction is unknown to the controller), unless the entry
//! gives `inertia` / `viscosity` itself.

mod contacts;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use gid_rbd::{BaseKind, JointKind, Model, ModelError, Shape, UrdfModel, UrdfOptions};
use nalgebra::Vector3;
use serde::Deserialize;

pub use contacts::{Imu, Sole};

/// An error reading or checking a robot file. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("{file}: cannot read: {cause}")]
    Io {
        /// The file.
        file: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The TOML is malformed, a key is unknown or missing, or a value has the wrong type.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: PathBuf,
        /// The parser's message (it names the key and the line).
        message: String,
    },
    /// A value is out of range or inconsistent with the URDF.
    #[error("{file}: {what}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// What is wrong, naming the table and key.
        what: String,
    },
    /// The URDF failed to load.
    #[error("{file}: its URDF: {source}")]
    Model {
        /// The robot file.
        file: PathBuf,
        /// The model error (it names the URDF and the element).
        #[source]
        source: ModelError,
    },
}

/// How the robot's root link meets the world.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Base {
    /// The root link is bolted to the world (an arm on a table).
    Fixed(FixedBase),
    /// The root link floats on a 6-DOF unactuated joint (a humanoid).
    Free(FreeBase),
    /// The root link rides on two driven wheels (eq. 8-9) and passive casters.
    Wheeled(Wheels),
}

/// `[base] kind = "fixed"`: no other key.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedBase {}

/// `[base] kind = "free"`: the frames the base estimate takes as standing still on the ground
/// (its feet: `[[sole]]` frames), if any.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeBase {
    /// Frames in contact with the ground and at rest: the controller's base estimate derives
    /// the base position and velocity from their kinematics.
    #[serde(default)]
    pub stance: Vec<String>,
}

/// `[base] kind = "wheeled"`: the two wheels of eq. 9 and the casters that keep the base level.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// The left wheel's joint (axis +y: a positive angle drives forward).
    pub left_joint: String,
    /// The right wheel's joint.
    pub right_joint: String,
    /// Wheel radius `R` [m].
    pub radius: f64,
    /// Half the distance between the wheels `W` [m].
    pub half_track: f64,
    /// Links whose collision sphere is a passive ball caster on the floor.
    #[serde(default)]
    pub casters: Vec<String>,
}

/// `[rates]`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rates {
    /// Joint boards (IJU or current drive) [Hz]; 4 kHz in the paper (V-B).
    pub board_hz: f64,
    /// GID [Hz]; 1 kHz in the paper. Must divide `board_hz`.
    pub control_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Rates {
            board_hz: 4000.0,
            control_hz: 1000.0,
        }
    }
}

impl Rates {
    /// The board period [s].
    pub fn board_dt(&self) -> f64 {
        1.0 / self.board_hz
    }
    /// How many board periods make one GID cycle.
    pub fn boards_per_cycle(&self) -> usize {
        (self.board_hz / self.control_hz).round() as usize
    }
}

/// `[iju]`: the IJU's own loop and its safety settings, the same for every IJU of the robot.
/// Ratios are to each joint's actuator class (`max_effort`, `max_velocity`).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IjuSettings {
    /// Cut-off `g` of the disturbance observer's low-pass [rad/s] (paper V-A: 630).
    pub dob_cutoff: f64,
    /// Cut-off of the IJU's own velocity estimate from its encoder [rad/s].
    pub velocity_filter_cutoff: f64,
    /// The observer's nominal inertia `J_n` over the catalogue reflected rotor inertia
    /// `N² J_m`: what the board's designer believes (0.9: the catalogue 10 % off the truth).
    pub nominal_inertia_ratio: f64,
    /// Gain of the velocity limiter [1/s].
    pub velocity_limit_gain: f64,
    /// Over-speed trip, times `max_velocity`.
    pub overspeed_ratio: f64,
    /// Torque sensor plausibility range, times `max_effort`.
    pub sensor_range_ratio: f64,
    /// A stuck encoder is a torque above this times `max_effort` ...
    pub stuck_torque_ratio: f64,
    /// ... with no count for this long [s].
    pub stuck_time: f64,
    /// Damping of the safe state, times `max_effort` [N·m·s/rad per N·m].
    pub safe_damping_ratio: f64,
}

impl Default for IjuSettings {
    fn default() -> Self {
        IjuSettings {
            dob_cutoff: 630.0,
            velocity_filter_cutoff: 2000.0,
            nominal_inertia_ratio: 0.9,
            velocity_limit_gain: 100.0,
            overspeed_ratio: 1.3,
            sensor_range_ratio: 1.5,
            stuck_torque_ratio: 0.5,
            stuck_time: 0.05,
            safe_damping_ratio: 0.1,
        }
    }
}

/// `[estimator]`: the controller's state estimate from the encoders.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Estimator {
    /// Cut-off of each joint's velocity estimate [rad/s].
    pub velocity_cutoff: f64,
    /// Cut-off of the wheels' speed estimate [rad/s]: lower than the joints', as the wheel
    /// encoders sit on the motors behind a compliant gear whose resonance must stay out of the
    /// base's velocity feedback.
    pub wheel_velocity_cutoff: f64,
}

impl Default for Estimator {
    fn default() -> Self {
        Estimator {
            velocity_cutoff: 300.0,
            wheel_velocity_cutoff: 60.0,
        }
    }
}

/// One joint's entry in `[joints]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointEntry {
    /// Its actuator class in `[actuators]`.
    pub actuator: String,
    /// An Idealized Joint Unit (else a current-driven motor).
    #[serde(default)]
    pub iju: bool,
    /// Assigned inertia `I_a` [kg·m² or kg] (eq. 11; required for an IJU).
    pub inertia: Option<f64>,
    /// Assigned viscosity `ν_a` [N·m·s or N·s/m] (eq. 11; required for an IJU).
    pub viscosity: Option<f64>,
}

/// One actuator class (joint-side values, as a data-sheet reader writes them).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorClass {
    /// Gear ratio `N` (motor angle per joint angle; rad per m for a screw).
    pub gear_ratio: f64,
    /// Rotor inertia at the motor shaft `J_m` [kg·m²]; reflected to the joint: `N² J_m`.
    pub rotor_inertia: f64,
    /// Peak joint torque [N·m] (force [N] for a prismatic joint).
    pub max_effort: f64,
    /// Joint speed limit [rad/s] ([m/s]).
    pub max_velocity: f64,
    /// Coulomb friction at the joint [N·m].
    pub coulomb_friction: f64,
    /// Viscous friction at the joint [N·m·s].
    pub viscous_friction: f64,
    /// Series stiffness between gear and link [N·m/rad].
    pub stiffness: f64,
    /// Whether a torque transducer measures that twist.
    pub torque_sensor: bool,
    /// Encoder counts per motor turn.
    pub encoder_counts: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobotFile {
    urdf: PathBuf,
    base: Base,
    #[serde(default)]
    rates: Rates,
    #[serde(default)]
    iju: IjuSettings,
    #[serde(default)]
    estimator: Estimator,
    joints: BTreeMap<String, JointEntry>,
    #[serde(default)]
    actuators: BTreeMap<String, ActuatorClass>,
    #[serde(default)]
    sole: Vec<Sole>,
    imu: Option<Imu>,
}

/// A robot file, read and checked against its URDF.
#[derive(Clone, Debug)]
pub struct RobotFile {
    /// The file it was read from (or `<string>`).
    pub path: PathBuf,
    /// The URDF's path (resolved against the file's directory).
    pub urdf: PathBuf,
    /// The URDF's text, read once.
    pub urdf_text: String,
    /// The base.
    pub base: Base,
    /// Board and controller rates.
    pub rates: Rates,
    /// The IJUs' loop.
    pub iju: IjuSettings,
    /// The state estimator.
    pub estimator: Estimator,
    /// Every movable joint of the URDF.
    pub joints: BTreeMap<String, JointEntry>,
    /// The actuator classes.
    pub actuators: BTreeMap<String, ActuatorClass>,
    /// Contact faces that stand on the floor (`[[sole]]`).
    pub soles: Vec<Sole>,
    /// The inertial unit (`[imu]`).
    pub imu: Option<Imu>,
}

/// What the controller's model gave one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointDynamics {
    /// The joint.
    pub name: String,
    /// Whether it is an IJU.
    pub iju: bool,
    /// Armature per DOF [kg m² or kg].
    pub armature: Vec<f64>,
    /// Viscosity per DOF [N m s or N s/m].
    pub viscosity: Vec<f64>,
}

/// The wheels as the controller sees them (eq. 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelModel {
    /// Radius `R` [m].
    pub radius: f64,
    /// Half track `W` [m].
    pub half_track: f64,
    /// Each wheel's torque limit [N·m] (its actuator's `max_effort`).
    pub max_torque: Option<f64>,
}

/// The controller's model of the robot.
#[derive(Clone, Debug)]
pub struct ControllerModel {
    /// The model: a fixed base, a free base (`root_joint`, unactuated), or the wheel-equivalent
    /// joint of eq. 8 (`root_joint`) with the wheels locked into the base; each joint's armature
    /// and viscosity set (eq. 11).
    pub model: Model,
    /// The wheel map of a wheeled base.
    pub wheels: Option<WheelModel>,
    /// Unactuated joints (the free base's `root_joint`).
    pub passive_joints: Vec<String>,
    /// What each joint was given.
    pub dynamics: Vec<JointDynamics>,
}

fn in_range(x: f64, lo_open: f64) -> bool {
    x.is_finite() && x > lo_open
}

impl RobotFile {
    /// Reads and checks a robot file and its URDF.
    pub fn load(path: impl AsRef<Path>) -> Result<RobotFile, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|cause| RobotError::Io {
            file: path.into(),
            cause,
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        RobotFile::from_toml_str(&text, path, dir)
    }

    /// Parses a robot file's text; `file` names it in errors, `dir` resolves its `urdf`.
    pub fn from_toml_str(text: &str, file: &Path, dir: &Path) -> Result<RobotFile, RobotError> {
        let raw: RawRobotFile = toml::from_str(text).map_err(|e| RobotError::Toml {
            file: file.into(),
            message: e.to_string(),
        })?;
        let urdf = dir.join(&raw.urdf);
        let urdf_text = std::fs::read_to_string(&urdf).map_err(|cause| RobotError::Invalid {
            file: file.into(),
            what: format!(
                "urdf = {:?}: cannot read {}: {cause}",
                raw.urdf,
                urdf.display()
            ),
        })?;
        let rf = RobotFile {
            path: file.into(),
            urdf,
            urdf_text,
            base: raw.base,
            rates: raw.rates,
            iju: raw.iju,
            estimator: raw.estimator,
            joints: raw.joints,
            actuators: raw.actuators,
            soles: raw.sole,
            imu: raw.imu,
        };
        rf.validate()?;
        Ok(rf)
    }

    fn invalid(&self, what: impl Into<String>) -> RobotError {
        RobotError::Invalid {
            file: self.path.clone(),
            what: what.into(),
        }
    }

    /// The URDF read with `options`.
    pub fn urdf_model(&self, options: &UrdfOptions) -> Result<UrdfModel, RobotError> {
        gid_rbd::parse_urdf(&self.urdf_text, &self.urdf, options).map_err(|source| {
            RobotError::Model {
                file: self.path.clone(),
                source,
            }
        })
    }

    /// The actuator class of `joint`.
    pub fn actuator_of(&self, joint: &str) -> Option<&ActuatorClass> {
        self.joints
            .get(joint)
            .and_then(|j| self.actuators.get(&j.actuator))
    }

    /// The wheels, for a wheeled base.
    pub fn wheels(&self) -> Option<&Wheels> {
        match &self.base {
            Base::Wheeled(w) => Some(w),
            _ => None,
        }
    }

    fn validate(&self) -> Result<(), RobotError> {
        let r = &self.rates;
        if !(in_range(r.board_hz, 0.0) && in_range(r.control_hz, 0.0)) {
            return Err(self.invalid(format!(
                "[rates] board_hz {} and control_hz {} must be finite and > 0",
                r.board_hz, r.control_hz
            )));
        }
        let ratio = r.board_hz / r.control_hz;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
            return Err(self.invalid(format!(
                "[rates] control_hz {} must divide board_hz {} (a whole number of board periods per GID cycle)",
                r.control_hz, r.board_hz
            )));
        }
        let s = &self.iju;
        for (key, x) in [
            ("dob_cutoff", s.dob_cutoff),
            ("velocity_filter_cutoff", s.velocity_filter_cutoff),
            ("nominal_inertia_ratio", s.nominal_inertia_ratio),
            ("velocity_limit_gain", s.velocity_limit_gain),
            ("overspeed_ratio", s.overspeed_ratio),
            ("sensor_range_ratio", s.sensor_range_ratio),
            ("stuck_torque_ratio", s.stuck_torque_ratio),
            ("stuck_time", s.stuck_time),
            ("safe_damping_ratio", s.safe_damping_ratio),
        ] {
            if !in_range(x, 0.0) {
                return Err(self.invalid(format!("[iju] {key} = {x} must be finite and > 0")));
            }
        }
        let e = &self.estimator;
        for (key, x) in [
            ("velocity_cutoff", e.velocity_cutoff),
            ("wheel_velocity_cutoff", e.wheel_velocity_cutoff),
        ] {
            if !in_range(x, 0.0) {
                return Err(self.invalid(format!("[estimator] {key} = {x} must be finite and > 0")));
            }
        }
        for (name, a) in &self.actuators {
            for (key, x, strict) in [
                ("gear_ratio", a.gear_ratio, true),
                ("rotor_inertia", a.rotor_inertia, true),
                ("max_effort", a.max_effort, true),
                ("max_velocity", a.max_velocity, true),
                ("coulomb_friction", a.coulomb_friction, false),
                ("viscous_friction", a.viscous_friction, false),
                ("stiffness", a.stiffness, true),
            ] {
                let ok = x.is_finite() && if strict { x > 0.0 } else { x >= 0.0 };
                if !ok {
                    let range = if strict { "> 0" } else { ">= 0" };
                    return Err(self.invalid(format!(
                        "[actuators.{name}] {key} = {x} must be finite and {range}"
                    )));
                }
            }
            if a.encoder_counts == 0 {
                return Err(self.invalid(format!("[actuators.{name}] encoder_counts must be > 0")));
            }
        }
        let um = self.urdf_model(&UrdfOptions::default())?;
        let model = &um.model;
        let mut used = BTreeSet::new();
        for (name, j) in &self.joints {
            let Some(jid) = model.joint_id(name) else {
                return Err(self.invalid(format!(
                    "[joints] '{name}' is not a movable joint of {}",
                    self.urdf.display()
                )));
            };
            let Some(class) = self.actuators.get(&j.actuator) else {
                return Err(self.invalid(format!(
                    "[joints] '{name}': actuator class '{}' is not in [actuators]",
                    j.actuator
                )));
            };
            used.insert(j.actuator.as_str());
            for (key, x) in [("inertia", j.inertia), ("viscosity", j.viscosity)] {
                if let Some(x) = x {
                    if !(x.is_finite() && x >= 0.0) {
                        return Err(self.invalid(format!(
                            "[joints] '{name}': {key} = {x} must be finite and >= 0"
                        )));
                    }
                }
            }
            if j.iju {
                if j.inertia.is_none() || j.viscosity.is_none() {
                    return Err(self.invalid(format!(
                        "[joints] '{name}' is an IJU: give its assigned inertia and viscosity (eq. 11)"
                    )));
                }
                if j.inertia == Some(0.0) {
                    return Err(self.invalid(format!(
                        "[joints] '{name}': an IJU's assigned inertia must be > 0"
                    )));
                }
                if !class.torque_sensor {
                    return Err(self.invalid(format!(
                        "[joints] '{name}' is an IJU on actuator class '{}', which has no torque sensor (torque_sensor = false): an IJU closes its loop on one",
                        j.actuator
                    )));
                }
            }
            if model.joints[jid].nv() != 1 {
                return Err(self.invalid(format!("[joints] '{name}' is not a 1-DOF joint")));
            }
        }
        for j in model.joints.iter().skip(1) {
            if !self.joints.contains_key(&j.name) {
                return Err(self.invalid(format!(
                    "[joints] has no entry for '{}', a movable joint of {}: give its actuator (every joint is driven by something)",
                    j.name,
                    self.urdf.display()
                )));
            }
        }
        if let Some(unused) = self.actuators.keys().find(|k| !used.contains(k.as_str())) {
            return Err(self.invalid(format!(
                "[actuators.{unused}] is used by no joint: remove it"
            )));
        }
        self.validate_contacts(model)?;
        if let Base::Wheeled(w) = &self.base {
            if !(in_range(w.radius, 0.0) && in_range(w.half_track, 0.0)) {
                return Err(self.invalid(format!(
                    "[base] radius {} and half_track {} must be finite and > 0",
                    w.radius, w.half_track
                )));
            }
            for (key, name) in [
                ("left_joint", &w.left_joint),
                ("right_joint", &w.right_joint),
            ] {
                let ok = model
                    .joint_id(name)
                    .is_some_and(|j| matches!(model.joints[j].kind, JointKind::Revolute { .. }));
                if !ok {
                    return Err(self.invalid(format!(
                        "[base] {key} = '{name}' is not a revolute joint of {}",
                        self.urdf.display()
                    )));
                }
            }
            if w.left_joint == w.right_joint {
                return Err(self.invalid("[base] left_joint and right_joint are the same joint"));
            }
            for c in &w.casters {
                let has_sphere = um
                    .collisions
                    .iter()
                    .any(|k| k.link == *c && matches!(k.shape, Shape::Sphere { .. }));
                if !has_sphere {
                    return Err(self.invalid(format!(
                        "[base] caster '{c}' is not a link with a collision sphere in {}",
                        self.urdf.display()
                    )));
                }
            }
        }
        Ok(())
    }

    /// `[[sole]]`, `[imu]` and a free base's `stance`: values physical, frames in the URDF.
    fn validate_contacts(&self, model: &Model) -> Result<(), RobotError> {
        let urdf = self.urdf.display();
        let mut names = BTreeSet::new();
        for s in &self.soles {
            s.check().map_err(|w| self.invalid(w))?;
            if !names.insert(s.name.as_str()) {
                return Err(self.invalid(format!("[[sole]] '{}' is named twice", s.name)));
            }
            if model.frame_id(&s.link).is_none() {
                return Err(self.invalid(format!(
                    "[[sole]] '{}': link '{}' is not a link of {urdf}",
                    s.name, s.link
                )));
            }
        }
        if let Some(imu) = &self.imu {
            imu.check().map_err(|w| self.invalid(w))?;
            if model.frame_id(&imu.link).is_none() {
                return Err(
                    self.invalid(format!("[imu] link '{}' is not a link of {urdf}", imu.link))
                );
            }
        }
        if let Base::Free(f) = &self.base {
            for s in &f.stance {
                if model.frame_id(s).is_none() {
                    return Err(
                        self.invalid(format!("[base] stance frame '{s}' is not a link of {urdf}"))
                    );
                }
            }
            if !f.stance.is_empty() && self.imu.is_none() {
                return Err(self.invalid(
                    "[base] stance: a base estimate from leg kinematics needs an [imu] for the base orientation",
                ));
            }
        } else if !self.soles.is_empty() {
            return Err(self.invalid(
                "[[sole]]: soles stand a free base on the floor; this base is not kind = \"free\"",
            ));
        }
        Ok(())
    }

    /// The controller's model: the URDF on this file's base (a wheeled base as the
    /// wheel-equivalent joint of eq. 8 with the wheels locked), each joint's dynamics set:
    /// - IJU joints: the assigned `I_a`, `ν_a` (eq. 11);
    /// - current-driven joints: the reflected rotor inertia `N² J_m` of their actuator class as
    ///   armature and no viscosity (their friction is unknown to the controller), unless the
    ///   entry gives `inertia` / `viscosity`;
    /// - a wheeled base joint: the spin inertia of both wheels with their reflected rotors,
    ///   `I_w = I_wheel,axle + N² J_m`, seen through eq. 9's kinematics
    ///   (`φ̇_L,R = (v_x ∓ W ω_z)/R`): armature `2 I_w / R²` on `v_x` and `2 W² I_w / R²` on
    ///   `ω_z` (each side's own `I_w` summed), no viscosity; the wheels' mass is merged into
    ///   the base.
    pub fn controller_model(&self) -> Result<ControllerModel, RobotError> {
        let (base, locked) = match &self.base {
            Base::Fixed(_) => (BaseKind::Fixed, vec![]),
            Base::Free(_) => (BaseKind::Free, vec![]),
            Base::Wheeled(w) => (
                BaseKind::Planar,
                vec![w.left_joint.clone(), w.right_joint.clone()],
            ),
        };
        let options = UrdfOptions {
            base,
            locked_joints: locked,
        };
        let mut model = self.urdf_model(&options)?.model;
        let model_err = |source| RobotError::Model {
            file: self.path.clone(),
            source,
        };
        let reflected = |c: &ActuatorClass| c.gear_ratio * c.gear_ratio * c.rotor_inertia;
        let mut dynamics = Vec::new();
        for (name, j) in &self.joints {
            if self
                .wheels()
                .is_some_and(|w| *name == w.left_joint || *name == w.right_joint)
            {
                continue;
            }
            let class = &self.actuators[&j.actuator];
            let arm = j.inertia.unwrap_or_else(|| reflected(class));
            let visc = j.viscosity.unwrap_or(0.0);
            model = model
                .with_joint_dynamics(name, arm, visc)
                .map_err(model_err)?;
            dynamics.push(JointDynamics {
                name: name.clone(),
                iju: j.iju,
                armature: vec![arm],
                viscosity: vec![visc],
            });
        }
        let mut passive_joints = vec![];
        let mut wheels = None;
        match &self.base {
            Base::Fixed(_) => {}
            Base::Free(_) => passive_joints.push("root_joint".to_string()),
            Base::Wheeled(w) => {
                // The full tree (wheels free, fixed base) gives the wheels' own spin inertia.
                let full = self.urdf_model(&UrdfOptions::default())?.model;
                let mut iw = 0.0;
                let mut limit: Option<f64> = None;
                for name in [&w.left_joint, &w.right_joint] {
                    let jid = full.require_joint(name).map_err(model_err)?;
                    let axis = match full.joints[jid].kind {
                        JointKind::Revolute { axis } => axis,
                        _ => Vector3::y(),
                    };
                    let spin = axis.dot(&(full.inertias[jid].rot_about_origin() * axis));
                    let entry = &self.joints[name];
                    let class = &self.actuators[&entry.actuator];
                    iw += entry.inertia.unwrap_or(spin + reflected(class));
                    limit = Some(limit.map_or(class.max_effort, |l: f64| l.min(class.max_effort)));
                }
                let (r, hw) = (w.radius, w.half_track);
                let base_arm = [hw * hw * iw / (r * r), iw / (r * r)];
                let root = model.require_joint("root_joint").map_err(model_err)?;
                let iv = model.joints[root].v_index;
                model.armature[iv] = base_arm[0];
                model.armature[iv + 1] = base_arm[1];
                model.damping[iv] = 0.0;
                model.damping[iv + 1] = 0.0;
                dynamics.push(JointDynamics {
                    name: "root_joint".into(),
                    iju: false,
                    armature: base_arm.to_vec(),
                    viscosity: vec![0.0, 0.0],
                });
                wheels = Some(WheelModel {
                    radius: r,
                    half_track: hw,
                    max_torque: limit,
                });
            }
        }
        Ok(ControllerModel {
            model,
            wheels,
            passive_joints,
            dynamics,
        })
    }
}
