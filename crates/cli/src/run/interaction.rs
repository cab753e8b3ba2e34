//! The experiment of section VI-B: whole-body cooperative physical interaction. The head and
//! both hands are softly held in world coordinates by impedance (top level), a weak joint-space
//! position objective over the body and the base holds the redundancy near the initial posture
//! (below), gravity compensation lowest. A human pushes the base, twists it, and pulls the right
//! hand; the checks say whether the base yields while the hands and head keep their poses, and
//! whether everything comes back and settles.

use std::path::PathBuf;

use gid_control::robot::Robot;
use gid_control::{log3, Controller, JointSet, Objective, PerAxis, Space, Task, TaskId};
use gid_rbd::Se3;
use gid_sim::plant::{Interaction, PlantSettings, Profile, Push};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use toml::Table;

use super::error::RunError;
use super::output::{Check, Log, Metrics};
use super::plot::{Legend, Plot, Series};
use super::progress::Progress;
use super::robot_loop::{LoopSettings, RobotLoop};
use super::scenario;
use super::{Context, Outcome};

/// Gains of the controller's tasks (eq. 4, per unit operational inertia). Pose gains are per row
/// `[rx, ry, rz, x, y, z]` in world axes (orientation first, as the pose rows are ordered).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Hands' stiffness per row [1/s²].
    pub k_hand: [f64; 6],
    /// Hands' damping per row [1/s].
    pub d_hand: [f64; 6],
    /// The pose rows each hand holds on its own, of `[rx, ry, rz, x, y, z]`.
    pub hand_rows: Vec<usize>,
    /// The world axes `[x, y, z]` the hands hold as a pair instead of one by one: their relative
    /// position (right palm minus left) and their midpoint, two tasks (points spaces) with gains
    /// of their own. A twist of the base moves the hands apart along its forward axis and leaves
    /// their midpoint; a pull on one hand moves them apart and their midpoint half as far: a
    /// stiff relative and a soft midpoint objective resist the twist and let the pull move the
    /// pair. An axis here is not also a hand row (the rows would be linearly dependent).
    pub pair_axes: Vec<usize>,
    /// Relative position stiffness per axis `[x, y, z]` [1/s²].
    pub k_hands_relative: [f64; 3],
    /// Relative position damping per axis [1/s].
    pub d_hands_relative: [f64; 3],
    /// Midpoint stiffness per axis [1/s²].
    pub k_hands_mean: [f64; 3],
    /// Midpoint damping per axis [1/s].
    pub d_hands_mean: [f64; 3],
    /// Head stiffness per row [1/s²].
    pub k_head: [f64; 6],
    /// Head damping per row [1/s].
    pub d_head: [f64; 6],
    /// The head pose rows held, of `[rx, ry, rz, x, y, z]` (its lateral position is all but
    /// uncontrollable when the head sits above the yaw axes of base and neck).
    pub head_rows: Vec<usize>,
    /// Largest head force of the impedance (eq. 3) [N].
    pub head_max_force: f64,
    /// Largest head moment of the impedance (eq. 3) [N·m].
    pub head_max_moment: f64,
    /// Body joints' weak position objective: stiffness [1/s²].
    pub k_posture: f64,
    /// Body joints' damping [1/s].
    pub d_posture: f64,
    /// Base (wheel-equivalent joint) position objective, `[yaw, forward]` stiffness [1/s²].
    pub k_base: [f64; 2],
    /// Base damping `[yaw, forward]` [1/s].
    pub d_base: [f64; 2],
    /// Integral rate of the head's pose rows `[rx, ry, rz, x, y, z]` [1/s]: the head target moves
    /// by `rate · ∫e dt` against the controller's own estimate of its error (0: no integral).
    pub i_head: [f64; 6],
    /// Integral rate of each hand's pose rows [1/s].
    pub i_hand: [f64; 6],
    /// Largest head target shift of its integral per row, `[orientation rad, position m]` (the
    /// anti-windup limit).
    pub i_head_limit: [f64; 2],
    /// Largest hand target shift per row `[rad, m]`: the anti-windup limit, which also bounds
    /// how much of a yield a human imposes on a hand the integral can take back.
    pub i_hand_limit: [f64; 2],
}

/// The plant's settings in a scenario (`[plant]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Multibody step [s] (divides the 250 µs board period).
    pub dt: f64,
    /// Wheel-floor friction coefficient.
    pub wheel_friction: f64,
    /// Scale of every link's mass and inertia in the plant only.
    pub mass_scale: f64,
    /// Scale of every drive's hidden friction.
    pub friction_scale: f64,
    /// Sensor noise seed.
    pub seed: u64,
}

impl PlantConfig {
    /// The plant's settings (no scene).
    pub(super) fn settings(&self) -> PlantSettings {
        PlantSettings {
            dt: self.dt,
            wheel_friction: self.wheel_friction,
            mass_scale: self.mass_scale,
            friction_scale: self.friction_scale,
            seed: self.seed,
            ..PlantSettings::default()
        }
    }
}

/// A scripted push: a force, a moment, or both, on a link at a point, with a time profile; or,
/// with a `stiffness`, a spring-damper pulling the point toward a target that starts at its
/// position plus `offset` and moves at `velocity` (the force and moment then stay zero).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    /// A name for checks and metrics, where a scenario has several pushes (optional).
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
    /// Spring stiffness [N/m]; zero: no spring, the force and moment above.
    #[serde(default)]
    pub stiffness: f64,
    /// Spring damping [N·s/m], against the point's velocity relative to the target's.
    #[serde(default)]
    pub damping: f64,
    /// The spring target's offset from where the point is at the start, world axes [m].
    #[serde(default)]
    pub offset: [f64; 3],
    /// The spring target's velocity, world axes [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
}

