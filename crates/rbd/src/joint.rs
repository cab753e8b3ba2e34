//! Joint kinds: their configuration, motion subspace `S` and configuration-space operations.
//!
//! Every motion subspace here is constant in the child (successor) frame, so the joint bias
//! `c_J = Ṡ q̇` of RBDA section 4.4 is zero and the velocity-product term is `v × (S q̇)`.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::spatial::{axis_angle, exp6, log6, Force, Motion, Se3};

/// The kind of a (non-fixed) joint. Fixed URDF joints are merged into their parent body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about a unit axis of the joint frame; `nq = nv = 1`.
    Revolute {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Translation along a unit axis of the joint frame; `nq = nv = 1`.
    Prismatic {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// 6-DOF unactuated joint (translation 3 + spherical 3). `q = [x, y, z, qx, qy, qz, qw]`: the
    /// child origin in the parent frame and the unit quaternion child→parent. `v = [ω; v]`, the
    /// child's spatial velocity in child coordinates, so `S = 1₆`; `nq = 7`, `nv = 6`.
    Free,
    /// The wheel-equivalent 2-DOF joint of eq. 8 for a two-wheeled base: `q = [x, y, θ]` in the
    /// parent (world) plane, `v = [ω_z, v_x]` in the child (base) frame, `S₀` with the columns
    /// rot-z and trans-x. Non-holonomic: `q` is integrated from `v`, never differentiated.
    Planar,
}

impl JointKind {
    /// Dimension of the configuration.
    #[inline]
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Free => 7,
            JointKind::Planar => 3,
        }
    }
    /// Dimension of the velocity.
    #[inline]
    pub fn nv(&self) -> usize {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::Free => 6,
            JointKind::Planar => 2,
        }
    }
    /// A short name: `revolute`, `prismatic`, `free`, `planar`.
    pub fn name(&self) -> &'static str {
        match self {
            JointKind::Revolute { .. } => "revolute",
            JointKind::Prismatic { .. } => "prismatic",
            JointKind::Free => "free",
            JointKind::Planar => "planar",
        }
    }

    /// The joint transform `X_J(q)`: the pose of the child frame in the joint frame.
    #[inline]
    pub fn transform(&self, q: &[f64]) -> Se3 {
        match self {
            JointKind::Revolute { axis } => Se3::new(axis_angle(axis, q[0]), Vector3::zeros()),
            JointKind::Prismatic { axis } => Se3::from_translation(axis * q[0]),
            JointKind::Free => {
                let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
                Se3::from_quaternion(&quat, Vector3::new(q[0], q[1], q[2]))
            }
            JointKind::Planar => {
                let (s, c) = q[2].sin_cos();
                Se3::new(
                    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                    Vector3::new(q[0], q[1], 0.0),
                )
            }
        }
    }

    /// Column `k` of the motion subspace `S` in the child frame.
    #[inline]
    pub fn subspace_column(&self, k: usize) -> Motion {
        let z = Vector3::zeros();
        match self {
            JointKind::Revolute { axis } => Motion::new(*axis, z),
            JointKind::Prismatic { axis } => Motion::new(z, *axis),
            JointKind::Free => {
                let mut e = Vector3::zeros();
                e[k % 3] = 1.0;
                if k < 3 {
                    Motion::new(e, z)
                } else {
                    Motion::new(z, e)
                }
            }
            JointKind::Planar => {
                if k == 0 {
                    Motion::new(Vector3::z(), z)
                } else {
                    Motion::new(z, Vector3::x())
                }
            }
        }
    }

    /// `S q̇` (or `S q̈`): the joint's motion for the joint velocity `v`.
    #[inline]
    pub fn motion(&self, v: &[f64]) -> Motion {
        match self {
            JointKind::Revolute { axis } => Motion::new(axis * v[0], Vector3::zeros()),
            JointKind::Prismatic { axis } => Motion::new(Vector3::zeros(), axis * v[0]),
            JointKind::Free => Motion::new(
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(v[3], v[4], v[5]),
            ),
            JointKind::Planar => {
                Motion::new(Vector3::new(0.0, 0.0, v[0]), Vector3::new(v[1], 0.0, 0.0))
            }
        }
    }

    /// `Sᵀ f` written into `out` (length `nv`): the generalized force of a spatial force.
    #[inline]
    pub fn project_force(&self, f: &Force, out: &mut [f64]) {
        match self {
            JointKind::Revolute { axis } => out[0] = axis.dot(&f.ang),
            JointKind::Prismatic { axis } => out[0] = axis.dot(&f.lin),
            JointKind::Free => {
                out[..3].copy_from_slice(f.ang.as_slice());
                out[3..6].copy_from_slice(f.lin.as_slice());
            }
            JointKind::Planar => {
                out[0] = f.ang.z;
                out[1] = f.lin.x;
            }
        }
    }

    /// `q ⊕ v`: the configuration reached from `q` moving with the constant velocity `v` for
    /// unit time, written into `out`.
    pub fn integrate(&self, q: &[f64], v: &[f64], out: &mut [f64]) {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => out[0] = q[0] + v[0],
            JointKind::Free => {
                let m = self.transform(q);
                let d = exp6(&self.motion(v));
                let n = m.compose(&d);
                write_free(&n, q, out);
            }
            JointKind::Planar => {
                // The exact arc of a unicycle with constant (ω, v_x).
                let (w, u) = (v[0], v[1]);
                let th = q[2];
                let th1 = th + w;
                let (dx, dy) = if w.abs() < 1e-9 {
                    let mid = th + 0.5 * w;
                    (u * mid.cos(), u * mid.sin())
                } else {
                    (
                        u / w * (th1.sin() - th.sin()),
                        -u / w * (th1.cos() - th.cos()),
                    )
                };
                out[0] = q[0] + dx;
                out[1] = q[1] + dy;
                out[2] = th1;
            }
        }
    }

    /// `q1 ⊖ q0`: the velocity that takes `q0` to `q1` in unit time, written into `out`.
    ///
    /// For the wheel-equivalent joint the lateral component of the planar displacement has no
    /// velocity to express it (the wheels cannot slide sideways); it is dropped, so
    /// `integrate(q0, difference(q0, q1)) = q1` only when `q1` is reachable by one arc.
    pub fn difference(&self, q0: &[f64], q1: &[f64], out: &mut [f64]) {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => out[0] = q1[0] - q0[0],
            JointKind::Free => {
                let m0 = self.transform(q0);
                let m1 = self.transform(q1);
                let tw = log6(&m0.inv_compose(&m1));
                out[..3].copy_from_slice(tw.ang.as_slice());
                out[3..6].copy_from_slice(tw.lin.as_slice());
            }
            JointKind::Planar => {
                let m0 = self.transform(q0);
                let m1 = self.transform(q1);
                let tw = log6(&m0.inv_compose(&m1));
                out[0] = tw.ang.z;
                out[1] = tw.lin.x;
            }
        }
    }

    /// The neutral configuration (zero, identity quaternion), written into `out`.
    pub fn neutral(&self, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        if let JointKind::Free = self {
            out[6] = 1.0;
        }
    }

    /// Renormalizes the quaternion of a free joint (no-op for the others).
    pub fn normalize(&self, q: &mut [f64]) {
        if let JointKind::Free = self {
            let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
            if n > 0.0 {
                q[3..7].iter_mut().for_each(|x| *x /= n);
            }
        }
    }
}

