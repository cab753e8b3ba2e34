//! [`Replay`]: what a run recorded for its 3D replay (`replay.json`), and the frame-by-frame
//! builder a runner fills it with.
//!
//! A replay is a list of frames at the log rate. Every per-frame track (arrows, targets, the
//! centre of mass, contacts, moving scene boxes, strip-chart series) holds exactly one entry per
//! frame; [`Replay::frame`] pads every track, so a runner only says what it has at each frame and
//! a track first named late is back-filled as hidden. Units are SI; positions and vectors are in
//! the world frame (z up); quaternions are `[x, y, z, w]` (the order of gid-rbd's free joint).

use std::path::PathBuf;

use gid_rbd::{BaseKind, Model};
use serde::{Deserialize, Serialize};

use crate::error::ViewerError;

/// How the robot's root is attached to the world: the same choice as gid-rbd's [`BaseKind`],
/// written `"fixed"`, `"planar"` or `"free"` in `replay.json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Base {
    /// The root link is the world.
    #[default]
    Fixed,
    /// The wheel-equivalent planar joint of eq. 8: `q` starts with `(x, y, θ)`.
    Planar,
    /// A free joint: `q` starts with `(x, y, z, qx, qy, qz, qw)`.
    Free,
}

impl From<BaseKind> for Base {
    fn from(b: BaseKind) -> Self {
        match b {
            BaseKind::Fixed => Base::Fixed,
            BaseKind::Planar => Base::Planar,
            BaseKind::Free => Base::Free,
        }
    }
}

impl From<Base> for BaseKind {
    fn from(b: Base) -> Self {
        match b {
            Base::Fixed => BaseKind::Fixed,
            Base::Planar => BaseKind::Planar,
            Base::Free => BaseKind::Free,
        }
    }
}

/// What an arrow stands for: it sets the colour and the unit of its label.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArrowKind {
    /// A force [N].
    Force,
    /// A torque [N·m], drawn along its axis with a double head.
    Torque,
}

impl ArrowKind {
    /// The unit its label is written in.
    pub fn unit(self) -> &'static str {
        match self {
            ArrowKind::Force => "N",
            ArrowKind::Torque => "N·m",
        }
    }
}

/// A named external force or torque acting at a point of a link, one entry per frame. A frame
/// whose vector is zero (or not finite) draws no arrow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arrow {
    /// Its name (the scenario's event name).
    pub name: String,
    /// The link it acts on (shown in the label).
    pub link: String,
    /// Force or torque.
    pub kind: ArrowKind,
    /// The world point it acts at [m], per frame.
    pub point: Vec<[f64; 3]>,
    /// The world vector [N or N·m], per frame.
    pub vector: Vec<[f64; 3]>,
}

/// A named task target, drawn as a translucent ghost frame (axes), one pose per frame. A frame
/// with no position (`null`) hides it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Its name (the task's).
    pub name: String,
    /// World position [m], per frame (`None`: hidden).
    pub position: Vec<Option<[f64; 3]>>,
    /// World orientation, `[x, y, z, w]`, per frame.
    pub quaternion: Vec<[f64; 4]>,
}

/// A named contact: its point and the force the environment applies there, per frame. A zero
/// force hides it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Its name (e.g. `l_wheel`, `box/table`).
    pub name: String,
    /// World contact point [m], per frame.
    pub point: Vec<[f64; 3]>,
    /// World force on the robot or object [N], per frame.
    pub force: Vec<[f64; 3]>,
}

/// A box of the scene (a table, a grasped object), static (one pose) or moving (one pose per
/// frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneBox {
    /// Its name.
    pub name: String,
    /// Edge lengths [m] along its own axes.
    pub size: [f64; 3],
    /// Colour, RGBA in 0..1.
    pub color: [f64; 4],
    /// World centre [m]: one entry (static) or one per frame.
    pub centre: Vec<[f64; 3]>,
    /// World orientation `[x, y, z, w]`: one entry (static) or one per frame.
    pub rotation: Vec<[f64; 4]>,
}

/// A time series for the strip chart under the view, one value per frame (`NaN`, written `null`
/// in JSON, where there is none).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Its name.
    pub name: String,
    /// Its unit (series sharing a unit share a lane of the chart).
    pub unit: String,
    /// Values, per frame.
    #[serde(with = "nullable")]
    pub values: Vec<f64>,
}

