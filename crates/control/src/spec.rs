//! Controllers described in TOML, naming the links and joints of any URDF.
//!
//! ```toml
//! # The model: a URDF with a base kind, or a robot file (gid-robot: base, IJUs, wheels).
//! # Paths are relative to this file; both are optional when the caller gives the model.
//! urdf = "../robots/panda.urdf"
//! base = "fixed"                       # fixed | planar | free
//! # robot = "../robots/mobile21.toml"  # instead: a robot file, which names its URDF
//! passive_joints = []                  # unactuated joints besides a free base
//!
//! [settings]                           # all optional
//! compensation = "gravity_coriolis"    # none | gravity | gravity_coriolis | full
//! singular_tolerance = 1e-8
//!
//! [[task]]
//! name = "hand"
//! level = 1                            # higher is more important
//! space = "pose"                       # pose | position | orientation | points | joints | com | momentum
//! frame = "panda_hand"                 # frame spaces: any link
//! offset = [0.0, 0.0, 0.1]             # the point, in the frame (default origin)
//! axes = "world"                       # world | local
//! select = [3, 4, 5]                   # rows of the space used (default all)
//! objective = "impedance"              # none | acceleration | velocity | position | impedance
//!                                      # | stiffness | spring
//! stiffness = 100.0                    # one value or one per axis (full dimension)
//! damping = 20.0
//! max_force = [5.0, 5.0, 5.0, 50.0, 50.0, 50.0]   # |f_i| ≤ F_i (eq. 3); or lower/upper
//!
//! [[task]]
//! name = "palm"                        # gains in N/m and N s/m, whatever the arm's pose
//! level = 1
//! space = "position"
//! frame = "panda_hand"
//! objective = "stiffness"
//! stiffness = [300.0, 300.0, 500.0]
//! damping = 30.0
//! stiffness_block = "hand"             # stiffness tasks of one level naming one block are
//!                                      # scaled by their block of J H⁻¹ Jᵀ: at rest a wrench
//!                                      # on their rows balances exactly their springs (no
//!                                      # force bounds in a block)
//!
//! [[task]]
//! name = "hands_apart"                 # Σ wᵢ pᵢ: here the right palm relative to the left
//! level = 1
//! space = "points"
//! points = [{ frame = "r_palm", weight = 1.0 }, { frame = "l_palm", weight = -1.0 }]
//! objective = "impedance"
//! stiffness = 400.0
//! damping = 40.0
//!
//! [[task]]
//! name = "posture"
//! level = 0
//! space = "joints"
//! joints = "all"                       # all | actuated | body | ["joint", ...]
//! objective = "position"
//! bandwidth = 2.0                      # rad/s, critically damped
//!
//! [[contact]]
//! name = "left_foot"
//! frame = "left_sole"
//! kind = "surface"                     # surface (eq. 10) | point
//! mu = 0.7                             # μ_t (or μ for a point)
//! mu_r = 0.02
//! dx = 0.1                             # half length along x
//! dy = 0.05                            # half width along y
//! # position = [0, 0, 0], rpy = [0, 0, 0]: the contact frame in `frame`
//! # max_normal = 1000.0, min_normal = 0.0
//! ```

use std::path::{Path, PathBuf};

use gid_rbd::{BaseKind, Model, Se3, UrdfOptions};

use crate::contact::{Contact, ContactModel};
use crate::controller::{Compensation, Controller, ControllerBuilder, Settings};
use crate::error::ConfigError;
use crate::task::{Axes, FramePart, JointSet, Objective, PerAxis, Space, Task, WeightedPoint};
use nalgebra::Vector3;

/// A controller file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The URDF, relative to the file.
    pub urdf: Option<PathBuf>,
    /// `fixed`, `planar` or `free`.
    pub base: Option<String>,
    /// A robot parameter file (mobile21-style), relative to the file.
    pub robot: Option<PathBuf>,
    /// Joints locked at zero when reading the URDF.
    #[serde(default)]
    pub locked_joints: Vec<String>,
    /// Unactuated joints.
    #[serde(default)]
    pub passive_joints: Vec<String>,
    /// Settings.
    #[serde(default)]
    pub settings: SettingsSpec,
    /// The tasks.
    #[serde(default, rename = "task")]
    pub tasks: Vec<TaskSpec>,
    /// The contacts.
    #[serde(default, rename = "contact")]
    pub contacts: Vec<ContactSpec>,
    /// The file's directory, for relative paths (set by [`ControllerSpec::from_file`]).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// `[settings]`.
