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
    /// The grasped object's largest position error from the grasp's target in the window [m]
    /// (truth against the target carried into the plant's world; needs `[grasp]`).
    ObjectError,
    /// The largest drift of a pad's centre over the object's face, from where the window found
    /// it, in the face's plane [m] (needs `[grasp]`).
    Slip,
    /// The largest friction a pad used in the window, `|f_t| / (μ f_n)` with the friction `μ`
    /// the grasp assumes (samples with `f_n` > 0.5 N; needs `[grasp]`).
    FrictionUse,
    /// Time in the window with some pad not touching the object [s] (needs `[grasp]`).
    ContactLost,
    /// The smallest distance of the robot's centre of mass, projected on the floor, inside
    /// the support polygon (the convex hull of the `[[sole]]` corners carrying load) in the
    /// window [m]; negative outside. A sample with no loaded corner at all (the robot off the
    /// floor, or fallen on something that is not a sole) has no support polygon and so no
    /// margin, and the window's smallest margin is not defined: the check has no value and
    /// fails as "no support", its note saying in how many samples and from when (the log's
    /// `support_margin [m]` column is empty there). Needs soles.
    SupportMargin,
    /// Time in the window with some corner of some `[[sole]]` carrying no load (lifted off
    /// the floor) [s]. Needs soles.
    SoleLift,
}

