//! [`ViewerError`]: every way building a replay page can fail, each naming what is at fault.

use std::path::PathBuf;

/// An error building, reading or writing a replay.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// A file could not be read or written.
    #[error("{}: {cause}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// `replay.json` is not a valid replay.
    #[error("{}: {message}", file.display())]
    Json {
        /// The file.
        file: PathBuf,
        /// serde_json's message (with line and column).
        message: String,
    },
    /// The URDF could not be read into a model.
    #[error(transparent)]
    Model(#[from] gid_rbd::ModelError),
    /// The URDF's visual elements are malformed.
    #[error("{}:{line}: {what}", file.display())]
    Visual {
        /// The URDF file.
        file: PathBuf,
        /// The line of the element at fault.
        line: u32,
        /// What is wrong.
        what: String,
    },
    /// The URDF file named by a replay was not found.
    #[error("replay's URDF '{}' not found (tried {})", urdf.display(), tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    UrdfNotFound {
        /// The path the replay gives.
        urdf: PathBuf,
        /// Where it was looked for.
        tried: Vec<PathBuf>,
    },
    /// The replay does not fit the model or is inconsistent.
    #[error("replay: {0}")]
    Replay(String),
}
