//! The URDF reader's public types: how to read a file ([`UrdfOptions`] and its policies), what
//! it gives back besides the model ([`UrdfModel`]: collisions, repairs, mimic joints), and the
//! bounds on its numbers. The reader itself is `urdf.rs`.

use nalgebra::Matrix3;

use crate::model::Model;
use crate::spatial::Se3;

/// How the root link of a URDF is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BaseKind {
    /// The root link is the world (a fixed-base arm).
    #[default]
    Fixed,
    /// A 6-DOF free joint named `root_joint` (a humanoid, a grasped object).
    Free,
    /// The wheel-equivalent 2-DOF joint of eq. 8, named `root_joint` (a two-wheeled base).
    Planar,
}

impl std::str::FromStr for BaseKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fixed" => Ok(BaseKind::Fixed),
            "free" | "floating" => Ok(BaseKind::Free),
            "planar" | "wheeled" => Ok(BaseKind::Planar),
            _ => Err(format!(
                "unknown base '{s}': expected fixed, planar or free"
            )),
        }
    }
}

/// Options for building a [`Model`] from a URDF.
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// How the root link is attached to the world.
    pub base: BaseKind,
    /// Joints to treat as fixed at their zero position (e.g. the wheels, whose motion the
    /// wheel-equivalent base joint stands for).
    pub locked_joints: Vec<String>,
}

/// What loading does with a link whose rotational inertia is not that of a real body beyond
/// round-off ([`crate::inertia_tolerance`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InertiaPolicy {
    /// Refuse a rotational inertia that is not positive semidefinite (a triangle-inequality
    /// violation alone loads, as in Pinocchio); round-off loads as written.
    #[default]
    Refuse,
    /// Replace every rotational inertia that is not physically consistent (a negative principal
    /// moment, or one larger than the sum of the other two) by the nearest one that is, about
    /// the same principal axes ([`crate::nearest_consistent_moments`]), and report each change
    /// in [`UrdfModel::inertia_repairs`].
    Repair,
}

impl std::str::FromStr for InertiaPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "refuse" | "strict" => Ok(InertiaPolicy::Refuse),
            "repair" => Ok(InertiaPolicy::Repair),
            _ => Err(format!(
                "unknown inertia policy '{s}': expected refuse or repair"
            )),
        }
    }
}

/// What loading does with `<mimic>` joints (a joint whose position follows another's,
/// `q = multiplier · q_leader + offset`), which the model cannot impose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MimicPolicy {
    /// Load each follower as an independent joint with its own `q` and `v` (Pinocchio's
    /// default), and list it in [`UrdfModel::mimic_joints`] so a caller can warn or impose the
    /// relation on its states.
    #[default]
    Independent,
    /// Refuse a URDF with a `<mimic>` on a moving joint, naming the joints.
    Refuse,
}

impl std::str::FromStr for MimicPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "independent" => Ok(MimicPolicy::Independent),
            "refuse" => Ok(MimicPolicy::Refuse),
            _ => Err(format!(
                "unknown mimic policy '{s}': expected independent or refuse"
            )),
        }
    }
}

/// How strictly a URDF is read, beyond [`UrdfOptions`] (a separate struct so that code building
/// `UrdfOptions` with its two fields keeps compiling). Used by [`parse_urdf_with`] and
/// [`read_urdf_file_with`]; the plain functions use the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UrdfChecks {
    /// Inertias that are not physically consistent.
    pub inertia: InertiaPolicy,
    /// `<mimic>` joints.
    pub mimic: MimicPolicy,
}

/// One link inertia changed by [`InertiaPolicy::Repair`].
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaRepair {
    /// The URDF link.
    pub link: String,
    /// Principal moments before, ascending [kg·m²].
    pub before: [f64; 3],
    /// Principal moments after, about the same axes [kg·m²].
    pub after: [f64; 3],
    /// The principal axes in the link frame (one per column, in the order of the moments).
    pub axes: Matrix3<f64>,
}

impl std::fmt::Display for InertiaRepair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b, c] = self.before;
        let [x, y, z] = self.after;
        write!(
            f,
            "link '{}': principal moments ({a:.6e}, {b:.6e}, {c:.6e}) kg·m² replaced by \
             ({x:.6e}, {y:.6e}, {z:.6e}), the nearest physically consistent ones, about the same axes",
            self.link
        )?;
        for k in 0..3 {
            let ax = self.axes.column(k);
            write!(
                f,
                "{} ({:.4}, {:.4}, {:.4})",
                if k == 0 { "; axes" } else { "," },
                ax[0],
                ax[1],
                ax[2]
            )?;
        }
        Ok(())
    }
}

/// A `<mimic>` joint that was loaded as an independent joint ([`MimicPolicy::Independent`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MimicJoint {
    /// The following joint.
    pub joint: String,
    /// The joint it follows.
    pub leader: String,
    /// `q = multiplier · q_leader + offset`.
    pub multiplier: f64,
    /// `q = multiplier · q_leader + offset` [rad or m].
    pub offset: f64,
}

impl std::fmt::Display for MimicJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "joint '{}' mimics '{}' (q = {} · q_{} + {})",
            self.joint, self.leader, self.multiplier, self.leader, self.offset
        )
    }
}

/// The largest magnitude of a length in a URDF (origins, collision sizes) [m].
pub const URDF_MAX_LENGTH: f64 = 1e6;
/// The largest magnitude of an angle in a URDF (`rpy`) [rad].
pub const URDF_MAX_ANGLE: f64 = 1e6;
/// The largest link mass in a URDF [kg].
pub const URDF_MAX_MASS: f64 = 1e9;
/// The largest magnitude of an `<inertia>` entry in a URDF [kg·m²].
pub const URDF_MAX_INERTIA: f64 = 1e12;
/// The largest magnitude of a `<mimic>` multiplier or offset.
pub const URDF_MAX_MIMIC: f64 = 1e6;

/// A collision primitive of a link, kept for simulators (wheel radius, caster spheres).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere {
        /// Radius [m].
        radius: f64,
    },
    /// A cylinder along its local z axis.
    Cylinder {
        /// Radius [m].
        radius: f64,
        /// Length [m].
        length: f64,
    },
    /// A box centred on its frame.
    Box {
        /// Edge lengths [m].
        size: [f64; 3],
    },
    /// A mesh (never loaded).
    Mesh,
}

/// A link's collision element.
#[derive(Clone, Debug)]
pub struct Collision {
    /// The URDF link.
    pub link: String,
    /// The pose of the geometry in the link frame.
    pub origin: Se3,
    /// The geometry.
    pub shape: Shape,
}

/// A URDF's model and what else it says that the dynamics does not use.
#[derive(Clone, Debug)]
pub struct UrdfModel {
    /// The rigid-body model.
    pub model: Model,
    /// Collision primitives, by link.
    pub collisions: Vec<Collision>,
    /// Each URDF link's own mass, in file order.
    pub link_masses: Vec<(String, f64)>,
    /// The inertias [`InertiaPolicy::Repair`] changed, in file order (empty otherwise).
    pub inertia_repairs: Vec<InertiaRepair>,
    /// The `<mimic>` joints loaded as independent joints, in file order.
    pub mimic_joints: Vec<MimicJoint>,
}
