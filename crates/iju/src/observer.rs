//! The disturbance observer (Ohnishi), discretized for a zero-order-hold torque and an encoder
//! whose count difference gives the mean velocity of each period (see the crate docs).

use crate::math::exp;
use crate::params::ParamError;

/// Estimates the lumped disturbance `τ_d` of the nominal plant `J_n q̈ = τ − τ_d` from the applied
/// torque and the measured mean velocity, through the low-pass `Q(s) = g/(s + g)`.
///
/// Per period call [`update`](Self::update) with the new mean velocity, compute the command with
/// the estimate, then [`push_torque`](Self::push_torque) with the torque actually applied.
#[derive(Clone, Copy, Debug)]
pub struct DisturbanceObserver {
    nominal_inertia: f64,
    dt: f64,
    /// Pole of the discrete low-pass, `exp(−g dt)`.
    a: f64,
    /// Applied torques of the last two periods, `τ_{k−1}` and `τ_{k−2}`.
    tau1: f64,
    tau2: f64,
    /// Mean velocity of the previous period `ω_{k−1}`.
    w_prev: f64,
    primed: bool,
    estimate: f64,
    acceleration: f64,
}

impl DisturbanceObserver {
    /// An observer with nominal inertia `J_n` [kg·m²], cut-off `g` [rad/s] and period `dt` \[s\].
    pub fn new(nominal_inertia: f64, cutoff: f64, dt: f64) -> Result<Self, ParamError> {
        for (name, value) in [
            ("nominal_inertia", nominal_inertia),
            ("observer_cutoff", cutoff),
            ("dt", dt),
        ] {
            if !value.is_finite() {
                return Err(ParamError::NotFinite { name, value });
            }
            if value <= 0.0 {
                return Err(ParamError::NotPositive { name, value });
            }
        }
        if cutoff * dt > 1.0 {
            return Err(ParamError::ObserverTooFast { g_dt: cutoff * dt });
        }
        Ok(DisturbanceObserver {
            nominal_inertia,
            dt,
            a: exp(-cutoff * dt),
            tau1: 0.0,
            tau2: 0.0,
            w_prev: 0.0,
            primed: false,
            estimate: 0.0,
            acceleration: 0.0,
        })
    }

    /// Takes the mean velocity `ω_k` of the period just ended [rad/s] and returns the new
    /// estimate `τ̂_d` [N·m].
    ///
    /// `d_k = (τ_{k−1} + τ_{k−2})/2 − J_n (ω_k − ω_{k−1})/dt` is exact for a constant disturbance
    /// of the nominal plant under a zero-order-hold torque; then `τ̂_k = a τ̂_{k−1} + (1−a) d_k`.
    pub fn update(&mut self, mean_velocity: f64) -> f64 {
        if !self.primed {
            // No previous period yet: nothing has been measured, the estimate stays.
            self.w_prev = mean_velocity;
            self.primed = true;
            return self.estimate;
        }
        let accel = (mean_velocity - self.w_prev) / self.dt;
        self.w_prev = mean_velocity;
        let raw = 0.5 * (self.tau1 + self.tau2) - self.nominal_inertia * accel;
        self.estimate = self.a * self.estimate + (1.0 - self.a) * raw;
        self.acceleration = self.a * self.acceleration + (1.0 - self.a) * accel;
        self.estimate
    }

    /// Starts the observer in the steady state of a joint at rest transmitting `torque`
    /// [N·m]: the estimate and the last two applied torques set to it (a rotor at rest
    /// carries its load's torque as disturbance, and the motor has been supplying it). Call
    /// before the first [`update`](Self::update); without it the estimate starts at zero and
    /// a loaded joint drops its load for the observer's time constant `1/g`.
    pub fn start_at_rest(&mut self, torque: f64) {
        self.tau1 = torque;
        self.tau2 = torque;
        self.estimate = torque;
    }

    /// Records the torque applied during the coming period (after saturation) [N·m].
    pub fn push_torque(&mut self, applied: f64) {
        self.tau2 = self.tau1;
        self.tau1 = applied;
    }

    /// The current estimate `τ̂_d` [N·m].
    pub fn estimate(&self) -> f64 {
        self.estimate
    }

    /// The measured acceleration through the same low-pass `Q` [rad/s²].
    pub fn acceleration(&self) -> f64 {
        self.acceleration
    }

    /// Forgets all history (estimate, torques, velocity).
    pub fn reset(&mut self) {
        self.tau1 = 0.0;
        self.tau2 = 0.0;
        self.w_prev = 0.0;
        self.primed = false;
        self.estimate = 0.0;
        self.acceleration = 0.0;
    }
}
