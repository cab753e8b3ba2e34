//! `[phases.<name>]`: a scenario's sequence, as data. A phase starts at a time (`start`) or
//! when another ends (`after`, plus `delay`), lasts `duration`, and at its start changes the
//! task set: it moves pose targets (minimum jerk over its duration), switches tasks on and off,
//! holds a task where it is, sets gains, closes the grasp or moves the grasped object's target.
//!
//! ```toml
//! [phases.approach]
//! start = 0.5
//! duration = 6.0
//! move.l_hand = { frame = "object", position = [0.0, 0.18, 0.0], align = { axis = [0.0, -1.0, 0.0], to = [0.0, -1.0, 0.0] } }
//!
//! [phases.close]
//! after = "approach"
//! duration = 1.5
//! hold = ["base"]          # enabled, its target where it is now
//!
//! [phases.lift]
//! after = "squeeze"
//! duration = 2.0
//! object = [0.0, 0.0, 0.1]  # the grasped object's target moves 10 cm up
//! ```
//!
//! Everything runs controller-side, on the estimated state, when GID is due.

use std::collections::BTreeMap;

use gid_control::spec::{ControllerSpec, JointsSpec};
use gid_control::{Controller, PerAxis, TaskId};
use gid_rbd::Se3;
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use crate::grasp::{GraspState, GraspSupervisor};
use crate::trajectory::Segment;
use crate::LoopError;

/// The frame a move's position is given in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoveFrame {
    /// The controller's world.
    #[default]
    World,
    /// The object of `[grasp]`, where the robot is told it rests.
    Object,
}

/// `align = { axis, to }`: the smallest rotation of the task frame that turns its own `axis`
/// onto `to` (in the move's frame); without it the orientation is kept.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlignSpec {
    /// An axis of the task frame (its own coordinates).
    pub axis: [f64; 3],
    /// Where it should point (the move's frame).
    pub to: [f64; 3],
}

/// `move.<task>`: a pose task's target moves to `position` over the phase's duration.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveSpec {
    /// `world` (default) or `object`.
    #[serde(default)]
    pub frame: MoveFrame,
    /// Where the task's point goes [m].
    pub position: [f64; 3],
    /// The orientation: turned so (default: kept).
    pub align: Option<AlignSpec>,
}

/// `gains.<task>`: new stiffness and damping (a value or one per row).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainSpec {
    /// Stiffness [1/s²].
    pub stiffness: PerAxis,
    /// Damping [1/s].
    pub damping: PerAxis,
}

/// What the phase does to the grasp.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspAction {
    /// Close it: the pads' places on the object are fixed where they are, and its GID drives
    /// the hands.
    Close,
}

/// `[phases.<name>]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Start [s]; or give `after`.
    pub start: Option<f64>,
    /// The phase whose end this one starts at (plus `delay`).
    pub after: Option<String>,
    /// Added to `after`'s end [s].
    #[serde(default)]
    pub delay: f64,
    /// Duration [s]: its moves take it; checks may take it as their window.
    #[serde(default)]
    pub duration: f64,
    /// Pose targets moved, by task name.
    #[serde(default, rename = "move")]
    pub moves: BTreeMap<String, MoveSpec>,
    /// Tasks switched on.
    #[serde(default)]
    pub enable: Vec<String>,
    /// Tasks switched off.
    #[serde(default)]
    pub disable: Vec<String>,
    /// Tasks switched on with their target where they are (joint tasks by named joints, frame
    /// tasks).
    #[serde(default)]
    pub hold: Vec<String>,
    /// Gains set, by task name.
    #[serde(default)]
    pub gains: BTreeMap<String, GainSpec>,
    /// The grasp.
    pub grasp: Option<GraspAction>,
    /// The grasped object's target moves by this (world axes) [m] over the duration.
    pub object: Option<[f64; 3]>,
}

