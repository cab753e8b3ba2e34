//! The physics under an Idealized Joint Unit: a harmonic-drive joint as the controller never
//! sees it (DESIGN.md section 4).
//!
//! # Model
//! All quantities of the state are at the joint side of the gear (angles, velocities and torques
//! multiplied by the gear ratio `N` from the motor shaft); the parameters are given where a data
//! sheet gives them (motor values at the motor shaft) and converted.
//!
//! ```text
//!  current loop        rotor + wave generator            gear + torque sensor        link
//!  τ_cmd ─▶ 1st order ─▶ τ_m ─▶ J θ̈ = τ_m − F(θ̇) − τ_s      τ_s = k(θ − q) + c(θ̇ − q̇)  ─▶ I_l q̈ = τ_s + τ_ext
//!           + limits          J = J_m N²                      (one lumped compliance)      (or locked: q ≡ 0)
//! ```
//!
//! * **Current loop**: `τ̇_m = ω_c (τ_cmd − τ_m)`, integrated exactly over a substep, then limited
//!   by the motor's peak (current-limit) torque and by the voltage envelope of a DC motor:
//!   driving torque `≤ τ_stall (1 − |ω_m|/ω_0)` in the direction of motion (back-EMF), so the
//!   rotor cannot exceed its no-load speed `ω_0` — the motor's velocity limit.
//! * **Friction on the motor side**, unknown to the controller: Coulomb `F_c`, viscous `b`, and
//!   stiction with a Stribeck drop `F(ω) = (F_c + (F_s − F_c) e^{−(ω_m/v_s)²}) sgn ω + b ω`.
//!   Stick-slip is event-correct to the substep (Karnopp): a rotor at rest stays at rest while the
//!   net non-friction torque is within `±F_s` (friction balances it exactly); it breaks away beyond
//!   that; a moving rotor whose velocity would change sign within a substep stops and sticks.
//! * **Gear and torque sensor**: the flexspline and the torsion-cylinder sensor in series are one
//!   spring-damper of stiffness `k` between gear output and link; the sensor reads the torque in
//!   it, plus bias, Gaussian noise from a seeded generator ([`Rng`]), quantization to the ADC
//!   step, and clipping at its full scale.
//! * **Encoder on the motor shaft** (the paper's order: encoder, motor, gear, sensor), finite
//!   counts per motor turn; the counter is an `i32` that wraps like hardware.
//!
//! # Integrator
//! Semi-implicit (symplectic) Euler at a fixed substep (25 µs by default, ten per 250 µs control
//! period): the current loop, then the spring torque at the current positions, then both
//! velocities (rotor with the Karnopp friction step), then both positions with the new
//! velocities. The stiffest mode, a 1e-4 kg·m² output flange on the 3000 N·m/rad spring,
//! has `ω h ≈ 0.14`, far inside the method's stability bound of 2.

use thiserror::Error;

/// The hidden physics of one geared joint. Motor-side values are at the motor shaft.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorParams {
    /// Gear ratio `N` (motor turns per joint turn).
    pub gear_ratio: f64,
    /// Rotor, wave generator and encoder disk inertia at the motor shaft [kg·m²].
    pub rotor_inertia: f64,
    /// Coulomb (kinetic) friction at the motor shaft [N·m].
    pub coulomb_friction: f64,
    /// Static (breakaway) friction at the motor shaft [N·m]; ≥ Coulomb.
    pub static_friction: f64,
    /// Stribeck velocity at the motor shaft [rad/s].
    pub stribeck_velocity: f64,
    /// Viscous friction at the motor shaft [N·m·s/rad].
    pub viscous_friction: f64,
    /// Stiffness of gear and torque sensor in series, at the joint [N·m/rad].
    pub sensor_stiffness: f64,
    /// Damping of that compliance, at the joint [N·m·s/rad].
    pub sensor_damping: f64,
    /// Standard deviation of the torque sensor's noise [N·m].
    pub sensor_noise: f64,
    /// Bias of the torque sensor (what remains after taring) [N·m].
    pub sensor_bias: f64,
    /// Full scale of the torque sensor: readings clip at `±range` [N·m].
    pub sensor_range: f64,
    /// Quantization step of the torque sensor's ADC [N·m]; 0 for none.
    pub sensor_resolution: f64,
    /// Encoder counts per motor turn (after quadrature).
    pub encoder_counts_per_rev: u32,
    /// Bandwidth of the current (torque) loop [rad/s].
    pub current_bandwidth: f64,
    /// Peak motor torque, the current limit [N·m] at the motor shaft.
    pub motor_peak_torque: f64,
    /// Voltage-limited stall torque of the back-EMF envelope [N·m] at the motor shaft.
    pub motor_stall_torque: f64,
    /// No-load speed of the motor at the supply voltage [rad/s] at the motor shaft.
    pub motor_no_load_speed: f64,
    /// Integration substep \[s\].
    pub substep: f64,
}

