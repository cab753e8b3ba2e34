//! A closed-loop scenario as data (one TOML file) and its runner.
//!
//! ```toml
//! description = "a human pushes the hand of an impedance-held arm"
//! duration = 8.0
//! robot = "../robots/panda.toml"      # the robot file, relative to this file
//! log_rate = 100.0                    # [Hz]
//!
//! [loop]                              # optional
//! observer = true                     # the IJUs' disturbance observers
//! friction_compensation = 0.0         # of the catalogue friction, on boards without an IJU
//! link_side_joints = []               # joints estimated less their drive's wind-up (τ_s / k)
//! # [loop.friction_observer]          # optional: a drive without a torque sensor's friction
//! # joints = ["waist_pitch"]          # from the model's residual, less what the arms' torque
//! # hands = ["l_palm", "r_palm"]      # sensors see of a person's forces on the hands;
//! # bandwidth = 40.0                  # rad/s
//! # limit = 2.0                       # N m
//!
//! [plant]                             # optional: dt, wheel_friction, mass_scale, friction_scale, seed
//!
//! [initial]                           # joint values at the start (others zero)
//! panda_joint4 = -2.0
//!
//! [controller]                        # the task set, in gid_control::spec form (no model keys:
//! [[controller.task]]                 # the model is the robot file's)
//! name = "hand"
//! level = 2
//! space = "pose"
//! frame = "panda_hand"
//! objective = "impedance"
//! stiffness = 100.0
//! damping = 20.0
//!
//! [integrals.hand]                    # integral action on a pose task's target (optional)
//! rate = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
//! limit = [0.05, 0.01]
//!
//! [events.push]                       # a wrench, or a spring with `stiffness`
//! link = "panda_hand"
//! force = [20.0, 0.0, 0.0]
//! start = 1.0
//! duration = 2.0
//!
//! [checks.push_hand_travel_m]         # declared checks
//! metric = "travel"                   # see Metric
//! event = "push"                      # the window: the event's [start, end] ...
//! at_least = 0.02                     # ... and the link, and the direction: the event's
//!
//! [metrics.push_hand_travel_y_m]      # measured like a check, reported without a threshold
//! metric = "travel"
//! event = "push"
//! direction = [0.0, 1.0, 0.0]
//!
//! [[plot]]                            # optional PNG plots of log columns
//! file = "hand.png"
//! title = "Hand"
//! y_label = "error [m]"
//! columns = ["panda_hand position_error [m]"]
//! ```
//!
//! Every frame a check reads is logged (`<frame> x|y|z [m]`, `<frame> position_error [m]`,
//! `<frame> orientation_error [deg]`), with the base's true pose for a wheeled base
//! (`base_x [m]`, `base_y [m]`, `base_yaw [rad]`), the kinetic energy, and each event's applied
//! force and moment. A frame's error is from where it was at the start of the run, which is
//! where the task targets are set from. The link name `com` reads the robot's true centre of
//! mass (position only). A robot with `[[sole]]`s also logs `support_margin [m]` (see
//! `Metric::SupportMargin`) and offers the `support_margin` and `sole_lift` metrics. A free
//! base starts standing on the floor: its height puts the lowest `[base] stance` frame at z = 0
//! (`crate::stand_on_floor`), in the controller as in the plant.

mod checks;
mod overrides;
mod phases;
mod run;
mod scene;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gid_control::spec::ControllerSpec;
use gid_sim::plant::{Interaction, PlantSettings, Profile, Push};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use checks::{CheckOutcome, CheckSpec, Comparison, Metric};
pub use overrides::{value_at_mut, with_defaults};
pub use phases::{timeline, AlignSpec, GainSpec, GraspAction, MoveFrame, MoveSpec, PhaseSpec};
pub use run::{
    build, build_controller, run, run_with, Built, GroundContact, Log, RunResult, SceneRecord,
    Start, Watch,
};
pub use scene::{GraspSpec, HandSpec, ObjectBoxSpec, PadSpec, SceneSpec, SupportSpec};

