//! Spatial algebra (Featherstone), with every 6-vector ordered `[angular; linear]`.
//!
//! - [`Motion`]: a spatial velocity or acceleration `[ω; v]`, `v` being the velocity of the point
//!   at the origin of the frame it is expressed in.
//! - [`Force`]: a spatial force `[n; f]`, `n` the moment about that origin.
//! - [`Se3`]: the pose of a frame B in a frame A (`p_A = R p_B + t`); it acts on motions, forces and
//!   inertias expressed in B to give them in A (the Plücker transforms `ᴬX_B` and `ᴬX_B*`).
//! - [`Inertia`]: a rigid-body inertia kept compact (mass, centre of mass, rotational inertia about
//!   the centre of mass), which transforms and adds exactly without 6×6 products.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

/// The skew-symmetric matrix `[a]×` such that `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A spatial motion vector `[ω; v]` (velocity, acceleration, or a motion-subspace column).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Angular part ω.
    pub ang: Vector3<f64>,
    /// Linear part: the velocity of the point at the frame origin.
    pub lin: Vector3<f64>,
}

/// A spatial force vector `[n; f]` (wrench), the moment `n` taken about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Moment about the frame origin.
    pub ang: Vector3<f64>,
    /// Force.
    pub lin: Vector3<f64>,
}

macro_rules! vector_ops {
    ($t:ident) => {
        impl $t {
            /// The zero vector.
            #[inline]
            pub fn zero() -> Self {
                Self {
                    ang: Vector3::zeros(),
                    lin: Vector3::zeros(),
                }
            }
            /// Builds from the angular and linear parts.
            #[inline]
            pub fn new(ang: Vector3<f64>, lin: Vector3<f64>) -> Self {
                Self { ang, lin }
            }
            /// As a 6-vector `[angular; linear]`.
            #[inline]
            pub fn to_vector(&self) -> Vector6<f64> {
                Vector6::new(
                    self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z,
                )
            }
            /// From a 6-vector `[angular; linear]`.
            #[inline]
            pub fn from_vector(v: &Vector6<f64>) -> Self {
                Self {
                    ang: Vector3::new(v[0], v[1], v[2]),
                    lin: Vector3::new(v[3], v[4], v[5]),
                }
            }
            /// Component `k` of `[angular; linear]`.
            #[inline]
            pub fn get(&self, k: usize) -> f64 {
                if k < 3 {
                    self.ang[k]
                } else {
                    self.lin[k - 3]
                }
            }
        }
        impl core::ops::Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t {
                    ang: self.ang + o.ang,
                    lin: self.lin + o.lin,
                }
            }
        }
        impl core::ops::AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.ang += o.ang;
                self.lin += o.lin;
            }
        }
        impl core::ops::Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t {
                    ang: self.ang - o.ang,
                    lin: self.lin - o.lin,
                }
            }
        }
        impl core::ops::SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.ang -= o.ang;
                self.lin -= o.lin;
            }
        }
        impl core::ops::Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t {
                    ang: -self.ang,
                    lin: -self.lin,
                }
            }
        }
        impl core::ops::Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t {
                    ang: self.ang * s,
                    lin: self.lin * s,
                }
            }
        }
    };
}
vector_ops!(Motion);
vector_ops!(Force);

