//! What a user asks of the controller: operational spaces, motion objectives (eq. 3-4), force
//! bounds and force objectives, grouped into [`Task`]s with a priority level.

use nalgebra::Vector3;

/// Handle of a task in a built [`crate::Controller`], to set its targets each cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TaskId(pub(crate) usize);

impl TaskId {
    /// The task's index in the order the tasks were given.
    pub fn index(&self) -> usize {
        self.0
    }
}

/// The coordinates in which a frame task's rows are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Axes {
    /// World axes, about the task point: `[ω; ṗ]` with `ṗ` the velocity of the point
    /// ("world-aligned at the frame").
    #[default]
    World,
    /// The frame's own axes: `[Rᵀω; Rᵀṗ]`; accelerations are `Rᵀ p̈` (the classical acceleration
    /// of the point in the moving axes).
    Local,
}

/// Which part of a frame's motion a task controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FramePart {
    /// The position of the point: 3 rows `[x, y, z]`.
    Position,
    /// The orientation of the frame: 3 rows `[rx, ry, rz]` (errors by the log map of SO(3)).
    Orientation,
    /// Both: 6 rows `[rx, ry, rz, x, y, z]` (spatial `[angular; linear]`).
    Pose,
}

impl FramePart {
    /// Number of rows.
    pub fn dim(&self) -> usize {
        match self {
            FramePart::Position | FramePart::Orientation => 3,
            FramePart::Pose => 6,
        }
    }
}

/// A set of joints for a joint-space task.
#[derive(Clone, Debug, PartialEq)]
pub enum JointSet {
    /// Every joint of the model, in model order.
    All,
    /// Every joint whose DOFs are all actuated (the wheel-equivalent base joint counts as
    /// actuated, a free floating base does not).
    Actuated,
    /// Every actuated joint except the root (base) joint: the body's own joints.
    Body,
    /// The joints named, in this order.
    Named(Vec<String>),
}

/// An operational space `x` with `ẋ = J q̇` (eq. 1).
#[derive(Clone, Debug, PartialEq)]
pub enum Space {
    /// A point rigidly attached to a model frame (any URDF link).
    Frame {
        /// The frame (link) name.
        frame: String,
        /// The point in the frame's coordinates \[m\]; the task frame has the frame's axes.
        offset: Vector3<f64>,
        /// Position, orientation or both.
        part: FramePart,
        /// World or local axes.
        axes: Axes,
    },
    /// Joint coordinates: one row per DOF of each joint (errors through the joint's
    /// configuration difference, so a free or planar joint works too).
    Joints(JointSet),
    /// A weighted sum of points' positions, `x = Σ wᵢ pᵢ`, world axes: 3 rows. With weights
    /// `(1, −1)` it is where one point is relative to another (two hands' placement on a held
    /// object), with `(½, ½)` their midpoint: a stiff relative and a soft mean objective make a
    /// pair of hands resist what moves one relative to the other and yield to what moves both
    /// the same way.
    Points(Vec<WeightedPoint>),
    /// The centre of mass of the moving bodies, world axes: 3 rows.
    CenterOfMass,
    /// The total (centroidal) momentum `h_G = A_G q̇` about the centre of mass, world axes:
    /// 6 rows `[angular; linear]`. Its "acceleration" is `ḣ_G`, so velocity and acceleration
    /// objectives apply to momentum and its rate of change.
    Momentum,
}

/// One term `w p` of a [`Space::Points`] sum.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedPoint {
    /// The frame (link) name.
    pub frame: String,
    /// The point in the frame's coordinates \[m\].
    pub offset: Vector3<f64>,
    /// Its weight `w` (finite, non-zero).
    pub weight: f64,
}

impl WeightedPoint {
    /// The origin of frame `frame` with weight `weight`.
    pub fn new(frame: &str, weight: f64) -> WeightedPoint {
        WeightedPoint {
            frame: frame.into(),
            offset: Vector3::zeros(),
            weight,
        }
    }
}

impl Space {
    /// Where the origin of frame `a` is relative to that of frame `b`: `p_a − p_b`, world axes.
    pub fn relative_position(a: &str, b: &str) -> Space {
        Space::Points(vec![
            WeightedPoint::new(a, 1.0),
            WeightedPoint::new(b, -1.0),
        ])
    }
    /// The midpoint of the frames' origins, world axes.
    pub fn mean_position<S: AsRef<str>>(frames: &[S]) -> Space {
        let w = 1.0 / frames.len().max(1) as f64;
        Space::Points(
            frames
                .iter()
                .map(|f| WeightedPoint::new(f.as_ref(), w))
                .collect(),
        )
    }
    /// The 6D pose of frame `frame` (world axes).
    pub fn pose(frame: &str) -> Space {
        Self::frame(frame, FramePart::Pose)
    }
    /// The position of frame `frame`'s origin (world axes).
    pub fn position(frame: &str) -> Space {
        Self::frame(frame, FramePart::Position)
    }
    /// The orientation of frame `frame` (world axes).
    pub fn orientation(frame: &str) -> Space {
        Self::frame(frame, FramePart::Orientation)
    }
    fn frame(frame: &str, part: FramePart) -> Space {
        Space::Frame {
            frame: frame.into(),
            offset: Vector3::zeros(),
            part,
            axes: Axes::World,
        }
    }
    /// The joints named.
    pub fn joints<S: AsRef<str>>(names: &[S]) -> Space {
        Space::Joints(JointSet::Named(
            names.iter().map(|s| s.as_ref().to_string()).collect(),
        ))
    }
    /// This frame space about the point `offset` (frame coordinates) instead of the origin.
    pub fn at(mut self, point: Vector3<f64>) -> Space {
        if let Space::Frame { offset, .. } = &mut self {
            *offset = point;
        }
        self
    }
    /// This frame space in the frame's own axes.
    pub fn local(mut self) -> Space {
        if let Space::Frame { axes, .. } = &mut self {
            *axes = Axes::Local;
        }
        self
    }
}

