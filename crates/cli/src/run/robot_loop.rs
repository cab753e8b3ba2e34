//! The closed loop of the whole robot: the plant (`gid-sim`) underneath, and on top of it what a
//! real robot runs: per joint an Idealized Joint Unit at 4 kHz (the major joints) or a plain
//! current-commanded motor (waist, grippers, wheels), state estimation from the encoders and the
//! wheel odometry, and GID (`gid-control`) at 1 kHz.
//!
//! Only [`Sensors`] readings go up and only torque commands go down: the controller side of this
//! module never reads the plant's state. The plant's truth is read here only by the scenario's
//! evaluation (`truth_*` methods), as a motion-capture system would.

use std::path::Path;
use std::time::Instant;

use gid_control::robot::Robot;
use gid_control::Controller;
use gid_iju::{Iju, Params as IjuParams};
use gid_sim::plant::{PlantSettings, RobotPlant, Sensors};
use gid_sim::robot::RobotFile;

use super::error::RunError;

/// Rates and options of the loop.
#[derive(Clone, Debug)]
pub struct LoopSettings {
    /// IJU / motor-board period [s] (250 µs in the paper).
    pub board_dt: f64,
    /// GID runs every this many board periods (4: 1 kHz).
    pub gid_every: usize,
    /// Disturbance observer cut-off of every IJU [rad/s].
    pub observer_cutoff: f64,
    /// Whether the IJUs' observers are on (off: the same eq. 11 reference without correction).
    pub observer: bool,
    /// Cut-off of the controller's joint-velocity estimate from the encoders [rad/s].
    pub velocity_cutoff: f64,
    /// Cut-off of the wheel-speed estimate of the odometry [rad/s]: lower than the joints', as
    /// the wheel encoders sit on the motors behind a compliant gear whose resonance must stay
    /// out of the base's velocity feedback.
    pub wheel_velocity_cutoff: f64,
    /// Fraction of the catalogue friction (`[actuators.*] coulomb_friction`, `viscous_friction`)
    /// that the boards of the drives without an IJU (wheels, waist, grippers) add to their
    /// torque command in the direction of the joint's estimated velocity. 0 turns it off. An IJU
    /// needs none: its disturbance observer cancels friction whatever its value.
    pub friction_compensation: f64,
    /// Joint speed over which that compensation blends in, `tanh(ω̂ / ω_s)` [rad/s]: it keeps
    /// encoder quantisation at rest from toggling the compensation's sign.
    pub friction_compensation_speed: f64,
    /// The plant.
    pub plant: PlantSettings,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            board_dt: 250e-6,
            gid_every: 4,
            observer_cutoff: 630.0,
            observer: true,
            velocity_cutoff: 300.0,
            wheel_velocity_cutoff: 60.0,
            friction_compensation: 0.0,
            friction_compensation_speed: 0.05,
            plant: PlantSettings::default(),
        }
    }
}

/// What sits on one drive: its IJU, or nothing (a current-commanded motor).
struct Board {
    iju: Option<Iju>,
    /// Controller velocity index of this joint, `None` for the wheels.
    ctrl_v: Option<usize>,
    /// Controller configuration index.
    ctrl_q: Option<usize>,
    /// Friction added to the command of a board without an IJU: Coulomb [N·m] and viscous
    /// [N·m·s] (the catalogue's, times `friction_compensation`; zero on an IJU board).
    friction: [f64; 2],
    /// Joint angle per encoder count.
    rad_per_count: f64,
    prev_counts: i32,
    /// Angle increment of the last period [rad].
    increment: f64,
    velocity: f64,
}

/// Controller-side odometry of the two wheels (eq. 8's joint state).
struct Odometry {
    radius: f64,
    half_track: f64,
    x: f64,
    y: f64,
    theta: f64,
    v: f64,
    w: f64,
}

