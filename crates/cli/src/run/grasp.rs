//! The experiment of section VI-C: whole-body cooperative grasping and manipulation of a box.
//!
//! A 300 g box rests on a table out of the arms' reach. Only the two hands' trajectories are
//! given for the approach (no task moves the base: it follows through the posture objective).
//! The hands close on the box's sides; the object's own GID (section III-C: a 6-DOF unactuated
//! body with a weak impedance of its pose toward a target, eq. 10 at each hand) gives the
//! wrench each hand must exert, set as the hand task's force objective, while each hand's
//! impedance follows the object's target (the hands move as the object would). The box is
//! lifted, held while a human pushes and twists the base, pushed down by a human and let go.
//!
//! Controller side (the supervisor below) sees only the estimate: the object's pose is the
//! middle of both hands (as in the paper), from the controller's own kinematics. The checks
//! read the plant's truth.

use gid_control::grasp::{GraspGid, ObjectSpec, OBJECT_FRAME};
use gid_control::{
    Contact, ContactModel, Controller, ControllerBuilder, JointSet, Objective, PerAxis, Space,
    Task, TaskId,
};
use gid_loop::scenario::{EventSpec, PlantSpec as PlantConfig};
use gid_loop::{ClosedLoop, LoopSettings};
use gid_rbd::{forward_kinematics_velocity, Data, Model, Motion, ReferenceFrame, Se3};
use gid_sim::plant::PlantSettings;
use gid_sim::scene::{BoxObject, ContactParams, Pad, Scene, Support};
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use toml::Table;

use super::error::RunError;
use super::output::{Check, Log, Metrics};
use super::plot::{Legend, Plot, Series};
use super::progress::Progress;
use super::scenario;
use super::{Context, Outcome};

/// The box and what it stands on (`[box]`, plant world: floor at z = 0).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxConfig {
    /// Mass [kg] (the plant's and the object GID's: the robot is told what it lifts).
    pub mass: f64,
    /// Edge lengths `[x, y, z]` [m]; the hands squeeze the two faces normal to y.
    pub size: [f64; 3],
    /// Centre at the start, resting on the table [m].
    pub position: [f64; 3],
    /// Friction coefficient between the pads and the box (the plant's truth).
    pub friction: f64,
    /// Friction coefficient between the box and the table.
    pub table_friction: f64,
    /// Table top: horizontal size `[x, y]` [m]; centred under the box, its top face under it.
    pub table_size: [f64; 2],
}

/// The contact pads: the outer face of each gripper finger (`[pads]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PadConfig {
    /// Left and right finger links.
    pub links: [String; 2],
    /// Pad centre in each finger's frame [m] (left, right).
    pub centres: [[f64; 3]; 2],
    /// Outward normal in each finger's frame (left, right).
    pub normals: [[f64; 3]; 2],
    /// Half the pad's side [m].
    pub half_side: f64,
    /// Normal stiffness per pad corner [N/m].
    pub stiffness: f64,
    /// Normal damping per pad corner [N·s/m].
    pub damping: f64,
}

/// The grasp as the controller plans it (`[grasp]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspConfig {
    /// Friction coefficient the controller assumes between pads and box.
    pub friction: f64,
    /// Fraction of the assumed friction the grasp QP may use (the rest is margin).
    pub friction_margin: f64,
    /// Torsional friction `μ_r` of eq. 10 [m].
    pub torsional_friction: f64,
    /// Smallest normal force per hand [N]: the squeeze that carries what the object's GID cannot
    /// know (a person pressing on the box).
    pub min_normal_force: f64,
    /// Largest normal force per hand [N] (the gripper's force limit).
    pub max_normal_force: f64,
    /// Object impedance stiffness [1/s²] and damping [1/s] (eq. 4, per unit object inertia).
    pub k_object: f64,
    /// See `k_object`.
    pub d_object: f64,
    /// Lateral clearance of each pad from the box face before closing [m].
    pub clearance: f64,
    /// How far past the box face the closing hands aim [m] (so that they surely touch).
    pub press: f64,
    /// Lift above the resting height [m].
    pub lift_height: f64,
}

/// Phase times [s] (`[phases]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phases {
    /// Approach start.
    pub approach_start: f64,
    /// Approach duration (hands to beside the box).
    pub approach: f64,
    /// Closing duration (hands onto the box's faces).
    pub close: f64,
    /// Squeeze ramp (grasp wrenches from zero to the object GID's).
    pub squeeze: f64,
    /// Lift duration.
    pub lift: f64,
}

/// Gains (`[gains]`, eq. 4 per unit operational inertia; pose rows `[rx, ry, rz, x, y, z]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Hands' stiffness per row [1/s²].
    pub k_hand: [f64; 6],
    /// Hands' damping per row [1/s].
    pub d_hand: [f64; 6],
    /// Body posture stiffness [1/s²].
    pub k_posture: f64,
    /// Body posture damping [1/s].
    pub d_posture: f64,
    /// Base `[yaw, forward]` stiffness once the box is reached [1/s²] (no base task before).
    pub k_base: [f64; 2],
    /// Base damping [1/s].
    pub d_base: [f64; 2],
}

/// Thresholds (`[checks]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checks {
    /// Smallest base travel during the approach [m].
    pub approach_base_travel: f64,
    /// Largest object error while held after the lift [m].
    pub lifted_position: f64,
    /// Largest object error while the base is pushed or twisted (until 1 s after) [m].
    pub disturbed_position: f64,
    /// Smallest downward yield of the object when pushed down [m].
    pub push_down_yield: f64,
    /// Largest object error `return_time` after the push-down's release [m].
    pub return_position: f64,
    /// See `return_position` [s].
    pub return_time: f64,
    /// Largest slip of the box relative to each pad [m].
    pub slip: f64,
}