use crate::LoopError;

/// `[loop]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopSpec {
    /// Whether the IJUs' disturbance observers run.
    pub observer: bool,
    /// Fraction of the catalogue friction the boards without an IJU compensate along the
    /// estimated joint velocity (see `LoopSettings::friction_compensation`).
    pub friction_compensation: f64,
    /// The joints whose estimate is the link side's (see `LoopSettings::link_side_joints`).
    pub link_side_joints: Vec<String>,
    /// `[loop.friction_observer]` (see `LoopSettings::friction_observer`).
    pub friction_observer: Option<FrictionObserverSpec>,
}

/// `[loop.friction_observer]`: see [`crate::FrictionObserverSettings`].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionObserverSpec {
    /// The observed joints (drives without an IJU).
    pub joints: Vec<String>,
    /// The frames where people push or pull (default none).
    #[serde(default)]
    pub hands: Vec<String>,
    /// The residual's bandwidth [rad/s].
    pub bandwidth: f64,
    /// The largest compensation [N·m].
    pub limit: f64,
}

impl LoopSpec {
    /// The loop's settings from this table, with the plant's `plant`.
    pub fn settings(&self, plant: gid_sim::plant::PlantSettings) -> crate::LoopSettings {
        crate::LoopSettings {
            observer: self.observer,
            friction_compensation: self.friction_compensation,
            link_side_joints: self.link_side_joints.clone(),
            friction_observer: self.friction_observer.as_ref().map(|f| {
                crate::FrictionObserverSettings {
                    joints: f.joints.clone(),
                    hands: f.hands.clone(),
                    bandwidth: f.bandwidth,
                    limit: f.limit,
                }
            }),
            plant,
            ..crate::LoopSettings::default()
        }
    }
}

impl Default for LoopSpec {
    fn default() -> Self {
        LoopSpec {
            observer: true,
            friction_compensation: 0.0,
            link_side_joints: Vec::new(),
            friction_observer: None,
        }
    }
}

/// `[plant]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// Multibody step [s] (divides the board period).
    pub dt: f64,
    /// Wheel-floor friction coefficient.
    pub wheel_friction: f64,
    /// Scale of every link's mass and inertia in the plant only.
    pub mass_scale: f64,
    /// Scale of every drive's hidden friction.
    pub friction_scale: f64,
    /// Sensor noise seed.
    pub seed: u64,
}

impl Default for PlantSpec {
    fn default() -> Self {
        let d = PlantSettings::default();
        PlantSpec {
            dt: d.dt,
            wheel_friction: d.wheel_friction,
            mass_scale: d.mass_scale,
            friction_scale: d.friction_scale,
            seed: d.seed,
        }
    }
}

impl PlantSpec {
    /// The plant's settings (no scene).
    pub fn settings(&self) -> PlantSettings {
        PlantSettings {
            dt: self.dt,
            wheel_friction: self.wheel_friction,
            mass_scale: self.mass_scale,
            friction_scale: self.friction_scale,
            seed: self.seed,
            ..PlantSettings::default()
        }
    }
}

/// `[integrals.<task>]`: integral action on a pose, points or CoM task's target ([`crate::PoseIntegral`]).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct IntegralSpec {
    /// Rate per row `[rx, ry, rz, x, y, z]` [1/s].
    pub rate: [f64; 6],
    /// Largest target shift `[orientation rad, position m]` (anti-windup).
    pub limit: [f64; 2],
}