impl ActuatorParams {
    /// A harmonic-drive joint of the paper's robot (67 cm tall, 5 N payload per arm): a small
    /// frameless BLDC motor, a size 11–14 harmonic drive at ratio 100 and a torsion torque
    /// sensor. Estimates and where they come from:
    /// * `N = 100`: the usual ratio of small harmonic drives in arm joints.
    /// * `J_m = 2.2e-6 kg·m²`: a 30–40 mm frameless BLDC rotor (about 1e-6), a size-11 wave
    ///   generator (of the same order in Harmonic Drive's tables) and the encoder disk; 0.022
    ///   kg·m² at the joint, more than the assigned `I_a = 0.015` of Fig. 5a. The IJU's nominal
    ///   value is 10 % lower (0.020): a designer's catalogue sum, not the truth.
    /// * Friction 2 mN·m Coulomb, 3 mN·m breakaway, 3e-6 N·m·s/rad viscous at the motor
    ///   (0.2 N·m, 0.3 N·m and 0.03 N·m·s/rad at the joint): the order of the no-load running and
    ///   starting torques Harmonic Drive publishes for small units, at their low end (they rise
    ///   with speed and at low temperature). At 1 N·m command this is 20–45 % of the torque:
    ///   large enough that an uncorrected joint misses eq. 11 badly, which is the point of the
    ///   IJU; the tests vary it by ±50 %.
    /// * `k = 3000 N·m/rad`: Harmonic Drive gives K1 ≈ 2.7e3 and 4.7e3 N·m/rad for sizes 11 and
    ///   14 at ratio 100; in series with a stiffer torsion-cylinder sensor.
    /// * Torque sensor ±5 N·m, 16-bit (0.15 mN·m step), 0.5 mN·m noise, 1 mN·m residual bias.
    /// * Encoder 65 536 counts per motor turn (optical incremental with interpolation, or a
    ///   16-bit magnetic encoder): 6.55e6 counts per joint turn. A coarse encoder makes the
    ///   observer's acceleration estimate noisy (`g J_n Δω` per count), which the locked-output
    ///   torque test shows at once.
    /// * Current loop 5000 rad/s (about 800 Hz, typical of a 20 kHz PWM drive).
    /// * Motor: 0.05 N·m peak (5 N·m at the joint: a few N·m of rated torque for a 5 N payload
    ///   on a 0.3 m arm plus its own links), 0.25 N·m voltage-limited stall torque and 942 rad/s
    ///   (9000 rpm) no-load speed at 24 V: 9.4 rad/s at the joint.
    pub fn harmonic_drive_joint() -> Self {
        ActuatorParams {
            gear_ratio: 100.0,
            rotor_inertia: 2.2e-6,
            coulomb_friction: 2.0e-3,
            static_friction: 3.0e-3,
            stribeck_velocity: 10.0,
            viscous_friction: 3.0e-6,
            sensor_stiffness: 3000.0,
            sensor_damping: 0.2,
            sensor_noise: 0.5e-3,
            sensor_bias: 1.0e-3,
            sensor_range: 5.0,
            sensor_resolution: 5.0 / 32768.0,
            encoder_counts_per_rev: 65_536,
            current_bandwidth: 5000.0,
            motor_peak_torque: 0.05,
            motor_stall_torque: 0.25,
            motor_no_load_speed: 942.0,
            substep: 25e-6,
        }
    }