/// The `grasp` scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspScenario {
    /// `grasp`.
    pub kind: String,
    /// One sentence.
    pub description: String,
    /// Simulated time [s].
    pub duration: f64,
    /// The robot file.
    pub robot: String,
    /// Log rate [Hz].
    pub log_rate: f64,
    /// The box and table.
    #[serde(rename = "box")]
    pub box_: BoxConfig,
    /// The pads.
    pub pads: PadConfig,
    /// The grasp plan.
    pub grasp: GraspConfig,
    /// Phase times.
    pub phases: Phases,
    /// Gains.
    pub gains: Gains,
    /// Plant settings.
    pub plant: PlantConfig,
    /// Pushes and twists of the base while the box is held.
    pub base_events: Vec<PushConfig>,
    /// The push on the object.
    pub object_push: PushConfig,
    /// Check thresholds.
    pub checks: Checks,
}

/// Defaults of `grasp`.
pub fn defaults() -> Table {
    let base_event = |name: &str, force: [f64; 3], torque: [f64; 3], start: f64| PushConfig {
        name: name.into(),
        link: "base_link".into(),
        point: if force == [0.0; 3] {
            [0.0; 3]
        } else {
            [0.2 * force[0].signum(), 0.0, 0.05]
        },
        force,
        torque,
        start,
        duration: 1.0,
        ramp: 0.1,
    };
    let s = GraspScenario {
        kind: "grasp".into(),
        description: String::new(),
        duration: 29.0,
        robot: "robots/mobile21.toml".into(),
        log_rate: 100.0,
        box_: BoxConfig {
            mass: 0.3,
            size: [0.16, 0.30, 0.14],
            position: [0.66, 0.0, 0.333],
            friction: 0.6,
            table_friction: 0.4,
            table_size: [0.2, 0.4],
        },
        pads: PadConfig {
            links: ["l_finger".into(), "r_finger".into()],
            centres: [[0.0, -0.012, 0.0], [0.0, 0.012, 0.0]],
            normals: [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
            half_side: 0.02,
            stiffness: 1e4,
            damping: 20.0,
        },
        grasp: GraspConfig {
            friction: 0.5,
            friction_margin: 0.8,
            torsional_friction: 0.005,
            min_normal_force: 11.0,
            max_normal_force: 18.0,
            k_object: 50.0,
            d_object: 14.0,
            clearance: 0.03,
            press: 0.002,
            lift_height: 0.1,
        },
        phases: Phases {
            approach_start: 0.5,
            approach: 6.0,
            close: 1.5,
            squeeze: 1.0,
            lift: 2.0,
        },
        gains: Gains {
            k_hand: [200.0, 200.0, 200.0, 100.0, 100.0, 100.0],
            d_hand: [28.3, 28.3, 28.3, 20.0, 20.0, 20.0],
            k_posture: 9.0,
            d_posture: 6.0,
            // Stiff enough that a 30 N push moves the base ~5 cm and a 5 N·m twist ~18° (as in
            // `interaction`); with the weak base of `interaction` (4, 2) the hands' hold alone
            // lets it travel 30 cm and turn 50°.
            k_base: [36.0, 36.0],
            d_base: [12.0, 12.0],
        },
        plant: PlantConfig {
            dt: 250e-6,
            wheel_friction: 0.9,
            mass_scale: 1.0,
            friction_scale: 1.0,
            seed: 1,
        },
        base_events: vec![
            base_event("push_1", [30.0, 0.0, 0.0], [0.0; 3], 14.0),
            base_event("twist_1", [0.0; 3], [0.0, 0.0, 5.0], 16.0),
            base_event("push_2", [-30.0, 0.0, 0.0], [0.0; 3], 18.0),
            base_event("twist_2", [0.0; 3], [0.0, 0.0, -5.0], 20.0),
        ],
        object_push: PushConfig {
            name: "push_down".into(),
            link: "box".into(),
            point: [0.0, 0.0, 0.07],
            force: [0.0, 0.0, -5.0],
            torque: [0.0; 3],
            start: 23.0,
            duration: 1.0,
            ramp: 0.1,
        },
        checks: Checks {
            approach_base_travel: 0.3,
            lifted_position: 0.01,
            disturbed_position: 0.02,
            push_down_yield: 0.01,
            return_position: 0.01,
            return_time: 3.0,
            slip: 0.005,
        },
    };
    scenario::to_table(&s)
}

/// Minimum-jerk blend `s(τ)`, `ṡ`, `s̈` for `τ = (t − t0)/T`.
fn min_jerk(t: f64, t0: f64, duration: f64) -> (f64, f64, f64) {
    if duration <= 0.0 || t >= t0 + duration {
        return (1.0, 0.0, 0.0);
    }
    if t <= t0 {
        return (0.0, 0.0, 0.0);
    }
    let x = (t - t0) / duration;
    let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / duration;
    let dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x * x) / (duration * duration);
    (s, ds, dds)
}

/// Where the phases start.
#[derive(Clone, Copy, Debug)]
struct Timeline {
    approach: f64,
    close: f64,
    squeeze: f64,
    lift: f64,
    hold: f64,
}

impl Timeline {
    fn new(p: &Phases) -> Timeline {
        let close = p.approach_start + p.approach;
        let squeeze = close + p.close;
        let lift = squeeze + p.squeeze;
        Timeline {
            approach: p.approach_start,
            close,
            squeeze,
            lift,
            hold: lift + p.lift,
        }
    }
}

/// A pose trajectory from `a` to `b` (min-jerk in position and along the rotation's geodesic).
#[derive(Clone, Copy, Debug)]
struct Segment {
    a: Se3,
    b: Se3,
    t0: f64,
    duration: f64,
}

impl Segment {
    /// Pose, `[ω; v]` and `[ω̇; a]` (world) at `t`.
    fn at(&self, t: f64) -> (Se3, [f64; 6], [f64; 6]) {
        let (s, ds, dds) = min_jerk(t, self.t0, self.duration);
        let dp = self.b.trans - self.a.trans;
        let w = gid_control::log3(&(self.b.rot * self.a.rot.transpose()));
        let rot = *Rotation3::new(w * s).matrix() * self.a.rot;
        let pose = Se3::new(rot, self.a.trans + dp * s);
        let (v, a) = (dp * ds, dp * dds);
        let (om, al) = (w * ds, w * dds);
        (
            pose,
            [om.x, om.y, om.z, v.x, v.y, v.z],
            [al.x, al.y, al.z, a.x, a.y, a.z],
        )
    }
}

