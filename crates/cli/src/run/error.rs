//! The runner's errors. All of them are bad input (exit status 2) except failed checks, which
//! are not errors but a result (exit status 1).

use std::fmt;
use std::path::PathBuf;

/// Why `gid run` could not run a scenario.
#[derive(Debug)]
pub enum RunError {
    /// Neither a built-in name nor an existing file.
    UnknownScenario {
        /// What the user gave.
        name: String,
        /// The built-in names.
        known: Vec<&'static str>,
    },
    /// A scenario or output file could not be read or written.
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A scenario file is not valid TOML.
    Parse {
        /// The scenario (name or path).
        scenario: String,
        /// The parser's message.
        message: String,
    },
    /// The scenario's `kind` is missing or unknown.
    UnknownKind {
        /// The scenario.
        scenario: String,
        /// The kind found (None when absent).
        kind: Option<String>,
        /// The known kinds.
        known: Vec<&'static str>,
    },
    /// A key (from the file or from `--set`) that the scenario kind does not have.
    UnknownKey {
        /// Dotted path of the key.
        key: String,
        /// Where it came from (`--set` or the file).
        origin: String,
    },
    /// A value of the wrong type for its key.
    WrongType {
        /// Dotted path of the key.
        key: String,
        /// The type the key holds.
        expected: &'static str,
        /// The value given.
        found: String,
    },
    /// `--set` without `key=value` form.
    BadSet(String),
    /// A value that has the right type but is not acceptable (a parameter check failed).
    Invalid {
        /// What is at fault (a key or a parameter).
        what: String,
        /// Why.
        message: String,
    },
}

impl RunError {
    /// Shorthand for [`RunError::Invalid`].
    pub fn invalid(what: impl Into<String>, message: impl fmt::Display) -> Self {
        RunError::Invalid {
            what: what.into(),
            message: message.to_string(),
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::UnknownScenario { name, known } => write!(
                f,
                "unknown scenario `{name}`: not a built-in ({}) and no such file",
                known.join(", ")
            ),
            RunError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            RunError::Parse { scenario, message } => {
                write!(f, "scenario `{scenario}` is not valid TOML: {message}")
            }
            RunError::UnknownKind {
                scenario,
                kind: Some(kind),
                known,
            } => write!(
                f,
                "scenario `{scenario}` has unknown kind `{kind}` (known kinds: {})",
                known.join(", ")
            ),
            RunError::UnknownKind {
                scenario,
                kind: None,
                known,
            } => write!(
                f,
                "scenario `{scenario}` has no `kind` string (known kinds: {})",
                known.join(", ")
            ),
            RunError::UnknownKey { key, origin } => {
                write!(f, "{origin}: unknown key `{key}` for this scenario")
            }
            RunError::WrongType {
                key,
                expected,
                found,
            } => write!(f, "key `{key}` takes {expected}, found `{found}`"),
            RunError::BadSet(arg) => {
                write!(
                    f,
                    "--set `{arg}`: expected KEY=VALUE, e.g. --set plant.friction_scale=1.5"
                )
            }
            RunError::Invalid { what, message } => write!(f, "invalid `{what}`: {message}"),
        }
    }
}

impl std::error::Error for RunError {}