    /// Checks every value; the first at fault is named.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        positive("gear_ratio", self.gear_ratio)?;
        positive("rotor_inertia", self.rotor_inertia)?;
        non_negative("coulomb_friction", self.coulomb_friction)?;
        non_negative("static_friction", self.static_friction)?;
        positive("stribeck_velocity", self.stribeck_velocity)?;
        non_negative("viscous_friction", self.viscous_friction)?;
        positive("sensor_stiffness", self.sensor_stiffness)?;
        non_negative("sensor_damping", self.sensor_damping)?;
        non_negative("sensor_noise", self.sensor_noise)?;
        finite("sensor_bias", self.sensor_bias)?;
        positive("sensor_range", self.sensor_range)?;
        non_negative("sensor_resolution", self.sensor_resolution)?;
        if self.encoder_counts_per_rev == 0 {
            return Err(ActuatorError::NotPositive {
                name: "encoder_counts_per_rev",
                value: 0.0,
            });
        }
        positive("current_bandwidth", self.current_bandwidth)?;
        positive("motor_peak_torque", self.motor_peak_torque)?;
        positive("motor_stall_torque", self.motor_stall_torque)?;
        positive("motor_no_load_speed", self.motor_no_load_speed)?;
        positive("substep", self.substep)?;
        if self.static_friction < self.coulomb_friction {
            return Err(ActuatorError::StaticBelowCoulomb {
                static_friction: self.static_friction,
                coulomb_friction: self.coulomb_friction,
            });
        }
        Ok(())
    }

    /// Rotor inertia seen at the joint, `J_m N²` [kg·m²].
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }

    /// Peak torque at the joint, `N τ_peak` [N·m].
    pub fn joint_peak_torque(&self) -> f64 {
        self.motor_peak_torque * self.gear_ratio
    }

    /// No-load speed at the joint, `ω_0 / N` [rad/s].
    pub fn joint_no_load_speed(&self) -> f64 {
        self.motor_no_load_speed / self.gear_ratio
    }

    /// Encoder counts per joint turn.
    pub fn joint_counts_per_rev(&self) -> f64 {
        self.encoder_counts_per_rev as f64 * self.gear_ratio
    }

    /// The same joint with all friction (Coulomb, static, viscous) scaled by `factor`.
    pub fn with_friction_scaled(mut self, factor: f64) -> Self {
        self.coulomb_friction *= factor;
        self.static_friction *= factor;
        self.viscous_friction *= factor;
        self
    }
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self::harmonic_drive_joint()
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), ActuatorError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ActuatorError::NotFinite { name, value })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), ActuatorError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::NotPositive { name, value })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), ActuatorError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ActuatorError::Negative { name, value })
    }
}

/// Why an actuator plant was refused.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum ActuatorError {
    /// A value is NaN or infinite.
    #[error("actuator parameter `{name}` must be finite, found {value}")]
    NotFinite {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be > 0 is not.
    #[error("actuator parameter `{name}` must be > 0, found {value}")]
    NotPositive {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be ≥ 0 is negative.
    #[error("actuator parameter `{name}` must be >= 0, found {value}")]
    Negative {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// Breakaway friction below Coulomb friction.
    #[error(
        "actuator parameter `static_friction` ({static_friction} N·m) must be >= \
         `coulomb_friction` ({coulomb_friction} N·m)"
    )]
    StaticBelowCoulomb {
        /// Static friction found.
        static_friction: f64,
        /// Coulomb friction found.
        coulomb_friction: f64,
    },
    /// The load's inertia is not positive and finite.
    #[error("load inertia must be > 0 and finite, found {0}")]
    LoadInertia(f64),
    /// The load's viscosity is negative or not finite.
    #[error("load viscosity must be >= 0 and finite, found {0}")]
    LoadViscosity(f64),
}

/// A small deterministic generator (xoshiro256++ seeded through SplitMix64) for sensor noise:
/// the same seed gives the same noise on every machine.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// A generator from a seed (any value, zero included).
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in the open interval (0, 1).
    pub fn uniform(&mut self) -> f64 {
        // 53 random bits, shifted by half a step so that neither 0 nor 1 occurs.
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller; the second value of each pair is kept for the next call).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        self.spare = Some(r * phi.sin());
        r * phi.cos()
    }
}