/// The unit quaternion `[x, y, z, w]` of a rotation matrix, in closed form (Shepperd's method:
/// the largest of the four candidate pivots keeps it well conditioned). Unlike an iterative
/// projection it always terminates, even on a non-finite matrix (the result is then NaN).
pub fn quaternion_from_rotation(r: &Matrix3<f64>) -> nalgebra::Vector4<f64> {
    let t = r.trace();
    let (x, y, z, w) = if t > 0.0 {
        let s = (t + 1.0).sqrt() * 2.0;
        (
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
            0.25 * s,
        )
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = (1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt() * 2.0;
        (
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(2, 1)] - r[(1, 2)]) / s,
        )
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = (1.0 + r[(1, 1)] - r[(0, 0)] - r[(2, 2)]).sqrt() * 2.0;
        (
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
        )
    } else {
        let s = (1.0 + r[(2, 2)] - r[(0, 0)] - r[(1, 1)]).sqrt() * 2.0;
        (
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        )
    };
    let v = nalgebra::Vector4::new(x, y, z, w);
    v / v.norm()
}

fn write_free(m: &Se3, q_prev: &[f64], out: &mut [f64]) {
    let mut c = quaternion_from_rotation(&m.rot); // [x, y, z, w]
                                                  // Keep the hemisphere of the previous quaternion so that small steps stay small.
    let prev = nalgebra::Vector4::new(q_prev[3], q_prev[4], q_prev[5], q_prev[6]);
    if c.dot(&prev) < 0.0 {
        c = -c;
    }
    out[0] = m.trans.x;
    out[1] = m.trans.y;
    out[2] = m.trans.z;
    out[3] = c[0];
    out[4] = c[1];
    out[5] = c[2];
    out[6] = c[3];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_from_rotation_matches_nalgebra_and_terminates_on_nan() {
        for rpy in [
            [0.3, -0.2, 0.9],
            [3.1, 0.1, -0.2],
            [0.0, 3.1, 0.0],
            [0.1, 0.2, 3.13],
            [0.0, 0.0, 0.0],
        ] {
            let r = crate::spatial::Se3::from_xyz_rpy([0.0; 3], rpy).rot;
            let q = quaternion_from_rotation(&r);
            let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
            // A quaternion and back, entries ≤ 1, near π too: a few roundings (measured
            // 3.9e-16); 1e-12.
            assert!(
                (uq.to_rotation_matrix().matrix() - r).norm() < 1e-12,
                "{rpy:?}"
            );
        }
        let nan = Matrix3::from_element(f64::NAN);
        assert!(quaternion_from_rotation(&nan).iter().all(|x| x.is_nan()));
    }

    #[test]
    fn free_integrate_difference_round_trip() {
        let j = JointKind::Free;
        let q0 = [0.1, -0.3, 0.5, 0.1, 0.2, -0.3, 0.927_361_849_549_570_3];
        let mut q0n = q0;
        j.normalize(&mut q0n);
        let v = [0.3, -0.2, 0.1, 0.5, 0.4, -0.6];
        let mut q1 = [0.0; 7];
        j.integrate(&q0n, &v, &mut q1);
        let mut d = [0.0; 6];
        j.difference(&q0n, &q1, &mut d);
        // exp then log of SE(3) on O(1) numbers: round-off (measured 2.2e-16); 1e-13.
        for k in 0..6 {
            assert!((d[k] - v[k]).abs() < 1e-13, "{d:?} vs {v:?}");
        }
    }

    #[test]
    fn planar_integrate_follows_the_arc() {
        let j = JointKind::Planar;
        let q0 = [0.2, -0.1, 0.3];
        let v = [0.8, 0.5];
        let mut q1 = [0.0; 3];
        j.integrate(&q0, &v, &mut q1);
        let mut d = [0.0; 2];
        j.difference(&q0, &q1, &mut d);
        // The arc's closed form and its inverse on O(1) numbers: round-off (measured 2.2e-16);
        // 1e-13.
        assert!(
            (d[0] - v[0]).abs() < 1e-13 && (d[1] - v[1]).abs() < 1e-13,
            "{d:?}"
        );
        // Many small straight steps converge to the same arc.
        let mut q = q0;
        let n = 20000;
        for _ in 0..n {
            let mut next = [0.0; 3];
            let th = q[2];
            next[0] = q[0] + v[1] / n as f64 * th.cos();
            next[1] = q[1] + v[1] / n as f64 * th.sin();
            next[2] = th + v[0] / n as f64;
            q = next;
        }
        // Euler's steps lag the heading by half a step: first order, ~|v_x| |ω| / (2n) = 1e-5
        // (measured 7.4e-6); 2e-5.
        for k in 0..3 {
            assert!((q[k] - q1[k]).abs() < 2e-5, "{q:?} vs {q1:?}");
        }
    }
}
