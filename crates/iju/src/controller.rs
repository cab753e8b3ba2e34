//! The per-joint controller: eq. 11 reference, disturbance observer, limits and faults.

use crate::math::exp;
use crate::observer::DisturbanceObserver;
use crate::params::{ParamError, Params};

/// What the unit does with its reference (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The Idealized Joint Unit: `τ = J_n q̈_ref + τ̂_d`.
    Iju,
    /// The same reference without the observer's correction: `τ = J_n q̈_ref`.
    ObserverOff,
    /// A plain torque-commanded motor: `τ = τ_a`.
    FeedForward,
}

/// A latched sensor or safety fault. The unit stays in its safe state until [`Iju::reset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Fault {
    /// The torque sensor reading is NaN or infinite.
    TorqueSensorNotFinite = 1,
    /// The torque sensor reading is at or beyond its full scale.
    TorqueSensorOutOfRange = 2,
    /// More encoder counts in one period than the overspeed trip allows.
    EncoderJump = 3,
    /// No encoder count for `stuck_time` while the rotor must have been accelerating.
    EncoderStuck = 4,
    /// The measured velocity exceeded `overspeed_trip`.
    Overspeed = 5,
    /// The torque command `τ_a` is NaN or infinite.
    CommandNotFinite = 6,
}

impl Fault {
    /// The numeric fault code reported to the main controller.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Whether the encoder can still be used in the safe state (for damping).
    pub fn encoder_trusted(self) -> bool {
        !matches!(self, Fault::EncoderJump | Fault::EncoderStuck)
    }
}

/// The readings and command of one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// Torque asked of the joint, `τ_a` of eq. 11 [N·m].
    pub tau_a: f64,
    /// Raw incremental encoder counter (wraps around; only differences are used).
    pub encoder_counts: i32,
    /// Torque sensor reading `τ_s` [N·m]: the torque the joint transmits to its link.
    pub joint_torque: f64,
}

/// The command and the unit's view of the joint after one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Motor torque command at the joint side of the gear [N·m], after the torque limit. The
    /// motor driver divides it by the gear ratio and the torque constant to get a current.
    pub torque: f64,
    /// Joint angle from the encoder \[rad\] (zero at the first reading plus the initial counts).
    pub q: f64,
    /// Filtered joint velocity [rad/s].
    pub qd: f64,
    /// Joint acceleration from the encoder through the observer's low-pass [rad/s²].
    pub qdd: f64,
    /// Reference acceleration (eq. 11, after the velocity limit) [rad/s²].
    pub qdd_ref: f64,
    /// External torque on the joint `τ_e = −τ_s` [N·m].
    pub tau_ext: f64,
    /// Observer estimate `τ̂_d` of the lumped disturbance [N·m].
    pub disturbance: f64,
    /// The torque limit clipped the command this period.
    pub saturated: bool,
    /// The velocity limit replaced eq. 11 by braking this period.
    pub velocity_limited: bool,
    /// The latched fault, if any (the unit is then in its safe state).
    pub fault: Option<Fault>,
}

/// One Idealized Joint Unit. Built once from validated [`Params`]; [`step`](Self::step) runs
/// one 250 µs period with no allocation and no panic.
#[derive(Clone, Debug)]
pub struct Iju {
    params: Params,
    mode: Mode,
    rad_per_count: f64,
    /// Pole of the velocity low-pass, `exp(−ω_v dt)`.
    velocity_pole: f64,
    /// Largest plausible count difference in one period (from the overspeed trip).
    max_counts_per_period: i64,
    stuck_periods: u32,
    observer: DisturbanceObserver,
    initialized: bool,
    prev_counts: i32,
    position_counts: i64,
    velocity: f64,
    last_torque: f64,
    stuck_count: u32,
    fault: Option<Fault>,
}

