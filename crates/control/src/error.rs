//! Errors: [`ConfigError`] when a controller is built (may allocate, names what is at fault),
//! [`CycleError`] from the per-cycle calls (holds only numbers, `'static` strings and the task's
//! shared name, an [`Arc<str>`] clone: never allocates).

use std::path::PathBuf;
use std::sync::Arc;

use gid_rbd::{ModelError, StateError};
use gid_solve::SolveError;

use crate::task::TaskId;

/// An error building a controller, a robot model or a grasp solver.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The dynamics model could not be built (URDF, unknown joint, bad inertia).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The robot file is unreadable or wrong.
    #[error(transparent)]
    Robot(#[from] gid_robot::RobotError),
    /// A file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A TOML file is malformed or has unknown or missing keys.
    #[error("{file}: {message}")]
    Toml {
        /// The file (or `<string>`).
        file: PathBuf,
        /// The parser's message, with the line.
        message: String,
    },
    /// A task, contact or parameter names a frame, link or joint the model does not have.
    #[error("{owner}: {what} '{name}' does not exist in model '{model}'")]
    UnknownName {
        /// The task or contact (or file section) that names it.
        owner: String,
        /// `frame`, `joint`.
        what: &'static str,
        /// The name.
        name: String,
        /// The model's name.
        model: String,
    },
    /// A vector given for a task has the wrong length.
    #[error("{owner}: {what} has {found} entries; expected {expected}")]
    Size {
        /// The task or contact.
        owner: String,
        /// Which vector (`stiffness`, `lower`, `target`, ...).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A value is out of its valid range (negative gain, NaN, crossed bounds, ...).
    #[error("{owner}: {what}")]
    Invalid {
        /// The task, contact or setting.
        owner: String,
        /// What is wrong.
        what: String,
    },
    /// A solver rejected its settings.
    #[error("solver settings: {0}")]
    Solver(#[from] SolveError),
}

impl ConfigError {
    /// A [`ConfigError::Invalid`] of `owner` (a task, contact, file or key).
    pub fn invalid(owner: &str, what: impl Into<String>) -> Self {
        ConfigError::Invalid {
            owner: owner.into(),
            what: what.into(),
        }
    }
}

/// An error of a per-cycle call (state, targets). Holds no heap data: returning one never
/// allocates.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleError {
    /// The sensed state has the wrong size or a non-finite entry. The controller's output then
    /// holds the safe output (see [`crate::Controller::compute`]).
    #[error("sensed state: {0}")]
    State(#[from] StateError),
    /// A task handle from another controller.
    #[error("task handle #{} does not belong to this controller", .0.index())]
    UnknownTask(TaskId),
    /// A contact handle from another controller.
    #[error("contact handle {0} does not belong to this controller")]
    UnknownContact(usize),
    /// A contact placement with a non-finite entry; the previous placement is kept.
    #[error("contact {0}: placement is not finite")]
    ContactNotFinite(usize),
    /// A target or force vector of the wrong length for its task.
    #[error("task '{task}': {what} has {found} entries; expected {expected}")]
    Size {
        /// The task's name.
        task: Arc<str>,
        /// Which value.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A target, gain or force with a NaN or infinite entry; the previous value is kept.
    #[error("task '{task}': {what}[{index}] = {value} is not finite")]
    NotFinite {
        /// The task's name.
        task: Arc<str>,
        /// Which value.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The target does not fit the task's space (e.g. a pose target on a joint-space task).
    #[error("task '{task}': a {what} target does not fit this task's space")]
    WrongKind {
        /// The task's name.
        task: Arc<str>,
        /// The kind of target given.
        what: &'static str,
    },
    /// A negative gain.
    #[error("task '{task}': {what}[{index}] = {value} must be non-negative")]
    Negative {
        /// The task's name.
        task: Arc<str>,
        /// Which gain.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
}

/// Checks `x` for length and finite entries, as a [`CycleError`] naming `task` and `what`.
pub(crate) fn check_task_vector(
    task: &Arc<str>,
    what: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), CycleError> {
    if x.len() != expected {
        return Err(CycleError::Size {
            task: task.clone(),
            what,
            expected,
            found: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CycleError::NotFinite {
            task: task.clone(),
            what,
            index,
            value,
        });
    }
    Ok(())
}
