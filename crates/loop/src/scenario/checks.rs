//! Declared checks: a metric over a window relative to a named event, on a link, against a
//! threshold. A check whose window holds no sample fails as "not exercised": it never passes on
//! a default value.

use std::collections::BTreeMap;

use gid_control::log3;
use gid_rbd::Se3;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::EventSpec;
use crate::LoopError;

/// What a check measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// The frame's largest position error in the window [m], from where it was at the start.
    PositionError,
    /// The frame's largest orientation error in the window [deg].
    OrientationError,
    /// How far the frame travelled along `direction` (default: the event's force), from where
    /// the event found it: the largest `(p(t) − p(t₀)) · d` in the window [m].
    Travel,
    /// How far the frame turned about `axis` (default: the event's moment), from where the
    /// event found it: the largest `log(R(t) R(t₀)ᵀ) · a` in the window [deg].
    Rotation,
    /// The frame's position error `after` seconds past the event's end [m].
    ErrorAfter,
    /// Kinetic energy `after` seconds past the event's end over its peak between the end and
    /// then (0 when the peak is under 1 µJ: nothing moved).
    EnergyRatio,
}

impl Metric {
    fn needs_link(self) -> bool {
        !matches!(self, Metric::EnergyRatio)
    }
    fn needs_after(self) -> bool {
        matches!(self, Metric::ErrorAfter | Metric::EnergyRatio)
    }
}

/// `[checks.<name>]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// What is measured.
    pub metric: Metric,
    /// The event whose window (its `[start, end]`), link and direction the check takes; none:
    /// the whole run.
    pub event: Option<String>,
    /// The frame read (default: the event's link).
    pub link: Option<String>,
    /// For `travel`: the direction, world axes (default: the event's).
    pub direction: Option<[f64; 3]>,
    /// For `rotation`: the axis, world axes (default: the event's moment).
    pub axis: Option<[f64; 3]>,
    /// Added to the window's start [s].
    #[serde(default)]
    pub from: f64,
    /// Added to the window's end [s].
    #[serde(default)]
    pub to: f64,
    /// For `error_after` and `energy_ratio`: seconds past the event's end.
    pub after: Option<f64>,
    /// Passes when the value is at most this.
    pub at_most: Option<f64>,
    /// Passes when the value is at least this.
    pub at_least: Option<f64>,
}

/// How a value meets its threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comparison {
    /// `value ≤ threshold`.
    AtMost,
    /// `value ≥ threshold`.
    AtLeast,
}

/// A check's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct CheckOutcome {
    /// Its name.
    pub name: String,
    /// The measured value; `None` when the window held no sample (not exercised).
    pub value: Option<f64>,
    /// The threshold.
    pub threshold: f64,
    /// How the value meets it.
    pub comparison: Comparison,
    /// Whether it passed (never when not exercised).
    pub pass: bool,
    /// The window the value was taken over [s].
    pub window: [f64; 2],
    /// The frame read, if any.
    pub link: Option<String>,
    /// Why there is no value, when there is none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl CheckOutcome {
    /// A check on a plain value (the loop's own: divergence, faults).
    pub fn at_most(name: &str, value: f64, threshold: f64, window: [f64; 2]) -> Self {
        CheckOutcome {
            name: name.into(),
            value: Some(value),
            threshold,
            comparison: Comparison::AtMost,
            pass: value <= threshold,
            window,
            link: None,
            note: None,
        }
    }
}