/// When each phase starts and ends [s], by name; errors name the phase.
pub fn timeline(
    phases: &BTreeMap<String, PhaseSpec>,
    file: &str,
) -> Result<BTreeMap<String, [f64; 2]>, LoopError> {
    let mut out: BTreeMap<String, [f64; 2]> = BTreeMap::new();
    for name in phases.keys() {
        let mut chain: Vec<&str> = Vec::new();
        let mut at = name.as_str();
        // Walk back along `after` to a phase with a known start.
        loop {
            if chain.contains(&at) {
                return Err(LoopError::invalid(
                    format!("{file}: phases.{name}"),
                    format!("`after` goes round in a circle: {chain:?}"),
                ));
            }
            chain.push(at);
            let p = &phases[at];
            let bad = |why: String| Err(LoopError::invalid(format!("{file}: phases.{at}"), why));
            if !(p.duration.is_finite() && p.duration >= 0.0) {
                return bad(format!("duration {} must be finite and >= 0", p.duration));
            }
            if !p.delay.is_finite() {
                return bad(format!("delay {} must be finite", p.delay));
            }
            match (&p.start, &p.after) {
                (Some(s), None) => {
                    if !(s.is_finite() && *s >= 0.0) {
                        return bad(format!("start {s} must be finite and >= 0"));
                    }
                    if p.delay != 0.0 {
                        return bad("`delay` is only for `after`".into());
                    }
                    break;
                }
                (None, Some(a)) => {
                    if !phases.contains_key(a) {
                        let known: Vec<&str> = phases.keys().map(String::as_str).collect();
                        return bad(format!("after '{a}' is not among [phases] {known:?}"));
                    }
                    if out.contains_key(a) {
                        break;
                    }
                    at = a;
                }
                _ => return bad("give one of `start` and `after`".into()),
            }
        }
        for n in chain.iter().rev() {
            let p = &phases[*n];
            let start = match &p.after {
                Some(a) => out[a][1] + p.delay,
                None => p.start.unwrap_or(0.0),
            };
            if start < 0.0 {
                return Err(LoopError::invalid(
                    format!("{file}: phases.{n}"),
                    format!("starts at {start} s, before the run"),
                ));
            }
            out.insert(n.to_string(), [start, start + p.duration]);
        }
    }
    Ok(out)
}

/// A task's hold: its target from the estimate.
#[derive(Clone, Debug)]
enum Hold {
    Frame(TaskId),
    /// A joint task: the estimate's entries at these `q` indices, into the buffer.
    Joints(TaskId, Vec<usize>, Vec<f64>),
}

#[derive(Clone, Debug)]
struct Phase {
    start: f64,
    duration: f64,
    moves: Vec<(TaskId, MoveSpec)>,
    enable: Vec<TaskId>,
    disable: Vec<TaskId>,
    hold: Vec<Hold>,
    gains: Vec<(TaskId, Vec<f64>, Vec<f64>)>,
    close: bool,
    object: Option<Vector3<f64>>,
    started: bool,
}

/// The phases at run time.
#[derive(Clone, Debug)]
pub(crate) struct Sequencer {
    phases: Vec<Phase>,
    /// Per task a phase moves: the move under way (its last target once over).
    moving: Vec<(TaskId, Option<Segment>)>,
    /// Where the object is told to rest (controller world), for `frame = "object"`.
    object: Se3,
}

fn expand(p: &PerAxis, dim: usize, key: &str) -> Result<Vec<f64>, LoopError> {
    let v = match p {
        PerAxis::Uniform(x) => vec![*x; dim],
        PerAxis::Each(v) if v.len() == dim => v.clone(),
        PerAxis::Each(v) => {
            return Err(LoopError::invalid(
                key,
                format!("{} values for a task of dimension {dim}", v.len()),
            ))
        }
    };
    if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(LoopError::invalid(key, "gains must be finite and >= 0"));
    }
    Ok(v)
}

