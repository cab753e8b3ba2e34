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

    /// Writes the CSV: a header line, then one line per row, values in shortest round-trip form;
    /// a value with no meaning at that row (not finite, e.g. the support margin while no sole is
    /// loaded) is an empty cell, never `NaN`.
    pub fn write_csv(&self, path: &Path) -> Result<(), RunError> {
        let mut text = String::with_capacity(self.rows.len() * 12 + 256);
        text.push_str(&self.headers.join(","));
        text.push('\n');
        for row in self.rows.chunks(self.headers.len().max(1)) {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    text.push(',');
                }
                if v.is_finite() {
                    let _ = write!(text, "{v}");
                }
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
    /// The measured value; `None` (JSON `null`) when the run gave none, with the reason in
    /// `note` (the check then fails).
    pub value: Option<f64>,
    /// The threshold it is compared with.
    pub threshold: f64,
    /// Whether it passed (a check with no value never passes).
    pub pass: bool,
    /// Why there is no value (e.g. "not exercised: no sample in [11.000, 13.000] s").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// The link a declared check reads (its own `link` or its event's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
}

impl Check {
    /// Passes when `value ≤ threshold`; a value that is not finite is no measurement: the
    /// check fails as not exercised.
    pub fn at_most(name: impl Into<String>, value: f64, threshold: f64) -> Self {
        Check::compare(name.into(), value, threshold, value <= threshold)
    }

    /// Passes when `value ≥ threshold` (a value that is not finite fails, as for
    /// [`Check::at_most`]).
    pub fn at_least(name: impl Into<String>, value: f64, threshold: f64) -> Self {
        Check::compare(name.into(), value, threshold, value >= threshold)
    }

    fn compare(name: String, value: f64, threshold: f64, pass: bool) -> Self {
        let mut check = Check {
            name,
            value: Some(value),
            threshold,
            pass,
            note: None,
            link: None,
        };
        if !value.is_finite() {
            check.not_exercised("not exercised: the run gave no finite value");
        }
        check
    }

    /// Marks the check as having no value, for the reason `why`: it fails.
    pub fn not_exercised(&mut self, why: &str) {
        self.value = None;
        self.pass = false;
        self.note = Some(why.to_string());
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
    /// The scenario's measured figures, by name (numbers only: one the run gave no value
    /// for is listed in `unmeasured` instead).
    pub metrics: Map<String, Value>,
    /// The metrics the run gave no value for (e.g. an event's figure when the run ended
    /// before the event); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unmeasured: Vec<String>,
    /// The checks, in order.
    pub checks: Vec<Check>,
}

impl Summary {
    /// Writes it as pretty JSON (no number in it is NaN or infinite: a check without a value
    /// has `null` and a `note`).
    pub fn write(&self, path: &Path) -> Result<(), RunError> {
        let mut text =
            serde_json::to_string_pretty(self).map_err(|e| RunError::invalid("summary.json", e))?;
        text.push('\n');
        write_file(path, text.as_bytes())
    }
}

/// Metrics as an ordered JSON object, and the names of those the run gave no value for.
#[derive(Default)]
pub struct Metrics {
    values: Map<String, Value>,
    unmeasured: Vec<String>,
}

impl Metrics {
    /// Records a number; one that is not finite is no measurement and goes to `unmeasured`.
    pub fn set(&mut self, name: &str, value: f64) {
        match serde_json::Number::from_f64(value) {
            Some(n) => self.set_value(name, Value::Number(n)),
            None => self.set_value(name, Value::Null),
        }
    }

    /// Records any JSON value; `null` is no measurement and goes to `unmeasured`.
    pub fn set_value(&mut self, name: &str, value: Value) {
        self.values.remove(name);
        self.unmeasured.retain(|n| n != name);
        if value.is_null() {
            self.unmeasured.push(name.to_string());
        } else {
            self.values.insert(name.to_string(), value);
        }
    }

    /// The JSON object of the measured metrics, and the names of the unmeasured ones.
    pub fn into_parts(self) -> (Map<String, Value>, Vec<String>) {
        (self.values, self.unmeasured)
    }
}

/// Writes a file, naming it in the error.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    std::fs::write(path, bytes).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}