/// A gain or bound given for every axis alike or axis by axis (in the space's full dimension).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum PerAxis {
    /// The same value on every axis.
    Uniform(f64),
    /// One value per axis of the space (before selection).
    Each(Vec<f64>),
}

impl From<f64> for PerAxis {
    fn from(x: f64) -> Self {
        PerAxis::Uniform(x)
    }
}

impl From<Vec<f64>> for PerAxis {
    fn from(x: Vec<f64>) -> Self {
        PerAxis::Each(x)
    }
}

impl PerAxis {
    /// The values for a space of dimension `dim`, or the length found when it does not fit.
    pub(crate) fn expand(&self, dim: usize) -> Result<Vec<f64>, usize> {
        match self {
            PerAxis::Uniform(x) => Ok(vec![*x; dim]),
            PerAxis::Each(v) if v.len() == dim => Ok(v.clone()),
            PerAxis::Each(v) => Err(v.len()),
        }
    }
}

/// A motion objective, turned into a target operational acceleration `ẍ` each cycle (eq. 3-4).
///
/// Every objective also takes feed-forward targets (velocity `v̄`, acceleration `ā`, zero
/// unless set), so with `e` the position error (`x̄ − x`, or the log map of SO(3)):
///
/// | objective | target acceleration |
/// |---|---|
/// | `None` | none: the rows carry only their force objective |
/// | `Acceleration` | `ẍ = ā` |
/// | `Velocity { gain }` | `ẍ = ā + K_v (v̄ − ẋ)` |
/// | `Position { bandwidth: ω }` | `ẍ = ā + ω² e + 2ω (v̄ − ẋ)` (critically damped tracking) |
/// | `Impedance { stiffness, damping }` | `ẍ = ā + K_p e + K_v (v̄ − ẋ)`, eq. 4 when `v̄ = ā = 0` |
/// | `Stiffness { stiffness, damping }` | `ẍ = ā + m(q) (K e + D (v̄ − ẋ))`, `m` the row's mobility |
/// | `Spring { stiffness, damping }` | none: the rows' force objective is `f + K e + D (v̄ − ẋ)` |
///
/// Gains of the acceleration objectives are per unit of operational inertia (s⁻² and s⁻¹): the
/// apparent stiffness in N/m is `Λ(q) K_p`, which changes with the pose (an arm folding toward
/// the body has a smaller `Λ` along its length, so it yields more). `Stiffness` takes its gains
/// in N/m and N·s/m (N·m/rad and N·m·s/rad on rotations) and scales them each cycle by the row's
/// mobility `m(q)`, the diagonal of its level's `Λ⁻¹ = J H⁻¹ Jᵀ`: the row holds a force on it
/// with `K` N/m in every pose, at the task's priority like any motion objective. A `Spring` is a
/// physical spring-damper applied as a force instead (N/m and N·s/m, N·m/rad and N·m·s/rad on rotations): its force is
/// applied as a known force, the same whatever the pose, and the levels above it treat it as
/// they treat every lower level's force.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// No motion objective: the task's rows carry only the force objective set on them.
    None,
    /// Track the acceleration target.
    Acceleration,
    /// Track the velocity target with the gain `K_v` [1/s].
    Velocity {
        /// `K_v` per axis.
        gain: PerAxis,
    },
    /// Track the position target, critically damped with natural frequency `bandwidth` [rad/s].
    Position {
        /// `ω` [rad/s].
        bandwidth: f64,
    },
    /// Eq. 4: stiffness `K_p` [1/s²] and damping `K_v` [1/s] per axis.
    Impedance {
        /// `K_p` per axis.
        stiffness: PerAxis,
        /// `K_v` per axis.
        damping: PerAxis,
    },
    /// Eq. 4 with physical gains: stiffness `K` [N/m or N·m/rad] and damping `D` [N·s/m or
    /// N·m·s/rad] per axis, turned into a target acceleration each cycle through the row's
    /// mobility `m(q)` (the diagonal of its level's `J H⁻¹ Jᵀ`): `ẍ = ā + m(q) (K e + D (v̄ −
    /// ẋ))`. A force `f` on the row alone then moves it `f / K` whatever the pose, where an
    /// `Impedance` of gain `k` gives `f m(q) / k`, which changes as the arm folds or extends.
    ///
    /// Rows of several `Stiffness` tasks of one level that name the same
    /// [`stiffness_block`](Task::stiffness_block) are scaled together by their block `M` of
    /// `J H⁻¹ Jᵀ`: `ẍ_B = ā_B + M (K e + D (v̄ − ẋ))_B`. Per row, a force on one point (a palm)
    /// also accelerates the point along the block's other rows (its own forward row, through
    /// the arm's off-diagonal mobility), and each of them then holds a load it was not given.
    /// The block's rows then accelerate as `M (K e + D (v̄ − ẋ))` with no term left for one
    /// row alone: in closed loop they are a spring-damper `K`, `D` on the body's own inertia
    /// `Λ_B = M⁻¹`. At rest, and with nothing at a higher level reacting to them (the block's
    /// level is the top one, or the levels above do not move), a wrench `w` on the block's
    /// rows is balanced exactly by their springs, `K e = −w`; a disturbance elsewhere on the
    /// body loads them with its dynamically consistent share `K e = −Λ_B J_B H⁻¹ τ`, so that a
    /// pure moment on a body about an axis that is itself a row of the block (a base's yaw)
    /// loads that row alone. A disabled task's rows pass nothing to the others; force bounds
    /// on a block's task are refused (the other rows would carry what a bound cut off).
    Stiffness {
        /// `K` per axis.
        stiffness: PerAxis,
        /// `D` per axis.
        damping: PerAxis,
    },
    /// A spring-damper on the rows, applied as a force objective computed each cycle:
    /// `f = K e + D (v̄ − ẋ)` in the task's axes (for a pose `[moment; force]` about the task
    /// point), added to the force set with `set_force`. No force is chosen by the level's LCP on
    /// these rows: like the rows of `None`, they carry only their force objective, so put them
    /// at a level below the tasks that must hold whatever the springs do.
    Spring {
        /// `K` per axis [N/m or N·m/rad].
        stiffness: PerAxis,
        /// `D` per axis [N·s/m or N·m·s/rad].
        damping: PerAxis,
    },
}