/// A declared check of the run, shown with its pass/fail; clicking it jumps to its window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckMark {
    /// Its name.
    pub name: String,
    /// The measured value (`NaN`, written `null`, when the window had no samples).
    #[serde(with = "nullable_one")]
    pub value: f64,
    /// Its threshold.
    pub threshold: f64,
    /// Whether it passed.
    pub pass: bool,
    /// The time window it measured, `[t0, t1]` [s], if it has one.
    #[serde(default)]
    pub window: Option<[f64; 2]>,
}

/// Everything a replay page shows: the robot's true configuration per frame and the overlays.
/// Serialized as `replay.json` beside a run's other outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Replay {
    /// The scenario's name (the page's title).
    pub scenario: String,
    /// The URDF: absolute, or relative to the run directory (see [`crate::resolve_urdf`]).
    pub urdf: PathBuf,
    /// How the root link is attached to the world.
    pub base: Base,
    /// Joints the model treats as fixed at zero (e.g. the wheels under a planar base), so the
    /// model rebuilt from the URDF has the same `q` layout.
    #[serde(default)]
    pub locked_joints: Vec<String>,
    /// The model's moving joints in its order (checked against the rebuilt model).
    pub joint_names: Vec<String>,
    /// Frame times [s], non-decreasing.
    pub times: Vec<f64>,
    /// The true configuration per frame, in the model's `q` layout.
    pub q: Vec<Vec<f64>>,
    /// External forces and torques.
    #[serde(default)]
    pub arrows: Vec<Arrow>,
    /// Task targets (ghost frames).
    #[serde(default)]
    pub targets: Vec<Target>,
    /// The robot's centre of mass [m], per frame (empty: not shown; `None`: hidden).
    #[serde(default)]
    pub com: Vec<Option<[f64; 3]>>,
    /// Contact forces.
    #[serde(default)]
    pub contacts: Vec<Contact>,
    /// Boxes of the scene.
    #[serde(default)]
    pub scene: Vec<SceneBox>,
    /// Strip-chart series.
    #[serde(default)]
    pub series: Vec<Series>,
    /// The run's checks.
    #[serde(default)]
    pub checks: Vec<CheckMark>,
}

const ZERO3: [f64; 3] = [0.0; 3];
const IDENTITY_Q: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

