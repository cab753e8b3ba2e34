//! The IJU's parameters and their validation.

use core::fmt;

/// Everything an Idealized Joint Unit is configured with. All values SI, all torques and angles
/// at the joint side of the gear (what GID and the link see), not at the motor shaft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Control period `dt` \[s\] (250 µs in the paper).
    pub dt: f64,
    /// Assigned inertia `I_a` of eq. 11 [kg·m²]; > 0.
    pub inertia: f64,
    /// Assigned viscosity `ν_a` of eq. 11 [N·m·s/rad]; ≥ 0.
    pub viscosity: f64,
    /// Nominal inertia `J_n` of the observer [kg·m²]: the rotor and gear inertia seen at the
    /// joint side (`J_rotor N²`) as the designer knows it; > 0.
    pub nominal_inertia: f64,
    /// Cut-off `g` of the observer's low-pass [rad/s] (630 in the paper); > 0 with `g·dt ≤ 1`.
    pub observer_cutoff: f64,
    /// Cut-off of the low-pass on the encoder velocity used in eq. 11, in the velocity limit and
    /// in the output [rad/s]; > 0.
    pub velocity_filter_cutoff: f64,
    /// Encoder counts per revolution of the joint (for an encoder on the motor shaft: counts per
    /// motor turn times the gear ratio); > 0.
    pub encoder_counts_per_rev: u32,
    /// Saturation of the torque command (the motor's current limit seen at the joint) [N·m]; > 0.
    pub torque_limit: f64,
    /// Velocity limit `v_lim`: the unit does not accelerate beyond it and brakes above it
    /// [rad/s]; > 0.
    pub velocity_limit: f64,
    /// Rate `k_v` of the velocity limit's acceleration bound `k_v (v_lim − |q̇|)` [1/s]; > 0.
    pub velocity_limit_gain: f64,
    /// Velocity at which the unit faults [rad/s]; > `velocity_limit`.
    pub overspeed_trip: f64,
    /// Full scale of the torque sensor [N·m]: a reading at or beyond it is a fault; > 0.
    pub torque_sensor_range: f64,
    /// Stuck-encoder test: the motor torque minus the sensor torque beyond which a joint at rest
    /// must be accelerating (above any static friction) [N·m]; > 0.
    pub stuck_torque: f64,
    /// Stuck-encoder test: how long that may last without a single encoder count \[s\]; ≥ `dt`.
    pub stuck_time: f64,
    /// Damping of the safe state while the encoder is trusted [N·m·s/rad]; ≥ 0.
    pub safe_damping: f64,
}

impl Params {
    /// The values of the paper's evaluation (section VI-A): `I_a = 0.015 kg·m²`,
    /// `ν_a = 0.1 N·m·s/rad`, `g = 630 rad/s`, 4 kHz; the rest for the harmonic-drive joint that
    /// `gid-sim`'s actuator plant models (N = 100, 65 536 counts per motor turn, 5 N·m peak,
    /// 8.5 rad/s rated speed).
    pub fn paper() -> Self {
        Params {
            dt: crate::PAPER_PERIOD,
            inertia: 0.015,
            viscosity: 0.1,
            nominal_inertia: 0.020,
            observer_cutoff: crate::PAPER_OBSERVER_CUTOFF,
            velocity_filter_cutoff: 2000.0,
            encoder_counts_per_rev: 65_536 * 100,
            torque_limit: 5.0,
            velocity_limit: 8.5,
            velocity_limit_gain: 100.0,
            overspeed_trip: 10.5,
            torque_sensor_range: 5.0,
            stuck_torque: 1.0,
            stuck_time: 0.02,
            safe_damping: 0.5,
        }
    }

