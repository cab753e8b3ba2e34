//! Errors of model construction and of the state-size checks at the API boundary.

use std::path::PathBuf;

/// Where in a URDF a problem was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Location {
    /// The file (or `<string>` for in-memory text).
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<u32>,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}", self.file.display(), l),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// An error building a [`crate::Model`].
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {cause}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The cause (in the message, so it is not repeated as a source).
        cause: std::io::Error,
    },
    /// The XML is malformed.
    #[error("{at}: malformed XML: {message}")]
    Xml {
        /// Where.
        at: Location,
        /// The parser's message.
        message: String,
    },
    /// A URDF element is missing, has a bad value, or is not understood.
    #[error("{at}: {what}")]
    Urdf {
        /// Where.
        at: Location,
        /// What is wrong, naming the element and link or joint.
        what: String,
    },
    /// A joint names a link that does not exist.
    #[error("{at}: joint '{joint}' names {role} link '{link}', which does not exist")]
    MissingLink {
        /// Where.
        at: Location,
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// The links do not form one tree.
    #[error("{at}: {what}")]
    Topology {
        /// Where.
        at: Location,
        /// A loop, several roots, a link with two parents.
        what: String,
    },
    /// A link's inertia is not physical.
    #[error("{at}: link '{link}': {what}")]
    Inertia {
        /// Where.
        at: Location,
        /// The link.
        link: String,
        /// Which condition fails.
        what: String,
    },
    /// A joint's axis is zero or not finite.
    #[error("{at}: joint '{joint}': axis {axis:?} is zero or not finite")]
    Axis {
        /// Where.
        at: Location,
        /// The joint.
        joint: String,
        /// The axis as given.
        axis: [f64; 3],
    },
    /// An option names a joint or link that does not exist.
    #[error("{what} '{name}' does not exist in the model")]
    UnknownName {
        /// `joint`, `link` or `frame`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A builder call is inconsistent (bad parent index, bad value).
    #[error("{0}")]
    Builder(String),
}

/// A state vector of the wrong size or with non-finite entries.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Wrong length.
    #[error("{what} has {found} entries; the model expects {expected}")]
    Size {
        /// Which vector (`q`, `v`, `a`, `tau`).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// NaN or infinite entry.
    #[error("{what}[{index}] is not finite ({value})")]
    NotFinite {
        /// Which vector.
        what: &'static str,
        /// The index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A free joint's quaternion is zero, not finite, or far from unit norm.
    #[error(
        "q[{index}..{end}] (the quaternion [x, y, z, w] of free joint '{joint}') has norm {norm:e}; \
         expected a unit quaternion (norm within {tol:e} of 1)",
        end = index + 4,
        tol = QUATERNION_NORM_TOL
    )]
    Quaternion {
        /// The joint.
        joint: String,
        /// Index of the quaternion's first entry in `q`.
        index: usize,
        /// Its norm (0, NaN, inf or far from 1).
        norm: f64,
    },
}

/// How far from 1 the norm of a free joint's quaternion may be in [`crate::check_configuration`]:
/// enough for quaternions written with a few digits, not for a zero or a scaled one.
pub const QUATERNION_NORM_TOL: f64 = 1e-3;

/// The articulated-body algorithm met a joint whose articulated inertia `D = Sᵀ Iᴬ S` (plus the
/// joint's armature) is singular: the subtree it drives has no inertia along the joint's motion
/// (a massless leaf, a link without `<inertial>`), so `q̈` is undefined there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "joint '{joint}': the articulated inertia D = SᵀIᴬS of the bodies it drives is singular \
     (the subtree has no mass or inertia along the joint's motion), so forward dynamics is undefined; \
     give its child links an <inertial>, give the joint an armature, or lock it"
)]
pub struct SingularInertia {
    /// The joint's name.
    pub joint: String,
    /// The index of the joint (equivalently of the body it drives).
    pub body: usize,
}

/// Checks that `x` has `expected` finite entries.
pub fn check_vector(what: &'static str, x: &[f64], expected: usize) -> Result<(), StateError> {
    if x.len() != expected {
        return Err(StateError::Size {
            what,
            expected,
            found: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StateError::NotFinite { what, index, value });
    }
    Ok(())
}