#[derive(Clone, Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsSpec {
    /// The lowest-priority compensation.
    pub compensation: Option<Compensation>,
    /// [`Settings::singular_tolerance`].
    pub singular_tolerance: Option<f64>,
    /// [`Settings::contact_weight`].
    pub contact_weight: Option<f64>,
    /// [`Settings::residual_weight`].
    pub residual_weight: Option<f64>,
    /// [`Settings::always_lcp`].
    pub always_lcp: Option<bool>,
}

/// `joints = "all"` or a list of names.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(untagged)]
pub enum JointsSpec {
    /// `all`, `actuated` or `body`.
    Set(String),
    /// Names.
    Names(Vec<String>),
}

/// One `[[task]]`.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Name.
    pub name: String,
    /// Priority level (default 0).
    #[serde(default)]
    pub level: i32,
    /// `pose`, `position`, `orientation`, `joints`, `com`, `momentum`.
    pub space: String,
    /// The frame of a frame space.
    pub frame: Option<String>,
    /// The point in the frame.
    pub offset: Option<[f64; 3]>,
    /// `world` or `local`.
    pub axes: Option<String>,
    /// The joints of a joint space.
    pub joints: Option<JointsSpec>,
    /// The weighted points of a points space.
    pub points: Option<Vec<PointSpec>>,
    /// Rows used.
    pub select: Option<Vec<usize>>,
    /// `none`, `acceleration`, `velocity`, `position`, `impedance` (default `none`).
    pub objective: Option<String>,
    /// Impedance stiffness.
    pub stiffness: Option<PerAxis>,
    /// Impedance damping.
    pub damping: Option<PerAxis>,
    /// Velocity gain.
    pub gain: Option<PerAxis>,
    /// Position bandwidth.
    pub bandwidth: Option<f64>,
    /// `|f| ≤ max_force`.
    pub max_force: Option<PerAxis>,
    /// Lower force bounds.
    pub lower: Option<PerAxis>,
    /// Upper force bounds.
    pub upper: Option<PerAxis>,
    /// A `stiffness` task's mobility block (rows of the level's tasks naming the same block
    /// are scaled together: [`Objective::Stiffness`]).
    pub stiffness_block: Option<String>,
}

/// One term of `points = [...]`.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    /// The frame.
    pub frame: String,
    /// The point in the frame (default its origin).
    pub offset: Option<[f64; 3]>,
    /// Its weight.
    pub weight: f64,
}

/// One `[[contact]]`.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Name.
    pub name: String,
    /// Frame.
    pub frame: String,
    /// `surface` or `point`.
    pub kind: String,
    /// μ_t.
    pub mu: f64,
    /// μ_r.
    #[serde(default)]
    pub mu_r: f64,
    /// d_x.
    #[serde(default)]
    pub dx: f64,
    /// d_y.
    #[serde(default)]
    pub dy: f64,
    /// Contact frame origin in `frame`.
    pub position: Option<[f64; 3]>,
    /// Contact frame orientation in `frame` (URDF roll-pitch-yaw).
    pub rpy: Option<[f64; 3]>,
    /// Maximum normal force.
    pub max_normal: Option<f64>,
    /// Minimum normal force.
    pub min_normal: Option<f64>,
}

fn toml_err(file: &Path, e: impl std::fmt::Display) -> ConfigError {
    ConfigError::Toml {
        file: file.into(),
        message: e.to_string(),
    }
}

impl ControllerSpec {
    /// Parses TOML text (`file` names it in errors and anchors relative paths).
    pub fn from_toml_str(
        text: &str,
        file: impl AsRef<Path>,
    ) -> Result<ControllerSpec, ConfigError> {
        let file = file.as_ref();
        let mut spec: ControllerSpec = toml::from_str(text).map_err(|e| toml_err(file, e))?;
        spec.dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(spec)
    }

    /// Reads a file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<ControllerSpec, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: path.into(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The settings the file gives over the defaults.
    pub fn settings(&self) -> Result<Settings, ConfigError> {
        let mut s = Settings::default();
        let f = &self.settings;
        if let Some(c) = f.compensation {
            s.compensation = c;
        }
        if let Some(x) = f.singular_tolerance {
            s.singular_tolerance = x;
        }
        if let Some(x) = f.contact_weight {
            s.contact_weight = x;
        }
        if f.residual_weight.is_some() {
            s.residual_weight = f.residual_weight;
        }
        if let Some(x) = f.always_lcp {
            s.always_lcp = x;
        }
        Ok(s)
    }