impl Sequencer {
    /// Resolves the phases against the controller (task names, dimensions).
    pub(crate) fn new(
        phases: &BTreeMap<String, PhaseSpec>,
        times: &BTreeMap<String, [f64; 2]>,
        ctrl: &mut Controller,
        spec: &ControllerSpec,
        q0: &[f64],
        object: Option<Se3>,
    ) -> Result<Sequencer, LoopError> {
        let model = ctrl.model().clone();
        let ids_by_name: Vec<(String, TaskId)> = ctrl
            .task_names()
            .filter_map(|n| ctrl.task(n).map(|id| (n.to_string(), id)))
            .collect();
        let mut out = Vec::new();
        for (name, p) in phases {
            let key = |what: &str, task: &str| format!("phases.{name}.{what}.{task}");
            let task = |what: &str, t: &str| {
                ids_by_name
                    .iter()
                    .find(|(n, _)| n == t)
                    .map(|(_, id)| *id)
                    .ok_or_else(|| {
                        LoopError::invalid(key(what, t), "names no task of [controller]")
                    })
            };
            let mut moves = Vec::new();
            for (t, m) in &p.moves {
                let id = task("move", t)?;
                ctrl.task_pose(id, q0)
                    .map_err(|_| LoopError::invalid(key("move", t), "is not a pose task"))?;
                if m.frame == MoveFrame::Object && object.is_none() {
                    return Err(LoopError::invalid(
                        key("move", t),
                        "frame = \"object\" needs a [grasp] (its object)",
                    ));
                }
                let finite = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
                if !finite(&m.position)
                    || m.align.is_some_and(|a| {
                        !finite(&a.axis)
                            || !finite(&a.to)
                            || Vector3::from(a.axis).norm() < 1e-9
                            || Vector3::from(a.to).norm() < 1e-9
                    })
                {
                    return Err(LoopError::invalid(
                        key("move", t),
                        "position and align's axis and to must be finite (the axes non-zero)",
                    ));
                }
                moves.push((id, *m));
            }
            let ids = |what: &str, names: &[String]| -> Result<Vec<TaskId>, LoopError> {
                names.iter().map(|t| task(what, t)).collect()
            };
            let enable = ids("enable", &p.enable)?;
            let disable = ids("disable", &p.disable)?;
            let mut hold = Vec::new();
            for t in &p.hold {
                let id = task("hold", t)?;
                if ctrl.task_pose(id, q0).is_ok() {
                    hold.push(Hold::Frame(id));
                    continue;
                }
                let ts = spec.tasks.iter().find(|s| s.name == *t);
                let Some(JointsSpec::Names(joints)) = ts.and_then(|s| s.joints.as_ref()) else {
                    return Err(LoopError::invalid(
                        key("hold", t),
                        "hold takes a frame task or a joint task with named joints",
                    ));
                };
                let mut idx = Vec::new();
                for j in joints {
                    let jid = model.joint_id(j).ok_or_else(|| {
                        LoopError::invalid(key("hold", t), format!("no joint '{j}'"))
                    })?;
                    let jt = &model.joints[jid];
                    idx.extend(jt.q_index..jt.q_index + jt.nq());
                }
                let n = idx.len();
                hold.push(Hold::Joints(id, idx, vec![0.0; n]));
            }
            let mut gains = Vec::new();
            for (t, g) in &p.gains {
                let id = task("gains", t)?;
                let dim = ctrl
                    .task_dim(id)
                    .map_err(|e| LoopError::invalid(key("gains", t), e))?;
                let k = expand(&g.stiffness, dim, &key("gains", t))?;
                let d = expand(&g.damping, dim, &key("gains", t))?;
                gains.push((id, k, d));
            }
            if (p.grasp.is_some() || p.object.is_some()) && object.is_none() {
                return Err(LoopError::invalid(
                    format!("phases.{name}"),
                    "grasp and object need a [grasp]",
                ));
            }
            if p.object.is_some_and(|o| o.iter().any(|x| !x.is_finite())) {
                return Err(LoopError::invalid(
                    format!("phases.{name}.object"),
                    "must be finite",
                ));
            }
            let [start, end] = times[name];
            out.push(Phase {
                start,
                duration: end - start,
                moves,
                enable,
                disable,
                hold,
                gains,
                close: p.grasp == Some(GraspAction::Close),
                object: p.object.map(Vector3::from),
                started: false,
            });
        }
        // In order of their start (a stable sort keeps the names' order among equals).
        out.sort_by(|a, b| a.start.total_cmp(&b.start));
        let mut moving: Vec<(TaskId, Option<Segment>)> = Vec::new();
        for p in &out {
            for (id, _) in &p.moves {
                if !moving.iter().any(|(m, _)| m == id) {
                    moving.push((*id, None));
                }
            }
        }
        Ok(Sequencer {
            phases: out,
            moving,
            object: object.unwrap_or(Se3::identity()),
        })
    }

