//! The two-armed two-wheeled robot of the paper (`robots/mobile21.urdf` + `robots/mobile21.toml`):
//! its controller model and the task set of section VI-B.
//!
//! The controller model has the wheel-equivalent joint of eq. 8 as its root (`root_joint`,
//! `q = [x, y, θ]`, `v = [ω_z, v_x]`) with both wheels locked into the base: nv = 21. Joint
//! dynamics of eq. 11 (armature on `H`'s diagonal, viscosity in `b`):
//! - IJU joints (neck and arms): the assigned `I_a`, `ν_a` of the TOML.
//! - Other geared joints (waist, grippers): no IJU makes them ideal, so the model carries what
//!   the joint really has: the reflected rotor inertia `N² J_m` of their actuator class
//!   (`[actuators.*] gear_ratio`, `rotor_inertia`) as armature, and no viscosity (their friction
//!   is unknown to the controller, as on the real robot).
//! - The base joint: the spin inertia of both wheels with their reflected rotors,
//!   `I_w = I_wheel,axle + N² J_m`, seen through eq. 9's kinematics
//!   (`φ̇_L,R = (v_x ∓ W ω_z)/R`): armature `2 I_w / R²` on `v_x` and `2 W² I_w / R²` on `ω_z`,
//!   no viscosity. The wheels' mass is merged into the base body as a rigid part.
//!
//! A TOML joint entry may give `inertia` / `viscosity` for a non-IJU joint too; they then
//! replace the values above.

use std::path::{Path, PathBuf};

use gid_rbd::{JointKind, Model};
use gid_robot::RobotFile;

use crate::controller::{Controller, ControllerBuilder};
use crate::error::ConfigError;
use crate::task::{JointSet, Objective, Space, Task, TaskId};
use crate::wheels::{WheelConfig, WheelGeometry};

/// What the controller's model gave one joint.
pub use gid_robot::JointDynamics;

/// The robot's controller model and parameters.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The controller model (wheel-equivalent root, wheels locked, joint dynamics set).
    pub model: Model,
    /// Eq. 9's geometry and the wheel torque limit.
    pub wheels: WheelConfig,
    /// What each joint was given.
    pub dynamics: Vec<JointDynamics>,
    /// The URDF it was read from.
    pub urdf: PathBuf,
}