    /// The tasks, checked for known keywords (names are checked against the model on build).
    pub fn tasks(&self) -> Result<Vec<Task>, ConfigError> {
        self.tasks.iter().map(task_from_spec).collect()
    }

    /// The contacts.
    pub fn contacts(&self) -> Result<Vec<Contact>, ConfigError> {
        self.contacts.iter().map(contact_from_spec).collect()
    }

    /// Builds the controller for `model` (the file's model keys are ignored).
    pub fn build(&self, model: Model) -> Result<Controller, ConfigError> {
        let mut b = ControllerBuilder::new(model);
        self.fill(&mut b)?;
        b.build()
    }

    /// Builds the controller for a robot file's controller model (its base, passive joints
    /// and wheel map; the file's own model keys are ignored).
    pub fn build_for_robot(
        &self,
        robot: &gid_robot::ControllerModel,
    ) -> Result<Controller, ConfigError> {
        let mut b = ControllerBuilder::for_robot(robot);
        self.fill(&mut b)?;
        b.build()
    }

    /// Whether the file names a model of its own (`urdf`, `base`, `robot`, `locked_joints`).
    pub fn names_a_model(&self) -> bool {
        self.urdf.is_some()
            || self.base.is_some()
            || self.robot.is_some()
            || !self.locked_joints.is_empty()
    }

    fn fill(&self, b: &mut ControllerBuilder) -> Result<(), ConfigError> {
        for t in self.tasks()? {
            b.add_task(t);
        }
        for c in self.contacts()? {
            b.add_contact(c);
        }
        for p in &self.passive_joints {
            b.passive_joint(p);
        }
        b.settings(self.settings()?);
        Ok(())
    }

    /// Builds the controller with the model the file names (`robot`, or `urdf` + `base`).
    pub fn build_with_own_model(&self) -> Result<Controller, ConfigError> {
        let owner = self.dir.display().to_string();
        let mut b = match (&self.robot, &self.urdf) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::invalid(
                    &owner,
                    "`robot` and `urdf` at once: a robot file names its URDF, give one of them",
                ));
            }
            (Some(robot), None) => {
                let rf = gid_robot::RobotFile::load(self.dir.join(robot))?;
                ControllerBuilder::for_robot(&rf.controller_model()?)
            }
            (None, Some(urdf)) => {
                let base: BaseKind = match &self.base {
                    None => BaseKind::Fixed,
                    Some(s) => s
                        .parse()
                        .map_err(|e: String| ConfigError::invalid(&owner, e))?,
                };
                let model = Model::from_urdf_file(
                    self.dir.join(urdf),
                    &UrdfOptions {
                        base,
                        locked_joints: self.locked_joints.clone(),
                    },
                )?;
                ControllerBuilder::new(model)
            }
            (None, None) => {
                return Err(ConfigError::invalid(&owner, "the file names no `urdf`"));
            }
        };
        self.fill(&mut b)?;
        b.build()
    }
}

/// Reads a controller file and builds it with the model it names.
pub fn load_controller(path: impl AsRef<Path>) -> Result<Controller, ConfigError> {
    ControllerSpec::from_file(path)?.build_with_own_model()
}