    /// Starts the phases due at `t` and sets the targets of the moves under way. Never
    /// allocates.
    pub(crate) fn update(
        &mut self,
        ctrl: &mut Controller,
        q: &[f64],
        t: f64,
        mut grasp: Option<&mut GraspSupervisor>,
    ) {
        for p in self.phases.iter_mut() {
            if p.started || t < p.start {
                continue;
            }
            p.started = true;
            for (id, m) in &p.moves {
                let Some(slot) = self.moving.iter_mut().find(|(i, _)| i == id) else {
                    continue;
                };
                let from = match slot.1 {
                    Some(s) => s.at(t).0,
                    // The task's names were checked at build: a pose task.
                    None => ctrl.task_pose(*id, q).unwrap_or(Se3::identity()),
                };
                let (pos, rot_ref) = match m.frame {
                    MoveFrame::World => (Vector3::from(m.position), Matrix3::identity()),
                    MoveFrame::Object => (
                        self.object.act_point(&Vector3::from(m.position)),
                        self.object.rot,
                    ),
                };
                let rot = match m.align {
                    Some(a) => {
                        let now = from.rot * Vector3::from(a.axis);
                        let to = rot_ref * Vector3::from(a.to);
                        Rotation3::rotation_between(&now, &to)
                            .map_or(Matrix3::identity(), |r| *r.matrix())
                            * from.rot
                    }
                    None => from.rot,
                };
                slot.1 = Some(Segment {
                    a: from,
                    b: Se3::new(rot, pos),
                    t0: p.start,
                    duration: p.duration,
                });
            }
            for id in &p.disable {
                let _ = ctrl.set_enabled(*id, false);
            }
            for id in &p.enable {
                let _ = ctrl.set_enabled(*id, true);
            }
            for h in p.hold.iter_mut() {
                match h {
                    Hold::Frame(id) => {
                        if let Ok(pose) = ctrl.task_pose(*id, q) {
                            let _ = ctrl.set_pose_target(*id, &pose);
                        }
                        if let Some(slot) = self.moving.iter_mut().find(|(i, _)| i == id) {
                            slot.1 = None;
                        }
                        let _ = ctrl.set_enabled(*id, true);
                    }
                    Hold::Joints(id, idx, buf) => {
                        for (b, i) in buf.iter_mut().zip(idx.iter()) {
                            *b = q[*i];
                        }
                        let _ = ctrl.set_joint_target(*id, buf);
                        let _ = ctrl.set_enabled(*id, true);
                    }
                }
            }
            for (id, k, d) in &p.gains {
                let _ = ctrl.set_gains(*id, k, d);
            }
            if let Some(g) = grasp.as_deref_mut() {
                if p.close {
                    g.close();
                }
                if let Some(o) = p.object {
                    g.move_object(o, p.duration, t);
                }
            }
        }
        let grasped = grasp
            .as_deref()
            .is_some_and(|g| g.state() != GraspState::Open);
        for (id, m) in &self.moving {
            let (id, Some(seg)) = (*id, m) else { continue };
            // Once the grasp has closed, its hands follow the object: the grasp sets them.
            if grasped
                && grasp
                    .as_deref()
                    .is_some_and(|g| g.hand_tasks().any(|h| h == id))
            {
                continue;
            }
            let (pose, vel, acc) = seg.at(t);
            let _ = ctrl.set_pose_target(id, &pose);
            let _ = ctrl.set_velocity_target(id, &vel);
            let _ = ctrl.set_acceleration_target(id, &acc);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(start: Option<f64>, after: Option<&str>, delay: f64, duration: f64) -> PhaseSpec {
        PhaseSpec {
            start,
            after: after.map(str::to_string),
            delay,
            duration,
            ..PhaseSpec::default()
        }
    }

    #[test]
    fn phases_chain_by_after_and_delay() {
        let mut p = BTreeMap::new();
        p.insert("c".into(), phase(None, Some("b"), 0.5, 2.0));
        p.insert("a".into(), phase(Some(1.0), None, 0.0, 3.0));
        p.insert("b".into(), phase(None, Some("a"), 0.0, 1.0));
        let t = timeline(&p, "f").unwrap();
        assert_eq!(t["a"], [1.0, 4.0]);
        assert_eq!(t["b"], [4.0, 5.0]);
        assert_eq!(t["c"], [5.5, 7.5]);
    }

    #[test]
    fn a_circle_an_unknown_phase_or_two_starts_are_refused_by_name() {
        let mut p = BTreeMap::new();
        p.insert("a".into(), phase(None, Some("b"), 0.0, 1.0));
        p.insert("b".into(), phase(None, Some("a"), 0.0, 1.0));
        let e = timeline(&p, "f").unwrap_err().to_string();
        assert!(e.contains("circle"), "{e}");
        let mut p = BTreeMap::new();
        p.insert("a".into(), phase(None, Some("nope"), 0.0, 1.0));
        let e = timeline(&p, "f").unwrap_err().to_string();
        assert!(e.contains("phases.a") && e.contains("nope"), "{e}");
        let mut p = BTreeMap::new();
        p.insert("a".into(), phase(Some(1.0), Some("a"), 0.0, 1.0));
        let e = timeline(&p, "f").unwrap_err().to_string();
        assert!(e.contains("one of `start` and `after`"), "{e}");
        let mut p = BTreeMap::new();
        p.insert("a".into(), phase(Some(1.0), None, 0.0, f64::NAN));
        assert!(timeline(&p, "f").is_err());
    }
}