impl Motion {
    /// Motion cross product `self ×ₘ m` (RBDA eq. 2.31): the rate of change of `m` seen from a
    /// frame moving with velocity `self`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// Force cross product `self ×* f` (RBDA eq. 2.32).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// The scalar product with a force: power.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

/// A rigid transform: the pose of frame B in frame A, `p_A = rot · p_B + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation taking B coordinates to A coordinates.
    pub rot: Matrix3<f64>,
    /// Position of B's origin in A.
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }
    /// Builds from a rotation matrix and a translation.
    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }
    /// A pure translation.
    #[inline]
    pub fn from_translation(trans: Vector3<f64>) -> Self {
        Self {
            rot: Matrix3::identity(),
            trans,
        }
    }
    /// From URDF's `xyz` and fixed-axis `rpy` (roll about x, then pitch about y, then yaw about z).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self {
            rot: *r.matrix(),
            trans: Vector3::from(xyz),
        }
    }
    /// From a unit quaternion (B to A) and a translation.
    pub fn from_quaternion(q: &UnitQuaternion<f64>, trans: Vector3<f64>) -> Self {
        Self {
            rot: *q.to_rotation_matrix().matrix(),
            trans,
        }
    }
    /// Composition: `self * other` is the pose of C in A when `self` is B in A and `other` C in B.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }
    /// The inverse: the pose of A in B.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }
    /// `self⁻¹ * other` without forming the inverse.
    #[inline]
    pub fn inv_compose(&self, other: &Se3) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt * other.rot,
            trans: rt * (other.trans - self.trans),
        }
    }
    /// A point given in B, in A.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
    /// A point given in A, in B.
    #[inline]
    pub fn inv_act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot.tr_mul(&(p - self.trans))
    }
    /// A motion given in B, in A (`ᴬX_B m`).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            ang,
            lin: self.rot * m.lin + self.trans.cross(&ang),
        }
    }
    /// A motion given in A, in B (`ᴮX_A m`).
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.rot.tr_mul(&m.ang),
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
        }
    }
    /// A force given in B, in A (`ᴬX_B* f`).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force {
            ang: self.rot * f.ang + self.trans.cross(&lin),
            lin,
        }
    }
    /// A force given in A, in B (`ᴮX_A* f`).
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
            lin: self.rot.tr_mul(&f.lin),
        }
    }
    /// The 6×6 motion transform `ᴬX_B`, `[angular; linear]`.
    pub fn to_motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&self.trans) * self.rot));
        x
    }
    /// Transforms a symmetric 6×6 motion-to-force operator (an articulated inertia) given in B
    /// into A: `ᴬX_B* M ᴮX_A`, computed by 3×3 blocks.
    pub fn act_matrix6(&self, m: &Matrix6<f64>) -> Matrix6<f64> {
        let r = &self.rot;
        let a = m.fixed_view::<3, 3>(0, 0);
        let b = m.fixed_view::<3, 3>(0, 3);
        let c = m.fixed_view::<3, 3>(3, 3);
        // Rotate into A's axes, still about B's origin (A and C symmetric: half of R X Rᵀ).
        let ar = mul_transpose_symmetric(&(r * a), r);
        let br = r * b * r.transpose();
        let cr = mul_transpose_symmetric(&(r * c), r);
        // Move the reference point from B's origin to A's: with T = [t]×,
        // A' = A + K + Kᵀ − T C T with K = T Bᵀ, and B' = B + T C. Products by T are column
        // cross products, and − (T C) T = (T (T C)ᵀ)ᵀ.
        let t = &self.trans;
        let tc = cross_columns(t, &cr);
        let k = cross_columns(t, &br.transpose());
        let a2 = ar + k + k.transpose() + cross_columns(t, &tc.transpose()).transpose();
        let b2 = br + tc;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a2);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b2);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b2.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&cr);
        out
    }
}

/// `x rᵀ` when it is known to be symmetric (`x = r s` with `s` symmetric): the upper triangle,
/// mirrored.
#[inline]
pub(crate) fn mul_transpose_symmetric(x: &Matrix3<f64>, r: &Matrix3<f64>) -> Matrix3<f64> {
    let mut o = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = x[(i, 0)] * r[(j, 0)] + x[(i, 1)] * r[(j, 1)] + x[(i, 2)] * r[(j, 2)];
            o[(i, j)] = v;
            o[(j, i)] = v;
        }
    }
    o
}

/// `[t]× m`, column by column.
#[inline]
fn cross_columns(t: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        t.cross(&m.column(0)),
        t.cross(&m.column(1)),
        t.cross(&m.column(2)),
    ])
}

