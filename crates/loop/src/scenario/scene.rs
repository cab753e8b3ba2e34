//! `[scene]` (what the plant holds besides the robot: one box object, static supports, the
//! robot's contact pads) and `[grasp]` (the grasp supervisor of the object: which hand task
//! carries which pad, what the robot is told about the object, the grasp's limits and gains).
//!
//! ```toml
//! [scene.object]                       # a box on its own free joint (plant world, floor z = 0)
//! name = "box"
//! mass = 0.3
//! size = [0.16, 0.30, 0.14]
//! position = [0.66, 0.0, 0.333]
//!
//! [scene.supports.table]               # an axis-aligned static box
//! centre = [0.66, 0.0, 0.248]
//! size = [0.2, 0.4, 0.03]
//!
//! [[scene.pad]]                        # a square pad on a robot link
//! link = "l_finger"
//! centre = [0.0, -0.012, 0.0]
//! normal = [0.0, -1.0, 0.0]
//! half_side = 0.02
//!
//! [grasp]
//! hand = [{ task = "l_hand", pad = "l_finger" }, { task = "r_hand", pad = "r_finger" }]
//! friction = 0.5
//! ...
//! ```

use std::collections::BTreeMap;

use gid_control::grasp::ObjectSpec;
use gid_control::Controller;
use gid_rbd::Se3;
use gid_sim::scene::{BoxObject, ContactParams, Pad, Scene, Support};
use nalgebra::Vector3;
use serde::Deserialize;

use crate::grasp::{GraspHand, GraspLimits, GraspSettings, GraspSupervisor};
use crate::{ClosedLoop, LoopError};

use super::checks::GraspSample;

/// `[scene.object]`: a box.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectBoxSpec {
    /// Its name: a link name for events and checks.
    pub name: String,
    /// Mass [kg].
    pub mass: f64,
    /// Edge lengths [m].
    pub size: [f64; 3],
    /// Centre at the start (plant world) [m].
    pub position: [f64; 3],
}

/// `[scene.supports.<name>]`: an axis-aligned static box.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// Centre (plant world) [m].
    pub centre: [f64; 3],
    /// Edge lengths [m].
    pub size: [f64; 3],
}

/// `[[scene.pad]]`: a square contact pad on a robot link.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PadSpec {
    /// The link.
    pub link: String,
    /// Centre of the pad's face in the link frame [m].
    pub centre: [f64; 3],
    /// Outward normal in the link frame.
    pub normal: [f64; 3],
    /// An in-plane axis in the link frame (default x).
    #[serde(default = "x_axis")]
    pub axis: [f64; 3],
    /// Half the square's side [m].
    pub half_side: f64,
}

fn x_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

fn yes() -> bool {
    true
}

/// `[scene]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// The object.
    pub object: ObjectBoxSpec,
    /// Static supports by name.
    #[serde(default)]
    pub supports: BTreeMap<String, SupportSpec>,
    /// Whether the object can land on the floor (z = 0).
    #[serde(default = "yes")]
    pub floor: bool,
    /// The robot's pads.
    #[serde(default, rename = "pad")]
    pub pads: Vec<PadSpec>,
    /// Stiffness, damping and friction of the contacts.
    #[serde(default)]
    pub contact: ContactParams,
}

fn check3(key: &str, v: &[f64; 3], positive: bool) -> Result<(), LoopError> {
    if v.iter().all(|x| x.is_finite() && (!positive || *x > 0.0)) {
        Ok(())
    } else {
        let what = if positive { "finite and > 0" } else { "finite" };
        Err(LoopError::invalid(key, format!("{v:?} must be {what}")))
    }
}

impl SceneSpec {
    /// The plant's scene, values checked with their keys named.
    pub fn scene(&self) -> Result<Scene, LoopError> {
        let o = &self.object;
        if !(o.mass.is_finite() && o.mass > 0.0) {
            return Err(LoopError::invalid(
                "scene.object.mass",
                format!("{} kg must be positive", o.mass),
            ));
        }
        check3("scene.object.size", &o.size, true)?;
        check3("scene.object.position", &o.position, false)?;
        let mut supports = Vec::new();
        for (name, s) in &self.supports {
            check3(&format!("scene.supports.{name}.centre"), &s.centre, false)?;
            check3(&format!("scene.supports.{name}.size"), &s.size, true)?;
            supports.push(Support {
                name: name.clone(),
                centre: Vector3::from(s.centre),
                size: Vector3::from(s.size),
            });
        }
        if self.floor {
            supports.push(Support::floor());
        }
        let mut pads = Vec::new();
        for p in &self.pads {
            let key = format!("scene.pad ({})", p.link);
            check3(&key, &p.centre, false)?;
            check3(&key, &p.normal, false)?;
            check3(&key, &p.axis, false)?;
            pads.push(Pad {
                link: p.link.clone(),
                centre: Vector3::from(p.centre),
                normal: Vector3::from(p.normal),
                axis: Vector3::from(p.axis),
                half_side: p.half_side,
            });
        }
        self.contact
            .validate()
            .map_err(|e| LoopError::invalid("scene.contact", e))?;
        Ok(Scene {
            object: BoxObject {
                name: o.name.clone(),
                size: Vector3::from(o.size),
                mass: o.mass,
                pose: Se3::from_translation(Vector3::from(o.position)),
            },
            supports,
            pads,
            contact: self.contact,
        })
    }
}