/// `[events.<name>]`: a force, a moment, or both, on a link at a point, with a time profile; or,
/// with a `stiffness`, a spring-damper pulling the point toward a target that starts at its
/// position plus `offset` and moves at `velocity` (force and moment then stay zero).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventSpec {
    /// The link pushed.
    pub link: String,
    /// Point of application in the link frame [m].
    pub point: [f64; 3],
    /// Force, world axes [N].
    pub force: [f64; 3],
    /// Moment, world axes [N·m].
    pub torque: [f64; 3],
    /// Start [s].
    pub start: f64,
    /// Duration [s].
    pub duration: f64,
    /// Ramp at each end [s].
    pub ramp: f64,
    /// Spring stiffness [N/m]; zero: no spring, the force and moment above.
    pub stiffness: f64,
    /// Spring damping [N·s/m], against the point's velocity relative to the target's.
    pub damping: f64,
    /// The spring target's offset from where the point is at the start, world axes [m].
    pub offset: [f64; 3],
    /// The spring target's velocity, world axes [m/s].
    pub velocity: [f64; 3],
}

impl EventSpec {
    /// The plant's scripted interaction, or why it is not one.
    pub fn interaction(&self, name: &str) -> Result<Interaction, LoopError> {
        let bad = |why: &str| Err(LoopError::invalid(format!("events.{name}"), why));
        if self.link.is_empty() {
            return bad("names no `link`");
        }
        let nonzero = |v: &[f64; 3]| v.iter().any(|x| *x != 0.0);
        let spring_values = self.damping != 0.0 || nonzero(&self.offset) || nonzero(&self.velocity);
        let push = if self.stiffness != 0.0 {
            if nonzero(&self.force) || nonzero(&self.torque) {
                return bad("a spring (stiffness) and a force or torque at once: give one of them");
            }
            Push::Spring {
                offset: Vector3::from(self.offset),
                velocity: Vector3::from(self.velocity),
                stiffness: self.stiffness,
                damping: self.damping,
            }
        } else if spring_values {
            return bad(
                "damping, offset or velocity without a stiffness: set `stiffness` for a spring",
            );
        } else {
            Push::Wrench {
                force: Vector3::from(self.force),
                torque: Vector3::from(self.torque),
            }
        };
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad("its duration must be finite and > 0");
        }
        if !(self.start.is_finite() && self.start >= 0.0) {
            return bad("its start must be finite and >= 0");
        }
        Ok(Interaction {
            link: self.link.clone(),
            point: Vector3::from(self.point),
            push,
            profile: Profile {
                start: self.start,
                duration: self.duration,
                ramp: self.ramp,
            },
        })
    }

    /// When the event is over [s].
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// The direction the event pushes a point along (unit): its force, or its spring's offset
    /// and velocity; `None` for a pure moment.
    pub fn direction(&self) -> Option<Vector3<f64>> {
        let f = Vector3::from(self.force);
        let s = Vector3::from(self.offset) + Vector3::from(self.velocity);
        f.try_normalize(1e-12).or_else(|| s.try_normalize(1e-12))
    }

    /// The axis the event turns about (unit): its moment's.
    pub fn axis(&self) -> Option<Vector3<f64>> {
        Vector3::from(self.torque).try_normalize(1e-12)
    }
}

/// Keeps one event of a scenario table (as `gid run --only EVENT` does): every other event
/// goes, with the checks and metrics that name one of them; checks of the whole run stay. The
/// timing is unchanged, so the event's numbers compare with the full run's.
pub fn keep_only_event(table: &mut toml::Table, event: &str) -> Result<(), LoopError> {
    let names: Vec<String> = match table.get("events") {
        Some(toml::Value::Table(events)) => events.keys().cloned().collect(),
        _ => Vec::new(),
    };
    if !names.iter().any(|n| n == event) {
        return Err(LoopError::invalid(
            "--only",
            format!("the scenario has no event '{event}' (its events: {names:?})"),
        ));
    }
    if let Some(toml::Value::Table(events)) = table.get_mut("events") {
        events.retain(|name, _| name == event);
    }
    // Plots lose the columns of the events that went (`<event> force_x [N]`, ...), and a plot
    // left with none goes.
    let gone: Vec<String> = names.into_iter().filter(|n| n != event).collect();
    if let Some(toml::Value::Array(plots)) = table.get_mut("plot") {
        for p in plots.iter_mut() {
            if let Some(toml::Value::Array(cols)) = p.get_mut("columns") {
                cols.retain(|c| {
                    let c = c.as_str().unwrap_or("");
                    !gone.iter().any(|g| c.starts_with(&format!("{g} ")))
                });
            }
        }
        plots.retain(|p| {
            p.get("columns")
                .and_then(toml::Value::as_array)
                .is_none_or(|c| !c.is_empty())
        });
    }
    for key in ["checks", "metrics"] {
        if let Some(toml::Value::Table(checks)) = table.get_mut(key) {
            checks.retain(|_, c| match c.get("event").and_then(toml::Value::as_str) {
                Some(e) => e == event,
                None => true,
            });
        }
    }
    Ok(())
}