impl PushConfig {
    /// The plant's scripted interaction, or why it is not one (a spring with a force or
    /// moment as well; spring values without a stiffness). Errors name the push by its `name`,
    /// or else by `key` (its table in the scenario).
    pub(super) fn interaction(&self, key: &str) -> Result<Interaction, RunError> {
        let owner = if self.name.is_empty() {
            key
        } else {
            &self.name
        };
        let nonzero = |v: &[f64; 3]| v.iter().any(|x| *x != 0.0);
        let spring_values = self.damping != 0.0 || nonzero(&self.offset) || nonzero(&self.velocity);
        let push = if self.stiffness != 0.0 {
            if nonzero(&self.force) || nonzero(&self.torque) {
                return Err(RunError::invalid(
                    owner,
                    "a spring (stiffness) and a force or torque at once: give one of them",
                ));
            }
            Push::Spring {
                offset: Vector3::from(self.offset),
                velocity: Vector3::from(self.velocity),
                stiffness: self.stiffness,
                damping: self.damping,
            }
        } else if spring_values {
            return Err(RunError::invalid(
                owner,
                "damping, offset or velocity without a stiffness: set `stiffness` for a spring",
            ));
        } else {
            Push::Wrench {
                force: Vector3::from(self.force),
                torque: Vector3::from(self.torque),
            }
        };
        Ok(Interaction {
            link: self.link.clone(),
            point: Vector3::from(self.point),
            push,
            profile: Profile {
                start: self.start,
                duration: self.duration,
                ramp: self.ramp,
            },
        })
    }
    /// When the push is over [s].
    pub(super) fn end(&self) -> f64 {
        self.start + self.duration
    }
}

/// Thresholds of the checks.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checks {
    /// Largest hand position error while the base is pushed or twisted [m].
    pub hand_position: f64,
    /// Largest hand orientation error then [deg].
    pub hand_orientation_deg: f64,
    /// Largest head position error during every event [m].
    pub head_position: f64,
    /// Largest head orientation error then [deg].
    pub head_orientation_deg: f64,
    /// Smallest base travel under the push [m].
    pub push_base_travel: f64,
    /// Smallest base rotation under the twist [deg].
    pub twist_base_rotation_deg: f64,
    /// Smallest right-hand displacement under the pull [m].
    pub pull_hand_travel: f64,
    /// Smallest base travel under the pull [m].
    pub pull_base_travel: f64,
    /// Largest hand position error `return_time` after each release [m].
    pub return_position: f64,
    /// Time after each release at which the hands must be back [s].
    pub return_time: f64,
    /// Largest ratio of the kinetic energy at `return_time` after a release to its peak after it.
    pub settle_energy_ratio: f64,
    /// Smallest real-time factor of the whole closed loop.
    pub real_time_factor: f64,
}

/// The `interaction` scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionScenario {
    /// `interaction`.
    pub kind: String,
    /// One sentence.
    pub description: String,
    /// Simulated time [s].
    pub duration: f64,
    /// The robot file (relative to the working directory or the repository).
    pub robot: String,
    /// Whether the IJUs' disturbance observers run.
    pub observer: bool,
    /// Fraction of the catalogue friction that the boards without an IJU (wheels, waist,
    /// grippers) compensate, in the direction of the estimated joint velocity (0: none; see
    /// `LoopSettings::friction_compensation`).
    pub friction_compensation: f64,
    /// Log rate [Hz].
    pub log_rate: f64,
    /// Controller gains.
    pub gains: Gains,
    /// Plant settings.
    pub plant: PlantConfig,
    /// The push on the base.
    pub push: PushConfig,
    /// The twist of the base.
    pub twist: PushConfig,
    /// The pull on the right hand.
    pub pull: PushConfig,
    /// Check thresholds.
    pub checks: Checks,
}