fn task_from_spec(t: &TaskSpec) -> Result<Task, ConfigError> {
    let owner = format!("task '{}'", t.name);
    let bad = |what: String| ConfigError::invalid(&owner, what);
    let need_frame = || {
        t.frame
            .clone()
            .ok_or_else(|| bad(format!("space '{}' needs `frame`", t.space)))
    };
    let axes = match t.axes.as_deref() {
        None | Some("world") => Axes::World,
        Some("local") => Axes::Local,
        Some(a) => return Err(bad(format!("axes '{a}': expected world or local"))),
    };
    let offset = t.offset.map(Vector3::from).unwrap_or_else(Vector3::zeros);
    let frame_space = |part| -> Result<Space, ConfigError> {
        Ok(Space::Frame {
            frame: need_frame()?,
            offset,
            part,
            axes,
        })
    };
    let space = match t.space.as_str() {
        "pose" => frame_space(FramePart::Pose)?,
        "position" => frame_space(FramePart::Position)?,
        "orientation" => frame_space(FramePart::Orientation)?,
        "joints" => Space::Joints(match &t.joints {
            None => return Err(bad("space 'joints' needs `joints`".into())),
            Some(JointsSpec::Set(s)) => match s.as_str() {
                "all" => JointSet::All,
                "actuated" => JointSet::Actuated,
                "body" => JointSet::Body,
                _ => {
                    return Err(bad(format!(
                        "joints '{s}': expected all, actuated, body or a list"
                    )))
                }
            },
            Some(JointsSpec::Names(n)) => JointSet::Named(n.clone()),
        }),
        "points" => match &t.points {
            None => return Err(bad("space 'points' needs `points`".into())),
            Some(p) => Space::Points(
                p.iter()
                    .map(|p| WeightedPoint {
                        frame: p.frame.clone(),
                        offset: p.offset.map(Vector3::from).unwrap_or_else(Vector3::zeros),
                        weight: p.weight,
                    })
                    .collect(),
            ),
        },
        "com" => Space::CenterOfMass,
        "momentum" => Space::Momentum,
        s => {
            return Err(bad(format!(
                "space '{s}': expected pose, position, orientation, points, joints, com or momentum"
            )))
        }
    };
    if t.points.is_some() && t.space != "points" {
        return Err(bad(format!(
            "`points` is for space 'points', not '{}'",
            t.space
        )));
    }
    if t.space == "points" && (t.frame.is_some() || t.offset.is_some() || t.axes.is_some()) {
        return Err(bad(
            "space 'points' takes its frames and offsets in `points` (world axes): \
             drop `frame`, `offset` and `axes`"
                .into(),
        ));
    }
    let need = |x: &Option<PerAxis>, what: &str| {
        x.clone().ok_or_else(|| {
            bad(format!(
                "objective '{}' needs `{what}`",
                t.objective.as_deref().unwrap_or("")
            ))
        })
    };
    let objective = match t.objective.as_deref() {
        None | Some("none") | Some("force") => Objective::None,
        Some("acceleration") => Objective::Acceleration,
        Some("velocity") => Objective::Velocity {
            gain: need(&t.gain, "gain")?,
        },
        Some("position") => Objective::Position {
            bandwidth: t
                .bandwidth
                .ok_or_else(|| bad("objective 'position' needs `bandwidth`".into()))?,
        },
        Some(kind @ ("impedance" | "stiffness" | "spring")) => {
            let (stiffness, damping) = (need(&t.stiffness, "stiffness")?, need(&t.damping, "damping")?);
            match kind {
                "impedance" => Objective::Impedance { stiffness, damping },
                "stiffness" => Objective::Stiffness { stiffness, damping },
                _ => Objective::Spring { stiffness, damping },
            }
        }
        Some(o) => {
            return Err(bad(format!(
            "objective '{o}': expected none, acceleration, velocity, position, impedance, stiffness or spring"
        )))
        }
    };
    let mut task = Task::new(&t.name, space)
        .level(t.level)
        .objective(objective);
    task.select = t.select.clone();
    if let Some(m) = &t.max_force {
        if t.lower.is_some() || t.upper.is_some() {
            return Err(bad("give either `max_force` or `lower`/`upper`".into()));
        }
        task = task.max_force(m.clone());
    }
    task.lower = task.lower.or(t.lower.clone());
    task.upper = task.upper.or(t.upper.clone());
    task.stiffness_block = t.stiffness_block.clone();
    Ok(task)
}

fn contact_from_spec(c: &ContactSpec) -> Result<Contact, ConfigError> {
    let model = match c.kind.as_str() {
        "point" => ContactModel::Point { mu: c.mu },
        "surface" => ContactModel::Surface {
            mu_t: c.mu,
            mu_r: c.mu_r,
            dx: c.dx,
            dy: c.dy,
        },
        k => {
            return Err(ConfigError::invalid(
                &format!("contact '{}'", c.name),
                format!("kind '{k}': expected surface or point"),
            ))
        }
    };
    let mut contact = Contact::new(&c.name, &c.frame, model);
    contact.placement =
        Se3::from_xyz_rpy(c.position.unwrap_or([0.0; 3]), c.rpy.unwrap_or([0.0; 3]));
    contact.max_normal_force = c.max_normal;
    contact.min_normal_force = c.min_normal.unwrap_or(0.0);
    Ok(contact)
}