    /// Checks every value; the first one at fault is named in the error.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("dt", self.dt)?;
        positive("inertia", self.inertia)?;
        non_negative("viscosity", self.viscosity)?;
        positive("nominal_inertia", self.nominal_inertia)?;
        positive("observer_cutoff", self.observer_cutoff)?;
        positive("velocity_filter_cutoff", self.velocity_filter_cutoff)?;
        if self.encoder_counts_per_rev == 0 {
            return Err(ParamError::ZeroEncoderCounts);
        }
        positive("torque_limit", self.torque_limit)?;
        positive("velocity_limit", self.velocity_limit)?;
        positive("velocity_limit_gain", self.velocity_limit_gain)?;
        positive("overspeed_trip", self.overspeed_trip)?;
        positive("torque_sensor_range", self.torque_sensor_range)?;
        positive("stuck_torque", self.stuck_torque)?;
        positive("stuck_time", self.stuck_time)?;
        non_negative("safe_damping", self.safe_damping)?;
        let g_dt = self.observer_cutoff * self.dt;
        if g_dt > 1.0 {
            // Beyond one radian per sample the matched-pole filter no longer resembles the
            // continuous observer and the loop delay (about 1.5 samples) eats the phase margin.
            return Err(ParamError::ObserverTooFast { g_dt });
        }
        if self.overspeed_trip <= self.velocity_limit {
            return Err(ParamError::OverspeedBelowLimit {
                overspeed_trip: self.overspeed_trip,
                velocity_limit: self.velocity_limit,
            });
        }
        if self.stuck_time < self.dt {
            return Err(ParamError::StuckTimeBelowPeriod {
                stuck_time: self.stuck_time,
                dt: self.dt,
            });
        }
        Ok(())
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        Err(ParamError::NotFinite { name, value })
    } else if value <= 0.0 {
        Err(ParamError::NotPositive { name, value })
    } else {
        Ok(())
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        Err(ParamError::NotFinite { name, value })
    } else if value < 0.0 {
        Err(ParamError::Negative { name, value })
    } else {
        Ok(())
    }
}

/// Why a [`Params`] was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// A value that must be finite is NaN or infinite.
    NotFinite {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be > 0 is not.
    NotPositive {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A value that must be ≥ 0 is negative.
    Negative {
        /// The field at fault.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `encoder_counts_per_rev` is zero.
    ZeroEncoderCounts,
    /// `observer_cutoff · dt` exceeds 1 rad per sample.
    ObserverTooFast {
        /// The product found.
        g_dt: f64,
    },
    /// `overspeed_trip` is not above `velocity_limit`.
    OverspeedBelowLimit {
        /// The trip velocity found.
        overspeed_trip: f64,
        /// The velocity limit found.
        velocity_limit: f64,
    },
    /// `stuck_time` is shorter than one control period.
    StuckTimeBelowPeriod {
        /// The stuck time found.
        stuck_time: f64,
        /// The control period.
        dt: f64,
    },
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamError::NotFinite { name, value } => {
                write!(f, "IJU parameter `{name}` must be finite, found {value}")
            }
            ParamError::NotPositive { name, value } => {
                write!(f, "IJU parameter `{name}` must be > 0, found {value}")
            }
            ParamError::Negative { name, value } => {
                write!(f, "IJU parameter `{name}` must be >= 0, found {value}")
            }
            ParamError::ZeroEncoderCounts => {
                write!(f, "IJU parameter `encoder_counts_per_rev` must be > 0, found 0")
            }
            ParamError::ObserverTooFast { g_dt } => write!(
                f,
                "IJU parameters `observer_cutoff` * `dt` must be <= 1 rad per sample, found {g_dt}"
            ),
            ParamError::OverspeedBelowLimit {
                overspeed_trip,
                velocity_limit,
            } => write!(
                f,
                "IJU parameter `overspeed_trip` ({overspeed_trip} rad/s) must exceed \
                 `velocity_limit` ({velocity_limit} rad/s)"
            ),
            ParamError::StuckTimeBelowPeriod { stuck_time, dt } => write!(
                f,
                "IJU parameter `stuck_time` ({stuck_time} s) must be at least one period `dt` ({dt} s)"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ParamError {}