/// The controller-side sequencer: hand trajectories, the object's GID and its estimate. It
/// runs on the controller's model and estimated state only.
struct Supervisor {
    model: Model,
    data: Data,
    /// Pad frames: (body, placement of the pad centre in the body) in the controller model.
    pads: [(usize, Se3); 2],
    hands: [TaskId; 2],
    base: TaskId,
    timeline: Timeline,
    approach: [Segment; 2],
    close: [Segment; 2],
    clearance: f64,
    press: f64,
    approach_time: f64,
    close_time: f64,
    object: GraspGid,
    /// The box as the controller was told it (its world: the odometry frame at axle height).
    box_pose: Se3,
    box_half: Vector3<f64>,
    lift_height: f64,
    lift_time: f64,
    squeeze_time: f64,
    started_approach: bool,
    base_held: bool,
    /// Pads' poses in the object frame, fixed when the grasp closes.
    grip: Option<[Se3; 2]>,
    /// Object pose in the left pad's frame, fixed with `grip`.
    object_in_left: Se3,
    /// The object's target when the lift starts.
    lift_from: Se3,
    infeasible_at: Option<f64>,
    infeasible_cycles: u64,
    last_wrench: [[f64; 6]; 2],
    // For the log (controller side).
    estimate: Se3,
    target: Se3,
    commanded: [[f64; 6]; 2],
}

impl Supervisor {
    fn pad_pose(&self, k: usize) -> Se3 {
        let (body, at) = self.pads[k];
        self.data.o_m_i[body].compose(&at)
    }

    fn pad_velocity(&self, k: usize) -> Motion {
        let (body, at) = self.pads[k];
        gid_rbd::body_point_velocity(&self.data, body, &at, ReferenceFrame::LocalWorldAligned)
    }

    /// The object's pose as the middle of both pads (paper VI-C), oriented as the left pad was
    /// relative to the box when the grasp closed; velocity likewise.
    fn estimate_object(&self) -> (Se3, Motion) {
        let (l, r) = (self.pad_pose(0), self.pad_pose(1));
        let rot = l.rot * self.object_in_left.rot;
        let pose = Se3::new(rot, (l.trans + r.trans) * 0.5);
        let (vl, vr) = (self.pad_velocity(0), self.pad_velocity(1));
        (
            pose,
            Motion::new((vl.ang + vr.ang) * 0.5, (vl.lin + vr.lin) * 0.5),
        )
    }

    fn object_target(&self, t: f64) -> (Se3, [f64; 6], [f64; 6]) {
        let mut to = self.lift_from;
        to.trans.z += self.lift_height;
        Segment {
            a: self.lift_from,
            b: to,
            t0: self.timeline.lift,
            duration: self.lift_time,
        }
        .at(t)
    }

    fn supervise(&mut self, ctrl: &mut Controller, q: &[f64], v: &[f64], t: f64) {
        forward_kinematics_velocity(&self.model, &mut self.data, q, v);
        gid_rbd::update_frame_placements(&self.model, &mut self.data);
        let tl = self.timeline;
        if !self.started_approach {
            self.started_approach = true;
            // The approach starts where the pads are; it ends beside the box's faces, the pads'
            // normals turned onto the faces' normals.
            for k in 0..2 {
                let start = self.pad_pose(k);
                let side = if k == 0 { 1.0 } else { -1.0 };
                let face = self.box_pose.rot * Vector3::y() * side;
                let outward = start.rot * self.pad_normal(k);
                let align = Rotation3::rotation_between(&outward, &(-face))
                    .map_or(Matrix3::identity(), |r| *r.matrix());
                let rot = align * start.rot;
                let beside = self.box_pose.trans + face * (self.box_half.y + self.clearance);
                let pre = Se3::new(rot, beside);
                let touch = Se3::new(
                    rot,
                    self.box_pose.trans + face * (self.box_half.y - self.press),
                );
                self.approach[k] = Segment {
                    a: start,
                    b: pre,
                    t0: tl.approach,
                    duration: self.approach_time,
                };
                self.close[k] = Segment {
                    a: pre,
                    b: touch,
                    t0: tl.close,
                    duration: self.close_time,
                };
            }
        }
        // The base has no objective until the hands are beside the box.
        if t >= tl.close && !self.base_held {
            // From here the base is held (weakly) where the approach brought it.
            self.base_held = true;
            let _ = ctrl.set_joint_target(self.base, &q[..3]);
            let _ = ctrl.set_enabled(self.base, true);
        }
        if t < tl.squeeze {
            for k in 0..2 {
                let seg = if t < tl.close {
                    &self.approach[k]
                } else {
                    &self.close[k]
                };
                let (pose, vel, acc) = seg.at(t);
                let _ = ctrl.set_pose_target(self.hands[k], &pose);
                let _ = ctrl.set_velocity_target(self.hands[k], &vel);
                let _ = ctrl.set_acceleration_target(self.hands[k], &acc);
                let _ = ctrl.set_force(self.hands[k], &[0.0; 6]);
            }
            self.target = self.box_pose;
            self.estimate =
                Se3::from_translation((self.pad_pose(0).trans + self.pad_pose(1).trans) * 0.5);
            return;
        }
        // The grasp closes: the pads' places on the object are fixed where they are.
        if self.grip.is_none() {
            let (l, r) = (self.pad_pose(0), self.pad_pose(1));
            let centre = (l.trans + r.trans) * 0.5;
            let obj = Se3::new(self.box_pose.rot, centre);
            let inv = obj.inverse();
            let grip = [inv.compose(&l), inv.compose(&r)];
            self.object_in_left = l.inverse().compose(&obj);
            for (k, g) in grip.iter().enumerate() {
                // Contact frame: at the pad centre, z along the pad's outward normal (into the
                // object), x along the object's x.
                let z = g.rot * self.pad_normal(k);
                let x = (Vector3::x() - z * z.x).normalize();
                let y = z.cross(&x);
                let placement = Se3::new(Matrix3::from_columns(&[x, y, z]), g.trans);
                let _ = self.object.set_contact_placement(k, &placement);
            }
            self.grip = Some(grip);
            self.lift_from = obj;
        }
        let grip = self.grip.unwrap_or([Se3::identity(); 2]);
        let (est, vel) = self.estimate_object();
        self.estimate = est;
        let lifting = self.infeasible_at.is_none();
        let (target, tv, ta) = if lifting {
            self.object_target(t)
        } else {
            (self.lift_from, [0.0; 6], [0.0; 6])
        };
        self.target = target;
        let _ = self.object.set_target(&target);
        let feasible = self.object.solve(&est, &vel).is_ok() && self.object.feasible();
        if !feasible {
            self.infeasible_cycles += 1;
            if t < tl.lift && self.infeasible_at.is_none() {
                // Found before the lift: do not lift; let go of the squeeze.
                self.infeasible_at = Some(t);
            }
        } else {
            for k in 0..2 {
                if let Some(f) = self.object.hand_force_objective(k) {
                    self.last_wrench[k] = [f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z];
                }
            }
        }
        if let Some(t_bad) = self.infeasible_at {
            // Reported before the lift: let go, back to beside the box, and stay there.
            for k in 0..2 {
                let back = Segment {
                    a: self.close[k].b,
                    b: self.close[k].a,
                    t0: t_bad,
                    duration: self.close_time,
                };
                let (pose, vel, acc) = back.at(t);
                let _ = ctrl.set_pose_target(self.hands[k], &pose);
                let _ = ctrl.set_velocity_target(self.hands[k], &vel);
                let _ = ctrl.set_acceleration_target(self.hands[k], &acc);
                let _ = ctrl.set_force(self.hands[k], &[0.0; 6]);
                self.commanded[k] = [0.0; 6];
            }
            return;
        }
        let ramp = ((t - tl.squeeze) / self.squeeze_time).clamp(0.0, 1.0);
        for (k, g) in grip.iter().enumerate() {
            let pose = target.compose(g);
            // The hand follows the object's target with the object's motion: same velocity and
            // acceleration at the pad (pure translation of the target here).
            let _ = ctrl.set_pose_target(self.hands[k], &pose);
            let _ = ctrl.set_velocity_target(self.hands[k], &tv);
            let _ = ctrl.set_acceleration_target(self.hands[k], &ta);
            let f = self.last_wrench[k].map(|x| x * ramp);
            self.commanded[k] = f;
            let _ = ctrl.set_force(self.hands[k], &f);
        }
    }