/// `[[grasp.hand]]`: a hand's pose task and the pad it carries.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandSpec {
    /// The task (a pose task about the pad's centre).
    pub task: String,
    /// The pad, by its link (a `[[scene.pad]]`).
    pub pad: String,
}

/// `[grasp]`: the grasp supervisor ([`GraspSupervisor`]): the hands and what the robot is told
/// of the object, with the [`GraspLimits`] keys beside them in the same table.
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "toml::Table")]
pub struct GraspSpec {
    /// The hands (`[[grasp.hand]]`).
    pub hands: Vec<HandSpec>,
    /// The object's mass the robot is told [kg] (default: the scene's).
    pub mass: Option<f64>,
    /// Its size [m] (default: the scene's).
    pub size: Option<[f64; 3]>,
    /// Where it rests, plant world [m] (default: the scene's).
    pub position: Option<[f64; 3]>,
    /// How it squeezes and lets go.
    pub limits: GraspLimits,
}

// By hand rather than with `#[serde(flatten)]`: a flattened struct ignores keys nobody knows
// and its type errors lose the key's name; here every error names its key.
impl TryFrom<toml::Table> for GraspSpec {
    type Error = String;

    fn try_from(mut t: toml::Table) -> Result<Self, String> {
        fn take<T: serde::de::DeserializeOwned>(
            t: &mut toml::Table,
            key: &str,
        ) -> Result<Option<T>, String> {
            t.remove(key)
                .map(|v| v.try_into().map_err(|e| format!("{key}: {e}")))
                .transpose()
        }
        Ok(GraspSpec {
            hands: take(&mut t, "hand")?.ok_or("missing key `hand` ([[grasp.hand]] tables)")?,
            mass: take(&mut t, "mass")?,
            size: take(&mut t, "size")?,
            position: take(&mut t, "position")?,
            limits: serde_path_to_error::deserialize(toml::Value::Table(t)).map_err(
                |e: serde_path_to_error::Error<toml::de::Error>| {
                    format!("{}: {}", e.path(), e.inner())
                },
            )?,
        })
    }
}

impl GraspSpec {
    /// The supervisor for `ctrl` at `q0`; `to_world` is the controller's world in the plant's.
    pub fn supervisor(
        &self,
        scene: &SceneSpec,
        ctrl: &mut Controller,
        q0: &[f64],
        to_world: &Se3,
    ) -> Result<GraspSupervisor, LoopError> {
        let o = &scene.object;
        let mut hands = Vec::new();
        let mut half_side = f64::INFINITY;
        for h in &self.hands {
            let task = ctrl.task(&h.task).ok_or_else(|| {
                LoopError::invalid(
                    format!("grasp.hand ({})", h.task),
                    "names no task of [controller]",
                )
            })?;
            let pad = scene.pads.iter().find(|p| p.link == h.pad).ok_or_else(|| {
                LoopError::invalid(
                    format!("grasp.hand ({})", h.task),
                    format!("pad '{}' is no [[scene.pad]] link", h.pad),
                )
            })?;
            half_side = half_side.min(pad.half_side);
            hands.push(GraspHand {
                task,
                link: pad.link.clone(),
                centre: Vector3::from(pad.centre),
                normal: Vector3::from(pad.normal),
            });
        }
        let size = self.size.unwrap_or(o.size);
        let position = Vector3::from(self.position.unwrap_or(o.position));
        let settings = GraspSettings {
            object: ObjectSpec::uniform_box(self.mass.unwrap_or(o.mass), size),
            pose: to_world.inverse().compose(&Se3::from_translation(position)),
            pad_half_side: half_side,
            limits: self.limits.clone(),
        };
        if size.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(LoopError::invalid(
                "grasp.size",
                format!("{size:?} must be > 0"),
            ));
        }
        GraspSupervisor::new(ctrl, q0, &hands, settings)
    }
}

