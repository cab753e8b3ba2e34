//! The wheel-equivalent joint of eq. 8 and the wheel-torque map of eq. 9.
//!
//! The controller's model drives the base by one 2-DOF joint with velocity `v = [ω_z, v_x]`
//! (base frame), so its generalized force is `(m_z, f_x)`: yaw moment about the axle centre and
//! forward force. Eq. 9 writes the same map with the vector ordered `(f_x, m_z)`:
//!
//! ```text
//! τ_L = R/2 · f_x − R/(2W) · m_z        τ_R = R/2 · f_x + R/(2W) · m_z        (eq. 9)
//! ```
//!
//! with `R` the wheel radius and `W` half the track, both wheel axes along +y and a positive
//! wheel torque driving forward. It is the statics of the base: each wheel pushes the ground
//! with `τ/R` forward at `y = ±W`, so `f_x = (τ_L + τ_R)/R` and `m_z = W (τ_R − τ_L)/R`.
//! The state of the equivalent joint is the odometry: `q = [x, y, θ]`, `v = [ω_z, v_x]`, given by
//! the caller as the base joint's part of the sensed state.

/// Wheel geometry of a two-wheeled base (eq. 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// Wheel radius `R` \[m\].
    pub radius: f64,
    /// Half the distance between the wheels `W` \[m\].
    pub half_track: f64,
}

impl WheelGeometry {
    /// Eq. 9: wheel torques `[τ_L, τ_R]` [N m] from the equivalent joint's generalized force
    /// `[m_z, f_x]` (in the joint's own order: yaw moment first).
    #[inline]
    pub fn wheel_torques(&self, base_force: [f64; 2]) -> [f64; 2] {
        let [m_z, f_x] = base_force;
        let (r, w) = (self.radius, self.half_track);
        [
            r / (2.0 * w) * (w * f_x - m_z),
            r / (2.0 * w) * (w * f_x + m_z),
        ]
    }

    /// The inverse of eq. 9: the generalized force `[m_z, f_x]` that the wheel torques
    /// `[τ_L, τ_R]` exert on the equivalent joint.
    #[inline]
    pub fn base_force(&self, wheel_torques: [f64; 2]) -> [f64; 2] {
        let [tl, tr] = wheel_torques;
        let (r, w) = (self.radius, self.half_track);
        [w * (tr - tl) / r, (tl + tr) / r]
    }

    /// Wheel angular velocities `[φ̇_L, φ̇_R]` [rad/s] for the equivalent joint's velocity
    /// `[ω_z, v_x]` (rolling without slipping); the dual of [`base_force`](Self::base_force).
    #[inline]
    pub fn wheel_speeds(&self, base_velocity: [f64; 2]) -> [f64; 2] {
        let [w_z, v_x] = base_velocity;
        let (r, w) = (self.radius, self.half_track);
        [(v_x - w * w_z) / r, (v_x + w * w_z) / r]
    }

    /// Odometry velocity `[ω_z, v_x]` of the equivalent joint from the wheel speeds.
    #[inline]
    pub fn base_velocity(&self, wheel_speeds: [f64; 2]) -> [f64; 2] {
        let [pl, pr] = wheel_speeds;
        let (r, w) = (self.radius, self.half_track);
        [r * (pr - pl) / (2.0 * w), r * (pl + pr) / 2.0]
    }
}

/// The wheel map of a controller: geometry, the DOFs of the base joint and the wheel torque
/// limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelConfig {
    /// Geometry of eq. 9.
    pub geometry: WheelGeometry,
    /// Each wheel's torque limit [N m], if any (the URDF's wheel `effort`).
    pub max_torque: Option<f64>,
}
