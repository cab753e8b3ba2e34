//! What runs on the robot below GID: one board per drive (an IJU, or a plain current drive with
//! an optional friction feed-forward), and the state estimate from the encoders and the wheel
//! odometry. Only sensor readings come in; only torque commands go out.

use gid_iju::Iju;

/// What sits on one drive: its IJU, or nothing (a current-commanded motor).
pub(crate) struct Board {
    pub iju: Option<Iju>,
    /// Controller velocity index of this joint, `None` for a wheel.
    pub ctrl_v: Option<usize>,
    /// Controller configuration index, `None` for a wheel.
    pub ctrl_q: Option<usize>,
    /// Friction added to the command of a board without an IJU: Coulomb [N·m] and viscous
    /// [N·m·s] (the catalogue's, times the loop's `friction_compensation`; zero on an IJU).
    pub friction: [f64; 2],
    /// Joint angle per encoder count.
    pub rad_per_count: f64,
    /// Compliance `1/k` of the gear and sensor [rad/(N·m)] whose wind-up `τ_s/k` the joint
    /// estimate takes off the encoder's angle; 0: the encoder's angle as it is.
    pub compliance: f64,
    /// The joint angle estimated last period [rad].
    pub prev_angle: f64,
    pub prev_counts: i32,
    /// Angle increment of the last period [rad].
    pub increment: f64,
    /// Filtered joint speed [rad/s].
    pub velocity: f64,
}

impl Board {
    /// The joint angle from the encoder's `counts` and the torque sensor's reading `tau_s`:
    /// `counts × angle per count − τ_s/k` (the encoder's angle when `compliance` is 0 or the
    /// reading is not finite).
    pub fn link_angle(&self, counts: i32, tau_s: f64) -> f64 {
        let theta = counts as f64 * self.rad_per_count;
        if self.compliance > 0.0 && tau_s.is_finite() {
            theta - self.compliance * tau_s
        } else {
            theta
        }
    }
}

/// Controller-side odometry of two wheels: the wheel-equivalent joint's state (eq. 8).
pub(crate) struct Odometry {
    pub radius: f64,
    pub half_track: f64,
    /// Drive indices of the left and right wheels.
    pub drives: [usize; 2],
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
    pub w: f64,
}

impl Odometry {
    /// Advances the unicycle by the exact wheel-angle increments (midpoint heading); the
    /// velocities come from the filtered wheel speeds.
    pub fn advance(&mut self, left: &Board, right: &Board) {
        let ds = self.radius * (left.increment + right.increment) / 2.0;
        let dth = self.radius * (right.increment - left.increment) / (2.0 * self.half_track);
        let mid = self.theta + 0.5 * dth;
        self.x += ds * mid.cos();
        self.y += ds * mid.sin();
        self.theta += dth;
        self.v = self.radius * (left.velocity + right.velocity) / 2.0;
        self.w = self.radius * (right.velocity - left.velocity) / (2.0 * self.half_track);
    }
}

/// The friction a board without an IJU adds to its command: Coulomb `f_c tanh(ω̂/ω_s)` plus
/// viscous `b ω̂`, from the estimated joint velocity `ω̂` (`friction = [f_c, b]`).
pub(crate) fn friction_feedforward(friction: [f64; 2], w: f64, speed: f64) -> f64 {
    friction[0] * (w / speed).tanh() + friction[1] * w
}

#[cfg(test)]
mod tests {
    use super::friction_feedforward;

    #[test]
    fn friction_feedforward_is_odd_zero_at_rest_and_tends_to_coulomb_plus_viscous() {
        let f = [0.1, 0.01];
        assert_eq!(friction_feedforward(f, 0.0, 0.05), 0.0);
        for w in [0.01, 0.3, 2.0, 15.0] {
            let p = friction_feedforward(f, w, 0.05);
            assert_eq!(p, -friction_feedforward(f, -w, 0.05));
            // tanh < 1: below Coulomb plus viscous, exactly (no tolerance).
            assert!(p > 0.0 && p <= 0.1 + 0.01 * w);
        }
        // Well above the blend speed: Coulomb plus viscous to rounding (tanh(40) is 1 in f64).
        let w = 2.0;
        assert!((friction_feedforward(f, w, 0.05) - (0.1 + 0.01 * w)).abs() < 1e-12);
        // Below it: linear in the speed, slope f_c / ω_s + b, to tanh(x) / x = 1 − x² / 3 with
        // x = 2e-3: 1.3e-6 relative; 1e-5 leaves margin.
        let w = 1e-4;
        let slope = 0.1 / 0.05 + 0.01;
        assert!((friction_feedforward(f, w, 0.05) / w - slope).abs() < 1e-5 * slope);
    }
}