/// `[[plot]]`: a PNG of some log columns against time.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// File name in the output directory.
    pub file: String,
    /// Title.
    pub title: String,
    /// The y axis label.
    pub y_label: String,
    /// Log column headers.
    pub columns: Vec<String>,
}

/// `[[signal]]`: an extra log column.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    /// `gid_torque` (GID's torque of a joint, N·m), `estimated_q` (the controller's estimate
    /// of a joint, rad), or `frame` (a frame's position and errors, like a check's).
    pub kind: String,
    /// The joint (`gid_torque`, `estimated_q`).
    pub joint: Option<String>,
    /// The frame (`frame`).
    pub frame: Option<String>,
}

/// A scenario file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Must be `closed_loop` where given (the CLI's other kinds have their own files).
    #[serde(default)]
    pub kind: Option<String>,
    /// One sentence.
    pub description: String,
    /// Simulated time [s].
    pub duration: f64,
    /// The robot file, relative to the scenario file.
    pub robot: PathBuf,
    /// Log rate [Hz].
    #[serde(default = "default_log_rate")]
    pub log_rate: f64,
    /// `[loop]`.
    #[serde(default, rename = "loop")]
    pub loop_: LoopSpec,
    /// `[plant]`.
    #[serde(default)]
    pub plant: PlantSpec,
    /// Joint values at the start, by name (controller joints; others zero).
    #[serde(default)]
    pub initial: BTreeMap<String, f64>,
    /// The task set.
    pub controller: ControllerSpec,
    /// Integral supervisors by task name.
    #[serde(default)]
    pub integrals: BTreeMap<String, IntegralSpec>,
    /// Named events.
    #[serde(default)]
    pub events: BTreeMap<String, EventSpec>,
    /// The plant's scene: an object, supports, the robot's pads.
    pub scene: Option<SceneSpec>,
    /// The grasp supervisor of the scene's object.
    pub grasp: Option<GraspSpec>,
    /// Named phases: the scenario's sequence.
    #[serde(default)]
    pub phases: BTreeMap<String, PhaseSpec>,
    /// Declared checks by name.
    #[serde(default)]
    pub checks: BTreeMap<String, CheckSpec>,
    /// Declared metrics by name: measured like checks, reported without a threshold.
    #[serde(default)]
    pub metrics: BTreeMap<String, CheckSpec>,
    /// Extra log signals.
    #[serde(default, rename = "signal")]
    pub signals: Vec<SignalSpec>,
    /// Plots.
    #[serde(default, rename = "plot")]
    pub plots: Vec<PlotSpec>,
    /// The directory relative paths are read from.
    #[serde(skip)]
    pub dir: PathBuf,
}

fn default_log_rate() -> f64 {
    100.0
}