    fn pad_normal(&self, k: usize) -> Vector3<f64> {
        // The pad's outward normal in the pad frame: the task frame has the finger's axes, whose
        // outward normal is ∓y for the left / right finger.
        if k == 0 {
            -Vector3::y()
        } else {
            Vector3::y()
        }
    }
}

/// Builds the closed loop, the supervisor and what the run needs to evaluate.
struct Setup {
    lp: ClosedLoop,
    sup: Supervisor,
    /// Height of the controller's world above the plant's floor (the axle height).
    axle: f64,
}

fn build(sc: &GraspScenario) -> Result<Setup, RunError> {
    let rf = gid_robot::RobotFile::load(resolve_path(&sc.robot))
        .map_err(|e| RunError::invalid("robot", e))?;
    let robot = rf
        .controller_model()
        .map_err(|e| RunError::invalid("robot", e))?;
    let b = &sc.box_;
    let positive = |what: &str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(RunError::invalid(what, format!("{x} must be positive")))
        }
    };
    positive("box.mass", b.mass)?;
    for (i, s) in b.size.iter().enumerate() {
        positive(&format!("box.size[{i}]"), *s)?;
    }
    positive("box.friction", b.friction)?;
    positive("grasp.friction", sc.grasp.friction)?;
    if !(sc.grasp.friction_margin > 0.0 && sc.grasp.friction_margin <= 1.0) {
        return Err(RunError::invalid(
            "grasp.friction_margin",
            format!("{} must be in (0, 1]", sc.grasp.friction_margin),
        ));
    }
    let axle = rf
        .wheels()
        .map(|w| w.radius)
        .ok_or_else(|| RunError::invalid("robot", "grasp needs a wheeled base"))?;
    // The scene in the plant's world.
    let half = Vector3::from(b.size) * 0.5;
    let centre = Vector3::from(b.position);
    let top = centre.z - half.z;
    let pad = |k: usize| Pad {
        link: sc.pads.links[k].clone(),
        centre: Vector3::from(sc.pads.centres[k]),
        normal: Vector3::from(sc.pads.normals[k]),
        axis: Vector3::x(),
        half_side: sc.pads.half_side,
    };
    let scene = Scene {
        object: BoxObject {
            name: "box".into(),
            size: Vector3::from(b.size),
            mass: b.mass,
            pose: Se3::from_translation(centre),
        },
        supports: vec![
            Support::table_top("table", centre.x, centre.y, top, b.table_size, 0.03),
            Support::floor(),
        ],
        pads: vec![pad(0), pad(1)],
        contact: ContactParams {
            pad_friction: b.friction,
            support_friction: b.table_friction,
            pad_stiffness: sc.pads.stiffness,
            pad_damping: sc.pads.damping,
            ..ContactParams::default()
        },
    };
    // The controller: both hands' pad poses (top), posture and base (below).
    let g = &sc.gains;
    let mut cb = ControllerBuilder::for_robot(&robot);
    let mut hand = |k: usize| {
        cb.add_task(
            Task::new(
                if k == 0 { "l_hand" } else { "r_hand" },
                Space::pose(&sc.pads.links[k]).at(Vector3::from(sc.pads.centres[k])),
            )
            .level(2)
            .objective(Objective::Impedance {
                stiffness: PerAxis::Each(g.k_hand.to_vec()),
                damping: PerAxis::Each(g.d_hand.to_vec()),
            }),
        )
    };
    let hands = [hand(0), hand(1)];
    cb.add_task(
        Task::new("posture", Space::Joints(JointSet::Body))
            .level(1)
            .objective(Objective::impedance(g.k_posture, g.d_posture)),
    );
    let base = cb.add_task(
        Task::new("base", Space::joints(&["root_joint"]))
            .level(1)
            .objective(Objective::Impedance {
                stiffness: PerAxis::Each(g.k_base.to_vec()),
                damping: PerAxis::Each(g.d_base.to_vec()),
            }),
    );
    let mut ctrl = cb.build().map_err(|e| RunError::invalid("controller", e))?;
    let q0 = reaching_posture(&robot.model);
    ctrl.set_targets_from_state(&q0)
        .map_err(|e| RunError::invalid("controller", e))?;
    ctrl.set_enabled(base, false)
        .map_err(|e| RunError::invalid("controller", e))?;
    // The object's GID: a surface contact per hand (eq. 10: friction, torsion, the pad's support
    // polygon, the gripper's force limit and a minimum squeeze).
    let gc = &sc.grasp;
    let mu = gc.friction * gc.friction_margin;
    let contact = |name: &str| Contact {
        max_normal_force: Some(gc.max_normal_force),
        min_normal_force: gc.min_normal_force,
        ..Contact::new(
            name,
            OBJECT_FRAME,
            ContactModel::Surface {
                mu_t: mu,
                mu_r: gc.torsional_friction,
                dx: sc.pads.half_side,
                dy: sc.pads.half_side,
            },
        )
    };
    let object = GraspGid::new(
        &ObjectSpec::uniform_box(b.mass, b.size),
        vec![contact("l_pad"), contact("r_pad")],
        gc.k_object,
        gc.d_object,
    )
    .map_err(|e| RunError::invalid("grasp", e))?;
    let model = robot.model.clone();
    let pad_frame = |k: usize| -> Result<(usize, Se3), RunError> {
        let f = model.frame_id(&sc.pads.links[k]).ok_or_else(|| {
            RunError::invalid("pads.links", format!("no link {}", sc.pads.links[k]))
        })?;
        let fr = &model.frames[f];
        Ok((
            fr.body,
            fr.placement
                .compose(&Se3::from_translation(Vector3::from(sc.pads.centres[k]))),
        ))
    };
    let pads = [pad_frame(0)?, pad_frame(1)?];
    let ph = &sc.phases;
    let timeline = Timeline::new(ph);
    // The controller is told where the box is, in its own world (axle height).
    let box_pose = Se3::from_translation(centre - Vector3::z() * axle);
    // Planned from the pads' poses at the first cycle.
    let unplanned = Segment {
        a: box_pose,
        b: box_pose,
        t0: 0.0,
        duration: 0.0,
    };
    let sup = Supervisor {
        data: Data::new(&model),
        model,
        pads,
        hands,
        base,
        timeline,
        approach: [unplanned; 2],
        close: [unplanned; 2],
        clearance: gc.clearance,
        press: gc.press,
        approach_time: ph.approach,
        close_time: ph.close,
        object,
        box_pose,
        box_half: half,
        lift_height: gc.lift_height,
        lift_time: ph.lift,
        squeeze_time: ph.squeeze.max(1e-3),
        started_approach: false,
        base_held: false,
        grip: None,
        object_in_left: Se3::identity(),
        lift_from: box_pose,
        infeasible_at: None,
        infeasible_cycles: 0,
        last_wrench: [[0.0; 6]; 2],
        estimate: box_pose,
        target: box_pose,
        commanded: [[0.0; 6]; 2],
    };
    let settings = LoopSettings {
        plant: PlantSettings {
            scene: Some(scene),
            ..sc.plant.settings()
        },
        ..LoopSettings::default()
    };
    let mut lp =
        ClosedLoop::new(&rf, ctrl, &q0, settings).map_err(|e| RunError::invalid("loop", e))?;
    let events = sc
        .base_events
        .iter()
        .enumerate()
        .map(|(i, e)| (format!("base_events[{i}]"), e));
    for (key, e) in events.chain(std::iter::once((
        "object_push".to_string(),
        &sc.object_push,
    ))) {
        let name = if e.name.is_empty() {
            key.clone()
        } else {
            e.name.clone()
        };
        lp.add_interaction(&name, &e.interaction(&key)?)
            .map_err(|err| RunError::invalid(format!("event {}", e.name), err))?;
    }
    Ok(Setup { lp, sup, axle })
}