/// The whole robot in closed loop.
pub struct RobotLoop {
    /// The plant (truth: evaluation only).
    pub plant: RobotPlant,
    /// GID.
    pub ctrl: Controller,
    /// The robot description the controller was built from.
    pub robot: Robot,
    settings: LoopSettings,
    boards: Vec<Board>,
    wheels: [usize; 2],
    odometry: Odometry,
    q: Vec<f64>,
    v: Vec<f64>,
    tau_gid: Vec<f64>,
    wheel_tau: [f64; 2],
    commands: Vec<f64>,
    ticks: u64,
    plant_steps: usize,
    /// Wall time spent in GID [s].
    pub gid_wall: f64,
    /// GID cycles run.
    pub gid_cycles: u64,
    /// GID cycles that returned a safe output or an error.
    pub gid_safe: u64,
    /// IJU periods in which some unit saturated its torque.
    pub iju_saturations: u64,
    /// Per drive, the periods in which its IJU saturated.
    pub drive_saturations: Vec<u64>,
}

impl RobotLoop {
    /// Builds plant, boards and estimator for the robot file `robot_toml` (which names its URDF),
    /// at the controller posture `q0` (controller order), and a controller from `make`.
    pub fn new(
        robot_toml: &Path,
        settings: LoopSettings,
        q0: &[f64],
        robot: Robot,
        ctrl: Controller,
    ) -> Result<RobotLoop, RunError> {
        let rf = RobotFile::read(robot_toml).map_err(|e| RunError::invalid("robot", e))?;
        let fc = settings.friction_compensation;
        if !(fc.is_finite() && fc >= 0.0) {
            return Err(RunError::invalid(
                "friction_compensation",
                format!("{fc} must be a finite fraction >= 0"),
            ));
        }
        let fs = settings.friction_compensation_speed;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(RunError::invalid(
                "friction_compensation_speed",
                format!("{fs} rad/s must be finite and > 0"),
            ));
        }
        let cm = &robot.model;
        if q0.len() != cm.nq {
            return Err(RunError::invalid(
                "initial posture",
                format!("{} values for nq = {}", q0.len(), cm.nq),
            ));
        }
        // The plant starts at the same posture (body joints by name), base at the origin.
        let initial: Vec<(String, f64)> = cm
            .joints
            .iter()
            .skip(2)
            .filter(|j| j.nq() == 1)
            .map(|j| (j.name.clone(), q0[j.q_index]))
            .collect();
        let plant = RobotPlant::new(robot_toml, settings.plant.clone(), &initial)
            .map_err(|e| RunError::invalid("plant", e))?;
        let steps = settings.board_dt / plant.dt();
        if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
            return Err(RunError::invalid(
                "plant.dt",
                format!(
                    "{} s must divide the board period {} s",
                    plant.dt(),
                    settings.board_dt
                ),
            ));
        }
        let mut boards = Vec::new();
        let mut wheels = [usize::MAX; 2];
        for (k, name) in plant.drive_names().iter().enumerate() {
            let entry = rf
                .joints
                .get(*name)
                .ok_or_else(|| RunError::invalid("robot", format!("joint '{name}' missing")))?;
            let class = &rf.actuators[&entry.actuator];
            let counts_per_rev = class.encoder_counts as f64 * class.gear_ratio;
            let ctrl_joint = cm.joint_id(name);
            if *name == rf.wheels.left_joint {
                wheels[0] = k;
            } else if *name == rf.wheels.right_joint {
                wheels[1] = k;
            }
            let iju = if entry.iju {
                let p = IjuParams {
                    dt: settings.board_dt,
                    inertia: entry.inertia.unwrap_or(0.01),
                    viscosity: entry.viscosity.unwrap_or(0.0),
                    // The designer's catalogue value of the reflected rotor inertia, 10 % off.
                    nominal_inertia: 0.9
                        * class.rotor_inertia
                        * class.gear_ratio
                        * class.gear_ratio,
                    observer_cutoff: settings.observer_cutoff,
                    velocity_filter_cutoff: 2000.0,
                    encoder_counts_per_rev: (class.encoder_counts as f64 * class.gear_ratio).round()
                        as u32,
                    torque_limit: class.max_effort,
                    velocity_limit: class.max_velocity,
                    velocity_limit_gain: 100.0,
                    overspeed_trip: 1.3 * class.max_velocity,
                    torque_sensor_range: 1.5 * class.max_effort,
                    stuck_torque: 0.5 * class.max_effort,
                    stuck_time: 0.05,
                    safe_damping: 0.1 * class.max_effort,
                };
                let mut u =
                    Iju::new(p).map_err(|e| RunError::invalid(format!("IJU of {name}"), e))?;
                if !settings.observer {
                    u.set_mode(gid_iju::Mode::ObserverOff);
                }
                Some(u)
            } else {
                None
            };
            let comp = if iju.is_some() {
                0.0
            } else {
                settings.friction_compensation
            };
            boards.push(Board {
                friction: [comp * class.coulomb_friction, comp * class.viscous_friction],
                iju,
                ctrl_v: ctrl_joint.map(|j| cm.joints[j].v_index),
                ctrl_q: ctrl_joint.map(|j| cm.joints[j].q_index),
                rad_per_count: std::f64::consts::TAU / counts_per_rev,
                prev_counts: 0,
                increment: 0.0,
                velocity: 0.0,
            });
        }
        if wheels.contains(&usize::MAX) {
            return Err(RunError::invalid(
                "robot",
                "the wheel joints have no drives",
            ));
        }
        let nd = boards.len();
        let mut lp = RobotLoop {
            plant,
            settings,
            boards,
            wheels,
            odometry: Odometry {
                radius: rf.wheels.radius,
                half_track: rf.wheels.half_track,
                x: q0[0],
                y: q0[1],
                theta: q0[2],
                v: 0.0,
                w: 0.0,
            },
            q: q0.to_vec(),
            v: vec![0.0; cm.nv],
            tau_gid: vec![0.0; cm.nv],
            wheel_tau: [0.0; 2],
            commands: vec![0.0; nd],
            ticks: 0,
            plant_steps: steps.round() as usize,
            gid_wall: 0.0,
            gid_cycles: 0,
            gid_safe: 0,
            iju_saturations: 0,
            drive_saturations: vec![0; nd],
            ctrl,
            robot,
        };
        let counts = lp.plant.sensors().encoder_counts.clone();
        for (b, c) in lp.boards.iter_mut().zip(counts) {
            b.prev_counts = c;
        }
        // Start from the holding torques the plant was preloaded with.
        let hold: Vec<f64> = lp.plant.drive_torques().collect();
        lp.commands.copy_from_slice(&hold);
        Ok(lp)
    }

    /// The controller's estimate of its configuration (encoders and odometry).
    pub fn estimated_q(&self) -> &[f64] {
        &self.q
    }

    /// The latched fault of each drive's IJU, by drive name (drives without an IJU or without a
    /// fault are left out).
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

    /// Last GID joint torques (controller order).
    pub fn gid_torques(&self) -> &[f64] {
        &self.tau_gid
    }

    /// Last wheel torques of eq. 9 [left, right].
    pub fn wheel_torques(&self) -> [f64; 2] {
        self.wheel_tau
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.plant.time()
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
        let dt = self.settings.board_dt;
        self.estimate(dt);
        if self.ticks.is_multiple_of(self.settings.gid_every as u64) {
            let t0 = Instant::now();
            supervise(&mut self.ctrl, &self.q, &self.v, self.plant.time());
            match self.ctrl.compute(&self.q, &self.v) {
                Ok(out) => {
                    self.tau_gid.copy_from_slice(out.tau.as_slice());
                    self.wheel_tau = out.wheel_torques.unwrap_or([0.0; 2]);
                    if !matches!(out.report.status, gid_control::Status::Ok) {
                        self.gid_safe += 1;
                    }
                }
                Err(_) => {
                    let out = self.ctrl.output();
                    self.tau_gid.copy_from_slice(out.tau.as_slice());
                    self.wheel_tau = out.wheel_torques.unwrap_or([0.0; 2]);
                    self.gid_safe += 1;
                }
            }
            self.gid_wall += t0.elapsed().as_secs_f64();
            self.gid_cycles += 1;
        }
        self.boards_step();
        self.plant.set_commands(&self.commands);
        for _ in 0..self.plant_steps {
            self.plant.step();
        }
        self.ticks += 1;
    }

    fn estimate(&mut self, dt: f64) {
        let a_joint = (-self.settings.velocity_cutoff * dt).exp();
        let a_wheel = (-self.settings.wheel_velocity_cutoff * dt).exp();
        let sensors: &Sensors = self.plant.sensors();
        for (k, b) in self.boards.iter_mut().enumerate() {
            let a = if b.ctrl_v.is_some() { a_joint } else { a_wheel };
            let c = sensors.encoder_counts[k];
            let delta = c.wrapping_sub(b.prev_counts) as f64;
            b.prev_counts = c;
            b.increment = delta * b.rad_per_count;
            b.velocity = a * b.velocity + (1.0 - a) * delta * b.rad_per_count / dt;
            if let (Some(iq), Some(iv)) = (b.ctrl_q, b.ctrl_v) {
                // The encoders are absolute after homing: counts × angle per count.
                self.q[iq] = c as f64 * b.rad_per_count;
                self.v[iv] = b.velocity;
            }
        }
        // Odometry of the wheel-equivalent joint: the unicycle advanced by the exact wheel-angle
        // increments (midpoint heading), velocities from the filtered wheel speeds.
        let o = &mut self.odometry;
        let (bl, br) = (&self.boards[self.wheels[0]], &self.boards[self.wheels[1]]);
        let ds = o.radius * (bl.increment + br.increment) / 2.0;
        let dth = o.radius * (br.increment - bl.increment) / (2.0 * o.half_track);
        let mid = o.theta + 0.5 * dth;
        o.x += ds * mid.cos();
        o.y += ds * mid.sin();
        o.theta += dth;
        o.v = o.radius * (bl.velocity + br.velocity) / 2.0;
        o.w = o.radius * (br.velocity - bl.velocity) / (2.0 * o.half_track);
        self.q[0] = o.x;
        self.q[1] = o.y;
        self.q[2] = o.theta;
        self.v[0] = o.w;
        self.v[1] = o.v;
    }

    fn boards_step(&mut self) {
        let sensors = self.plant.sensors();
        let mut saturated = false;
        for (k, b) in self.boards.iter_mut().enumerate() {
            let tau_a = match b.ctrl_v {
                Some(iv) => self.tau_gid[iv],
                None if k == self.wheels[0] => self.wheel_tau[0],
                None => self.wheel_tau[1],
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
                        self.drive_saturations[k] += 1;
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
            self.iju_saturations += 1;
        }
    }
}

