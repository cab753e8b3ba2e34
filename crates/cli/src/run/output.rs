//! What a run leaves behind: the time-series log (`log.csv`), the checks, and `summary.json` in
//! the shape of DESIGN.md section 5.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use serde_json::{Map, Value};

use super::error::RunError;

/// A time series with one column per signal; each header names the signal and its SI unit,
/// e.g. `t [s]`, `q [rad]`.
pub struct Log {
    headers: Vec<String>,
    rows: Vec<f64>,
}

impl Log {
    /// An empty log with these column headers.
    pub fn new<S: Into<String>>(headers: impl IntoIterator<Item = S>) -> Self {
        Log {
            headers: headers.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Reserves room for `rows` rows (so that logging does not reallocate inside a run).
    pub fn reserve(&mut self, rows: usize) {
        self.rows.reserve(rows * self.headers.len());
    }

    /// Appends one row; its length must match the headers (checked: a programming error in a
    /// scenario kind is reported, not panicked on).
    pub fn push(&mut self, row: &[f64]) -> Result<(), RunError> {
        if row.len() != self.headers.len() {
            return Err(RunError::invalid(
                "log row",
                format!("{} values for {} columns", row.len(), self.headers.len()),
            ));
        }
        self.rows.extend_from_slice(row);
        Ok(())
    }

    /// Writes the CSV: a header line, then one line per row, values in shortest round-trip form.
    pub fn write_csv(&self, path: &Path) -> Result<(), RunError> {
        let mut text = String::with_capacity(self.rows.len() * 12 + 256);
        text.push_str(&self.headers.join(","));
        text.push('\n');
        for row in self.rows.chunks(self.headers.len().max(1)) {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    text.push(',');
                }
                let _ = write!(text, "{v}");
            }
            text.push('\n');
        }
        write_file(path, text.as_bytes())
    }
}

/// One pass/fail check with its threshold, as reported in `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What is checked, with the comparison in the name (e.g. `angle_rms_error_max`).
    pub name: String,
    /// The measured value.
    pub value: f64,
    /// The threshold it is compared with.
    pub threshold: f64,
    /// Whether it passed (a NaN value never passes).
    pub pass: bool,
    /// Why there is no value (a check whose window held no sample: "not exercised").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// The link a declared check reads (its own `link` or its event's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
}

impl Check {
    /// Passes when `value ≤ threshold`.
    pub fn at_most(name: impl Into<String>, value: f64, threshold: f64) -> Self {
        Check {
            name: name.into(),
            value,
            threshold,
            pass: value <= threshold,
            note: None,
            link: None,
        }
    }

    /// Passes when `value ≥ threshold`.
    pub fn at_least(name: impl Into<String>, value: f64, threshold: f64) -> Self {
        Check {
            name: name.into(),
            value,
            threshold,
            pass: value >= threshold,
            note: None,
            link: None,
        }
    }
}

/// `summary.json`.
#[derive(Serialize)]
pub struct Summary {
    /// Scenario name (built-in name or file stem).
    pub scenario: String,
    /// Simulated duration [s].
    pub duration_s: f64,
    /// Wall-clock time of the simulation [s].
    pub wall_time_s: f64,
    /// Simulated time over wall time (how many times faster than real time).
    pub real_time_factor: f64,
    /// `true` when SIGINT/SIGTERM stopped the run (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<bool>,
    /// The simulated time reached when interrupted [s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_reached_s: Option<f64>,
    /// The scenario's measured figures, by name.
    pub metrics: Map<String, Value>,
    /// The checks, in order.
    pub checks: Vec<Check>,
}

impl Summary {
    /// Writes it as pretty JSON (non-finite numbers become `null`, as JSON has no NaN).
    pub fn write(&self, path: &Path) -> Result<(), RunError> {
        let mut text =
            serde_json::to_string_pretty(self).map_err(|e| RunError::invalid("summary.json", e))?;
        text.push('\n');
        write_file(path, text.as_bytes())
    }
}

/// Metrics as an ordered JSON object; non-finite values become `null`.
#[derive(Default)]
pub struct Metrics(Map<String, Value>);

impl Metrics {
    /// Records a number.
    pub fn set(&mut self, name: &str, value: f64) {
        let v = serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number);
        self.0.insert(name.to_string(), v);
    }

    /// Records any JSON value.
    pub fn set_value(&mut self, name: &str, value: Value) {
        self.0.insert(name.to_string(), value);
    }

    /// The JSON object.
    pub fn into_map(self) -> Map<String, Value> {
        self.0
    }
}

/// Writes a file, naming it in the error.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    std::fs::write(path, bytes).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}
