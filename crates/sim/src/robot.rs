//! The robot's actuator description (`robots/<robot>.toml`, its `[joints]` and `[actuators]`
//! tables) turned into the hidden plant parameters of each joint.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::actuator::ActuatorParams;

/// An error reading the robot's parameter file.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {cause}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        cause: std::io::Error,
    },
    /// The TOML is malformed or a field has the wrong type.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A joint names an actuator class that is not defined.
    #[error(
        "{file}: joint '{joint}' uses actuator class '{class}', which [actuators] does not define"
    )]
    UnknownClass {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// The class.
        class: String,
    },
    /// A value is out of range.
    #[error("{file}: {what}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        what: String,
    },
}

/// One actuator class of the robot file (joint-side values, as a data sheet reader writes them).
#[derive(Clone, Debug, Deserialize)]
pub struct ActuatorClass {
    /// Gear ratio `N`.
    pub gear_ratio: f64,
    /// Rotor inertia at the motor shaft [kg·m²].
    pub rotor_inertia: f64,
    /// Peak joint torque [N·m].
    pub max_effort: f64,
    /// Joint speed limit [rad/s].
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

/// A joint's entry in `[joints]`.
#[derive(Clone, Debug, Deserialize)]
pub struct JointEntry {
    /// Its actuator class.
    pub actuator: String,
    /// Whether it is an Idealized Joint Unit.
    pub iju: bool,
    /// Assigned inertia `I_a` (IJUs).
    pub inertia: Option<f64>,
    /// Assigned viscosity `ν_a` (IJUs).
    pub viscosity: Option<f64>,
}

/// The wheels of the robot file.
#[derive(Clone, Debug, Deserialize)]
pub struct WheelEntry {
    /// Left wheel joint.
    pub left_joint: String,
    /// Right wheel joint.
    pub right_joint: String,
    /// Wheel radius `R` [m].
    pub radius: f64,
    /// Half track `W` [m].
    pub half_track: f64,
}

/// The parts of the robot file the plant needs.
#[derive(Clone, Debug, Deserialize)]
pub struct RobotFile {
    /// The URDF, relative to the robot file.
    pub urdf: String,
    /// The wheels.
    pub wheels: WheelEntry,
    /// Every movable joint.
    pub joints: BTreeMap<String, JointEntry>,
    /// The actuator classes.
    pub actuators: BTreeMap<String, ActuatorClass>,
}

impl RobotFile {
    /// Reads and checks a robot file.
    pub fn read(path: &Path) -> Result<RobotFile, RobotFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| RobotFileError::Io {
            file: file.clone(),
            cause,
        })?;
        let parsed: RobotFile = toml::from_str(&text).map_err(|e| RobotFileError::Toml {
            file: file.clone(),
            message: e.to_string(),
        })?;
        for (joint, entry) in &parsed.joints {
            if !parsed.actuators.contains_key(&entry.actuator) {
                return Err(RobotFileError::UnknownClass {
                    file,
                    joint: joint.clone(),
                    class: entry.actuator.clone(),
                });
            }
        }
        Ok(parsed)
    }

    /// The hidden plant parameters of `joint`'s drive, from its class: the data-sheet values
    /// moved to the motor shaft, the rest (sensor noise, current loop, stiction) from
    /// [`ActuatorParams::harmonic_drive_joint`]. `friction_scale` scales all friction.
    pub fn actuator_params(&self, joint: &str, friction_scale: f64) -> Option<ActuatorParams> {
        let entry = self.joints.get(joint)?;
        let c = self.actuators.get(&entry.actuator)?;
        let n = c.gear_ratio;
        let base = ActuatorParams::harmonic_drive_joint();
        let peak = c.max_effort / n;
        Some(ActuatorParams {
            gear_ratio: n,
            rotor_inertia: c.rotor_inertia,
            coulomb_friction: friction_scale * c.coulomb_friction / n,
            static_friction: friction_scale * 1.5 * c.coulomb_friction / n,
            stribeck_velocity: base.stribeck_velocity,
            viscous_friction: friction_scale * c.viscous_friction / (n * n),
            sensor_stiffness: c.stiffness,
            // 10 % of critical damping of the rotor on the spring (harmonic drives and planetary
            // gears show damping ratios of a few to ten percent).
            sensor_damping: 0.2 * (c.stiffness * c.rotor_inertia * n * n).sqrt(),
            sensor_noise: base.sensor_noise * c.max_effort / 5.0,
            sensor_bias: base.sensor_bias * c.max_effort / 5.0,
            sensor_range: 1.5 * c.max_effort,
            sensor_resolution: 1.5 * c.max_effort / 32768.0,
            encoder_counts_per_rev: c.encoder_counts,
            current_bandwidth: base.current_bandwidth,
            motor_peak_torque: peak,
            // A motor sized to reach its peak torque up to about half its no-load speed.
            motor_stall_torque: 2.0 * peak,
            motor_no_load_speed: 1.2 * c.max_velocity * n,
            substep: base.substep,
        })
    }
}