/// Motor, current loop, rotor with friction, gear and the spring to the link: everything of a
/// joint's drive train up to the link, which is not part of it (a single-joint bench or the
/// whole-body simulator supplies the link's motion and receives [`spring_torque`](Self::spring_torque)).
#[derive(Clone, Debug)]
pub struct Actuator {
    params: ActuatorParams,
    // Joint-side constants derived from the motor-side parameters.
    inertia: f64,
    coulomb: f64,
    breakaway: f64,
    stribeck: f64,
    viscous: f64,
    /// Gear output angle `θ` \[rad\] and velocity [rad/s] (joint side).
    theta: f64,
    omega: f64,
    /// Torque the motor produced over the last substep, at the joint side [N·m].
    motor_torque: f64,
    /// State of the current loop (its torque at the end of the last substep) [N·m].
    current: f64,
    command: f64,
    stuck: bool,
}

impl Actuator {
    /// A drive at rest with no torque.
    pub fn new(params: ActuatorParams) -> Result<Self, ActuatorError> {
        params.validate()?;
        let n = params.gear_ratio;
        Ok(Actuator {
            params,
            inertia: params.reflected_inertia(),
            coulomb: params.coulomb_friction * n,
            breakaway: params.static_friction * n,
            stribeck: params.stribeck_velocity / n,
            viscous: params.viscous_friction * n * n,
            theta: 0.0,
            omega: 0.0,
            motor_torque: 0.0,
            current: 0.0,
            command: 0.0,
            stuck: true,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ActuatorParams {
        &self.params
    }

    /// Puts the drive at gear angle `theta` and velocity `omega` with its current loop settled
    /// at `torque` (joint side): how a whole-body run starts in equilibrium with gravity.
    pub fn set_state(&mut self, theta: f64, omega: f64, torque: f64) {
        self.theta = theta;
        self.omega = omega;
        self.current = torque;
        self.motor_torque = torque;
        self.command = torque;
        self.stuck = omega == 0.0;
    }

    /// The torque command at the joint side [N·m], held until the next call (the drive's input).
    pub fn set_command(&mut self, torque: f64) {
        // A non-finite command reaches no real motor: the drive electronics hold zero current.
        self.command = if torque.is_finite() { torque } else { 0.0 };
    }

    /// Torque the spring (gear + sensor) transmits to the link at link angle `q` and velocity
    /// `qd` [N·m].
    pub fn spring_torque(&self, q: f64, qd: f64) -> f64 {
        self.params.sensor_stiffness * (self.theta - q)
            + self.params.sensor_damping * (self.omega - qd)
    }

    /// Advances the drive by `h` with the link at `q`, `qd` (held over the substep); returns the
    /// spring torque the link felt during it. Positions are updated with the new velocities
    /// (semi-implicit Euler); call with the link's state *before* its own update.
    pub fn substep(&mut self, q: f64, qd: f64, h: f64) -> f64 {
        self.update_current_loop(h);
        let tau_s = self.spring_torque(q, qd);
        let drive = self.motor_torque - tau_s - self.viscous * self.omega;
        self.omega = self.friction_step(drive, h);
        self.theta += h * self.omega;
        tau_s
    }

    fn update_current_loop(&mut self, h: f64) {
        let p = &self.params;
        let x = p.current_bandwidth * h;
        let decay = (-x).exp();
        // The torque acts with the exact mean of the first-order response over the substep (its
        // impulse divided by h), so that the delivered impulse does not depend on the substep;
        // the loop's state is its value at the end of the substep.
        let start = self.current;
        let mean = self.command + (start - self.command) * (1.0 - decay) / x;
        let end = self.command + (start - self.command) * decay;
        let limit = |tau: f64| {
            let peak = p.motor_peak_torque * p.gear_ratio;
            let tau = tau.clamp(-peak, peak);
            // Back-EMF: torque in the direction of motion falls linearly to zero at no-load
            // speed; braking torque is limited only by the current limit.
            let speed_ratio = (self.omega * p.gear_ratio).abs() / p.motor_no_load_speed;
            let envelope = (p.motor_stall_torque * p.gear_ratio * (1.0 - speed_ratio)).max(0.0);
            if tau * self.omega > 0.0 && tau.abs() > envelope {
                envelope.copysign(tau)
            } else {
                tau
            }
        };
        self.motor_torque = limit(mean);
        self.current = limit(end);
    }

    /// Rotor velocity after one substep under the net non-friction torque `drive` (Karnopp).
    fn friction_step(&mut self, drive: f64, h: f64) -> f64 {
        if self.stuck {
            if drive.abs() <= self.breakaway {
                return 0.0;
            }
            self.stuck = false;
            return h * (drive - self.breakaway.copysign(drive)) / self.inertia;
        }
        let x = self.omega / self.stribeck;
        let level = self.coulomb + (self.breakaway - self.coulomb) * (-x * x).exp();
        let next = self.omega + h * (drive - level.copysign(self.omega)) / self.inertia;
        if next * self.omega <= 0.0 {
            // The velocity reaches zero within the substep: the rotor stops and sticks; whether
            // it breaks away again is decided with the next substep's torques.
            self.stuck = true;
            0.0
        } else {
            next
        }
    }

    /// Encoder counter: counts of the motor shaft, wrapping like a 32-bit hardware counter.
    pub fn encoder_counts(&self) -> i32 {
        let counts = (self.theta * self.params.gear_ratio / std::f64::consts::TAU
            * self.params.encoder_counts_per_rev as f64)
            .floor();
        // `as i64` saturates (NaN becomes 0); the truncation to i32 wraps as a counter does.
        counts as i64 as i32
    }

    /// Gear output angle `θ` (joint side) \[rad\].
    pub fn angle(&self) -> f64 {
        self.theta
    }

    /// Gear output velocity (joint side) [rad/s].
    pub fn velocity(&self) -> f64 {
        self.omega
    }

    /// Motor torque actually produced, at the joint side [N·m].
    pub fn motor_torque(&self) -> f64 {
        self.motor_torque
    }

    /// State of the current loop: its torque at the end of the last substep, at the joint side
    /// [N·m].
    pub fn current(&self) -> f64 {
        self.current
    }

    /// Whether the rotor is held by static friction.
    pub fn is_stuck(&self) -> bool {
        self.stuck
    }
}

/// The torque sensor's electronics: bias, noise, ADC step, full scale.
#[derive(Clone, Debug)]
pub struct TorqueSensor {
    bias: f64,
    noise: f64,
    resolution: f64,
    range: f64,
    rng: Rng,
}

impl TorqueSensor {
    /// A sensor with the actuator's sensor parameters and a noise seed.
    pub fn new(params: &ActuatorParams, seed: u64) -> Self {
        TorqueSensor {
            bias: params.sensor_bias,
            noise: params.sensor_noise,
            resolution: params.sensor_resolution,
            range: params.sensor_range,
            rng: Rng::new(seed),
        }
    }

    /// One reading of the true torque `tau` [N·m].
    pub fn read(&mut self, tau: f64) -> f64 {
        let mut y = tau + self.bias;
        if self.noise > 0.0 {
            y += self.noise * self.rng.normal();
        }
        if self.resolution > 0.0 {
            y = (y / self.resolution).round() * self.resolution;
        }
        y.clamp(-self.range, self.range)
    }
}

/// What the link of a single-joint bench is attached to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// A free link (output flange plus whatever is bolted on) with inertia [kg·m²] and bearing
    /// viscosity [N·m·s/rad].
    Free {
        /// Link inertia about the joint axis [kg·m²].
        inertia: f64,
        /// Viscous friction of the output bearing [N·m·s/rad].
        viscosity: f64,
    },
    /// The output clamped to the bench (Fig. 5b: "with IJU stalled").
    Locked,
}

/// A fault injected into the bench's sensors, for safety tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorFault {
    /// Sensors healthy.
    None,
    /// The encoder counter freezes at its current value.
    EncoderStuck,
    /// The torque sensor reads NaN (a broken bridge or ADC).
    TorqueNaN,
}

/// The sensor readings the controller gets (nothing else of the plant reaches it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Readings {
    /// Encoder counter (motor shaft).
    pub encoder_counts: i32,
    /// Torque sensor reading [N·m].
    pub joint_torque: f64,
}

