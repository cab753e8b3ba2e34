//! [`ClosedLoop`]: the plant underneath and, on top of it, what a real robot runs: per joint an
//! Idealized Joint Unit or a plain current drive at the board rate, state estimation from the
//! encoders and the wheel odometry (or, for a free base, the IMU and the leg kinematics), and
//! GID at its own rate.
//!
//! Only [`Sensors`] readings go up and only torque commands go down: nothing on the controller
//! side reads the plant's state. The plant's truth is offered separately ([`ClosedLoop::plant`])
//! for evaluation, as a motion-capture system would give it.

use std::time::Instant;

use gid_control::{Controller, Output};
use gid_iju::{Iju, Params as IjuParams};
use gid_rbd::{JointKind, Se3};
use gid_robot::RobotFile;
use gid_sim::plant::{Interaction, PlantSettings, RobotPlant, Sensors};
use nalgebra::Vector3;

use crate::base_estimate::{is_free, BaseEstimate};
use crate::boards::{friction_feedforward, Board, Odometry};
use crate::LoopError;

/// Options of the loop that are not the robot's (those are in its robot file).
#[derive(Clone, Debug)]
pub struct LoopSettings {
    /// Whether the IJUs' disturbance observers run (off: the same eq. 11 reference, uncorrected).
    pub observer: bool,
    /// Fraction of the catalogue friction (`[actuators.*] coulomb_friction`, `viscous_friction`)
    /// that the boards of the drives without an IJU add to their torque command along the
    /// joint's estimated velocity. 0 turns it off. An IJU needs none: its disturbance observer
    /// cancels friction whatever its value.
    pub friction_compensation: f64,
    /// Joint speed over which that compensation blends in, `tanh(ω̂ / ω_s)` [rad/s]: it keeps
    /// encoder quantisation at rest from toggling the compensation's sign.
    pub friction_compensation_speed: f64,
    /// The joints whose angle and velocity the controller gets from the link side: the motor
    /// encoder's angle less the wind-up of the gear and sensor compliance, `θ − τ_s/k`, with
    /// `τ_s` the joint torque sensor's reading and `k` the class's catalogue `stiffness`
    /// (each must have a torque sensor); the others get the encoder's angle. The encoder sits
    /// on the motor: its angle moves with the rotor on that compliance, a motion the
    /// controller's rigid model does not have. Where the links are held (both feet on the
    /// floor close the legs into a chain), the wind-up is all the encoders see, and the
    /// controller's task feedback, read through the leg kinematics of the base estimate,
    /// acts on it as on a motion of the whole body (see `scenarios/humanoid-stand.toml`).
    pub link_side_joints: Vec<String>,
    /// A friction observer on drives without a torque sensor (none by default).
    pub friction_observer: Option<FrictionObserverSettings>,
    /// The plant.
    pub plant: PlantSettings,
}

/// The friction observer of drives without a torque sensor (`gid_loop`'s
/// `friction_observer` module doc): each control period it takes the model's residual at
/// `joints`, less the share of the forces a person puts on `hands` (estimated from the arms'
/// torque-sensed joints), as their friction and cancels it on their next command.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionObserverSettings {
    /// The observed joints: 1-DOF drives without an IJU.
    pub joints: Vec<String>,
    /// The frames (links) where people may push or pull, at the end of chains of IJUs.
    pub hands: Vec<String>,
    /// The residual's low-pass bandwidth [rad/s], finite, above 0 and below the control rate's
    /// Nyquist frequency `π / Δt`.
    pub bandwidth: f64,
    /// The largest compensation on each joint [N·m], finite and non-negative.
    pub limit: f64,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            observer: true,
            friction_compensation: 0.0,
            friction_compensation_speed: 0.05,
            friction_observer: None,
            link_side_joints: Vec::new(),
            plant: PlantSettings::default(),
        }
    }
}

/// Counters of a run.
#[derive(Clone, Debug, Default)]
pub struct LoopStats {
    /// Wall time spent in GID [s].
    pub gid_wall: f64,
    /// GID cycles run.
    pub gid_cycles: u64,
    /// GID cycles that returned a safe output or an error.
    pub gid_safe: u64,
    /// Board periods in which some IJU saturated its torque.
    pub iju_saturations: u64,
    /// Per drive, the periods in which its IJU saturated.
    pub drive_saturations: Vec<u64>,
}