/// Runs `grasp`.
pub fn run(table: &Table, ctx: &Context) -> Result<Outcome, RunError> {
    let sc: GraspScenario = scenario::from_table(table)?;
    let Setup {
        mut lp,
        mut sup,
        axle,
    } = build(&sc)?;
    let tl = sup.timeline;
    let dt = 250e-6;
    let steps = (sc.duration / dt).round() as usize;
    let log_every = ((1.0 / sc.log_rate.max(1e-3)) / dt).round().max(1.0) as usize;
    let f_base = lp
        .plant()
        .model()
        .frame_id("base_link")
        .ok_or_else(|| RunError::invalid("robot", "no base_link"))?;
    let headers = [
        "t [s]",
        "base_x [m]",
        "base_y [m]",
        "base_yaw [rad]",
        "box_x [m]",
        "box_y [m]",
        "box_z [m]",
        "target_x [m]",
        "target_y [m]",
        "target_z [m]",
        "estimate_x [m]",
        "estimate_y [m]",
        "estimate_z [m]",
        "box_error [m]",
        "l_slip [m]",
        "r_slip [m]",
        "l_normal [N]",
        "r_normal [N]",
        "l_tangential [N]",
        "r_tangential [N]",
        "l_cmd_normal [N]",
        "r_cmd_normal [N]",
        "l_cmd_tangential [N]",
        "r_cmd_tangential [N]",
        "table_normal [N]",
        "l_pad_x [m]",
        "l_pad_y [m]",
        "l_pad_z [m]",
        "r_pad_x [m]",
        "r_pad_y [m]",
        "r_pad_z [m]",
        "kinetic_energy [J]",
    ];
    let mut log = Log::new(headers);
    log.reserve(steps / log_every + 2);
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(steps / log_every + 2);
    let mut progress = Progress::new(&ctx.name, sc.duration);
    let wall = std::time::Instant::now();
    let base0 = lp.plant().frame_pose(f_base);
    let mut diverged_at = None;
    let mut grip0: Option<[Vector3<f64>; 2]> = None;
    let mut max_slip = [0.0f64; 2];
    let mut max_cone = [0.0f64; 2];
    let mut lost_contact_s = 0.0;
    let mut base_at_close = None;
    let mu_assumed = sc.grasp.friction;
    let lift_done = tl.hold;
    for k in 0..steps {
        lp.tick_with(|c, q, v, t| sup.supervise(c, q, v, t));
        if lp.plant().has_diverged() {
            diverged_at = Some(lp.time());
            break;
        }
        if k % 400 == 399 {
            progress.advance(400.0 * dt);
        }
        let t = lp.time();
        if base_at_close.is_none() && t >= tl.close {
            base_at_close = Some(lp.plant().frame_pose(f_base).trans);
        }
        let obj = lp.plant().object_pose().unwrap_or(Se3::identity());
        let mut pads = [Vector3::zeros(); 2];
        lp.plant().pad_centres(&mut pads);
        let forces = [lp.plant().pad_forces()[0], lp.plant().pad_forces()[1]];
        // Slip: the pad centre's drift over the box face since the squeeze was complete.
        let mut slip = [0.0; 2];
        if t >= tl.lift && sup.infeasible_at.is_none() {
            let local = [obj.inv_act_point(&pads[0]), obj.inv_act_point(&pads[1])];
            let g0 = *grip0.get_or_insert(local);
            for i in 0..2 {
                let mut d = local[i] - g0[i];
                d.y = 0.0;
                slip[i] = d.norm();
                max_slip[i] = max_slip[i].max(slip[i]);
                let f = &forces[i];
                if f.normal > 0.5 {
                    max_cone[i] = max_cone[i].max(f.tangential.norm() / (mu_assumed * f.normal));
                }
                if f.points == 0 {
                    lost_contact_s += dt;
                }
            }
        }
        if k % log_every == 0 || k + 1 == steps {
            let base = lp.plant().frame_pose(f_base);
            let mut target = sup.target.trans;
            target.z += axle;
            let mut est = sup.estimate.trans;
            est.z += axle;
            let err = if t >= tl.squeeze {
                (obj.trans - target).norm()
            } else {
                f64::NAN
            };
            let cmd = sup.commanded;
            let cmd_normal = |i: usize| {
                sup.grip
                    .map(|g| {
                        let n = sup.target.rot * g[i].rot * sup.pad_normal(i);
                        Vector3::new(cmd[i][3], cmd[i][4], cmd[i][5]).dot(&n)
                    })
                    .unwrap_or(0.0)
            };
            let cmd_tan = |i: usize| {
                let f = Vector3::new(cmd[i][3], cmd[i][4], cmd[i][5]);
                let n = cmd_normal(i);
                (f.norm_squared() - n * n).max(0.0).sqrt()
            };
            let ke = lp.plant().kinetic_energy();
            rows.push(vec![
                t,
                base.trans.x,
                base.trans.y,
                base.rot[(1, 0)].atan2(base.rot[(0, 0)]),
                obj.trans.x,
                obj.trans.y,
                obj.trans.z,
                target.x,
                target.y,
                target.z,
                est.x,
                est.y,
                est.z,
                err,
                slip[0],
                slip[1],
                forces[0].normal,
                forces[1].normal,
                forces[0].tangential.norm(),
                forces[1].tangential.norm(),
                cmd_normal(0),
                cmd_normal(1),
                cmd_tan(0),
                cmd_tan(1),
                lp.plant().support_force().z,
                pads[0].x,
                pads[0].y,
                pads[0].z,
                pads[1].x,
                pads[1].y,
                pads[1].z,
                ke,
            ]);
        }
    }
    progress.finish();
    let wall_s = wall.elapsed().as_secs_f64();
    for r in &rows {
        log.push(r)?;
    }
    // Evaluation (truth).
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or(0)
    };
    let (ct, cerr, cz, ctz) = (col("t "), col("box_error"), col("box_z"), col("target_z"));
    let window_max = |a: f64, b: f64, c: usize| {
        rows.iter()
            .filter(|r| r[ct] >= a && r[ct] <= b)
            .map(|r| r[c])
            .fold(f64::NAN, f64::max)
    };
    let mut metrics = Metrics::default();
    let mut checks = Vec::new();
    let c = &sc.checks;
    let travel = base_at_close.map_or(0.0, |p: Vector3<f64>| (p - base0.trans).xy().norm());
    metrics.set("approach_base_travel_m", travel);
    checks.push(Check::at_least(
        "approach_base_travel",
        travel,
        c.approach_base_travel,
    ));
    checks.push(Check::at_least(
        "grasp_feasible",
        if sup.infeasible_at.is_none() {
            1.0
        } else {
            0.0
        },
        1.0,
    ));
    if let Some(t) = sup.infeasible_at {
        metrics.set("grasp_infeasible_at_s", t);
    }
    metrics.set("grasp_infeasible_cycles", sup.infeasible_cycles as f64);
    let first_event = sc
        .base_events
        .iter()
        .map(|e| e.start)
        .fold(sc.object_push.start, f64::min);
    let lifted = window_max(lift_done + 1.0, first_event, cerr);
    metrics.set("lifted_error_max_m", lifted);
    checks.push(Check::at_most("lifted_position", lifted, c.lifted_position));
    for e in &sc.base_events {
        let m = window_max(e.start, e.end() + 1.0, cerr);
        metrics.set(&format!("{}_error_max_m", e.name), m);
        checks.push(Check::at_most(
            format!("{}_object_position", e.name),
            m,
            c.disturbed_position,
        ));
    }
    let op = &sc.object_push;
    let yield_down = rows
        .iter()
        .filter(|r| r[ct] >= op.start && r[ct] <= op.end())
        .map(|r| r[ctz] - r[cz])
        .fold(f64::NAN, f64::max);
    metrics.set("push_down_yield_m", yield_down);
    checks.push(Check::at_least(
        "push_down_yield",
        yield_down,
        c.push_down_yield,
    ));
    let back = window_max(op.end() + c.return_time, sc.duration, cerr);
    metrics.set("push_down_return_error_m", back);
    checks.push(Check::at_most("push_down_return", back, c.return_position));
    let slip = max_slip[0].max(max_slip[1]);
    metrics.set("slip_max_l_m", max_slip[0]);
    metrics.set("slip_max_r_m", max_slip[1]);
    checks.push(Check::at_most("slip", slip, c.slip));
    metrics.set("pad_contact_lost_s", lost_contact_s);
    checks.push(Check::at_most("pad_contact_lost_s", lost_contact_s, 0.0));
    let cone = max_cone[0].max(max_cone[1]);
    metrics.set("friction_use_of_assumed_cone", cone);
    checks.push(Check::at_most("forces_inside_assumed_cones", cone, 1.0));
    let min_z = rows
        .iter()
        .filter(|r| r[ct] >= tl.lift)
        .map(|r| r[cz])
        .fold(f64::INFINITY, f64::min);
    metrics.set("box_min_height_after_lift_m", min_z);
    checks.push(Check::at_most(
        "simulation_diverged_at_s",
        diverged_at.unwrap_or(0.0),
        0.0,
    ));
    checks.push(Check::at_most(
        "iju_faults",
        lp.iju_faults().len() as f64,
        0.0,
    ));
    checks.push(Check::at_most(
        "plant_contact_failures",
        lp.plant().contact_failures() as f64,
        0.0,
    ));
    let simulated = lp.time();
    metrics.set("closed_loop_real_time_factor", simulated / wall_s.max(1e-9));
    metrics.set(
        "gid_mean_us",
        1e6 * lp.stats().gid_wall / (lp.stats().gid_cycles.max(1) as f64),
    );
    metrics.set("gid_safe_cycles", lp.stats().gid_safe as f64);
    let plots = plots(&rows, &headers, &sc, axle);
    Ok(Outcome {
        metrics,
        checks,
        log,
        plots,
        simulated_s: simulated,
        interrupted: false,
    })
}