/// Ground truth of the bench, for logs and checks only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// Link angle \[rad\].
    pub q: f64,
    /// Link velocity [rad/s].
    pub qd: f64,
    /// Gear output angle \[rad\].
    pub theta: f64,
    /// Gear output velocity [rad/s].
    pub theta_d: f64,
    /// Motor torque produced, at the joint side [N·m].
    pub motor_torque: f64,
    /// Torque in the gear/sensor spring (what a perfect sensor would read) [N·m].
    pub spring_torque: f64,
}

/// One actuator driving one link (or a locked output) on a test bench: the plant of the IJU
/// experiments of Fig. 5.
#[derive(Clone, Debug)]
pub struct SingleJoint {
    actuator: Actuator,
    sensor: TorqueSensor,
    load: Load,
    q: f64,
    qd: f64,
    external_torque: f64,
    fault: SensorFault,
    frozen_counts: i32,
    time: f64,
}

impl SingleJoint {
    /// A bench at rest; `seed` fixes the sensor noise.
    pub fn new(params: ActuatorParams, load: Load, seed: u64) -> Result<Self, ActuatorError> {
        if let Load::Free { inertia, viscosity } = load {
            if !(inertia.is_finite() && inertia > 0.0) {
                return Err(ActuatorError::LoadInertia(inertia));
            }
            if !(viscosity.is_finite() && viscosity >= 0.0) {
                return Err(ActuatorError::LoadViscosity(viscosity));
            }
        }
        Ok(SingleJoint {
            actuator: Actuator::new(params)?,
            sensor: TorqueSensor::new(&params, seed),
            load,
            q: 0.0,
            qd: 0.0,
            external_torque: 0.0,
            fault: SensorFault::None,
            frozen_counts: 0,
            time: 0.0,
        })
    }