impl Metric {
    fn needs_link(self) -> bool {
        !matches!(
            self,
            Metric::EnergyRatio | Metric::SupportMargin | Metric::SoleLift
        ) && !self.needs_grasp()
    }
    fn needs_grasp(self) -> bool {
        matches!(
            self,
            Metric::ObjectError | Metric::Slip | Metric::FrictionUse | Metric::ContactLost
        )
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
    /// Or the phase whose window (its `[start, end]`) the check takes.
    pub phase: Option<String>,
    /// The window runs to the end of the run instead of the event's or phase's end.
    #[serde(default)]
    pub until_end: bool,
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
    /// Why there is no value, when there is none (not exercised, or `support_margin`'s "no
    /// support").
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

/// What checks are declared against: the events, the phases' windows, whether there is a grasp.
#[derive(Clone, Copy)]
pub(crate) struct Context<'a> {
    pub events: &'a BTreeMap<String, EventSpec>,
    pub phases: &'a BTreeMap<String, [f64; 2]>,
    pub grasp: bool,
}

impl CheckSpec {
    pub(crate) fn validate(
        &self,
        name: &str,
        cx: &Context<'_>,
        file: &str,
        is_check: bool,
    ) -> Result<(), LoopError> {
        let events = cx.events;
        let table = if is_check { "checks" } else { "metrics" };
        let key = format!("{file}: {table}.{name}");
        let bad = |why: String| Err(LoopError::invalid(&key, why));
        if let Some(p) = &self.phase {
            if self.event.is_some() {
                return bad("give `event` or `phase`, not both".into());
            }
            if !cx.phases.contains_key(p) {
                let known: Vec<&str> = cx.phases.keys().map(String::as_str).collect();
                return bad(format!("phase '{p}' is not among [phases] {known:?}"));
            }
            if self.metric.needs_after() {
                return bad(format!("{:?} is measured after an `event`", self.metric));
            }
        }
        if self.metric.needs_grasp() && !cx.grasp {
            return bad(format!(
                "{:?} reads the grasp: the file has no [grasp]",
                self.metric
            ));
        }
        if self.metric == Metric::SupportMargin && self.link.is_some() {
            return bad(
                "support_margin reads the centre of mass and the soles, not a `link`".into(),
            );
        }
        if self.metric.needs_grasp() && self.link.is_some() {
            return bad(format!(
                "{:?} reads the grasp's object and pads, not a `link`",
                self.metric
            ));
        }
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
    /// The log period [s].
    pub dt: f64,
    /// Per sample, the grasp's (empty without one).
    pub grasp: Vec<GraspSample>,
    /// Half the object's size, in its frame [m].
    pub object_half: Vector3<f64>,
    /// Tracked frames, in the order of each sample's poses.
    pub frames: Vec<String>,
    /// Per sample, the true pose of each tracked frame.
    pub poses: Vec<Vec<Se3>>,
    /// Per sample, the true pose of each frame at the start of the run.
    pub start: Vec<Se3>,
    pub kinetic: Vec<f64>,
    /// Per sample, the support margin of the centre of mass (see [`Metric::SupportMargin`]).
    pub support: Vec<Option<f64>>,
    /// Per sample, whether a sole corner carried no load (see [`Metric::SoleLift`]).
    pub lifted: Vec<bool>,
}

/// What the grasp's metrics read at a sample.
pub(crate) struct GraspSample {
    /// The object's position error from the grasp's target [m].
    pub error: f64,
    /// The largest `|f_t| / (μ f_n)` over the pads with `f_n` > 0.5 N.
    pub friction_use: Option<f64>,
    /// Whether some pad touches not at all.
    pub lost: bool,
    /// Each pad's centre in the object frame [m].
    pub pads: Vec<Vector3<f64>>,
}

/// The largest drift of each pad over the face it lies on, from sample `k0`, in the face's
/// plane, over the samples `ks`.
fn slip(s: &Samples, k0: usize, ks: &[usize]) -> Option<f64> {
    let g0 = &s.grasp.get(k0)?.pads;
    let mut out: Option<f64> = None;
    for (i, p0) in g0.iter().enumerate() {
        // The face the pad lies on: its centre's largest coordinate relative to the half size.
        let face = (0..3)
            .max_by(|&a, &b| {
                (p0[a].abs() / s.object_half[a]).total_cmp(&(p0[b].abs() / s.object_half[b]))
            })
            .unwrap_or(0);
        for &k in ks {
            let Some(p) = s.grasp.get(k).and_then(|g| g.pads.get(i)) else {
                continue;
            };
            let mut d = p - p0;
            d[face] = 0.0;
            out = Some(out.map_or(d.norm(), |m: f64| m.max(d.norm())));
        }
    }
    out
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
    cx: &Context<'_>,
    duration: f64,
    s: &Samples,
) -> CheckOutcome {
    let events = cx.events;
    let ev = c.event.as_ref().and_then(|e| events.get(e));
    let phase = c.phase.as_ref().and_then(|p| cx.phases.get(p));
    let (a, b) = match (ev, phase) {
        (Some(e), _) => (e.start, e.end()),
        (None, Some(p)) => (p[0], p[1]),
        (None, None) => (0.0, duration),
    };
    let b = if c.until_end { duration } else { b };
    let (a, b) = (a + c.from, b + c.to);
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
        Metric::ObjectError | Metric::FrictionUse => {
            let g = |k: usize| s.grasp.get(k);
            in_window
                .iter()
                .filter_map(|&k| {
                    if c.metric == Metric::ObjectError {
                        g(k).map(|g| g.error)
                    } else {
                        g(k).and_then(|g| g.friction_use)
                    }
                })
                .reduce(f64::max)
        }
        Metric::Slip => match in_window.first() {
            Some(&k0) => slip(s, k0, &in_window),
            None => None,
        },
        Metric::SupportMargin => {
            let sampled: Vec<usize> = in_window
                .iter()
                .copied()
                .filter(|&k| k < s.support.len())
                .collect();
            let unsupported: Vec<usize> = sampled
                .iter()
                .copied()
                .filter(|&k| s.support[k].is_none())
                .collect();
            if let Some(&k0) = unsupported.first() {
                // No polygon, no margin: the window's smallest margin is not defined.
                return CheckOutcome {
                    name: name.into(),
                    value: None,
                    threshold,
                    comparison,
                    pass: false,
                    window,
                    link,
                    note: Some(format!(
                        "no support: no sole corner carried load in {} of the window's {} \
                         samples ({:.3} s), the first at {:.3} s",
                        unsupported.len(),
                        sampled.len(),
                        unsupported.len() as f64 * s.dt,
                        s.t[k0]
                    )),
                };
            }
            sampled
                .iter()
                .filter_map(|&k| s.support[k])
                .reduce(f64::min)
        }
        Metric::SoleLift => {
            let k: Vec<usize> = in_window
                .iter()
                .copied()
                .filter(|&k| k < s.lifted.len())
                .collect();
            (!k.is_empty()).then(|| k.iter().filter(|&&k| s.lifted[k]).count() as f64 * s.dt)
        }
        Metric::ContactLost => {
            let lost = in_window
                .iter()
                .filter(|&&k| s.grasp.get(k).is_some_and(|g| g.lost))
                .count();
            (!in_window.is_empty() && !s.grasp.is_empty()).then_some(lost as f64 * s.dt)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> CheckSpec {
        toml::from_str(text).unwrap()
    }

    /// Five samples 0.01 s apart in `[1.00, 1.04]` s; pad 0 on the box's +y face (half size
    /// 0.15) drifts 3 mm along x and presses 1 mm along y; pad 1 stays.
    fn samples(lost: [bool; 5], friction: [Option<f64>; 5]) -> Samples {
        let t: Vec<f64> = (0..5).map(|k| 1.0 + 0.01 * k as f64).collect();
        let grasp = (0..5)
            .map(|k| {
                let s = k as f64 / 4.0;
                GraspSample {
                    error: 0.001 * k as f64,
                    friction_use: friction[k],
                    lost: lost[k],
                    pads: vec![
                        Vector3::new(0.003 * s, 0.15 - 0.001 * s, 0.0),
                        Vector3::new(0.0, -0.15, 0.0),
                    ],
                }
            })
            .collect();
        Samples {
            dt: 0.01,
            grasp,
            object_half: Vector3::new(0.08, 0.15, 0.07),
            frames: vec![],
            poses: vec![vec![]; 5],
            start: vec![],
            kinetic: vec![0.0; 5],
            support: vec![],
            lifted: vec![],
            t,
        }
    }

    fn run(text: &str, s: &Samples, phases: &BTreeMap<String, [f64; 2]>) -> CheckOutcome {
        let events = BTreeMap::new();
        let cx = Context {
            events: &events,
            phases,
            grasp: true,
        };
        let c = spec(text);
        c.validate("c", &cx, "f", true).unwrap();
        evaluate("c", &c, &cx, 2.0, s)
    }

    #[test]
    fn sole_metrics_measure_their_window_and_fail_without_soles() {
        let mut s = samples([false; 5], [None; 5]);
        let mut phases = BTreeMap::new();
        phases.insert("all".to_string(), [1.0, 1.04]);
        phases.insert("early".to_string(), [1.0, 1.015]);
        let none = run("metric = \"sole_lift\"\nat_most = 0.0", &s, &phases);
        assert!(none.value.is_none() && !none.pass, "{none:?}");
        let none = run("metric = \"support_margin\"\nat_least = 0.0", &s, &phases);
        assert!(none.value.is_none() && !none.pass, "{none:?}");
        s.support = vec![Some(0.1), Some(0.05), Some(0.08), None, Some(0.1)];
        s.lifted = vec![false, false, true, true, false];
        let m = run(
            "metric = \"support_margin\"\nphase = \"early\"\nat_least = 0.0",
            &s,
            &phases,
        );
        assert_eq!(m.value, Some(0.05));
        assert!(m.pass);
        // A sample off the floor has no support at all: the window has no smallest margin,
        // and the check fails as "no support", saying how long and from when.
        let m = run(
            "metric = \"support_margin\"\nphase = \"all\"\nat_least = -1.0",
            &s,
            &phases,
        );
        assert!(m.value.is_none() && !m.pass, "{m:?}");
        let note = m.note.as_deref().unwrap_or_default();
        assert!(
            note.starts_with("no support")
                && note.contains("1 of the window's 5")
                && note.contains("1.030 s"),
            "{note}"
        );
        let json = serde_json::to_string(&m).unwrap();
        assert!(
            json.contains("\"value\":null") && !json.contains("e308"),
            "{json}"
        );
        let l = run(
            "metric = \"sole_lift\"\nphase = \"all\"\nat_most = 0.0",
            &s,
            &phases,
        );
        // Two 0.01 s intervals lifted: the sum of sample times, round-off on O(1) s.
        assert!((l.value.unwrap() - 0.02).abs() < 1e-12 && !l.pass, "{l:?}");
        let l = run(
            "metric = \"sole_lift\"\nphase = \"early\"\nat_most = 0.0",
            &s,
            &phases,
        );
        assert_eq!(l.value, Some(0.0));
    }

    #[test]
    fn grasp_metrics_measure_their_window_and_fail_when_it_is_empty() {
        let s = samples(
            [false, true, false, true, false],
            [Some(0.2), None, Some(0.7), None, Some(0.4)],
        );
        let mut phases = BTreeMap::new();
        phases.insert("hold".to_string(), [1.0, 1.04]);
        phases.insert("late".to_string(), [1.5, 1.6]);
        let slip = run(
            "metric = \"slip\"\nphase = \"hold\"\nat_most = 1.0",
            &s,
            &phases,
        );
        // In the face's plane only: the 1 mm press along the face's normal is not slip. The
        // 3 mm from differences of positions O(0.1) m: round-off.
        assert!((slip.value.unwrap() - 0.003).abs() < 1e-12, "{slip:?}");
        let lost = run(
            "metric = \"contact_lost\"\nphase = \"hold\"\nat_most = 0.0",
            &s,
            &phases,
        );
        // Two samples lost, 0.01 s each: round-off of the times.
        assert!((lost.value.unwrap() - 0.02).abs() < 1e-12 && !lost.pass);
        let cone = run(
            "metric = \"friction_use\"\nphase = \"hold\"\nat_most = 1.0",
            &s,
            &phases,
        );
        assert_eq!(cone.value, Some(0.7));
        let err = run(
            "metric = \"object_error\"\nphase = \"hold\"\nfrom = 0.015\nat_most = 0.01",
            &s,
            &phases,
        );
        // The largest error from 1.015 s on, 0.001 · 4: exact up to a rounding.
        assert!((err.value.unwrap() - 0.004).abs() < 1e-12 && err.pass);
        for m in ["slip", "contact_lost", "friction_use", "object_error"] {
            let c = run(
                &format!("metric = \"{m}\"\nphase = \"late\"\nat_least = 0.0"),
                &s,
                &phases,
            );
            assert!(c.value.is_none() && !c.pass, "{m}: {c:?}");
            assert!(c.note.as_deref().unwrap().contains("not exercised"));
        }
        // No pad ever pressed (no friction sample): not exercised either.
        let none = samples([true; 5], [None; 5]);
        let c = run(
            "metric = \"friction_use\"\nphase = \"hold\"\nat_most = 1.0",
            &none,
            &phases,
        );
        assert!(c.value.is_none() && !c.pass);
    }

    #[test]
    fn a_grasp_metric_without_a_grasp_or_an_unknown_phase_is_refused() {
        let events = BTreeMap::new();
        let phases = BTreeMap::new();
        let cx = Context {
            events: &events,
            phases: &phases,
            grasp: false,
        };
        let e = spec("metric = \"slip\"\nat_most = 1.0")
            .validate("s", &cx, "f", true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("checks.s") && e.contains("[grasp]"), "{e}");
        let e = spec("metric = \"position_error\"\nlink = \"a\"\nphase = \"nope\"\nat_most = 1.0")
            .validate("p", &cx, "f", true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("checks.p") && e.contains("nope"), "{e}");
    }
}

/// The signed distance of `p` inside the convex hull of `points` [m] (negative outside: minus
/// its distance to the hull); `None` for no point. A hull of one or two points has no inside.
pub(crate) fn polygon_margin(points: &[[f64; 2]], p: [f64; 2]) -> Option<f64> {
    let mut pts: Vec<[f64; 2]> = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    // Andrew's monotone chain: the hull counter-clockwise.
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    let seg_dist = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
    };
    match hull.len() {
        0 => None,
        1 => Some(-seg_dist(hull[0], hull[0])),
        2 => Some(-seg_dist(hull[0], hull[1])),
        n => {
            let edges = (0..n).map(|i| (hull[i], hull[(i + 1) % n]));
            let inside = edges.clone().all(|(a, b)| cross(a, b, p) >= 0.0);
            let d = edges
                .map(|(a, b)| seg_dist(a, b))
                .fold(f64::INFINITY, f64::min);
            Some(if inside { d } else { -d })
        }
    }
}

#[cfg(test)]
mod polygon_tests {
    use super::polygon_margin;