impl Robot {
    /// Loads the controller model of a wheeled robot from its robot file `params` (which names
    /// its URDF; `urdf` must be that file): see [`gid_robot::RobotFile::controller_model`].
    pub fn load(urdf: impl AsRef<Path>, params: impl AsRef<Path>) -> Result<Robot, ConfigError> {
        let (urdf, params) = (urdf.as_ref(), params.as_ref());
        let rf = RobotFile::load(params)?;
        let same = match (urdf.canonicalize(), rf.urdf.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if !same {
            return Err(ConfigError::invalid(
                &params.display().to_string(),
                format!(
                    "names the URDF {}, not {}",
                    rf.urdf.display(),
                    urdf.display()
                ),
            ));
        }
        let cm = rf.controller_model()?;
        let Some(w) = cm.wheels else {
            return Err(ConfigError::invalid(
                &params.display().to_string(),
                "Robot is the wheeled robot's loader: [base] kind must be \"wheeled\"",
            ));
        };
        Ok(Robot {
            model: cm.model,
            wheels: WheelConfig {
                geometry: WheelGeometry {
                    radius: w.radius,
                    half_track: w.half_track,
                },
                max_torque: w.max_torque,
            },
            dynamics: cm.dynamics,
            urdf: rf.urdf,
        })
    }

    /// The robot of this repository: `robots/mobile21.urdf` and `robots/mobile21.toml` under
    /// `root` (the checkout).
    pub fn load_default(root: impl AsRef<Path>) -> Result<Robot, ConfigError> {
        let r = root.as_ref().join("robots");
        Robot::load(r.join("mobile21.urdf"), r.join("mobile21.toml"))
    }

    /// A configuration with both arms reaching forward, elbows bent, hands in front of the
    /// torso (no kinematic singularity of the arms), base at the origin.
    pub fn reaching_posture(&self) -> Vec<f64> {
        let mut q = gid_rbd::neutral(&self.model);
        for (name, value) in [
            ("l_shoulder_pitch", -0.6),
            ("r_shoulder_pitch", -0.6),
            ("l_elbow_pitch", -1.1),
            ("r_elbow_pitch", -1.1),
            ("l_shoulder_roll", 0.15),
            ("r_shoulder_roll", -0.15),
            ("l_wrist_pitch", 0.3),
            ("r_wrist_pitch", 0.3),
        ] {
            if let Some(j) = self.model.joint_id(name) {
                q[self.model.joints[j].q_index] = value;
            }
        }
        q
    }

    /// The task set of section VI-B (whole-body physical interaction):
    /// - level 2: `head`, `l_hand`, `r_hand`: 6D impedance (eq. 4) of the head and both palms
    ///   in world coordinates, stiffness `k` [1/s²] and damping `d` [1/s] on every axis. The
    ///   head has only 5 DOFs under it (base yaw and x, waist pitch, neck yaw and pitch): its
    ///   roll is reachable only through the neck yaw of a pitched waist, a near-singular
    ///   direction that would ask for very large forces; the head's moments are therefore
    ///   bounded by `head_max_moment` (eq. 3), and that level is solved by the box LCP;
    /// - level 1: `posture`: weak joint-space position (eq. 4, `k_posture`, `d_posture`) over
    ///   every joint of the body, and `base`: a weak velocity objective (`v̄ = 0`, gain
    ///   `d_posture`) on the wheel-equivalent joint, so that the redundancy converges to the
    ///   neutral posture and the base rests when nothing pushes it;
    /// - below them, gravity compensation (the controller's [`crate::Compensation`]).
    ///
    /// This is the plain form, one stiffness for every axis. The `interaction` scenario of the
    /// `gid` runner builds its own, tuned for the closed loop with the plant: gains per row, the
    /// head's unreachable lateral row left out, and the hands' forward axis held as a pair
    /// (relative position stiff, midpoint soft, [`Space::relative_position`] and
    /// [`Space::mean_position`]).
    pub fn interaction_tasks(gains: &InteractionGains) -> Vec<Task> {
        let g = gains;
        let top = |name: &str, frame: &str| {
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(g.k, g.d))
        };
        let inf = f64::INFINITY;
        let m = g.head_max_moment;
        vec![
            top("head", "head").max_force(vec![m, m, m, inf, inf, inf]),
            top("l_hand", "l_palm"),
            top("r_hand", "r_palm"),
            Task::new("posture", Space::Joints(JointSet::Body))
                .level(1)
                .objective(Objective::impedance(g.k_posture, g.d_posture)),
            Task::new("base", Space::joints(&["root_joint"]))
                .level(1)
                .objective(Objective::Velocity {
                    gain: g.d_posture.into(),
                }),
        ]
    }

    /// A controller with the section VI-B task set, every target set from `q0` (head and hands
    /// held where they are at `q0`, posture toward `q0`), and the wheel map.
    pub fn interaction_controller(
        &self,
        q0: &[f64],
    ) -> Result<(Controller, InteractionTasks), ConfigError> {
        self.interaction_controller_with(q0, &InteractionGains::default())
    }

    /// [`interaction_controller`](Self::interaction_controller) with other gains.
    pub fn interaction_controller_with(
        &self,
        q0: &[f64],
        gains: &InteractionGains,
    ) -> Result<(Controller, InteractionTasks), ConfigError> {
        let (b, ids) = self.interaction_builder(gains);
        let mut ctrl = b.build()?;
        ctrl.set_targets_from_state(q0)
            .map_err(|e| ConfigError::invalid("initial state", e.to_string()))?;
        Ok((ctrl, ids))
    }

    /// A builder holding the section VI-B task set (add tasks or contacts, change settings,
    /// then build and call [`Controller::set_targets_from_state`]).
    pub fn interaction_builder(
        &self,
        gains: &InteractionGains,
    ) -> (ControllerBuilder, InteractionTasks) {
        let mut b = self.builder();
        let ids: Vec<TaskId> = Robot::interaction_tasks(gains)
            .into_iter()
            .map(|t| b.add_task(t))
            .collect();
        (
            b,
            InteractionTasks {
                head: ids[0],
                left_hand: ids[1],
                right_hand: ids[2],
                posture: ids[3],
                base: ids[4],
            },
        )
    }

    /// A controller builder for this robot's model with its wheel map.
    pub fn builder(&self) -> ControllerBuilder {
        let mut b = ControllerBuilder::new(self.model.clone());
        b.wheels(self.wheels);
        b
    }
}