/// A rigid-body spatial inertia, kept as mass, centre of mass and rotational inertia about the
/// centre of mass, all in the coordinates of the frame it is expressed in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass [m].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass [kg·m²], symmetric.
    pub rot: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// No mass, no inertia.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }
    /// Builds from mass, centre of mass and rotational inertia about the centre of mass.
    pub fn new(mass: f64, com: Vector3<f64>, rot: Matrix3<f64>) -> Self {
        Self { mass, com, rot }
    }
    /// A homogeneous box of mass `mass` and edge lengths `size`, centred at the frame's origin
    /// with its edges along the axes.
    pub fn solid_box(mass: f64, size: [f64; 3]) -> Self {
        let [a, b, c] = size;
        let k = mass / 12.0;
        Self::new(
            mass,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(
                k * (b * b + c * c),
                k * (a * a + c * c),
                k * (a * a + b * b),
            )),
        )
    }
    /// The momentum `I v` of a body moving with `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        // Linear momentum m (v_O + ω × c); angular momentum about O: I_c ω + c × h.
        let h = (v.lin + v.ang.cross(&self.com)) * self.mass;
        Force {
            ang: self.rot * v.ang + self.com.cross(&h),
            lin: h,
        }
    }
    /// This inertia, given in B, expressed in A.
    #[inline]
    pub fn transformed(&self, x: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            com: x.act_point(&self.com),
            rot: mul_transpose_symmetric(&(x.rot * self.rot), &x.rot),
        }
    }
    /// This inertia, given in A, expressed in B.
    #[inline]
    pub fn inv_transformed(&self, x: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            com: x.inv_act_point(&self.com),
            rot: x.rot.transpose() * self.rot * x.rot,
        }
    }
    /// The inertia of two bodies rigidly joined, both expressed in the same frame.
    pub fn add(&self, o: &Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                rot: self.rot + o.rot,
            };
        }
        let c = (self.com * self.mass + o.com * o.mass) / m;
        let d1 = self.com - c;
        let d2 = o.com - c;
        let parallel = |d: &Vector3<f64>, mass: f64| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
        };
        Inertia {
            mass: m,
            com: c,
            rot: self.rot + o.rot + parallel(&d1, self.mass) + parallel(&d2, o.mass),
        }
    }
    /// The rotational inertia about the frame origin.
    pub fn rot_about_origin(&self) -> Matrix3<f64> {
        let c = &self.com;
        self.rot + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
    }
    /// The 6×6 spatial inertia matrix `[angular; linear]` about the frame origin.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let cx = skew(&self.com) * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.rot_about_origin());
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&cx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&cx.transpose());
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        out
    }
    /// Kinetic energy `½ vᵀ I v`.
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