impl Iju {
    /// A unit with the given parameters, in [`Mode::Iju`].
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.validate()?;
        let rad_per_count = core::f64::consts::TAU / params.encoder_counts_per_rev as f64;
        // Twice the overspeed distance per period: a genuine motion cannot produce it, so a
        // larger difference is a counter glitch rather than speed.
        let max_counts = 2.0 * params.overspeed_trip * params.dt / rad_per_count + 2.0;
        let stuck_periods = (params.stuck_time / params.dt + 0.5) as u32;
        Ok(Iju {
            observer: DisturbanceObserver::new(
                params.nominal_inertia,
                params.observer_cutoff,
                params.dt,
            )?,
            velocity_pole: exp(-params.velocity_filter_cutoff * params.dt),
            rad_per_count,
            max_counts_per_period: max_counts as i64,
            stuck_periods: stuck_periods.max(1),
            params,
            mode: Mode::Iju,
            initialized: false,
            prev_counts: 0,
            position_counts: 0,
            velocity: 0.0,
            last_torque: 0.0,
            stuck_count: 0,
            fault: None,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Switches the mode; the observer and filters keep their state.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Clears the fault and all history; the next [`step`](Self::step) starts afresh from its
    /// readings (as at power-up).
    pub fn reset(&mut self) {
        self.observer.reset();
        self.initialized = false;
        self.velocity = 0.0;
        self.last_torque = 0.0;
        self.stuck_count = 0;
        self.fault = None;
    }

    /// One control period: read the sensors, compute and return the torque command.
    pub fn step(&mut self, input: &Input) -> Output {
        let p = self.params;
        if !self.initialized {
            self.prev_counts = input.encoder_counts;
            self.position_counts = input.encoder_counts as i64;
            self.initialized = true;
            // Bumpless start: a joint switched on under load (an arm held against gravity,
            // a leg carrying the body) starts with its observer already holding the sensed
            // torque, instead of dropping the load for the observer's 1/g.
            if input.joint_torque.is_finite() && input.joint_torque.abs() < p.torque_sensor_range {
                self.observer.start_at_rest(input.joint_torque);
                self.last_torque = input.joint_torque;
            }
        }
        // Wrapping difference of the hardware counter: exact while |Δ| < 2^31 per period.
        let delta = input.encoder_counts.wrapping_sub(self.prev_counts) as i64;
        self.prev_counts = input.encoder_counts;
        self.position_counts += delta;
        let mean_velocity = delta as f64 * self.rad_per_count / p.dt;

        self.velocity =
            self.velocity_pole * self.velocity + (1.0 - self.velocity_pole) * mean_velocity;

        if self.fault.is_none() {
            self.fault = self.check_inputs(input, delta);
        }
        if self.fault.is_none() && self.velocity.abs() > p.overspeed_trip {
            self.fault = Some(Fault::Overspeed);
        }
        if self.fault.is_none() && self.mode == Mode::Iju {
            // At rest the motor torque reaches the sensor less static friction; a larger
            // difference with no count at all means the rotor turns unseen.
            if delta == 0 && (self.last_torque - input.joint_torque).abs() > p.stuck_torque {
                self.stuck_count = self.stuck_count.saturating_add(1);
            } else {
                self.stuck_count = 0;
            }
            if self.stuck_count >= self.stuck_periods {
                self.fault = Some(Fault::EncoderStuck);
            }
        }

        let q = self.position_counts as f64 * self.rad_per_count;
        if let Some(fault) = self.fault {
            return self.safe_state(fault, q);
        }

        let disturbance = self.observer.update(mean_velocity);
        let tau_ext = -input.joint_torque;
        // eq. 11 solved for the acceleration.
        let mut qdd_ref = (input.tau_a + tau_ext - p.viscosity * self.velocity) / p.inertia;
        // Velocity limit as bounds on the acceleration that shrink continuously to zero at the
        // limit and brake beyond it: `−k_v (q̇ + v_lim) ≤ q̈_ref ≤ k_v (v_lim − q̇)`. Continuous,
        // so the joint settles on the limit without chattering between eq. 11 and braking.
        let upper = p.velocity_limit_gain * (p.velocity_limit - self.velocity);
        let lower = -p.velocity_limit_gain * (p.velocity_limit + self.velocity);
        let velocity_limited = qdd_ref > upper || qdd_ref < lower;
        if qdd_ref > upper {
            qdd_ref = upper;
        } else if qdd_ref < lower {
            qdd_ref = lower;
        }
        let wanted = match self.mode {
            Mode::Iju => p.nominal_inertia * qdd_ref + disturbance,
            Mode::ObserverOff => p.nominal_inertia * qdd_ref,
            Mode::FeedForward if velocity_limited => p.nominal_inertia * qdd_ref,
            Mode::FeedForward => input.tau_a,
        };
        let torque = wanted.clamp(-p.torque_limit, p.torque_limit);
        // The observer must see what is applied, not what was wanted (no wind-up).
        self.observer.push_torque(torque);
        self.last_torque = torque;
        Output {
            torque,
            q,
            qd: self.velocity,
            qdd: self.observer.acceleration(),
            qdd_ref,
            tau_ext,
            disturbance,
            saturated: torque != wanted,
            velocity_limited,
            fault: None,
        }
    }

    fn check_inputs(&self, input: &Input, delta: i64) -> Option<Fault> {
        if !input.tau_a.is_finite() {
            Some(Fault::CommandNotFinite)
        } else if !input.joint_torque.is_finite() {
            Some(Fault::TorqueSensorNotFinite)
        } else if input.joint_torque.abs() >= self.params.torque_sensor_range {
            Some(Fault::TorqueSensorOutOfRange)
        } else if delta.abs() > self.max_counts_per_period {
            Some(Fault::EncoderJump)
        } else {
            None
        }
    }

    /// Latched safe state: damping while the encoder is trusted, zero torque otherwise.
    fn safe_state(&mut self, fault: Fault, q: f64) -> Output {
        let p = self.params;
        let (torque, qd) = if fault.encoder_trusted() {
            let wanted = -p.safe_damping * self.velocity;
            (wanted.clamp(-p.torque_limit, p.torque_limit), self.velocity)
        } else {
            (0.0, 0.0)
        };
        self.observer.push_torque(torque);
        self.last_torque = torque;
        Output {
            torque,
            q,
            qd,
            qdd: 0.0,
            qdd_ref: 0.0,
            tau_ext: 0.0,
            disturbance: self.observer.estimate(),
            saturated: false,
            velocity_limited: false,
            fault: Some(fault),
        }
    }
}