/// Defaults of `interaction`.
pub fn defaults() -> Table {
    let s = InteractionScenario {
        kind: "interaction".into(),
        description: String::new(),
        duration: 16.5,
        robot: "robots/mobile21.toml".into(),
        observer: true,
        // 70 % of the catalogue friction: most of what holds a weakly commanded base still, and
        // never more than the real friction for a plant down to 70 % of the catalogue.
        friction_compensation: 0.7,
        log_rate: 100.0,
        // Found by coordinate scans over the nine robustness variations of issue 5 (nominal,
        // push, twist and pull each ×0.75 and ×1.25, plant masses ×0.9 and ×1.1), damping 2√k
        // on every row, with the wheels' and waist's friction compensated (see
        // `friction_compensation`). Stiff head pitch; head yaw and the hands' lateral and
        // orientation rows integrate their (controller-estimated) error, which removes the
        // steady part of what an unseen push or a plant mass error leaves there. The head's
        // forward row and the hands' forward rows have no integral: the base can only yield to a
        // push through the head's forward error (head x, z and pitch pin base x, waist and neck
        // pitch), and a hand pulled forward by a person must keep yielding. The hands' forward
        // axis is held as a pair (`pair_axes`): a twist moves the hands apart along it and leaves
        // their midpoint, a pull on one hand moves them apart and their midpoint half as far, so
        // a stiff relative objective (1.45× the hands' former forward stiffness, 125.5) and a
        // soft midpoint one (0.73×) keep the twisted hands in place while the pulled one yields
        // further than before. Rows not held have zero gains (others are refused). With
        // the forward rows held one by one, the twist's hand error and the pull's yield were the
        // same row's trade-off and could not both pass (twist ×1.25 left 2.3 cm).
        gains: Gains {
            k_hand: [236.3, 798.7, 527.2, 0.0, 110.8, 139.9],
            d_hand: [30.74, 56.52, 45.92, 0.0, 21.05, 23.65],
            hand_rows: vec![0, 1, 2, 4, 5],
            pair_axes: vec![0],
            k_hands_relative: [181.5, 0.0, 0.0],
            d_hands_relative: [26.94, 0.0, 0.0],
            k_hands_mean: [92.0, 0.0, 0.0],
            d_hands_mean: [19.18, 0.0, 0.0],
            k_head: [108.0, 1418.0, 230.4, 123.1, 0.0, 60.0],
            d_head: [20.78, 75.31, 30.36, 22.19, 0.0, 15.49],
            head_rows: vec![0, 1, 2, 3, 5],
            head_max_force: 1000.0,
            head_max_moment: 1000.0,
            k_posture: 5.034,
            d_posture: 4.487,
            k_base: [73.86, 4.992],
            d_base: [17.19, 4.469],
            i_head: [0.0, 1.0, 7.68, 0.0, 0.0, 0.0],
            i_hand: [5.2, 3.9, 1.385, 0.0, 10.14, 4.68],
            i_head_limit: [0.03, 0.02],
            i_hand_limit: [0.05, 0.007692],
        },
        plant: PlantConfig {
            dt: 250e-6,
            wheel_friction: 0.9,
            mass_scale: 1.0,
            friction_scale: 1.0,
            seed: 1,
        },
        push: PushConfig {
            name: String::new(),
            link: "base_link".into(),
            point: [0.2, 0.0, 0.05],
            force: [40.0, 0.0, 0.0],
            torque: [0.0; 3],
            start: 1.0,
            duration: 2.0,
            ramp: 0.1,
            ..PushConfig::default()
        },
        twist: PushConfig {
            name: String::new(),
            link: "base_link".into(),
            point: [0.0; 3],
            force: [0.0; 3],
            torque: [0.0, 0.0, 6.0],
            start: 6.0,
            duration: 2.0,
            ramp: 0.1,
            ..PushConfig::default()
        },
        pull: PushConfig {
            name: String::new(),
            link: "r_palm".into(),
            point: [0.0; 3],
            force: [15.0, 0.0, 0.0],
            torque: [0.0; 3],
            start: 11.0,
            duration: 2.0,
            ramp: 0.1,
            ..PushConfig::default()
        },
        checks: Checks {
            hand_position: 0.02,
            hand_orientation_deg: 3.0,
            head_position: 0.02,
            head_orientation_deg: 3.0,
            push_base_travel: 0.05,
            twist_base_rotation_deg: 5.0,
            pull_hand_travel: 0.03,
            pull_base_travel: 0.01,
            return_position: 0.005,
            return_time: 3.0,
            settle_energy_ratio: 0.25,
            real_time_factor: 10.0,
        },
    };
    scenario::to_table(&s)
}

/// A path as given, or else relative to the repository this binary was built from.
pub fn resolve_path(p: &str) -> PathBuf {
    let given = PathBuf::from(p);
    if given.exists() || given.is_absolute() {
        return given;
    }
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p);
    if repo.exists() {
        repo
    } else {
        given
    }
}