/// Gains of the section VI-B task set (per unit operational inertia, eq. 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InteractionGains {
    /// Head and hands stiffness [1/s²]. Default 50 (about 7 rad/s).
    pub k: f64,
    /// Head and hands damping [1/s]. Default 14 (damping ratio 1).
    pub d: f64,
    /// Posture stiffness [1/s²]. Default 4.
    pub k_posture: f64,
    /// Posture damping [1/s], also the base velocity gain. Default 4.
    pub d_posture: f64,
    /// Bound on each component of the head task's moment [N m] (eq. 3). Default 1.
    pub head_max_moment: f64,
}

impl Default for InteractionGains {
    fn default() -> Self {
        InteractionGains {
            k: 50.0,
            d: 14.0,
            k_posture: 4.0,
            d_posture: 4.0,
            head_max_moment: 1.0,
        }
    }
}

/// Handles of the section VI-B tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InteractionTasks {
    /// Head pose (level 2).
    pub head: TaskId,
    /// Left palm pose (level 2).
    pub left_hand: TaskId,
    /// Right palm pose (level 2).
    pub right_hand: TaskId,
    /// Body joints (level 1).
    pub posture: TaskId,
    /// Base velocity (level 1).
    pub base: TaskId,
}

/// The base state from odometry: the wheel-equivalent joint's `q = [x, y, θ]` and
/// `v = [ω_z, v_x]` (eq. 8; integrate the wheel speeds through
/// [`WheelGeometry::base_velocity`](crate::WheelGeometry::base_velocity)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Odometry {
    /// Position and heading in the world plane `[x, y, θ]` [m, m, rad].
    pub pose: [f64; 3],
    /// `[ω_z, v_x]` in the base frame [rad/s, m/s].
    pub velocity: [f64; 2],
}

/// Builds the controller's sensed state from a plant's joint readings by joint name: every
/// 1-DOF joint of the controller model is read from the plant joint of the same name, the
/// controller's wheel-equivalent root joint from [`Odometry`]. Made once; [`fill`](Self::fill)
/// never allocates.
#[derive(Clone, Debug)]
pub struct StateMap {
    /// `(plant q index, controller q index)`.
    q: Vec<(usize, usize)>,
    /// `(plant v index, controller v index)`.
    v: Vec<(usize, usize)>,
    root: Option<(usize, usize)>,
    nq: usize,
    nv: usize,
}

impl StateMap {
    /// Maps `plant` (any base, e.g. the simulator's free-floating robot with its wheel joints)
    /// to `controller`. Fails if a controller joint is missing from the plant.
    pub fn new(plant: &Model, controller: &Model) -> Result<StateMap, ConfigError> {
        let mut q = Vec::new();
        let mut v = Vec::new();
        let mut root = None;
        for j in controller.joints.iter().skip(1) {
            if matches!(j.kind, JointKind::Planar) {
                root = Some((j.q_index, j.v_index));
                continue;
            }
            let pj = plant
                .joint_id(&j.name)
                .ok_or_else(|| ConfigError::UnknownName {
                    owner: "state map".into(),
                    what: "joint",
                    name: j.name.clone(),
                    model: plant.name.clone(),
                })?;
            let p = &plant.joints[pj];
            if p.nq() != j.nq() || p.nv() != j.nv() {
                return Err(ConfigError::invalid(
                    "state map",
                    format!(
                        "joint '{}' has different sizes in the plant and the controller",
                        j.name
                    ),
                ));
            }
            q.extend((0..j.nq()).map(|k| (p.q_index + k, j.q_index + k)));
            v.extend((0..j.nv()).map(|k| (p.v_index + k, j.v_index + k)));
        }
        Ok(StateMap {
            q,
            v,
            root,
            nq: controller.nq,
            nv: controller.nv,
        })
    }

    /// Writes the controller's `q` (nq) and `v` (nv) from the plant's `q`, `v` and the
    /// odometry. Slices of the wrong size are left untouched and reported as `false`.
    pub fn fill(
        &self,
        plant_q: &[f64],
        plant_v: &[f64],
        odometry: &Odometry,
        q: &mut [f64],
        v: &mut [f64],
    ) -> bool {
        let fits = q.len() == self.nq
            && v.len() == self.nv
            && self.q.iter().all(|&(p, _)| p < plant_q.len())
            && self.v.iter().all(|&(p, _)| p < plant_v.len());
        if !fits {
            return false;
        }
        for &(p, c) in &self.q {
            q[c] = plant_q[p];
        }
        for &(p, c) in &self.v {
            v[c] = plant_v[p];
        }
        if let Some((iq, iv)) = self.root {
            q[iq..iq + 3].copy_from_slice(&odometry.pose);
            v[iv..iv + 2].copy_from_slice(&odometry.velocity);
        }
        true
    }
}