impl Replay {
    /// An empty replay of `model` (read from `urdf` with `base` and `locked_joints`): the joint
    /// names are taken from the model.
    pub fn new(
        scenario: impl Into<String>,
        urdf: impl Into<PathBuf>,
        base: impl Into<Base>,
        locked_joints: &[&str],
        model: &Model,
    ) -> Replay {
        Replay {
            scenario: scenario.into(),
            urdf: urdf.into(),
            base: base.into(),
            locked_joints: locked_joints.iter().map(|s| s.to_string()).collect(),
            joint_names: model_joint_names(model),
            times: Vec::new(),
            q: Vec::new(),
            arrows: Vec::new(),
            targets: Vec::new(),
            com: Vec::new(),
            contacts: Vec::new(),
            scene: Vec::new(),
            series: Vec::new(),
            checks: Vec::new(),
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether it has no frame.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Adds a static box to the scene (a table); [`Frame::scene_box`] moves one per frame.
    pub fn add_box(
        &mut self,
        name: impl Into<String>,
        size: [f64; 3],
        color: [f64; 4],
        centre: [f64; 3],
        rotation: [f64; 4],
    ) -> &mut Self {
        self.scene.push(SceneBox {
            name: name.into(),
            size,
            color,
            centre: vec![centre],
            rotation: vec![rotation],
        });
        self
    }

    /// Adds a check.
    pub fn add_check(
        &mut self,
        name: impl Into<String>,
        value: f64,
        threshold: f64,
        pass: bool,
        window: Option<[f64; 2]>,
    ) -> &mut Self {
        self.checks.push(CheckMark {
            name: name.into(),
            value,
            threshold,
            pass,
            window,
        });
        self
    }

    /// Starts a new frame at time `t` [s] with the true configuration `q`, and returns it so its
    /// overlays can be set. Every existing track gets a hidden (or, for series, `NaN`) entry for
    /// it, which the frame's setters overwrite; a moving scene box keeps its last pose.
    pub fn frame(&mut self, t: f64, q: &[f64]) -> Frame<'_> {
        self.times.push(t);
        self.q.push(q.to_vec());
        let n = self.times.len();
        for a in &mut self.arrows {
            a.point.push(ZERO3);
            a.vector.push(ZERO3);
        }
        for g in &mut self.targets {
            g.position.push(None);
            g.quaternion.push(IDENTITY_Q);
        }
        if !self.com.is_empty() {
            self.com.push(None);
        }
        for c in &mut self.contacts {
            c.point.push(ZERO3);
            c.force.push(ZERO3);
        }
        for b in &mut self.scene {
            if b.centre.len() > 1 || b.rotation.len() > 1 {
                let (c, r) = (
                    b.centre[b.centre.len() - 1],
                    b.rotation[b.rotation.len() - 1],
                );
                pad(&mut b.centre, n, c);
                pad(&mut b.rotation, n, r);
            }
        }
        for s in &mut self.series {
            s.values.push(f64::NAN);
        }
        Frame {
            replay: self,
            index: n - 1,
        }
    }

    /// Checks sizes and values: one entry per frame in every track, finite configurations of
    /// `nq` values (when `nq` is given), non-decreasing finite times.
    pub fn validate(&self, nq: Option<usize>) -> Result<(), ViewerError> {
        let n = self.times.len();
        let bad = |what: String| Err(ViewerError::Replay(what));
        if n == 0 {
            return bad("the replay has no frame".into());
        }
        if self.q.len() != n {
            return bad(format!(
                "{} configurations for {n} frame times",
                self.q.len()
            ));
        }
        for (k, t) in self.times.iter().enumerate() {
            if !t.is_finite() || (k > 0 && *t < self.times[k - 1]) {
                return bad(format!(
                    "frame {k}: time {t} is not finite or goes backwards"
                ));
            }
        }
        for (k, q) in self.q.iter().enumerate() {
            if let Some(nq) = nq {
                if q.len() != nq {
                    return bad(format!(
                        "frame {k}: q has {} values, the model's nq is {nq}",
                        q.len()
                    ));
                }
            }
            if let Some(i) = q.iter().position(|x| !x.is_finite()) {
                return bad(format!("frame {k}: q[{i}] = {} is not finite", q[i]));
            }
        }
        let len = |what: &str, name: &str, got: usize, allow_one: bool| {
            if got == n || (allow_one && got == 1) {
                Ok(())
            } else {
                bad(format!(
                    "{what} '{name}' has {got} entries for {n} frames{}",
                    if allow_one {
                        " (1 for a static one)"
                    } else {
                        ""
                    }
                ))
            }
        };
        for a in &self.arrows {
            len("arrow", &a.name, a.point.len(), false)?;
            len("arrow", &a.name, a.vector.len(), false)?;
            finite("arrow", &a.name, a.point.iter().chain(&a.vector).flatten())?;
        }
        for g in &self.targets {
            len("target", &g.name, g.position.len(), false)?;
            len("target", &g.name, g.quaternion.len(), false)?;
            finite("target", &g.name, g.position.iter().flatten().flatten())?;
            finite("target", &g.name, g.quaternion.iter().flatten())?;
        }
        if !self.com.is_empty() {
            len("track", "com", self.com.len(), false)?;
            finite("track", "com", self.com.iter().flatten().flatten())?;
        }
        for c in &self.contacts {
            len("contact", &c.name, c.point.len(), false)?;
            len("contact", &c.name, c.force.len(), false)?;
            finite("contact", &c.name, c.point.iter().chain(&c.force).flatten())?;
        }
        for b in &self.scene {
            len("scene box", &b.name, b.centre.len(), true)?;
            len("scene box", &b.name, b.rotation.len(), true)?;
            finite("scene box", &b.name, b.centre.iter().flatten())?;
            finite(
                "scene box",
                &b.name,
                b.rotation.iter().chain([&b.color]).flatten(),
            )?;
            if b.size.iter().any(|s| !s.is_finite() || *s < 0.0) {
                return bad(format!(
                    "scene box '{}': size {:?} must be finite and non-negative",
                    b.name, b.size
                ));
            }
        }
        for s in &self.series {
            len("series", &s.name, s.values.len(), false)?;
        }
        Ok(())
    }
}

fn finite<'a>(
    what: &str,
    name: &str,
    mut values: impl Iterator<Item = &'a f64>,
) -> Result<(), ViewerError> {
    match values.find(|x| !x.is_finite()) {
        Some(x) => Err(ViewerError::Replay(format!(
            "{what} '{name}' holds a non-finite value ({x})"
        ))),
        None => Ok(()),
    }
}

/// The names of `model`'s moving joints, in its order (the world's placeholder left out).
pub fn model_joint_names(model: &Model) -> Vec<String> {
    model
        .joints
        .iter()
        .skip(1)
        .map(|j| j.name.clone())
        .collect()
}

fn pad<T: Copy>(v: &mut Vec<T>, n: usize, fill: T) {
    while v.len() < n {
        v.push(fill);
    }
}

