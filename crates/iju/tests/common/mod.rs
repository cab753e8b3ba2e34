//! A rigid test joint for the IJU's own tests (the real actuator plant lives in `gid-sim`, which
//! this crate must not depend on): an inertia with optional Coulomb and viscous friction, an
//! external torque, an ideal torque sensor and an encoder of finite resolution.

#![allow(dead_code)]

use gid_iju::{Input, Params};

/// A rigid joint integrated with substeps of `dt / SUBSTEPS` under a zero-order-hold torque.
pub struct RigidJoint {
    pub inertia: f64,
    pub coulomb: f64,
    pub viscous: f64,
    pub q: f64,
    pub v: f64,
    /// External torque acting on the joint from the outside world [N·m].
    pub tau_ext: f64,
    /// Held at rest (the output locked): the sensor then reads the motor torque less friction.
    pub locked: bool,
    pub counts_per_rev: f64,
}

pub const SUBSTEPS: usize = 50;

impl RigidJoint {
    pub fn new(inertia: f64, counts_per_rev: u32) -> Self {
        RigidJoint {
            inertia,
            coulomb: 0.0,
            viscous: 0.0,
            q: 0.0,
            v: 0.0,
            tau_ext: 0.0,
            locked: false,
            counts_per_rev: counts_per_rev as f64,
        }
    }

    /// Counter value of the encoder.
    pub fn counts(&self) -> i32 {
        (self.q / core::f64::consts::TAU * self.counts_per_rev).floor() as i64 as i32
    }

    /// What the torque sensor between joint and world reads: the torque the joint transmits to
    /// the outside, `τ_s = −τ_e` when free; when locked, the motor torque less friction.
    pub fn sensor(&self, motor_torque: f64) -> f64 {
        if self.locked {
            let f = motor_torque.clamp(-self.coulomb, self.coulomb);
            motor_torque - f
        } else {
            -self.tau_ext
        }
    }

    /// Advances one control period `dt` with the motor torque held.
    pub fn advance(&mut self, motor_torque: f64, dt: f64) {
        if self.locked {
            return;
        }
        let h = dt / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let drive = motor_torque + self.tau_ext - self.viscous * self.v;
            let a = if self.v == 0.0 && drive.abs() <= self.coulomb {
                0.0
            } else {
                let sign = if self.v != 0.0 {
                    self.v.signum()
                } else {
                    drive.signum()
                };
                (drive - sign * self.coulomb) / self.inertia
            };
            let v_new = self.v + a * h;
            if self.v != 0.0 && v_new * self.v < 0.0 && self.coulomb > 0.0 {
                self.q += 0.5 * self.v * h;
                self.v = 0.0;
            } else {
                self.q += 0.5 * (self.v + v_new) * h;
                self.v = v_new;
            }
        }
    }

    pub fn input(&self, tau_a: f64, last_motor_torque: f64) -> Input {
        Input {
            tau_a,
            encoder_counts: self.counts(),
            joint_torque: self.sensor(last_motor_torque),
        }
    }
}

/// The paper's parameters with an encoder fine enough that quantization does not matter.
pub fn params() -> Params {
    Params {
        encoder_counts_per_rev: 1 << 30,
        ..Params::paper()
    }
}