    #[test]
    fn margin_inside_and_outside_a_rectangle_of_two_feet() {
        // Two 0.24 x 0.13 feet 0.18 m apart (centres at y = ±0.09): the hull spans y ±0.155.
        let mut pts = Vec::new();
        for y in [0.09, -0.09] {
            for (dx, dy) in [
                (-0.12, -0.065),
                (0.12, -0.065),
                (0.12, 0.065),
                (-0.12, 0.065),
            ] {
                pts.push([dx, y + dy]);
            }
        }
        // Distances to edges of coordinates O(0.1) m: round-off only, 1e-12 below.
        let m = |x: f64, y: f64| polygon_margin(&pts, [x, y]).unwrap();
        assert!((m(0.0, 0.0) - 0.12).abs() < 1e-12); // nearest: the toe/heel edges
        assert!((m(0.1, 0.0) - 0.02).abs() < 1e-12);
        assert!((m(0.0, 0.15) - 0.005).abs() < 1e-12);
        assert!((m(0.2, 0.0) + 0.08).abs() < 1e-12);
        assert!(polygon_margin(&[], [0.0, 0.0]).is_none());
        // One loaded edge: no inside, minus the distance to it.
        assert!(
            (polygon_margin(&[[0.0, 0.0], [1.0, 0.0]], [0.5, 0.1]).unwrap() + 0.1).abs() < 1e-12
        );
    }
}