/// The friction a board without an IJU adds to its command: Coulomb `f_c tanh(ω̂/ω_s)` plus
/// viscous `b ω̂`, from the estimated joint velocity `ω̂` (`friction = [f_c, b]`).
fn friction_feedforward(friction: [f64; 2], w: f64, speed: f64) -> f64 {
    friction[0] * (w / speed).tanh() + friction[1] * w
}

#[cfg(test)]
mod tests {
    use super::super::interaction::{build_loop, defaults, InteractionScenario};
    use gid_sim::plant::{Interaction, Profile, Push};
    use nalgebra::Vector3;

    /// A forward push of `force` [N] at the front of the base, from `start` for `duration` [s].
    fn push_at_base_front(force: f64, start: f64, duration: f64) -> Interaction {
        Interaction {
            link: "base_link".into(),
            point: Vector3::new(0.2, 0.0, 0.05),
            push: Push::Wrench {
                force: Vector3::new(force, 0.0, 0.0),
                torque: Vector3::zeros(),
            },
            profile: Profile {
                start,
                duration,
                ramp: 0.1,
            },
        }
    }

    #[test]
    fn friction_feedforward_is_odd_zero_at_rest_and_tends_to_coulomb_plus_viscous() {
        let f = [0.1, 0.01];
        assert_eq!(super::friction_feedforward(f, 0.0, 0.05), 0.0);
        for w in [0.01, 0.3, 2.0, 15.0] {
            let p = super::friction_feedforward(f, w, 0.05);
            assert_eq!(p, -super::friction_feedforward(f, -w, 0.05));
            assert!(p > 0.0 && p <= 0.1 + 0.01 * w);
        }
        // Well above the blend speed: Coulomb plus viscous to rounding.
        let w = 2.0;
        assert!((super::friction_feedforward(f, w, 0.05) - (0.1 + 0.01 * w)).abs() < 1e-12);
        // Below it: linear in the speed, slope f_c / ω_s + b.
        let w = 1e-4;
        let slope = 0.1 / 0.05 + 0.01;
        assert!((super::friction_feedforward(f, w, 0.05) / w - slope).abs() < 1e-3 * slope);
    }