/// The whole robot in closed loop.
pub struct ClosedLoop {
    plant: RobotPlant,
    ctrl: Controller,
    settings: LoopSettings,
    boards: Vec<Board>,
    odometry: Option<Odometry>,
    /// A free base's estimate (IMU, leg kinematics).
    base: Option<BaseEstimate>,
    /// Filter coefficients per board period: joints, wheels.
    alpha: [f64; 2],
    board_dt: f64,
    gid_every: u64,
    plant_steps: usize,
    q: Vec<f64>,
    v: Vec<f64>,
    tau_gid: Vec<f64>,
    wheel_tau: [f64; 2],
    commands: Vec<f64>,
    ticks: u64,
    interactions: Vec<String>,
    to_world: Se3,
    stats: LoopStats,
    /// The friction observer of the drives without a torque sensor, and the torques applied
    /// over the last control period (its input).
    friction_observer: Option<crate::friction_observer::FrictionObserver>,
    tau_applied: Vec<f64>,
    /// Whether an IJU saturated in a board period since the last GID cycle: its link torque
    /// was not its command, so the arms' residuals do not show the hands' forces alone.
    iju_saturated_since_gid: bool,
}

impl ClosedLoop {
    /// Builds plant, boards and estimator for `robot`, starting at the controller configuration
    /// `q0` (the plant at the same joint values, its base at the origin; a free base on its
    /// soles, the estimate's stance frames standing where `q0` puts them, so give `q0` on the
    /// floor with [`crate::stand_on_floor`]), with the controller
    /// `ctrl` (built on `robot.controller_model()`; its targets are the caller's).
    pub fn new(
        robot: &RobotFile,
        ctrl: Controller,
        q0: &[f64],
        settings: LoopSettings,
    ) -> Result<ClosedLoop, LoopError> {
        let fc = settings.friction_compensation;
        if !(fc.is_finite() && fc >= 0.0) {
            return Err(LoopError::invalid(
                "friction_compensation",
                format!("{fc} must be a finite fraction >= 0"),
            ));
        }
        let fs = settings.friction_compensation_speed;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(LoopError::invalid(
                "friction_compensation_speed",
                format!("{fs} rad/s must be finite and > 0"),
            ));
        }
        let cm = ctrl.model();
        if q0.len() != cm.nq || q0.iter().any(|x| !x.is_finite()) {
            return Err(LoopError::invalid(
                "initial posture",
                format!("{} values for nq = {}, all finite", q0.len(), cm.nq),
            ));
        }
        // The plant starts at the same posture (1-DOF joints by name), base at the origin.
        let initial: Vec<(String, f64)> = cm
            .joints
            .iter()
            .skip(1)
            .filter(|j| {
                matches!(
                    j.kind,
                    JointKind::Revolute { .. } | JointKind::Prismatic { .. }
                )
            })
            .map(|j| (j.name.clone(), q0[j.q_index]))
            .collect();
        if let Some(j) = settings
            .link_side_joints
            .iter()
            .find(|j| !robot.joints.contains_key(j.as_str()))
        {
            return Err(LoopError::invalid(
                "link_side_joints",
                format!("'{j}' is not a joint of {}", robot.path.display()),
            ));
        }
        let plant = RobotPlant::new(robot, settings.plant.clone(), &initial)
            .map_err(|e| LoopError::invalid("plant", e))?;
        let board_dt = robot.rates.board_dt();
        let steps = board_dt / plant.dt();
        if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
            return Err(LoopError::invalid(
                "plant.dt",
                format!(
                    "{} s must divide the board period {} s ([rates] board_hz of {})",
                    plant.dt(),
                    board_dt,
                    robot.path.display()
                ),
            ));
        }
        let s = &robot.iju;
        let wheels = robot.wheels();
        let mut boards = Vec::new();
        let mut wheel_drives = [usize::MAX; 2];
        for (k, name) in plant.drive_names().iter().enumerate() {
            let entry = robot.joints.get(*name).ok_or_else(|| {
                LoopError::invalid("robot", format!("joint '{name}' has no entry"))
            })?;
            let class = &robot.actuators[&entry.actuator];
            let counts_per_rev = class.encoder_counts as f64 * class.gear_ratio;
            let ctrl_joint = cm.joint_id(name);
            if let Some(w) = wheels {
                if *name == w.left_joint {
                    wheel_drives[0] = k;
                } else if *name == w.right_joint {
                    wheel_drives[1] = k;
                }
            }
            if ctrl_joint.is_none() && !wheel_drives.contains(&k) {
                return Err(LoopError::invalid(
                    "controller",
                    format!("the controller's model has no joint '{name}', which the plant drives"),
                ));
            }
            let iju = if entry.iju {
                let p = IjuParams {
                    dt: board_dt,
                    inertia: entry.inertia.unwrap_or(0.0),
                    viscosity: entry.viscosity.unwrap_or(0.0),
                    nominal_inertia: s.nominal_inertia_ratio
                        * class.rotor_inertia
                        * class.gear_ratio
                        * class.gear_ratio,
                    observer_cutoff: s.dob_cutoff,
                    velocity_filter_cutoff: s.velocity_filter_cutoff,
                    encoder_counts_per_rev: counts_per_rev.round() as u32,
                    torque_limit: class.max_effort,
                    velocity_limit: class.max_velocity,
                    velocity_limit_gain: s.velocity_limit_gain,
                    overspeed_trip: s.overspeed_ratio * class.max_velocity,
                    torque_sensor_range: s.sensor_range_ratio * class.max_effort,
                    stuck_torque: s.stuck_torque_ratio * class.max_effort,
                    stuck_time: s.stuck_time,
                    safe_damping: s.safe_damping_ratio * class.max_effort,
                };
                let mut u =
                    Iju::new(p).map_err(|e| LoopError::invalid(format!("IJU of {name}"), e))?;
                if !settings.observer {
                    u.set_mode(gid_iju::Mode::ObserverOff);
                }
                Some(u)
            } else {
                None
            };
            let comp = if iju.is_some() { 0.0 } else { fc };
            boards.push(Board {
                friction: [comp * class.coulomb_friction, comp * class.viscous_friction],
                iju,
                ctrl_v: ctrl_joint.map(|j| cm.joints[j].v_index),
                ctrl_q: ctrl_joint.map(|j| cm.joints[j].q_index),
                rad_per_count: std::f64::consts::TAU / counts_per_rev,
                compliance: if settings.link_side_joints.iter().any(|j| j == name) {
                    if !class.torque_sensor {
                        return Err(LoopError::invalid(
                            "link_side_joints",
                            format!(
                                "joint '{name}' has no torque sensor (class '{}'): its wind-up cannot be measured",
                                entry.actuator
                            ),
                        ));
                    }
                    1.0 / class.stiffness
                } else {
                    0.0
                },
                prev_angle: 0.0,
                prev_counts: 0,
                increment: 0.0,
                velocity: 0.0,
            });
        }
        let (odometry, to_world) = match wheels {
            Some(w) => {
                if wheel_drives.contains(&usize::MAX) {
                    return Err(LoopError::invalid(
                        "robot",
                        "the wheel joints have no drives",
                    ));
                }
                let root = cm
                    .joint_id("root_joint")
                    .filter(|&j| matches!(cm.joints[j].kind, JointKind::Planar));
                let Some(root) = root else {
                    return Err(LoopError::invalid(
                        "controller",
                        "a wheeled robot's controller model needs the wheel-equivalent root_joint (eq. 8)",
                    ));
                };
                let iq = cm.joints[root].q_index;
                (
                    Some(Odometry {
                        radius: w.radius,
                        half_track: w.half_track,
                        drives: wheel_drives,
                        x: q0[iq],
                        y: q0[iq + 1],
                        theta: q0[iq + 2],
                        v: 0.0,
                        w: 0.0,
                    }),
                    // The wheel-equivalent joint lives in the floor plane at the axle height.
                    Se3::from_translation(Vector3::new(0.0, 0.0, w.radius)),
                )
            }
            None => (None, Se3::identity()),
        };
        let base = if is_free(cm) {
            Some(BaseEstimate::new(robot, cm, q0)?)
        } else if cm.joints.iter().any(|j| matches!(j.kind, JointKind::Free)) {
            return Err(LoopError::invalid(
                "robot",
                "a free joint below the root has no estimate from the sensors",
            ));
        } else {
            None
        };
        let nd = boards.len();
        let rates = robot.rates;
        let control_dt = board_dt * rates.boards_per_cycle() as f64;
        let friction_observer = match &settings.friction_observer {
            None => None,
            Some(fo) => Some(friction_observer(
                cm,
                &boards,
                fo,
                settings.observer,
                control_dt,
            )?),
        };
        let mut lp = ClosedLoop {
            alpha: [
                (-robot.estimator.velocity_cutoff * board_dt).exp(),
                (-robot.estimator.wheel_velocity_cutoff * board_dt).exp(),
            ],
            plant,
            settings,
            boards,
            odometry,
            base,
            board_dt,
            gid_every: rates.boards_per_cycle() as u64,
            plant_steps: steps.round() as usize,
            q: q0.to_vec(),
            v: vec![0.0; cm.nv],
            tau_gid: vec![0.0; cm.nv],
            wheel_tau: [0.0; 2],
            commands: vec![0.0; nd],
            ticks: 0,
            interactions: Vec::new(),
            to_world,
            stats: LoopStats {
                drive_saturations: vec![0; nd],
                ..LoopStats::default()
            },
            friction_observer,
            tau_applied: vec![0.0; cm.nv],
            iju_saturated_since_gid: false,
            ctrl,
        };
        let sensors = lp.plant.sensors();
        for (k, b) in lp.boards.iter_mut().enumerate() {
            let c = sensors.encoder_counts[k];
            b.prev_counts = c;
            b.prev_angle = b.link_angle(c, sensors.joint_torque[k]);
        }
        // Start from the holding torques the plant was preloaded with.
        let hold: Vec<f64> = lp.plant.drive_torques().collect();
        lp.commands.copy_from_slice(&hold);
        Ok(lp)
    }

    /// The controller's estimate of its configuration (encoders, and the wheel odometry or a
    /// free base's IMU and leg kinematics).
    pub fn estimated_q(&self) -> &[f64] {
        &self.q
    }

    /// The controller's estimate of its velocity.
    pub fn estimated_v(&self) -> &[f64] {
        &self.v
    }

    /// What the sensors read at the end of the last board period.
    pub fn sensors(&self) -> &Sensors {
        self.plant.sensors()
    }

    /// The plant: its truth, for evaluation only (the controller never reads it).
    pub fn plant(&mut self) -> &mut RobotPlant {
        &mut self.plant
    }

    /// The controller (targets, gains, tasks on and off, its report).
    pub fn controller(&mut self) -> &mut Controller {
        &mut self.ctrl
    }

    /// The controller's last output and report.
    pub fn report(&self) -> &Output {
        self.ctrl.output()
    }

    /// Counters of the run so far.
    pub fn stats(&self) -> &LoopStats {
        &self.stats
    }

    /// The controller's world in the plant's: a pose the controller computes, e.g. a task
    /// target, is `to_world ∘ pose` in the plant's world. A wheeled base's controller lives in
    /// the floor plane at the axle height.
    pub fn controller_to_world(&self) -> Se3 {
        self.to_world
    }

    /// Board period [s].
    pub fn board_dt(&self) -> f64 {
        self.board_dt
    }

    /// GID period [s].
    pub fn control_dt(&self) -> f64 {
        self.board_dt * self.gid_every as f64
    }

    /// The latched fault of each drive's IJU, by drive name (drives without an IJU or without
    /// a fault are left out).
    pub fn iju_faults(&self) -> Vec<(String, gid_iju::Fault)> {
        let names = self.plant.drive_names();
        self.boards
            .iter()
            .zip(names)
            .filter_map(|(b, n)| {
                b.iju
                    .as_ref()
                    .and_then(|u| u.fault())
                    .map(|f| (n.to_string(), f))
            })
            .collect()
    }

    /// Last GID joint torques (controller order), with the friction observer's compensation
    /// when one runs.
    pub fn gid_torques(&self) -> &[f64] {
        &self.tau_gid
    }

    /// Last wheel torques of eq. 9 [left, right] (zero without wheels).
    pub fn wheel_torques(&self) -> [f64; 2] {
        self.wheel_tau
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// Adds a scripted interaction under `name` (unique).
    pub fn add_interaction(&mut self, name: &str, i: &Interaction) -> Result<(), LoopError> {
        if self.interactions.iter().any(|n| n == name) {
            return Err(LoopError::invalid(
                name,
                "an interaction of that name exists already",
            ));
        }
        self.plant
            .add_interaction(i)
            .map_err(|e| LoopError::invalid(name, e))?;
        self.interactions.push(name.to_string());
        Ok(())
    }

    /// Removes the interaction `name`; `false` if there is none.
    pub fn remove_interaction(&mut self, name: &str) -> bool {
        match self.interactions.iter().position(|n| n == name) {
            Some(k) => {
                self.interactions.remove(k);
                self.plant.remove_interaction(k)
            }
            None => false,
        }
    }

    /// The force and moment [N, N·m] (world axes, the moment about the point) that interaction
    /// `name` applied in the last step: truth, for evaluation.
    pub fn interaction_wrench(&self, name: &str) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let k = self.interactions.iter().position(|n| n == name)?;
        self.plant.interaction_wrench(k)
    }

    /// One board period: estimate, GID when due, boards, plant.
    pub fn tick(&mut self) {
        self.tick_with(|_, _, _, _| {});
    }

    /// [`tick`](Self::tick) with a controller-side supervisor: when GID is due, `supervise`
    /// gets the controller, the estimated `q` and `v` and the time, and may change targets,
    /// gains and force objectives before the cycle (a task sequencer or an object's GID, as on
    /// the real robot's control PC). It sees the estimate only, never the plant.
    pub fn tick_with<F: FnMut(&mut Controller, &[f64], &[f64], f64)>(&mut self, mut supervise: F) {
        self.estimate();
        if self.ticks.is_multiple_of(self.gid_every) {
            let t0 = Instant::now();
            supervise(&mut self.ctrl, &self.q, &self.v, self.plant.time());
            let ok = match self.ctrl.compute(&self.q, &self.v) {
                Ok(out) => matches!(out.report.status, gid_control::Status::Ok),
                Err(_) => false,
            };
            let out = self.ctrl.output();
            self.tau_gid.copy_from_slice(out.tau.as_slice());
            self.wheel_tau = out.wheel_torques.unwrap_or([0.0; 2]);
            if !ok {
                self.stats.gid_safe += 1;
            }
            self.stats.gid_wall += t0.elapsed().as_secs_f64();
            self.stats.gid_cycles += 1;
            // After the timing: the observer is the control PC's, not GID's. On a safe output
            // it restarts and adds nothing (the safe output is GID's alone).
            let hold = std::mem::take(&mut self.iju_saturated_since_gid);
            if let Some(fo) = &mut self.friction_observer {
                if ok {
                    fo.update(
                        self.ctrl.model(),
                        self.ctrl.data(),
                        &self.q,
                        &self.v,
                        &self.tau_applied,
                        hold,
                    );
                    fo.apply(&mut self.tau_gid);
                } else {
                    fo.reset();
                }
                self.tau_applied.copy_from_slice(&self.tau_gid);
            }
        }
        self.boards_step();
        self.plant.set_commands(&self.commands);
        for _ in 0..self.plant_steps {
            self.plant.step();
        }
        self.ticks += 1;
    }

    /// Whether this coming tick runs GID.
    pub fn gid_due(&self) -> bool {
        self.ticks.is_multiple_of(self.gid_every)
    }

    fn estimate(&mut self) {
        let dt = self.board_dt;
        let [a_joint, a_wheel] = self.alpha;
        let sensors: &Sensors = self.plant.sensors();
        for (k, b) in self.boards.iter_mut().enumerate() {
            let a = if b.ctrl_v.is_some() { a_joint } else { a_wheel };
            let c = sensors.encoder_counts[k];
            let delta = c.wrapping_sub(b.prev_counts) as f64;
            b.prev_counts = c;
            b.increment = delta * b.rad_per_count;
            // The encoders are absolute after homing: counts × angle per count (less the
            // wind-up with `link_side_joints`).
            let angle = b.link_angle(c, sensors.joint_torque[k]);
            let step = if b.compliance > 0.0 {
                angle - b.prev_angle
            } else {
                b.increment
            };
            b.prev_angle = angle;
            b.velocity = a * b.velocity + (1.0 - a) * step / dt;
            if let (Some(iq), Some(iv)) = (b.ctrl_q, b.ctrl_v) {
                self.q[iq] = angle;
                self.v[iv] = b.velocity;
            }
        }
        if let Some(o) = &mut self.odometry {
            o.advance(&self.boards[o.drives[0]], &self.boards[o.drives[1]]);
            self.q[0] = o.x;
            self.q[1] = o.y;
            self.q[2] = o.theta;
            self.v[0] = o.w;
            self.v[1] = o.v;
        }
        if let Some(b) = &mut self.base {
            b.update(sensors.imu.as_ref(), &mut self.q, &mut self.v);
        }
    }

    fn boards_step(&mut self) {
        let sensors = self.plant.sensors();
        let mut saturated = false;
        let wheels = self.odometry.as_ref().map(|o| o.drives);
        for (k, b) in self.boards.iter_mut().enumerate() {
            let tau_a = match (b.ctrl_v, wheels) {
                (Some(iv), _) => self.tau_gid[iv],
                (None, Some([l, _])) if k == l => self.wheel_tau[0],
                (None, Some(_)) => self.wheel_tau[1],
                (None, None) => 0.0,
            };
            self.commands[k] = match &mut b.iju {
                Some(u) => {
                    let out = u.step(&gid_iju::Input {
                        tau_a,
                        encoder_counts: sensors.encoder_counts[k],
                        joint_torque: sensors.joint_torque[k],
                    });
                    saturated |= out.saturated;
                    if out.saturated {
                        self.stats.drive_saturations[k] += 1;
                    }
                    out.torque
                }
                None => {
                    tau_a
                        + friction_feedforward(
                            b.friction,
                            b.velocity,
                            self.settings.friction_compensation_speed,
                        )
                }
            };
        }
        if saturated {
            self.stats.iju_saturations += 1;
            self.iju_saturated_since_gid = true;
        }
    }
}