impl Objective {
    /// Eq. 4 with the same stiffness and damping on every axis.
    pub fn impedance(stiffness: f64, damping: f64) -> Objective {
        Objective::Impedance {
            stiffness: stiffness.into(),
            damping: damping.into(),
        }
    }
}

/// A task: an operational space, the rows of it used, a motion objective, force bounds (eq. 3)
/// and a priority level (higher is more important).
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Name, for reports and errors.
    pub name: String,
    /// Priority level: levels are solved from the lowest to the highest number, each one LCP;
    /// a higher level is met exactly within its bounds and lower ones give way.
    pub level: i32,
    /// The operational space.
    pub space: Space,
    /// The rows of the space used, as indices into its full dimension (`None`: all).
    pub select: Option<Vec<usize>>,
    /// The motion objective.
    pub objective: Objective,
    /// Lower force bounds `L` per axis (full dimension; `-∞` allowed). `None`: `-∞`.
    pub lower: Option<PerAxis>,
    /// Upper force bounds `U` per axis (full dimension; `+∞` allowed). `None`: `+∞`.
    pub upper: Option<PerAxis>,
    /// For a [`Objective::Stiffness`] task: the name of the mobility block its rows share with
    /// the other `Stiffness` tasks of its level that name it. `None`: each row is scaled by its
    /// own mobility. See [`Objective::Stiffness`].
    pub stiffness_block: Option<String>,
}

impl Task {
    /// A task at level 0 with no motion objective, all rows, no bounds.
    pub fn new(name: &str, space: Space) -> Task {
        Task {
            name: name.into(),
            level: 0,
            space,
            select: None,
            objective: Objective::None,
            lower: None,
            upper: None,
            stiffness_block: None,
        }
    }
    /// Sets the priority level.
    pub fn level(mut self, level: i32) -> Task {
        self.level = level;
        self
    }
    /// Sets the motion objective.
    pub fn objective(mut self, objective: Objective) -> Task {
        self.objective = objective;
        self
    }
    /// Uses only these rows of the space (indices into its full dimension).
    pub fn select(mut self, rows: &[usize]) -> Task {
        self.select = Some(rows.to_vec());
        self
    }
    /// Eq. 3: `|f_i| ≤ F_i`.
    pub fn max_force(mut self, max: impl Into<PerAxis>) -> Task {
        let m = max.into();
        let neg = match &m {
            PerAxis::Uniform(x) => PerAxis::Uniform(-x),
            PerAxis::Each(v) => PerAxis::Each(v.iter().map(|x| -x).collect()),
        };
        self.upper = Some(m);
        self.lower = Some(neg);
        self
    }
    /// Puts a `Stiffness` task's rows in the mobility block `name` of its level (see
    /// [`Objective::Stiffness`]).
    pub fn stiffness_block(mut self, name: &str) -> Task {
        self.stiffness_block = Some(name.into());
        self
    }
    /// Sets both force bounds.
    pub fn bounds(mut self, lower: impl Into<PerAxis>, upper: impl Into<PerAxis>) -> Task {
        self.lower = Some(lower.into());
        self.upper = Some(upper.into());
        self
    }
}