/// The section VI-B task set with the scenario's gains, or what is wrong with the rows chosen.
fn tasks(g: &Gains) -> Result<Vec<Task>, RunError> {
    let bad = |what: String| RunError::invalid("gains", what);
    for (name, rows, dim) in [
        ("head_rows", &g.head_rows, 6),
        ("hand_rows", &g.hand_rows, 6),
        ("pair_axes", &g.pair_axes, 3),
    ] {
        if let Some(r) = rows.iter().find(|r| **r >= dim) {
            return Err(bad(format!("{name}: row {r} is outside 0..{dim}")));
        }
    }
    if let Some(a) = g
        .pair_axes
        .iter()
        .find(|a| g.hand_rows.contains(&(**a + 3)))
    {
        return Err(bad(format!(
            "axis {a} is in pair_axes and its row {} in hand_rows: a hand row and the pair's \
             relative and midpoint rows on one axis are linearly dependent",
            a + 3
        )));
    }
    // A gain on a row nobody holds would be silently ignored: refuse it.
    let unheld = |task: &str, list: &str, rows: &[usize], gains: [&[f64]; 3]| {
        let [k, d, i] = gains;
        match (0..k.len())
            .find(|r| !rows.contains(r) && (k[*r] != 0.0 || d[*r] != 0.0 || i[*r] != 0.0))
        {
            Some(r) => Err(bad(format!(
                "row {r} of {task} is not in {list}, yet its stiffness, damping or integral rate \
                 is not zero: hold the row or set them to 0"
            ))),
            None => Ok(()),
        }
    };
    let z3 = [0.0; 3];
    unheld(
        "head",
        "head_rows",
        &g.head_rows,
        [&g.k_head, &g.d_head, &g.i_head],
    )?;
    unheld(
        "hands",
        "hand_rows",
        &g.hand_rows,
        [&g.k_hand, &g.d_hand, &g.i_hand],
    )?;
    let (kr, dr) = (&g.k_hands_relative, &g.d_hands_relative);
    unheld("hands_relative", "pair_axes", &g.pair_axes, [kr, dr, &z3])?;
    let (km, dm) = (&g.k_hands_mean, &g.d_hands_mean);
    unheld("hands_mean", "pair_axes", &g.pair_axes, [km, dm, &z3])?;
    let pose = |name: &str, frame: &str, k: &[f64; 6], d: &[f64; 6]| {
        Task::new(name, Space::pose(frame))
            .level(2)
            .objective(Objective::Impedance {
                stiffness: PerAxis::Each(k.to_vec()),
                damping: PerAxis::Each(d.to_vec()),
            })
    };
    let (mf, mm) = (g.head_max_force, g.head_max_moment);
    let head_bound = vec![mm, mm, mm, mf, mf, mf];
    let mut tasks = vec![
        pose("head", "head", &g.k_head, &g.d_head)
            .bounds(
                PerAxis::Each(head_bound.iter().map(|x| -x).collect()),
                PerAxis::Each(head_bound.clone()),
            )
            .select(&g.head_rows),
        pose("l_hand", "l_palm", &g.k_hand, &g.d_hand).select(&g.hand_rows),
        pose("r_hand", "r_palm", &g.k_hand, &g.d_hand).select(&g.hand_rows),
        Task::new("posture", Space::Joints(JointSet::Body))
            .level(1)
            .objective(Objective::impedance(g.k_posture, g.d_posture)),
        Task::new("base", Space::joints(&["root_joint"]))
            .level(1)
            .objective(Objective::Impedance {
                stiffness: PerAxis::Each(g.k_base.to_vec()),
                damping: PerAxis::Each(g.d_base.to_vec()),
            }),
    ];
    if !g.pair_axes.is_empty() {
        let pair = |name: &str, space: Space, k: &[f64; 3], d: &[f64; 3]| {
            Task::new(name, space)
                .level(2)
                .select(&g.pair_axes)
                .objective(Objective::Impedance {
                    stiffness: PerAxis::Each(k.to_vec()),
                    damping: PerAxis::Each(d.to_vec()),
                })
        };
        tasks.push(pair(
            "hands_relative",
            Space::relative_position("r_palm", "l_palm"),
            &g.k_hands_relative,
            &g.d_hands_relative,
        ));
        tasks.push(pair(
            "hands_mean",
            Space::mean_position(&["l_palm", "r_palm"]),
            &g.k_hands_mean,
            &g.d_hands_mean,
        ));
    }
    Ok(tasks)
}

/// Position and orientation error [m, deg] of `pose` from `target`.
fn pose_error(pose: &Se3, target: &Se3) -> (f64, f64) {
    let dp = (pose.trans - target.trans).norm();
    let r = target.rot.transpose() * pose.rot;
    let angle = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos();
    (dp, angle.to_degrees())
}

/// Integral action on a pose task of the controller: a slow integrator of the task's error, as the
/// controller estimates it from its own model and the estimated state (never the plant's truth),
/// that moves the impedance target, `x̄' = x̄ + Kᵢ ∫ e dt` per row, so that a steady error under a
/// sustained unknown load (a push the controller cannot see, a plant mass its model does not
/// have, hidden joint friction) is driven to zero while the impedance (eq. 4) still sets the
/// response on faster time scales. Each row's shift is clamped (anti-windup).
struct PoseIntegral {
    task: TaskId,
    /// The task's own target (controller world).
    target: Se3,
    /// Per row `[rx, ry, rz, x, y, z]` [1/s].
    rate: [f64; 6],
    /// Clamp `[orientation, position]`.
    limit: [f64; 2],
    /// Target shift `[rotation vector; translation]`.
    shift: [f64; 6],
}

impl PoseIntegral {
    fn new(
        ctrl: &mut Controller,
        task: TaskId,
        q0: &[f64],
        rate: [f64; 6],
        limit: [f64; 2],
    ) -> Result<Self, RunError> {
        let target = ctrl
            .task_pose(task, q0)
            .map_err(|e| RunError::invalid("controller", e))?;
        Ok(PoseIntegral {
            task,
            target,
            rate,
            limit,
            shift: [0.0; 6],
        })
    }

    /// Advances the integral by `dt` from the estimated configuration `q` and moves the target.
    fn update(&mut self, ctrl: &mut Controller, q: &[f64], dt: f64) -> Result<(), RunError> {
        if self.rate.iter().all(|r| *r == 0.0) {
            return Ok(());
        }
        let err = |e| RunError::invalid("controller", e);
        let pose = ctrl.task_pose(self.task, q).map_err(err)?;
        // World-axes errors as the controller's pose rows take them.
        let e_rot = log3(&(self.target.rot * pose.rot.transpose()));
        let e_pos = self.target.trans - pose.trans;
        for i in 0..6 {
            let e = if i < 3 { e_rot[i] } else { e_pos[i - 3] };
            let lim = self.limit[i / 3];
            self.shift[i] = (self.shift[i] + self.rate[i] * e * dt).clamp(-lim, lim);
        }
        let s = &self.shift;
        let rot = *nalgebra::Rotation3::new(Vector3::new(s[0], s[1], s[2])).matrix();
        let moved = Se3::new(
            rot * self.target.rot,
            self.target.trans + Vector3::new(s[3], s[4], s[5]),
        );
        ctrl.set_pose_target(self.task, &moved).map_err(err)
    }
}