impl Scenario {
    /// Reads a scenario from a TOML table (as `gid run` resolves it: file, then `--set`);
    /// `file` names it in errors, `dir` anchors its relative paths.
    pub fn from_table(table: toml::Table, file: &str, dir: &Path) -> Result<Scenario, LoopError> {
        // The path of the value at fault (`plant.dt`, `controller.task[2].stiffness`) leads the
        // message: serde's own says only what it expected.
        let mut sc: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = e.path().to_string();
                let why = e.into_inner().message().to_string();
                match key.as_str() {
                    "" | "." => LoopError::invalid(file, why),
                    _ => LoopError::invalid(format!("{file}: {key}"), why),
                }
            })?;
        sc.dir = dir.to_path_buf();
        sc.validate(file)?;
        Ok(sc)
    }

    /// Reads a scenario file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scenario, LoopError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| LoopError::invalid(&file, e))?;
        let table: toml::Table = text.parse().map_err(|e| LoopError::invalid(&file, e))?;
        Scenario::from_table(table, &file, path.parent().unwrap_or(Path::new(".")))
    }

    /// The controller's configuration at the start: `[initial]`'s joint values (1-DOF joints
    /// by name), neutral elsewhere; `urdf` names the robot's URDF in the error for a name that
    /// is not a 1-DOF joint of `model` (the controller's model).
    pub fn initial_configuration(
        &self,
        model: &gid_rbd::Model,
        urdf: &Path,
    ) -> Result<Vec<f64>, LoopError> {
        let mut q0 = gid_rbd::neutral(model);
        for (name, v) in &self.initial {
            let j = model.joint_id(name).filter(|&j| model.joints[j].nq() == 1);
            let Some(j) = j else {
                return Err(LoopError::invalid(
                    format!("initial.{name}"),
                    format!(
                        "is not a 1-DOF joint of the controller's model of {}",
                        urdf.display()
                    ),
                ));
            };
            q0[model.joints[j].q_index] = *v;
        }
        Ok(q0)
    }

    /// The robot file's path.
    pub fn robot_path(&self) -> PathBuf {
        self.dir.join(&self.robot)
    }

    /// When each phase starts and ends [s].
    pub fn timeline(&self, file: &str) -> Result<BTreeMap<String, [f64; 2]>, LoopError> {
        phases::timeline(&self.phases, file)
    }

    fn validate(&self, file: &str) -> Result<(), LoopError> {
        let bad = |key: &str, why: String| Err(LoopError::invalid(format!("{file}: {key}"), why));
        if let Some(k) = &self.kind {
            if k != "closed_loop" {
                return bad("kind", format!("'{k}' is not a closed-loop scenario"));
            }
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 1e6) {
            return bad(
                "duration",
                format!("{} s must be in (0, 1e6]", self.duration),
            );
        }
        if !(self.log_rate.is_finite() && self.log_rate > 0.0 && self.log_rate <= 1e4) {
            return bad(
                "log_rate",
                format!("{} Hz must be in (0, 1e4]", self.log_rate),
            );
        }
        if self.controller.names_a_model() {
            return bad(
                "controller",
                "names a model (urdf, base, robot or locked_joints): a scenario's model is its robot file's".into(),
            );
        }
        for (name, v) in &self.initial {
            if !v.is_finite() {
                return bad(&format!("initial.{name}"), format!("{v} is not finite"));
            }
        }
        for (name, e) in &self.events {
            e.interaction(name)?;
        }
        if self.grasp.is_some() && self.scene.is_none() {
            return bad(
                "grasp",
                "a grasp needs a [scene] with its object and pads".into(),
            );
        }
        let phases = self.timeline(file)?;
        let cx = checks::Context {
            events: &self.events,
            phases: &phases,
            grasp: self.grasp.is_some(),
        };
        for (name, c) in &self.checks {
            c.validate(name, &cx, file, true)?;
        }
        for (name, c) in &self.metrics {
            c.validate(name, &cx, file, false)?;
        }
        for (name, p) in &self.phases {
            for task in p.moves.keys() {
                if self.integrals.contains_key(task) {
                    return bad(
                        &format!("phases.{name}.move.{task}"),
                        "the task has an integral ([integrals]), which sets its target".into(),
                    );
                }
            }
        }
        for task in self.integrals.keys() {
            if !self.controller.tasks.iter().any(|t| t.name == *task) {
                return bad(
                    &format!("integrals.{task}"),
                    "names no task of [controller]".into(),
                );
            }
        }
        Ok(())
    }
}