impl CheckSpec {
    pub(crate) fn validate(
        &self,
        name: &str,
        events: &BTreeMap<String, EventSpec>,
        file: &str,
        is_check: bool,
    ) -> Result<(), LoopError> {
        let table = if is_check { "checks" } else { "metrics" };
        let key = format!("{file}: {table}.{name}");
        let bad = |why: String| Err(LoopError::invalid(&key, why));
        let ev = match &self.event {
            Some(e) => match events.get(e) {
                Some(ev) => Some(ev),
                None => {
                    let known: Vec<&str> = events.keys().map(String::as_str).collect();
                    return bad(format!("event '{e}' is not among [events] {known:?}"));
                }
            },
            None => None,
        };
        match (self.at_most, self.at_least, is_check) {
            (Some(x), None, true) | (None, Some(x), true) if x.is_finite() => {}
            (None, None, false) => {}
            (_, _, true) => return bad("give one finite threshold: at_most or at_least".into()),
            (_, _, false) => {
                return bad("a metric has no threshold: declare a check for one".into())
            }
        }
        if !(self.from.is_finite() && self.to.is_finite()) {
            return bad("from and to must be finite".into());
        }
        if self.metric.needs_link() && self.link.is_none() && ev.is_none() {
            return bad(format!(
                "{:?} reads a link: give `link` or an `event`",
                self.metric
            ));
        }
        if self.metric.needs_after() {
            match (self.after, ev) {
                (Some(a), Some(_)) if a.is_finite() && a >= 0.0 => {}
                _ => return bad("needs an `event` and `after` >= 0 (seconds past its end)".into()),
            }
        } else if self.after.is_some() {
            return bad("`after` is only for error_after and energy_ratio".into());
        }
        let unit = |v: &Option<[f64; 3]>| v.map(|d| Vector3::from(d).try_normalize(1e-12));
        match self.metric {
            Metric::Travel => {
                let d = unit(&self.direction).unwrap_or_else(|| ev.and_then(EventSpec::direction));
                if d.is_none() {
                    return bad(
                        "travel needs a non-zero `direction` (or an event that pushes)".into(),
                    );
                }
            }
            Metric::Rotation => {
                let a = unit(&self.axis).unwrap_or_else(|| ev.and_then(EventSpec::axis));
                if a.is_none() {
                    return bad(
                        "rotation needs a non-zero `axis` (or an event with a moment)".into(),
                    );
                }
            }
            _ => {
                if self.direction.is_some() || self.axis.is_some() {
                    return bad("`direction` and `axis` are only for travel and rotation".into());
                }
            }
        }
        Ok(())
    }

    /// The frame this check reads.
    pub fn link<'a>(&'a self, events: &'a BTreeMap<String, EventSpec>) -> Option<&'a str> {
        if !self.metric.needs_link() {
            return None;
        }
        self.link.as_deref().or_else(|| {
            self.event
                .as_ref()
                .and_then(|e| events.get(e))
                .map(|e| e.link.as_str())
        })
    }
}

/// What was sampled at the log rate, for the checks.
pub(crate) struct Samples {
    pub t: Vec<f64>,
    /// Tracked frames, in the order of each sample's poses.
    pub frames: Vec<String>,
    /// Per sample, the true pose of each tracked frame.
    pub poses: Vec<Vec<Se3>>,
    /// Per sample, the true pose of each frame at the start of the run.
    pub start: Vec<Se3>,
    pub kinetic: Vec<f64>,
}

