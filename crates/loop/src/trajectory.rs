//! Minimum-jerk pose trajectories: what a phase moves a target along.

use gid_rbd::Se3;
use nalgebra::{Rotation3, Vector3};

/// Minimum-jerk blend `s(τ)`, `ṡ`, `s̈` for `τ = (t − t0)/T`: 0 before `t0`, 1 after `t0 + T`,
/// at rest at both ends.
pub fn min_jerk(t: f64, t0: f64, duration: f64) -> (f64, f64, f64) {
    if duration <= 0.0 || t >= t0 + duration {
        return (1.0, 0.0, 0.0);
    }
    if t <= t0 {
        return (0.0, 0.0, 0.0);
    }
    let x = (t - t0) / duration;
    let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / duration;
    let dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x * x) / (duration * duration);
    (s, ds, dds)
}

/// A pose trajectory from `a` to `b` over `[t0, t0 + duration]`: min-jerk in position and
/// along the rotation's geodesic.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    /// Start pose (world).
    pub a: Se3,
    /// End pose (world).
    pub b: Se3,
    /// Start time [s].
    pub t0: f64,
    /// Duration [s] (0: a step to `b`).
    pub duration: f64,
}

impl Segment {
    /// Resting at `pose`.
    pub fn rest(pose: Se3) -> Segment {
        Segment {
            a: pose,
            b: pose,
            t0: 0.0,
            duration: 0.0,
        }
    }

    /// Pose, `[ω; v]` and `[ω̇; a]` (world) at `t`.
    pub fn at(&self, t: f64) -> (Se3, [f64; 6], [f64; 6]) {
        let (s, ds, dds) = min_jerk(t, self.t0, self.duration);
        let dp = self.b.trans - self.a.trans;
        let w: Vector3<f64> = gid_control::log3(&(self.b.rot * self.a.rot.transpose()));
        let rot = *Rotation3::new(w * s).matrix() * self.a.rot;
        let pose = Se3::new(rot, self.a.trans + dp * s);
        let (v, a) = (dp * ds, dp * dds);
        let (om, al) = (w * ds, w * dds);
        (
            pose,
            [om.x, om.y, om.z, v.x, v.y, v.z],
            [al.x, al.y, al.z, a.x, a.y, a.z],
        )
    }

    /// When it ends [s].
    pub fn end(&self) -> f64 {
        self.t0 + self.duration.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn min_jerk_rests_at_both_ends_and_its_derivatives_are_consistent() {
        let (t0, d) = (1.0, 2.0);
        assert_eq!(min_jerk(0.5, t0, d), (0.0, 0.0, 0.0));
        assert_eq!(min_jerk(3.5, t0, d), (1.0, 0.0, 0.0));
        let h = 1e-6;
        for k in 1..20 {
            let t = t0 + d * k as f64 / 20.0;
            let (s, ds, dds) = min_jerk(t, t0, d);
            let (sp, dsp, _) = min_jerk(t + h, t0, d);
            let (sm, dsm, _) = min_jerk(t - h, t0, d);
            // Central differences, h = 1e-6: truncation h² s⃛ / 6 ~ 1e-12 (s⃛ ≤ 60 / d³ = 7.5),
            // round-off a few ε / h ~ 1e-10 on values O(1) (measured up to 4.7e-10 and 2.1e-10):
            // 5e-9.
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 5e-9);
            assert!(((dsp - dsm) / (2.0 * h) - dds).abs() < 5e-9);
            assert!((0.0..=1.0).contains(&s));
        }
        // Symmetric about the middle.
        let (a, _, _) = min_jerk(t0 + 0.3 * d, t0, d);
        let (b, _, _) = min_jerk(t0 + 0.7 * d, t0, d);
        // The polynomial's symmetry, evaluated twice: round-off on O(1).
        assert!((a + b - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_segment_ends_at_its_pose_and_turns_along_the_geodesic() {
        let a = Se3::new(Matrix3::identity(), Vector3::new(0.1, 0.2, 0.3));
        let rot = *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.8).matrix();
        let b = Se3::new(rot, Vector3::new(0.5, -0.2, 0.3));
        let seg = Segment {
            a,
            b,
            t0: 0.0,
            duration: 1.0,
        };
        let (end, v, _) = seg.at(1.0);
        // At s = 1 the geodesic's exponential lands on b: round-off of exp/log on O(1).
        assert!((end.trans - b.trans).norm() < 1e-12 && (end.rot - b.rot).norm() < 1e-12);
        assert!(v.iter().all(|x| *x == 0.0));
        let (mid, v, _) = seg.at(0.5);
        // Halfway in time is halfway in angle about z, and ω is along z.
        let angle = mid.rot[(1, 0)].atan2(mid.rot[(0, 0)]);
        // Half of 0.8 rad through log/exp and atan2, and ω's x, y (zero about z): round-off.
        assert!((angle - 0.4).abs() < 1e-12, "{angle}");
        assert!(v[0].abs() < 1e-12 && v[1].abs() < 1e-12 && v[2] > 0.0);
        // Velocity equals the pose's finite difference.
        let h = 1e-6;
        let (p1, _, _) = seg.at(0.5 + h);
        let (p0, _, _) = seg.at(0.5 - h);
        let fd = (p1.trans - p0.trans) / (2.0 * h);
        // As for min_jerk above: positions O(0.5) m, round-off ε · 0.5 / h ~ 1e-10 (measured
        // 1e-11), truncation ~1e-12: 1e-9.
        assert!((fd - Vector3::new(v[3], v[4], v[5])).norm() < 1e-9);
    }
}