/// What a run samples of the scene and the grasp, for the log, the checks and the replay.
pub(crate) struct Probe {
    object: String,
    pads: Vec<String>,
    friction: f64,
    to_world: Se3,
    centres: Vec<Vector3<f64>>,
    /// The pads' centres in the object frame when the grasp closed (the log's slip).
    at_close: Option<Vec<Vector3<f64>>>,
    half: Vector3<f64>,
}

/// One sample of the scene for the replay: the object's pose, each pad's centre and force.
pub(crate) type SceneSample = ([f64; 3], [f64; 4], Vec<([f64; 3], [f64; 3])>);

impl Probe {
    pub(crate) fn new(scene: &SceneSpec, friction: f64, to_world: Se3) -> Probe {
        Probe {
            object: scene.object.name.clone(),
            pads: scene.pads.iter().map(|p| p.link.clone()).collect(),
            friction,
            to_world,
            centres: vec![Vector3::zeros(); scene.pads.len()],
            at_close: None,
            half: Vector3::from(scene.object.size) * 0.5,
        }
    }

    /// Half the object's size.
    pub(crate) fn half(&self) -> Vector3<f64> {
        self.half
    }

    /// The pads' links.
    pub(crate) fn pads(&self) -> &[String] {
        &self.pads
    }

    /// The log's columns.
    pub(crate) fn headers(&self, grasp: bool) -> Vec<String> {
        let o = &self.object;
        let mut h = Vec::new();
        if grasp {
            for w in ["target", "estimate"] {
                for a in ["x", "y", "z"] {
                    h.push(format!("{o} {w}_{a} [m]"));
                }
            }
            h.push(format!("{o} error_from_target [m]"));
        }
        for p in &self.pads {
            h.push(format!("{p} pad_normal [N]"));
            h.push(format!("{p} pad_tangential [N]"));
            if grasp {
                h.push(format!("{p} commanded_normal [N]"));
                h.push(format!("{p} commanded_tangential [N]"));
                h.push(format!("{p} slip_since_closed [m]"));
            }
        }
        h.push("support_normal [N]".into());
        h
    }

    /// Samples the plant (truth) and the grasp (its targets) into `row`.
    pub(crate) fn sample(
        &mut self,
        lp: &mut ClosedLoop,
        grasp: Option<&GraspSupervisor>,
        row: &mut Vec<f64>,
    ) -> (Option<GraspSample>, SceneSample) {
        let obj = lp.plant().object_pose().unwrap_or(Se3::identity());
        lp.plant().pad_centres(&mut self.centres);
        let local: Vec<Vector3<f64>> = self.centres.iter().map(|c| obj.inv_act_point(c)).collect();
        let mut error = 0.0;
        if let Some(g) = grasp {
            let target = self.to_world.compose(&g.target());
            let est = self.to_world.compose(&g.estimate());
            row.extend(target.trans.iter().chain(est.trans.iter()));
            error = (obj.trans - target.trans).norm();
            row.push(error);
            if self.at_close.is_none() && g.state() != crate::grasp::GraspState::Open {
                self.at_close = Some(local.clone());
            }
        }
        let forces = lp.plant().pad_forces().to_vec();
        let mut use_max: Option<f64> = None;
        let mut lost = false;
        let mut pads = Vec::with_capacity(forces.len());
        for (k, f) in forces.iter().enumerate() {
            row.push(f.normal);
            row.push(f.tangential.norm());
            if let Some(g) = grasp {
                let (n, t) = g.commanded_force(k);
                row.push(n);
                row.push(t);
                let slip = self.at_close.as_ref().map_or(0.0, |c| {
                    // In the face's plane: drop the coordinate the pad presses along.
                    let mut d = local[k] - c[k];
                    let face = (0..3)
                        .max_by(|&a, &b| {
                            (c[k][a].abs() / self.half[a])
                                .total_cmp(&(c[k][b].abs() / self.half[b]))
                        })
                        .unwrap_or(0);
                    d[face] = 0.0;
                    d.norm()
                });
                row.push(slip);
            }
            if f.normal > 0.5 {
                let u = f.tangential.norm() / (self.friction * f.normal);
                use_max = Some(use_max.map_or(u, |m: f64| m.max(u)));
            }
            lost |= f.points == 0;
            pads.push((self.centres[k].into(), f.force.into()));
        }
        row.push(lp.plant().support_force().z);
        let q = nalgebra::UnitQuaternion::from_matrix(&obj.rot);
        let scene = (obj.trans.into(), [q.i, q.j, q.k, q.w], pads);
        let sample = grasp.map(|_| GraspSample {
            error,
            friction_use: use_max,
            lost,
            pads: local,
        });
        (sample, scene)
    }
}