    /// A push too weak to carry the base far against its wheels' gear friction: compensating that
    /// friction (the catalogue's, on the boards without an IJU) lets the base yield further.
    #[test]
    fn friction_compensation_lets_a_weak_push_move_the_base_further() {
        let sc: InteractionScenario = super::super::scenario::from_table(&defaults()).unwrap();
        let travel = |fc: f64| {
            let (mut lp, _) =
                build_loop(&sc.robot, &sc.gains, &sc.plant, true, fc, vec![]).unwrap();
            lp.plant
                .add_interaction(&push_at_base_front(20.0, 0.1, 1.5))
                .unwrap();
            for _ in 0..6000 {
                lp.tick();
            }
            lp.plant.q()[0]
        };
        let (without, with) = (travel(0.0), travel(1.0));
        eprintln!("base travel under 20 N: {without:.4} m uncompensated, {with:.4} m compensated");
        assert!(without > 0.0 && with > 1.1 * without, "{without} vs {with}");
    }

    #[test]
    fn a_negative_friction_compensation_is_refused_by_name() {
        let sc: InteractionScenario = super::super::scenario::from_table(&defaults()).unwrap();
        let err = build_loop(&sc.robot, &sc.gains, &sc.plant, true, -0.5, vec![])
            .err()
            .expect("refused");
        assert!(err.to_string().contains("friction_compensation"), "{err}");
    }

    #[test]
    fn odometry_follows_the_true_base_in_closed_loop() {
        let sc: InteractionScenario = super::super::scenario::from_table(&defaults()).unwrap();
        let (mut lp, _) = build_loop(&sc.robot, &sc.gains, &sc.plant, true, 0.0, vec![]).unwrap();
        lp.plant
            .add_interaction(&push_at_base_front(40.0, 0.2, 1.0))
            .unwrap();
        for k in 0..6000 {
            lp.tick();
            if k % 500 == 0 {
                let q = lp.plant.q();
                let yaw = 2.0 * q[5].atan2(q[6]);
                let e = lp.estimated_q();
                eprintln!(
                    "t {:.3} true ({:.5}, {:.5}, {:.5}) odom ({:.5}, {:.5}, {:.5})",
                    lp.time(),
                    q[0],
                    q[1],
                    yaw,
                    e[0],
                    e[1],
                    e[2]
                );
            }
        }
        let q = lp.plant.q();
        let e = lp.estimated_q();
        assert!(
            (q[0] - e[0]).abs() < 2e-3 && (q[1] - e[1]).abs() < 2e-3,
            "odometry {:?} vs true {:?}",
            &e[..3],
            &q[..3]
        );
    }
}