/// One frame of a [`Replay`] being filled: each setter names a track, creating it (hidden in
/// the earlier frames) the first time the name is used.
pub struct Frame<'a> {
    replay: &'a mut Replay,
    index: usize,
}

impl Frame<'_> {
    /// The frame's index.
    pub fn index(&self) -> usize {
        self.index
    }

    /// Sets the arrow `name`: a force or torque `vector` acting at world `point` on `link`.
    pub fn arrow(
        &mut self,
        name: &str,
        link: &str,
        kind: ArrowKind,
        point: [f64; 3],
        vector: [f64; 3],
    ) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        let k = match r.arrows.iter().position(|a| a.name == name) {
            Some(k) => k,
            None => {
                r.arrows.push(Arrow {
                    name: name.into(),
                    link: link.into(),
                    kind,
                    point: vec![ZERO3; n],
                    vector: vec![ZERO3; n],
                });
                r.arrows.len() - 1
            }
        };
        r.arrows[k].point[self.index] = point;
        r.arrows[k].vector[self.index] = vector;
        self
    }

    /// Sets the target `name` (a ghost frame) at world `position` with orientation `quaternion`
    /// (`[x, y, z, w]`).
    pub fn target(&mut self, name: &str, position: [f64; 3], quaternion: [f64; 4]) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        let k = match r.targets.iter().position(|a| a.name == name) {
            Some(k) => k,
            None => {
                r.targets.push(Target {
                    name: name.into(),
                    position: vec![None; n],
                    quaternion: vec![IDENTITY_Q; n],
                });
                r.targets.len() - 1
            }
        };
        r.targets[k].position[self.index] = Some(position);
        r.targets[k].quaternion[self.index] = quaternion;
        self
    }

    /// Sets the centre of mass [m].
    pub fn com(&mut self, com: [f64; 3]) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        pad(&mut r.com, n, None);
        r.com[self.index] = Some(com);
        self
    }

    /// Sets the contact `name`: the world `force` [N] at world `point`.
    pub fn contact(&mut self, name: &str, point: [f64; 3], force: [f64; 3]) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        let k = match r.contacts.iter().position(|a| a.name == name) {
            Some(k) => k,
            None => {
                r.contacts.push(Contact {
                    name: name.into(),
                    point: vec![ZERO3; n],
                    force: vec![ZERO3; n],
                });
                r.contacts.len() - 1
            }
        };
        r.contacts[k].point[self.index] = point;
        r.contacts[k].force[self.index] = force;
        self
    }

    /// Moves the scene box `name` (made by [`Replay::add_box`], or here with `size` and `color`
    /// the first time) to `centre` with `rotation` from this frame on.
    pub fn scene_box(
        &mut self,
        name: &str,
        size: [f64; 3],
        color: [f64; 4],
        centre: [f64; 3],
        rotation: [f64; 4],
    ) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        let k = match r.scene.iter().position(|a| a.name == name) {
            Some(k) => k,
            None => {
                r.scene.push(SceneBox {
                    name: name.into(),
                    size,
                    color,
                    centre: vec![centre],
                    rotation: vec![rotation],
                });
                r.scene.len() - 1
            }
        };
        let b = &mut r.scene[k];
        let (c0, r0) = (b.centre[0], b.rotation[0]);
        pad(&mut b.centre, n, c0);
        pad(&mut b.rotation, n, r0);
        b.centre[self.index] = centre;
        b.rotation[self.index] = rotation;
        self
    }

    /// Sets the series `name` (in `unit`) to `value`.
    pub fn series(&mut self, name: &str, unit: &str, value: f64) -> &mut Self {
        let n = self.index + 1;
        let r = &mut *self.replay;
        let k = match r.series.iter().position(|a| a.name == name) {
            Some(k) => k,
            None => {
                r.series.push(Series {
                    name: name.into(),
                    unit: unit.into(),
                    values: vec![f64::NAN; n],
                });
                r.series.len() - 1
            }
        };
        r.series[k].values[self.index] = value;
        self
    }
}

/// `Vec<f64>` with `NaN` ⇄ JSON `null` (serde_json writes a non-finite number as `null` and will
/// not read it back as a number).
mod nullable {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let o: Vec<Option<f64>> = v
            .iter()
            .map(|x| if x.is_finite() { Some(*x) } else { None })
            .collect();
        o.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let o: Vec<Option<f64>> = Vec::deserialize(d)?;
        Ok(o.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

/// `f64` with `NaN` ⇄ JSON `null`.
mod nullable_one {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        (if v.is_finite() { Some(*v) } else { None }).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}