fn plots(rows: &[Vec<f64>], headers: &[&str], sc: &GraspScenario, _axle: f64) -> Vec<Plot> {
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or(0)
    };
    let series = |label: &str, name: &str| {
        let (ct, c) = (col("t "), col(name));
        Series::solid(label, rows.iter().map(|r| (r[ct], r[c])).collect())
    };
    let dashed = |label: &str, name: &str| {
        let (ct, c) = (col("t "), col(name));
        Series::dashed(label, rows.iter().map(|r| (r[ct], r[c])).collect())
    };
    let mut out = vec![
        Plot {
            file: "object_position.png".into(),
            title: "Box position (truth) and its target".into(),
            x_label: "t [s]".into(),
            y_label: "position [m]".into(),
            series: vec![
                series("x", "box_x"),
                dashed("x target", "target_x"),
                series("y", "box_y"),
                dashed("y target", "target_y"),
                series("z", "box_z"),
                dashed("z target", "target_z"),
            ],
            y_range: None,
            legend: Legend::MiddleRight,
        },
        Plot {
            file: "slip.png".into(),
            title: "Slip of the box relative to each pad".into(),
            x_label: "t [s]".into(),
            y_label: "slip [m]".into(),
            series: vec![series("left pad", "l_slip"), series("right pad", "r_slip")],
            y_range: None,
            legend: Legend::UpperLeft,
        },
    ];
    // Friction use: the tangential force against the cone the controller assumed.
    let mu = sc.grasp.friction;
    let (ct, cln, crn, clt, crt) = (
        col("t "),
        col("l_normal"),
        col("r_normal"),
        col("l_tangential"),
        col("r_tangential"),
    );
    out.push(Plot {
        file: "grasp_wrenches.png".into(),
        title: format!("Pad forces (plant) against the friction limit μ f_n, μ = {mu}"),
        x_label: "t [s]".into(),
        y_label: "force [N]".into(),
        series: vec![
            series("left normal", "l_normal"),
            Series::solid(
                "left tangential",
                rows.iter().map(|r| (r[ct], r[clt])).collect(),
            ),
            Series::dashed(
                "left limit",
                rows.iter().map(|r| (r[ct], mu * r[cln])).collect(),
            ),
            series("right normal", "r_normal"),
            Series::solid(
                "right tangential",
                rows.iter().map(|r| (r[ct], r[crt])).collect(),
            ),
            Series::dashed(
                "right limit",
                rows.iter().map(|r| (r[ct], mu * r[crn])).collect(),
            ),
        ],
        y_range: None,
        legend: Legend::UpperLeft,
    });
    out.push(Plot {
        file: "commanded_grasp.png".into(),
        title: "Hand force objectives from the object's GID".into(),
        x_label: "t [s]".into(),
        y_label: "force [N]".into(),
        series: vec![
            series("left normal", "l_cmd_normal"),
            series("left tangential", "l_cmd_tangential"),
            series("right normal", "r_cmd_normal"),
            series("right tangential", "r_cmd_tangential"),
        ],
        y_range: None,
        legend: Legend::UpperLeft,
    });
    let (cx, cy) = (col("base_x"), col("base_y"));
    out.push(Plot {
        file: "base_path.png".into(),
        title: "Base path (truth)".into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series: vec![Series::solid(
            "base",
            rows.iter().map(|r| (r[cx], r[cy])).collect(),
        )],
        y_range: None,
        legend: Legend::UpperLeft,
    });
    // Side view at key instants (x–z plane, truth): the table top, and per instant the box and
    // a stick figure of the robot: chassis outline, a line up to the shoulder and out to the left
    // pad (drawn as its square).
    let tl = Timeline::new(&sc.phases);
    let instants = [
        ("start", 0.0),
        ("beside the box", tl.close),
        ("lifted", tl.hold + 1.0),
    ];
    let rect = |x: f64, z: f64, hx: f64, hz: f64| {
        vec![
            (x - hx, z - hz),
            (x + hx, z - hz),
            (x + hx, z + hz),
            (x - hx, z + hz),
            (x - hx, z - hz),
        ]
    };
    let half = Vector3::from(sc.box_.size) * 0.5;
    let b = &sc.box_;
    let top = b.position[2] - half.z;
    let mut side = vec![Series::solid(
        "table top",
        rect(b.position[0], top - 0.015, 0.5 * b.table_size[0], 0.015),
    )];
    for (label, at) in instants {
        let Some(r) = rows.iter().find(|r| r[ct] >= at) else {
            continue;
        };
        let (bx, bz) = (r[col("box_x")], r[col("box_z")]);
        side.push(Series::solid(
            format!("box, {label} ({:.1} s)", r[ct]),
            rect(bx, bz, half.x, half.z),
        ));
        // Chassis 0.03–0.22 m high, ±0.18 m long; shoulder 0.44 m above the floor.
        let (x, px, pz) = (r[cx], r[col("l_pad_x")], r[col("l_pad_z")]);
        let mut robot = rect(px, pz, 0.02, 0.02);
        robot.extend([(px - 0.02, pz), (x, 0.44), (x, 0.22)]);
        robot.extend([
            (x + 0.18, 0.22),
            (x + 0.18, 0.03),
            (x - 0.18, 0.03),
            (x - 0.18, 0.22),
        ]);
        robot.push((x, 0.22));
        side.push(Series::dashed(format!("robot, {label}"), robot));
    }
    out.push(Plot {
        file: "side_view.png".into(),
        title: "Side view at key instants (truth): table, box, robot chassis and left pad".into(),
        x_label: "x [m]".into(),
        y_label: "z [m]".into(),
        series: side,
        y_range: Some((0.0, 0.6)),
        legend: Legend::UpperLeft,
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_rests_at_both_ends_and_its_derivatives_are_consistent() {
        let (t0, d) = (1.0, 2.0);
        assert_eq!(min_jerk(0.5, t0, d), (0.0, 0.0, 0.0));
        assert_eq!(min_jerk(3.5, t0, d), (1.0, 0.0, 0.0));
        let h = 1e-6;
        for k in 1..20 {
            let t = t0 + d * k as f64 / 20.0;
            let (s, ds, dds) = min_jerk(t, t0, d);
            let (sp, dsp, _) = min_jerk(t + h, t0, d);
            let (sm, dsm, _) = min_jerk(t - h, t0, d);
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 1e-7);
            assert!(((dsp - dsm) / (2.0 * h) - dds).abs() < 1e-6);
            assert!((0.0..=1.0).contains(&s));
        }
        // Symmetric about the middle.
        let (a, _, _) = min_jerk(t0 + 0.3 * d, t0, d);
        let (b, _, _) = min_jerk(t0 + 0.7 * d, t0, d);
        assert!((a + b - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_segment_ends_at_its_pose_and_turns_along_the_geodesic() {
        let a = Se3::new(Matrix3::identity(), Vector3::new(0.1, 0.2, 0.3));
        let rot = *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.8).matrix();
        let b = Se3::new(rot, Vector3::new(0.5, -0.2, 0.3));
        let seg = Segment {
            a,
            b,
            t0: 0.0,
            duration: 1.0,
        };
        let (end, v, _) = seg.at(1.0);
        assert!((end.trans - b.trans).norm() < 1e-12 && (end.rot - b.rot).norm() < 1e-12);
        assert!(v.iter().all(|x| *x == 0.0));
        let (mid, v, _) = seg.at(0.5);
        // Halfway in time is halfway in angle about z, and ω is along z.
        let angle = mid.rot[(1, 0)].atan2(mid.rot[(0, 0)]);
        assert!((angle - 0.4).abs() < 1e-12, "{angle}");
        assert!(v[0].abs() < 1e-12 && v[1].abs() < 1e-12 && v[2] > 0.0);
        // Velocity equals the pose's finite difference.
        let h = 1e-6;
        let (p1, _, _) = seg.at(0.5 + h);
        let (p0, _, _) = seg.at(0.5 - h);
        let fd = (p1.trans - p0.trans) / (2.0 * h);
        assert!((fd - Vector3::new(v[3], v[4], v[5])).norm() < 1e-6);
    }
}

/// A path as given, or else relative to the repository this binary was built from.
pub fn resolve_path(p: &str) -> std::path::PathBuf {
    let given = std::path::PathBuf::from(p);
    if given.exists() || given.is_absolute() {
        return given;
    }
    let repo = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p);
    if repo.exists() {
        repo
    } else {
        given
    }
}

/// Both arms reaching forward, elbows bent, hands in front of the torso (no arm singularity),
/// base at the origin: where the approach starts.
fn reaching_posture(model: &Model) -> Vec<f64> {
    let mut q = gid_rbd::neutral(model);
    for (name, value) in [
        ("l_shoulder_pitch", -0.6),
        ("r_shoulder_pitch", -0.6),
        ("l_elbow_pitch", -1.1),
        ("r_elbow_pitch", -1.1),
        ("l_shoulder_roll", 0.15),
        ("r_shoulder_roll", -0.15),
        ("l_wrist_pitch", 0.3),
        ("r_wrist_pitch", 0.3),
    ] {
        if let Some(j) = model.joint_id(name) {
            q[model.joints[j].q_index] = value;
        }
    }
    q
}

/// A scripted push of the grasp scenario, with a name for its checks (see [`EventSpec`]).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    /// A name for checks and metrics.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// The link pushed.
    pub link: String,
    /// Point of application in the link frame [m].
    pub point: [f64; 3],
    /// Force, world axes [N].
    pub force: [f64; 3],
    /// Moment, world axes [N·m].
    pub torque: [f64; 3],
    /// Start [s].
    pub start: f64,
    /// Duration [s].
    pub duration: f64,
    /// Ramp at each end [s].
    pub ramp: f64,
}

impl PushConfig {
    /// The plant's scripted interaction; errors name the push by `name`, or else by `key`.
    fn interaction(&self, key: &str) -> Result<gid_sim::plant::Interaction, RunError> {
        let owner = if self.name.is_empty() {
            key
        } else {
            &self.name
        };
        EventSpec {
            link: self.link.clone(),
            point: self.point,
            force: self.force,
            torque: self.torque,
            start: self.start,
            duration: self.duration,
            ramp: self.ramp,
            ..EventSpec::default()
        }
        .interaction(owner)
        .map_err(|e| RunError::invalid(owner, e))
    }

    /// When the push is over [s].
    fn end(&self) -> f64 {
        self.start + self.duration
    }
}