    /// Reads the sensors (one reading per call: the noise advances).
    pub fn read(&mut self) -> Readings {
        let counts = match self.fault {
            SensorFault::EncoderStuck => self.frozen_counts,
            _ => self.actuator.encoder_counts(),
        };
        let torque = match self.fault {
            SensorFault::TorqueNaN => f64::NAN,
            _ => self
                .sensor
                .read(self.actuator.spring_torque(self.q, self.qd)),
        };
        Readings {
            encoder_counts: counts,
            joint_torque: torque,
        }
    }

    /// Holds the torque command [N·m, joint side] and advances the bench by `dt` in equal
    /// substeps no longer than the actuator's `substep`.
    pub fn step(&mut self, torque_command: f64, dt: f64) {
        self.actuator.set_command(torque_command);
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let n = (dt / self.actuator.params.substep - 1e-9).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let tau_s = self.actuator.substep(self.q, self.qd, h);
            match self.load {
                Load::Free { inertia, viscosity } => {
                    self.qd += h * (tau_s + self.external_torque - viscosity * self.qd) / inertia;
                    self.q += h * self.qd;
                }
                Load::Locked => {
                    self.qd = 0.0;
                }
            }
        }
        self.time += dt;
    }

    /// Sets the external torque on the link (a hand pushing it) [N·m]; no effect when locked.
    pub fn set_external_torque(&mut self, tau: f64) {
        self.external_torque = tau;
    }

    /// Injects (or clears, with [`SensorFault::None`]) a sensor fault.
    pub fn inject(&mut self, fault: SensorFault) {
        if fault == SensorFault::EncoderStuck {
            self.frozen_counts = self.actuator.encoder_counts();
        }
        self.fault = fault;
    }

    /// Ground truth.
    pub fn truth(&self) -> Truth {
        Truth {
            q: self.q,
            qd: self.qd,
            theta: self.actuator.angle(),
            theta_d: self.actuator.velocity(),
            motor_torque: self.actuator.motor_torque(),
            spring_torque: self.actuator.spring_torque(self.q, self.qd),
        }
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The drive train.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// The load.
    pub fn load(&self) -> Load {
        self.load
    }
}