/// The friction observer of `fo` on the controller model `cm`, its joints and hands checked.
fn friction_observer(
    cm: &gid_rbd::Model,
    boards: &[Board],
    fo: &FrictionObserverSettings,
    observer: bool,
    control_dt: f64,
) -> Result<crate::friction_observer::FrictionObserver, LoopError> {
    let bad = |what: String| LoopError::invalid("friction_observer", what);
    let nyquist = std::f64::consts::PI / control_dt;
    if !(fo.bandwidth.is_finite() && fo.bandwidth > 0.0 && fo.bandwidth < nyquist) {
        return Err(bad(format!(
            "bandwidth {} rad/s must be finite, above 0 and below the control rate's \
             Nyquist frequency {nyquist:.0} rad/s",
            fo.bandwidth
        )));
    }
    if !(fo.limit.is_finite() && fo.limit >= 0.0) {
        return Err(bad(format!(
            "limit {} N m must be finite and non-negative",
            fo.limit
        )));
    }
    if fo.joints.is_empty() {
        return Err(bad("names no joints".into()));
    }
    for (what, names) in [("joint", &fo.joints), ("frame", &fo.hands)] {
        if let Some(n) = names
            .iter()
            .find(|n| names.iter().filter(|m| m == n).count() > 1)
        {
            return Err(bad(format!("{what} '{n}' is named twice")));
        }
    }
    if !fo.hands.is_empty() && !observer {
        return Err(bad(
            "hands need the IJUs' observers (`observer = true`): without them the arms' own \
             friction would be read as forces on the hands"
                .into(),
        ));
    }
    // The controller DOFs whose board runs an IJU (a torque sensor on the link).
    let sensed: Vec<usize> = boards
        .iter()
        .filter(|b| b.iju.is_some())
        .filter_map(|b| b.ctrl_v)
        .collect();
    let mut joints = Vec::with_capacity(fo.joints.len());
    for name in &fo.joints {
        let j = cm
            .joint_id(name)
            .map(|j| &cm.joints[j])
            .ok_or_else(|| bad(format!("no joint '{name}' in the controller's model")))?;
        if j.nv() != 1 || !boards.iter().any(|b| b.ctrl_v == Some(j.v_index)) {
            return Err(bad(format!(
                "joint '{name}' is not a 1-DOF joint on a drive of its own"
            )));
        }
        if sensed.contains(&j.v_index) {
            return Err(bad(format!(
                "joint '{name}' is an IJU: its own disturbance observer already cancels its \
                 friction"
            )));
        }
        joints.push((j.v_index, fo.limit));
    }
    let mut hands = Vec::with_capacity(fo.hands.len());
    for name in &fo.hands {
        let id = cm
            .frame_id(name)
            .ok_or_else(|| bad(format!("no frame '{name}' in the controller's model")))?;
        let mut arm = Vec::new();
        let mut body = cm.frames[id].body;
        while body != 0 {
            let j = &cm.joints[body];
            arm.extend((j.v_index..j.v_index + j.nv()).filter(|k| sensed.contains(k)));
            body = cm.parents[body];
        }
        if arm.len() < 3 {
            return Err(bad(format!(
                "frame '{name}' has {} joints with torque sensors on its chain to the root: a \
                 force on it needs three to be seen",
                arm.len()
            )));
        }
        hands.push((id, arm));
    }
    Ok(crate::friction_observer::FrictionObserver::new(
        cm,
        joints,
        hands,
        fo.bandwidth,
        control_dt,
    ))
}
