//! The controller's resolved per-task, per-level and per-contact state, shared by the controller
//! module (which fills it) and the real-force stage of eq. 5-6 (which reads it).

use gid_rbd::Se3;
use gid_solve::BoxLcp;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::contact::Contact;
use crate::opspace::OpSpace;
use crate::task::{Axes, FramePart};

/// A task's space resolved against the model.
#[derive(Clone, Debug)]
pub(crate) enum Resolved {
    Frame {
        body: usize,
        placement: Se3,
        part: FramePart,
        axes: Axes,
    },
    Joints {
        joints: Vec<usize>,
    },
    /// `(body, placement, weight)` per point.
    Points(Vec<(usize, Se3, f64)>),
    Com,
    Momentum,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ObjKind {
    None,
    Acceleration,
    Velocity,
    Gains,
    /// Gains in physical units, scaled by each row's mobility every cycle.
    Stiffness,
    /// A physical spring-damper: a force objective, no target acceleration.
    Spring,
}

/// A task, resolved, with its targets and per-cycle values (all in the full dimension).
#[derive(Clone, Debug)]
pub(crate) struct TaskState {
    /// Shared, so that a per-cycle error can name the task without allocating.
    pub(crate) name: std::sync::Arc<str>,
    pub(crate) level: usize,
    pub(crate) row0: usize,
    pub(crate) select: Vec<usize>,
    pub(crate) dim: usize,
    pub(crate) space: Resolved,
    pub(crate) objective: ObjKind,
    pub(crate) kp: Vec<f64>,
    pub(crate) kd: Vec<f64>,
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    pub(crate) target_pos: Vector3<f64>,
    pub(crate) target_rot: Matrix3<f64>,
    pub(crate) target_q: Vec<f64>,
    pub(crate) target_vel: Vec<f64>,
    pub(crate) target_acc: Vec<f64>,
    pub(crate) force: Vec<f64>,
    /// A disabled task's rows carry no force (its LCP bounds are fixed at zero) and its force
    /// objective is not applied.
    pub(crate) enabled: bool,
    pub(crate) err: Vec<f64>,
    pub(crate) xd: Vec<f64>,
    pub(crate) bias: Vec<f64>,
}

/// One priority level: its stacked rows and solver.
#[derive(Clone, Debug)]
pub(crate) struct LevelState {
    pub(crate) level: i32,
    pub(crate) rows: usize,
    /// Stacked task Jacobian `J_v` of the level (rows × nv).
    pub(crate) jac: DMatrix<f64>,
    pub(crate) jdot: DVector<f64>,
    pub(crate) xdd: DVector<f64>,
    /// Per row, the part of `ẍ` still to be multiplied by the row's mobility (the diagonal of
    /// `Λ⁻¹`): `K e + D (v̄ − ẋ)` for a `Stiffness` row, 0 for others.
    pub(crate) xdd_per_mobility: DVector<f64>,
    /// Whether any task of the level has a `Stiffness` objective.
    pub(crate) stiffness_rows: bool,
    pub(crate) lower: DVector<f64>,
    pub(crate) upper: DVector<f64>,
    pub(crate) lo_eff: DVector<f64>,
    pub(crate) up_eff: DVector<f64>,
    pub(crate) motion: Vec<bool>,
    pub(crate) finite_bounds: bool,
    pub(crate) os: OpSpace,
    pub(crate) lcp: BoxLcp,
    /// The level's virtual force `f_v` (LCP force plus force objectives).
    pub(crate) fv: DVector<f64>,
    pub(crate) chol: Vec<f64>,
    pub(crate) resid: Vec<f64>,
    pub(crate) order: Vec<usize>,
    pub(crate) dependent: Vec<bool>,
    pub(crate) scale: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) w: DVector<f64>,
    pub(crate) rank: usize,
    /// The structure of a level of joint-space rows on distinct DOFs (solved without `Λ⁻¹`
    /// when unbounded).
    pub(crate) joint: Option<crate::controller::JointLevel>,
    /// The level rows of each stiffness block (scaled by their block of `Λ⁻¹`), and per row
    /// whether it is in one (else a stiffness row is scaled by its own diagonal).
    pub(crate) blocks: Vec<Vec<usize>>,
    pub(crate) in_block: Vec<bool>,
}

#[derive(Clone, Debug)]
pub(crate) struct ContactState {
    pub(crate) spec: Contact,
    pub(crate) body: usize,
    pub(crate) frame_placement: Se3,
    pub(crate) placement: Se3,
}
