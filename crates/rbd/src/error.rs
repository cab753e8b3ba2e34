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