/// The largest distance, over the log rows with time (column 0) in `[a, b]`, of the point made
/// of columns `cols` from where it was at the first of those rows: how far an event moved
/// something from where the event found it. NaN when no row falls in the window.
fn excursion<const N: usize>(rows: &[[f64; N]], a: f64, b: f64, cols: &[usize]) -> f64 {
    let mut window = window(rows, a, b).peekable();
    let Some(r0) = window.peek().copied() else {
        return f64::NAN;
    };
    window
        .map(|r| {
            cols.iter()
                .map(|&c| (r[c] - r0[c]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// The log rows with time (column 0) in `[a, b]`.
fn window<const N: usize>(rows: &[[f64; N]], a: f64, b: f64) -> impl Iterator<Item = &[f64; N]> {
    rows.iter().filter(move |r| r[0] >= a && r[0] <= b)
}

fn yaw(rot: &nalgebra::Matrix3<f64>) -> f64 {
    rot[(1, 0)].atan2(rot[(0, 0)])
}

/// Builds the closed loop for a scenario's robot, gains and plant.
pub fn build_loop(
    robot_file: &str,
    gains: &Gains,
    plant: &PlantConfig,
    observer: bool,
    friction_compensation: f64,
    extra: Vec<Task>,
) -> Result<(RobotLoop, Vec<f64>), RunError> {
    let toml_path = resolve_path(robot_file);
    let rf =
        gid_sim::robot::RobotFile::read(&toml_path).map_err(|e| RunError::invalid("robot", e))?;
    let urdf = toml_path
        .parent()
        .unwrap_or(std::path::Path::new("."))
        .join(&rf.urdf);
    let robot = Robot::load(&urdf, &toml_path).map_err(|e| RunError::invalid("robot", e))?;
    let q0 = robot.reaching_posture();
    let mut b = robot.builder();
    for t in tasks(gains)?.into_iter().chain(extra) {
        b.add_task(t);
    }
    let mut ctrl = b.build().map_err(|e| RunError::invalid("controller", e))?;
    ctrl.set_targets_from_state(&q0)
        .map_err(|e| RunError::invalid("controller", e))?;
    let settings = LoopSettings {
        observer,
        friction_compensation,
        plant: plant.settings(),
        ..LoopSettings::default()
    };
    let lp = RobotLoop::new(&toml_path, settings, &q0, robot, ctrl)?;
    Ok((lp, q0))
}

/// Runs `interaction`.
pub fn run(table: &Table, ctx: &Context) -> Result<Outcome, RunError> {
    let sc: InteractionScenario = scenario::from_table(table)?;
    let (mut lp, q0) = build_loop(
        &sc.robot,
        &sc.gains,
        &sc.plant,
        sc.observer,
        sc.friction_compensation,
        vec![],
    )?;
    for (key, p) in [("push", &sc.push), ("twist", &sc.twist), ("pull", &sc.pull)] {
        lp.plant
            .add_interaction(&p.interaction(key)?)
            .map_err(|e| RunError::invalid(key, e))?;
    }
    let id = |name: &str| -> Result<TaskId, RunError> {
        lp.ctrl
            .task(name)
            .ok_or_else(|| RunError::invalid("controller", format!("no task {name}")))
    };
    let (head_id, lh_id, rh_id) = (id("head")?, id("l_hand")?, id("r_hand")?);
    // Targets in the world: where the controller put them from its initial estimate.
    let mut target = |tid| {
        lp.ctrl
            .task_pose(tid, &q0)
            .map_err(|e| RunError::invalid("controller", e))
    };
    let (mut t_head, mut t_lh, mut t_rh) = (target(head_id)?, target(lh_id)?, target(rh_id)?);
    let g = &sc.gains;
    let mut integrals = [
        PoseIntegral::new(&mut lp.ctrl, head_id, &q0, g.i_head, g.i_head_limit)?,
        PoseIntegral::new(&mut lp.ctrl, lh_id, &q0, g.i_hand, g.i_hand_limit)?,
        PoseIntegral::new(&mut lp.ctrl, rh_id, &q0, g.i_hand, g.i_hand_limit)?,
    ];
    // build_loop keeps the default rates: GID every `gid_every` board periods.
    let rates = LoopSettings::default();
    let (gid_every, gid_dt) = (rates.gid_every, rates.gid_every as f64 * rates.board_dt);
    let mut q_est = q0.clone();
    let pm = lp.plant.model();
    let frame = |n: &str| {
        pm.frame_id(n)
            .ok_or_else(|| RunError::invalid("robot", format!("no frame {n}")))
    };
    let f_rwrist = frame("r_hand")?;
    let (f_head, f_lh, f_rh, f_base) = (
        frame("head")?,
        frame("l_palm")?,
        frame("r_palm")?,
        frame("base_link")?,
    );

    let headers = [
        "t [s]",
        "base_x [m]",
        "base_y [m]",
        "base_yaw [rad]",
        "odom_x [m]",
        "odom_y [m]",
        "odom_yaw [rad]",
        "l_hand_err [m]",
        "l_hand_rot_err [deg]",
        "r_hand_err [m]",
        "r_hand_rot_err [deg]",
        "head_err [m]",
        "head_rot_err [deg]",
        "r_hand_pull_disp [m]",
        "kinetic_energy [J]",
        "push_force [N]",
        "twist_torque [N m]",
        "pull_force [N]",
        "tau_waist [N m]",
        "tau_l_shoulder_pitch [N m]",
        "tau_r_shoulder_pitch [N m]",
        "tau_l_wheel [N m]",
        "tau_r_wheel [N m]",
        "base_pitch [rad]",
        "base_z [m]",
        "head_err_est [m]",
        "head_rot_err_est [deg]",
        "head_rot_err_x [deg]",
        "head_rot_err_y [deg]",
        "head_rot_err_z [deg]",
        "neck_yaw [rad]",
        "waist_pitch [rad]",
        "tau_neck_yaw [N m]",
        "r_wrist_ft_x [N]",
        "head_err_x [m]",
        "head_err_y [m]",
        "head_err_z [m]",
        "l_hand_err_x [m]",
        "l_hand_err_y [m]",
        "l_hand_err_z [m]",
        "r_hand_err_x [m]",
        "r_hand_err_y [m]",
        "r_hand_err_z [m]",
    ];
    let mut log = Log::new(headers);
    let board_dt = 250e-6;
    let steps = (sc.duration / board_dt).round() as usize;
    let log_every = ((1.0 / sc.log_rate) / board_dt).round().max(1.0) as usize;
    log.reserve(steps / log_every + 1);
    let qi = |name: &str| {
        lp.robot
            .model
            .joint_id(name)
            .map(|j| lp.robot.model.joints[j].q_index)
    };
    let (neck_yaw, waist_q) = (qi("neck_yaw"), qi("waist_pitch"));
    let vi = |name: &str| {
        let m = &lp.robot.model;
        m.joint_id(name).map(|j| m.joints[j].v_index)
    };
    let (neck_v, waist, lsp, rsp) = (
        vi("neck_yaw"),
        vi("waist_pitch"),
        vi("l_shoulder_pitch"),
        vi("r_shoulder_pitch"),
    );
    let mut progress = Progress::new(&ctx.name, sc.duration);
    let wall = std::time::Instant::now();
    let base0 = lp.plant.frame_pose(f_base);
    // The controller's wheel-equivalent joint lives in the floor plane at the axle height: its
    // world is the plant's lowered by the base height.
    for t in [&mut t_head, &mut t_lh, &mut t_rh] {
        t.trans.z += base0.trans.z;
    }
    let mut rows: Vec<[f64; 43]> = Vec::with_capacity(steps / log_every + 1);
    let mut diverged_at = None;
    // Where the right hand was when the pull began (truth, for the log).
    let mut r_at_pull: Option<Vector3<f64>> = None;
    for k in 0..steps {
        // The integrals run with GID, on the state the loop estimated for it last period.
        if k % gid_every == 0 {
            q_est.copy_from_slice(lp.estimated_q());
            for i in &mut integrals {
                i.update(&mut lp.ctrl, &q_est, gid_dt)?;
            }
        }
        lp.tick();
        if lp.plant.has_diverged() {
            diverged_at = Some(lp.time());
            break;
        }
        if r_at_pull.is_none() && lp.time() >= sc.pull.start {
            r_at_pull = Some(lp.plant.frame_pose(f_rh).trans);
        }
        if k % log_every == 0 || k + 1 == steps {
            let t = lp.time();
            let base = lp.plant.frame_pose(f_base);
            let (eh, rh_) = pose_error(&lp.plant.frame_pose(f_head), &t_head);
            let (el, rl) = pose_error(&lp.plant.frame_pose(f_lh), &t_lh);
            let rpose = lp.plant.frame_pose(f_rh);
            // Position errors by world axis (truth), for the plots' readers.
            let dh = lp.plant.frame_pose(f_head).trans - t_head.trans;
            let dl = lp.plant.frame_pose(f_lh).trans - t_lh.trans;
            let dr = rpose.trans - t_rh.trans;
            let (er, rr) = pose_error(&rpose, &t_rh);
            let ke = lp.plant.kinetic_energy();
            // What the plant applied for push, twist and pull (in the order added).
            let applied: [(Vector3<f64>, Vector3<f64>); 3] = std::array::from_fn(|k| {
                lp.plant
                    .interaction_wrench(k)
                    .unwrap_or((Vector3::zeros(), Vector3::zeros()))
            });
            // The evaluation-only wrist sensor (paper V-B), in world axes.
            let wrist_x =
                (lp.plant.frame_pose(f_rwrist).rot * lp.plant.force_sensor(f_rwrist).lin).x;
            let qe = lp.estimated_q().to_vec();
            let mut hp = lp.ctrl.task_pose(head_id, &qe).unwrap_or(Se3::identity());
            hp.trans.z += base0.trans.z;
            let est_head = pose_error(&hp, &t_head);
            let true_head = lp.plant.frame_pose(f_head);
            let head_axis =
                gid_control::log3(&(true_head.rot * t_head.rot.transpose())).map(f64::to_degrees);
            let q = lp.estimated_q();
            let tau = lp.gid_torques();
            let pick = |i: Option<usize>| i.map_or(f64::NAN, |i| tau[i]);
            let w = lp.wheel_torques();
            let row = [
                t,
                base.trans.x,
                base.trans.y,
                yaw(&base.rot),
                q[0],
                q[1],
                q[2],
                el,
                rl,
                er,
                rr,
                eh,
                rh_,
                r_at_pull.map_or(0.0, |p0| (rpose.trans - p0).norm()),
                ke,
                applied[0].0.x,
                applied[1].1.z,
                applied[2].0.x,
                pick(waist),
                pick(lsp),
                pick(rsp),
                w[0],
                w[1],
                (-base.rot[(2, 0)]).asin(),
                base.trans.z,
                est_head.0,
                est_head.1,
                head_axis.x,
                head_axis.y,
                head_axis.z,
                neck_yaw.map_or(f64::NAN, |i| qe[i]),
                waist_q.map_or(f64::NAN, |i| qe[i]),
                pick(neck_v),
                wrist_x,
                dh.x,
                dh.y,
                dh.z,
                dl.x,
                dl.y,
                dl.z,
                dr.x,
                dr.y,
                dr.z,
            ];
            log.push(&row)?;
            rows.push(row);
        }
        if k % 400 == 0 {
            progress.advance(400.0 * board_dt);
        }
    }
    progress.finish();
    let wall_s = wall.elapsed().as_secs_f64();
    let rtf = sc.duration / wall_s;

    // Evaluation over time windows of the log.
    let col = |c: usize| rows.iter().map(move |r| (r[0], r[c]));
    let max_in = |c: usize, a: f64, b: f64| window(&rows, a, b).map(|r| r[c]).fold(0.0, f64::max);
    let at = |c: usize, t0: f64| col(c).find(|(t, _)| *t >= t0).map_or(f64::NAN, |(_, v)| v);
    // Every event's travel is measured from where the body was when that event began (see
    // `excursion`): what an earlier event left behind never counts toward a later one.
    let travel = |a: f64, b: f64| excursion(&rows, a, b, &[1, 2]);
    let rotation = |a: f64, b: f64| excursion(&rows, a, b, &[3]);
    // The right hand's true displacement (its world-axis error columns move with it).
    let hand_travel = |a: f64, b: f64| excursion(&rows, a, b, &[40, 41, 42]);
    let c = &sc.checks;
    let mut checks = Vec::new();
    let mut metrics = Metrics::default();
    for (name, ev) in [("push", &sc.push), ("twist", &sc.twist), ("pull", &sc.pull)] {
        let (a, b) = (ev.start, ev.end());
        let hand_p = max_in(7, a, b).max(if name == "pull" { 0.0 } else { max_in(9, a, b) });
        let hand_r = max_in(8, a, b).max(if name == "pull" {
            0.0
        } else {
            max_in(10, a, b)
        });
        metrics.set(&format!("{name}_base_travel_m"), travel(a, b));
        metrics.set(
            &format!("{name}_base_rotation_deg"),
            rotation(a, b).to_degrees(),
        );
        metrics.set(&format!("{name}_hand_position_error_max_m"), hand_p);
        metrics.set(&format!("{name}_hand_orientation_error_max_deg"), hand_r);
        checks.push(Check::at_most(
            format!("{name}_head_position_error_max_m"),
            max_in(11, a, b),
            c.head_position,
        ));
        checks.push(Check::at_most(
            format!("{name}_head_orientation_error_max_deg"),
            max_in(12, a, b),
            c.head_orientation_deg,
        ));
        if name == "pull" {
            checks.push(Check::at_most(
                "pull_left_hand_position_error_max_m",
                hand_p,
                c.hand_position,
            ));
            checks.push(Check::at_least(
                "pull_right_hand_travel_m",
                hand_travel(a, b),
                c.pull_hand_travel,
            ));
            checks.push(Check::at_least(
                "pull_base_travel_m",
                travel(a, b),
                c.pull_base_travel,
            ));
        } else {
            checks.push(Check::at_most(
                format!("{name}_hand_position_error_max_m"),
                hand_p,
                c.hand_position,
            ));
            checks.push(Check::at_most(
                format!("{name}_hand_orientation_error_max_deg"),
                hand_r,
                c.hand_orientation_deg,
            ));
        }
        if name == "push" {
            checks.push(Check::at_least(
                "push_base_travel_m",
                travel(a, b),
                c.push_base_travel,
            ));
        }
        if name == "twist" {
            checks.push(Check::at_least(
                "twist_base_rotation_deg",
                rotation(a, b).to_degrees(),
                c.twist_base_rotation_deg,
            ));
        }
        let back = b + c.return_time;
        let ret = at(7, back).max(at(9, back));
        checks.push(Check::at_most(
            format!("{name}_hands_error_after_return_m"),
            ret,
            c.return_position,
        ));
        let peak = max_in(14, b, back);
        let late = at(14, back);
        let ratio = if peak > 1e-6 { late / peak } else { 0.0 };
        metrics.set(&format!("{name}_kinetic_energy_peak_after_release_j"), peak);
        checks.push(Check::at_most(
            format!("{name}_kinetic_energy_ratio_after_return"),
            ratio,
            c.settle_energy_ratio,
        ));
    }
    checks.push(Check::at_least("real_time_factor", rtf, c.real_time_factor));
    // A run whose state went non-finite fails here, whatever the windows above saw.
    checks.push(Check::at_most(
        "simulation_diverged_at_s",
        diverged_at.unwrap_or(0.0),
        0.0,
    ));
    metrics.set("gid_cycles", lp.gid_cycles as f64);
    metrics.set("gid_safe_cycles", lp.gid_safe as f64);
    metrics.set(
        "gid_mean_us",
        1e6 * lp.gid_wall / lp.gid_cycles.max(1) as f64,
    );
    metrics.set("iju_saturated_periods", lp.iju_saturations as f64);
    let names = lp
        .plant
        .drive_names()
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>();
    let sat: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(&lp.drive_saturations)
        .filter(|(_, &n)| n > 0)
        .map(|(name, &n)| (name.clone(), serde_json::Value::from(n)))
        .collect();
    metrics.set_value(
        "iju_saturated_periods_by_joint",
        serde_json::Value::Object(sat),
    );
    let faults: serde_json::Map<String, serde_json::Value> = lp
        .iju_faults()
        .into_iter()
        .map(|(n, f)| (n, serde_json::Value::from(format!("{f:?}"))))
        .collect();
    checks.push(Check::at_most("iju_faults", faults.len() as f64, 0.0));
    metrics.set_value("iju_faults_by_joint", serde_json::Value::Object(faults));
    metrics.set("contact_failures", lp.plant.contact_failures() as f64);
    metrics.set("closed_loop_real_time_factor", rtf);

    let series = |c: usize, label: &str| Series::solid(label, col(c).collect());
    let plots = vec![
        Plot {
            file: "task_errors.png".into(),
            title: "Hands and head: position error from their world targets".into(),
            x_label: "t [s]".into(),
            y_label: "error [m]".into(),
            series: vec![
                series(7, "left hand"),
                series(9, "right hand"),
                series(11, "head"),
            ],
            y_range: None,
            legend: Legend::UpperLeft,
        },
        Plot {
            file: "base_motion.png".into(),
            title: "Base: true motion and odometry".into(),
            x_label: "t [s]".into(),
            y_label: "x, y [m]; yaw [rad]".into(),
            series: vec![
                series(1, "x"),
                series(2, "y"),
                series(3, "yaw"),
                Series::dashed("odometry x", col(4).collect()),
                Series::dashed("odometry yaw", col(6).collect()),
            ],
            y_range: None,
            legend: Legend::UpperLeft,
        },
        Plot {
            file: "joint_torques.png".into(),
            title: "GID torques".into(),
            x_label: "t [s]".into(),
            y_label: "torque [N m]".into(),
            series: vec![
                series(18, "waist pitch"),
                series(19, "left shoulder pitch"),
                series(20, "right shoulder pitch"),
                series(21, "left wheel"),
                series(22, "right wheel"),
            ],
            y_range: None,
            legend: Legend::UpperLeft,
        },
        Plot {
            file: "interaction_forces.png".into(),
            title: "Human interaction".into(),
            x_label: "t [s]".into(),
            y_label: "force [N]; torque [N m]".into(),
            series: vec![
                series(15, "push on base (x)"),
                series(16, "twist of base (z)"),
                series(17, "pull on right hand (x)"),
                Series::dashed("right wrist F/T sensor (x, world)", col(33).collect()),
            ],
            y_range: None,
            legend: Legend::UpperRight,
        },
    ];
    Ok(Outcome {
        metrics,
        checks,
        log,
        plots,
        simulated_s: sc.duration,
    })
}

#[cfg(test)]
mod tests {
    use super::{defaults, excursion, scenario, tasks, InteractionScenario};

    #[test]
    fn an_axis_held_both_by_the_pair_and_by_each_hand_is_refused_by_name() {
        let sc: InteractionScenario = scenario::from_table(&defaults()).unwrap();
        assert!(tasks(&sc.gains).is_ok());
        let mut g = sc.gains.clone();
        g.hand_rows = vec![0, 1, 2, 3, 4, 5];
        g.pair_axes = vec![0];
        let err = tasks(&g).unwrap_err().to_string();
        assert!(
            err.contains("pair_axes") && err.contains("hand_rows") && err.contains("row 3"),
            "{err}"
        );
        g.hand_rows = vec![0, 1, 2];
        g.pair_axes = vec![3];
        let err = tasks(&g).unwrap_err().to_string();
        assert!(err.contains("pair_axes: row 3"), "{err}");
        // A gain on a row nobody holds is refused, by row and task.
        g.hand_rows = vec![0, 1, 2, 4, 5];
        g.pair_axes = vec![];
        let err = tasks(&g).unwrap_err().to_string();
        assert!(err.contains("row 0 of hands_relative"), "{err}");
        let mut h = sc.gains.clone();
        h.i_head[4] = 1.0;
        let err = tasks(&h).unwrap_err().to_string();
        assert!(
            err.contains("row 4 of head") && err.contains("head_rows"),
            "{err}"
        );
        // Without pair axes there are no pair tasks; with them, two.
        g.k_hands_relative = [0.0; 3];
        g.d_hands_relative = [0.0; 3];
        g.k_hands_mean = [0.0; 3];
        g.d_hands_mean = [0.0; 3];
        let n0 = tasks(&g).unwrap().len();
        g.pair_axes = vec![0];
        assert_eq!(tasks(&g).unwrap().len(), n0 + 2);
    }

    #[test]
    fn an_excursion_counts_from_where_the_window_starts_not_from_the_origin() {
        // A point left 2 cm out by an earlier event, moved 1 cm further and brought back past
        // its start during the window [1, 3]: 1 cm out, then 1.5 cm the other way.
        let rows = [
            [0.0, 0.0, 0.0],
            [0.5, 0.02, 0.0],
            [1.0, 0.02, 0.0],
            [2.0, 0.03, 0.0],
            [3.0, 0.005, 0.0],
            [4.0, 0.0, 0.08],
        ];
        assert!((excursion(&rows, 1.0, 3.0, &[1]) - 0.015).abs() < 1e-15);
        assert!((excursion(&rows, 1.0, 2.5, &[1]) - 0.01).abs() < 1e-15);
        // Distances combine the columns; only rows inside the window count.
        assert!(
            (excursion(&rows, 3.0, 4.0, &[1, 2]) - (0.005f64.powi(2) + 0.08f64.powi(2)).sqrt())
                .abs()
                < 1e-15
        );
        assert_eq!(excursion(&rows, 1.0, 1.0, &[1]), 0.0);
        assert!(excursion(&rows, 5.0, 6.0, &[1]).is_nan());
    }
}