/// Rotation matrix of angle `angle` about the unit axis `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The exponential map of SE(3): the pose reached after moving for unit time with the constant
/// body-frame twist `[ω; v]`.
pub fn exp6(twist: &Motion) -> Se3 {
    let w = twist.ang;
    let th2 = w.norm_squared();
    let th = th2.sqrt();
    let k = skew(&w);
    let k2 = k * k;
    // Series for small angles keep the map smooth at zero.
    let (a, b, c) = if th < 1e-6 {
        (1.0 - th2 / 6.0, 0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        (
            th.sin() / th,
            (1.0 - th.cos()) / th2,
            (th - th.sin()) / (th2 * th),
        )
    };
    let rot = Matrix3::identity() + k * a + k2 * b;
    let vmat = Matrix3::identity() + k * b + k2 * c;
    Se3 {
        rot,
        trans: vmat * twist.lin,
    }
}

/// The logarithm of SE(3), inverse of [`exp6`]: the body-frame twist that reaches `m` in unit time.
pub fn log6(m: &Se3) -> Motion {
    let r = &m.rot;
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let th = cos.acos();
    let vee = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let w = if th < 1e-6 {
        vee * (0.5 + th * th / 12.0)
    } else if std::f64::consts::PI - th < 1e-6 {
        // Near π: take the axis from the quaternion (closed form, no iteration).
        let c = crate::joint::quaternion_from_rotation(r);
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(c[3], c[0], c[1], c[2]))
            .scaled_axis()
    } else {
        vee * (th / (2.0 * th.sin()))
    };
    let th = w.norm();
    let k = skew(&w);
    let vinv = if th < 1e-6 {
        Matrix3::identity() - k * 0.5 + k * k / 12.0
    } else {
        let half = 0.5 * th;
        let coef = (1.0 - half * half.cos() / half.sin()) / (th * th);
        Matrix3::identity() - k * 0.5 + k * k * coef
    };
    Motion {
        ang: w,
        lin: vinv * m.trans,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Se3 {
        Se3::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -0.7, 1.1])
    }

    #[test]
    fn motion_and_force_transforms_are_dual() {
        // Power is frame-independent: (X m)·(X* f) = m·f.
        let x = sample();
        let m = Motion::new(Vector3::new(0.1, 0.2, -0.3), Vector3::new(1.0, -2.0, 0.5));
        let f = Force::new(Vector3::new(-0.4, 0.6, 0.2), Vector3::new(3.0, 1.0, -1.0));
        let p1 = m.dot(&f);
        let p2 = x.act_motion(&m).dot(&x.act_force(&f));
        // Every check here: a rotation and a cross product of O(1) numbers, a few roundings of
        // ~1e-16 each; 1e-12 leaves margin and is far below any wrong sign or term (O(0.1)).
        assert!((p1 - p2).abs() < 1e-12);
        let back = x.inv_act_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-12);
        let mm = x.to_motion_matrix() * m.to_vector();
        assert!((mm - x.act_motion(&m).to_vector()).norm() < 1e-12);
    }

    #[test]
    fn inertia_transform_matches_matrix_form() {
        let x = sample();
        let inertia = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.03, 0.001, 0.002, 0.001, 0.04, -0.003, 0.002, -0.003, 0.05),
        );
        let xm = x.to_motion_matrix();
        let xinv = x.inverse().to_motion_matrix();
        // I_A = X_B^A* I_B X_A^B = X^{-T} I X^{-1}.
        let expect = xinv.transpose() * inertia.to_matrix() * xinv;
        let got = inertia.transformed(&x).to_matrix();
        // Two 6×6 products against the closed form, entries O(1) (mass 2.5 kg, lever 0.6 m):
        // round-off of a few 1e-16 per entry; 1e-12 leaves margin, as above.
        assert!((expect - got).norm() < 1e-12);
        let got6 = x.act_matrix6(&inertia.to_matrix());
        assert!((expect - got6).norm() < 1e-12);
        let _ = xm;
        let v = Motion::new(Vector3::new(0.3, -0.1, 0.2), Vector3::new(0.5, 0.1, -0.7));
        let h = inertia.mul_motion(&v).to_vector();
        assert!((h - inertia.to_matrix() * v.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn act_matrix6_transforms_an_articulated_inertia() {
        // An articulated inertia is no rigid-body one: I − u uᵀ / d has a full 6×6 structure
        // (the lower-right block is no longer m 1, the off-diagonal one no longer skew).
        let x = sample();
        let rigid = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.03, 0.001, 0.002, 0.001, 0.04, -0.003, 0.002, -0.003, 0.05),
        )
        .to_matrix();
        let u = rigid * Vector6::new(0.2, -0.7, 0.4, 0.1, 0.3, -0.2);
        let m = rigid - u * u.transpose() / (u.norm() * 3.0);
        let xinv = x.inverse().to_motion_matrix();
        let expect = xinv.transpose() * m * xinv;
        let got = x.act_matrix6(&m);
        // Two 6×6 products in another order: round-off ~1e-16 relative per entry, summed over
        // 36 entries and 6-term sums; 1e-13 relative leaves margin.
        assert!(
            (expect - got).norm() < 1e-13 * expect.norm(),
            "{got} vs {expect}"
        );
    }

    #[test]
    fn inertia_addition_is_exact() {
        let a = Inertia::new(1.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 0.01);
        let b = Inertia::new(
            3.0,
            Vector3::new(0.0, 0.2, -0.1),
            Matrix3::identity() * 0.02,
        );
        let s = a.add(&b);
        // The combined centre of mass and the parallel-axis terms of decimal data O(1): a few
        // roundings per entry; 1e-12 leaves margin.
        assert!((s.to_matrix() - a.to_matrix() - b.to_matrix()).norm() < 1e-12);
    }

    #[test]
    fn exp_log_round_trip() {
        for tw in [
            Motion::new(Vector3::new(0.3, -0.2, 0.9), Vector3::new(0.1, 0.5, -0.4)),
            Motion::new(Vector3::new(1e-9, 0.0, 0.0), Vector3::new(0.1, 0.5, -0.4)),
            Motion::new(Vector3::new(0.0, 3.0, 0.0), Vector3::new(0.0, 0.0, 1.0)),
        ] {
            let m = exp6(&tw);
            let back = log6(&m);
            // exp and log of SE(3), near π (3 rad) and near zero (1e-9 rad) too: round-off
            // amplified near π (measured 1.1e-14); 1e-12.
            assert!(
                (back.to_vector() - tw.to_vector()).norm() < 1e-12,
                "{back:?} vs {tw:?}"
            );
        }
    }

    #[test]
    fn axis_angle_matches_nalgebra() {
        let axis = Vector3::new(0.2, -0.5, 0.8).normalize();
        let r = axis_angle(&axis, 0.7);
        let n = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.7);
        // Rodrigues' formula in two implementations, entries ≤ 1: a few roundings (~1e-16).
        assert!((r - n.matrix()).norm() < 1e-14);
    }
}