/// The angle of the rotation from `b` to `a` [deg].
pub(crate) fn angle_deg(a: &Se3, b: &Se3) -> f64 {
    let r = b.rot.transpose() * a.rot;
    ((r.trace() - 1.0) * 0.5)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Evaluates a validated check.
pub(crate) fn evaluate(
    name: &str,
    c: &CheckSpec,
    events: &BTreeMap<String, EventSpec>,
    duration: f64,
    s: &Samples,
) -> CheckOutcome {
    let ev = c.event.as_ref().and_then(|e| events.get(e));
    let (a, b) = match ev {
        Some(e) => (e.start + c.from, e.end() + c.to),
        None => (c.from, duration + c.to),
    };
    let link = c.link(events).map(str::to_string);
    let fi = link
        .as_ref()
        .and_then(|l| s.frames.iter().position(|f| f == l));
    let (threshold, comparison) = match (c.at_most, c.at_least) {
        (Some(x), _) => (x, Comparison::AtMost),
        (None, Some(x)) => (x, Comparison::AtLeast),
        (None, None) => (f64::NAN, Comparison::AtMost),
    };
    let in_window: Vec<usize> = (0..s.t.len())
        .filter(|&k| s.t[k] >= a && s.t[k] <= b)
        .collect();
    let first_at = |t0: f64| (0..s.t.len()).find(|&k| s.t[k] >= t0);
    let pose = |k: usize| fi.map(|f| s.poses[k][f]);
    let start_pose = fi.map(|f| s.start[f]);
    let mut window = [a, b];
    let value: Option<f64> = match c.metric {
        Metric::PositionError | Metric::OrientationError => {
            let (Some(p0), false) = (start_pose, in_window.is_empty()) else {
                return not_exercised(name, threshold, comparison, window, link);
            };
            in_window
                .iter()
                .filter_map(|&k| pose(k))
                .map(|p| {
                    if c.metric == Metric::PositionError {
                        (p.trans - p0.trans).norm()
                    } else {
                        angle_deg(&p, &p0)
                    }
                })
                .reduce(f64::max)
        }
        Metric::Travel | Metric::Rotation => {
            let Some(&k0) = in_window.first() else {
                return not_exercised(name, threshold, comparison, window, link);
            };
            let Some(p0) = pose(k0) else {
                return not_exercised(name, threshold, comparison, window, link);
            };
            let dir = |v: &Option<[f64; 3]>, fallback: Option<Vector3<f64>>| {
                v.and_then(|d| Vector3::from(d).try_normalize(1e-12))
                    .or(fallback)
            };
            if c.metric == Metric::Travel {
                let d = dir(&c.direction, ev.and_then(EventSpec::direction)).unwrap_or_default();
                in_window
                    .iter()
                    .filter_map(|&k| pose(k))
                    .map(|p| (p.trans - p0.trans).dot(&d))
                    .reduce(f64::max)
            } else {
                let ax = dir(&c.axis, ev.and_then(EventSpec::axis)).unwrap_or_default();
                in_window
                    .iter()
                    .filter_map(|&k| pose(k))
                    .map(|p| log3(&(p.rot * p0.rot.transpose())).dot(&ax).to_degrees())
                    .reduce(f64::max)
            }
        }
        Metric::ErrorAfter => {
            let end = ev.map_or(duration, EventSpec::end);
            let t0 = end + c.after.unwrap_or(0.0);
            window = [t0, t0];
            match (first_at(t0), start_pose) {
                (Some(k), Some(p0)) => pose(k).map(|p| (p.trans - p0.trans).norm()),
                _ => None,
            }
        }
        Metric::EnergyRatio => {
            let end = ev.map_or(duration, EventSpec::end);
            let t1 = end + c.after.unwrap_or(0.0);
            window = [end, t1];
            match first_at(t1) {
                Some(k1) => {
                    let peak = (0..s.t.len())
                        .filter(|&k| s.t[k] >= end && s.t[k] <= t1)
                        .map(|k| s.kinetic[k])
                        .fold(0.0, f64::max);
                    Some(if peak > 1e-6 {
                        s.kinetic[k1] / peak
                    } else {
                        0.0
                    })
                }
                None => None,
            }
        }
    };
    let Some(value) = value.filter(|v| v.is_finite()) else {
        return not_exercised(name, threshold, comparison, window, link);
    };
    let pass = match comparison {
        Comparison::AtMost => value <= threshold,
        Comparison::AtLeast => value >= threshold,
    };
    CheckOutcome {
        name: name.into(),
        value: Some(value),
        threshold,
        comparison,
        pass,
        window,
        link,
        note: None,
    }
}

fn not_exercised(
    name: &str,
    threshold: f64,
    comparison: Comparison,
    window: [f64; 2],
    link: Option<String>,
) -> CheckOutcome {
    CheckOutcome {
        name: name.into(),
        value: None,
        threshold,
        comparison,
        pass: false,
        note: Some(format!(
            "not exercised: no sample in [{:.3}, {:.3}] s",
            window[0], window[1]
        )),
        window,
        link,
    }
}
