//! What the robot handles besides itself: one rigid box on its own 6-DOF free joint, static
//! supports it can rest on (a table top, the floor), and the robot's contact pads that can
//! touch it (DESIGN.md section 4: "an object can slip and fall").
//!
//! # The contact model
//! Every contact is a *point* of one body inside a *box* of another:
//! - each pad is a square plate on a robot link, sampled at its four corners, tested against the
//!   object's box;
//! - the object's eight corners are tested against every support's box (axis-aligned, static).
//!
//! A point inside a box by a depth `δ` (to the nearest face, whose outward normal `n` is the
//! contact normal) gets:
//! - **normal force** `f_n = max(0, k δ + c δ̇)`: a linear spring-damper with no adhesion (the
//!   compliance of a rubber pad or of a cardboard box's face), applied as a known force in the
//!   smooth part of the step, as the casters' suspension is;
//! - **Coulomb friction** with that normal force: the tangential impulse that stops the points'
//!   relative sliding if it lies inside the friction cone `|f_t| ≤ μ f_n`, else the one on the
//!   cone's edge that dissipates most (sliding). It is solved implicitly at the velocity level,
//!   in the same convex QP as the wheels' rolling contacts (maximal dissipation with the normal
//!   force given). The cone is the regular octagon inscribed in the circle of radius `μ f_n`, so
//!   the plant never lets a contact hold more than Coulomb allows (at most 7.6 % less in the
//!   octagon's worst directions).
//!
//! A squeeze too weak for the load therefore lets the object slide, and an object nobody holds
//! falls onto what is under it.

use gid_rbd::Se3;
use nalgebra::Vector3;

/// The object: a homogeneous box on a free joint.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxObject {
    /// Body (link) name in the plant's model; human forces name it.
    pub name: String,
    /// Edge lengths `[x, y, z]` in its own frame [m].
    pub size: Vector3<f64>,
    /// Mass [kg].
    pub mass: f64,
    /// Initial pose of its centre (world).
    pub pose: Se3,
}

/// A static support: an axis-aligned box fixed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Support {
    /// Name, for reports.
    pub name: String,
    /// Centre (world) [m].
    pub centre: Vector3<f64>,
    /// Edge lengths (world axes) [m].
    pub size: Vector3<f64>,
}

impl Support {
    /// A table top: a slab of thickness `thickness` whose top face is at height `top`, centred
    /// at `(x, y)`, with the horizontal size `[sx, sy]`.
    pub fn table_top(name: &str, x: f64, y: f64, top: f64, size: [f64; 2], thickness: f64) -> Self {
        Support {
            name: name.into(),
            centre: Vector3::new(x, y, top - 0.5 * thickness),
            size: Vector3::new(size[0], size[1], thickness),
        }
    }

    /// The floor (z = 0), as a very large slab.
    pub fn floor() -> Self {
        Support {
            name: "floor".into(),
            centre: Vector3::new(0.0, 0.0, -0.5),
            size: Vector3::new(1e3, 1e3, 1.0),
        }
    }
}

/// A square contact pad on a robot link.
#[derive(Clone, Debug, PartialEq)]
pub struct Pad {
    /// The link the pad belongs to.
    pub link: String,
    /// Centre of the pad's face in the link frame [m].
    pub centre: Vector3<f64>,
    /// Outward normal of the face in the link frame (normalized when the scene is built).
    pub normal: Vector3<f64>,
    /// One in-plane axis of the face in the link frame (made orthogonal to `normal`).
    pub axis: Vector3<f64>,
    /// Half the side of the square [m]; the four corners are the contact points.
    pub half_side: f64,
}

/// Stiffness, damping and friction of the scene's contacts.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// Friction coefficient between a pad and the object.
    pub pad_friction: f64,
    /// Friction coefficient between the object and a support.
    pub support_friction: f64,
    /// Normal stiffness per pad point [N/m].
    pub pad_stiffness: f64,
    /// Normal damping per pad point [N·s/m].
    pub pad_damping: f64,
    /// Normal stiffness per object corner on a support [N/m].
    pub support_stiffness: f64,
    /// Normal damping per object corner on a support [N·s/m].
    pub support_damping: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        // Rubber-faced pads on a cardboard box: μ ≈ 0.6; cardboard on a wooden table: μ ≈ 0.4.
        // 1e4 N/m per point (4e4 N/m per pad) makes a 10 N squeeze press the pad in 0.25 mm;
        // the box between two pads then rings at √(8e4 / 0.3 kg) ≈ 520 rad/s, well resolved by
        // a 250 µs step, and the damping gives it a damping ratio of about 0.5.
        ContactParams {
            pad_friction: 0.6,
            support_friction: 0.4,
            pad_stiffness: 1e4,
            pad_damping: 20.0,
            support_stiffness: 1e4,
            support_damping: 15.0,
        }
    }
}

impl ContactParams {
    /// Checks that every value is finite and non-negative (stiffnesses positive).
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("pad_friction", self.pad_friction),
            ("support_friction", self.support_friction),
            ("pad_stiffness", self.pad_stiffness),
            ("pad_damping", self.pad_damping),
            ("support_stiffness", self.support_stiffness),
            ("support_damping", self.support_damping),
        ];
        for (name, x) in all {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!(
                    "contact {name} = {x} must be finite and non-negative"
                ));
            }
        }
        if self.pad_stiffness <= 0.0 || self.support_stiffness <= 0.0 {
            return Err("contact stiffnesses must be positive".into());
        }
        Ok(())
    }
}

/// The object, its supports and the pads that may touch it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The object.
    pub object: BoxObject,
    /// What it can rest on (include [`Support::floor`] for it to land on the floor).
    pub supports: Vec<Support>,
    /// The robot's pads.
    pub pads: Vec<Pad>,
    /// Contact parameters.
    pub contact: ContactParams,
}

/// How deep the point `c` (box coordinates) is inside a box of half extents `half`: `None`
/// outside or on the surface, else the depth to the nearest face and that face's outward
/// normal (box coordinates).
pub fn penetration(c: &Vector3<f64>, half: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
    let mut best = (f64::INFINITY, 0usize);
    for k in 0..3 {
        let d = half[k] - c[k].abs();
        if d <= 0.0 {
            return None;
        }
        if d < best.0 {
            best = (d, k);
        }
    }
    let mut n = Vector3::zeros();
    n[best.1] = if c[best.1] >= 0.0 { 1.0 } else { -1.0 };
    Some((best.0, n))
}

/// The normal force of a spring-damper contact: `max(0, k δ + c δ̇)`, zero when not touching.
pub fn normal_force(depth: f64, depth_rate: f64, stiffness: f64, damping: f64) -> f64 {
    if depth <= 0.0 {
        0.0
    } else {
        (stiffness * depth + damping * depth_rate).max(0.0)
    }
}

/// The eight corners of a box of half extents `half`, in its own coordinates.
pub fn box_corners(half: &Vector3<f64>) -> [Vector3<f64>; 8] {
    let mut out = [Vector3::zeros(); 8];
    for (i, c) in out.iter_mut().enumerate() {
        for k in 0..3 {
            c[k] = if (i >> k) & 1 == 1 { half[k] } else { -half[k] };
        }
    }
    out
}

/// Directions of the inscribed friction octagon's four facet pairs, as `(cos, sin)` in the
/// tangent plane; each facet pair bounds `|d · f_t| ≤ μ f_n cos(π/8)`.
pub const OCTAGON: [(f64, f64); 4] = [
    (1.0, 0.0),
    (
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ),
    (0.0, 1.0),
    (
        -std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ),
];

/// `cos(π/8)`: the inscribed octagon's apothem over its circumradius.
pub const OCTAGON_APOTHEM: f64 = 0.923_879_532_511_286_7;

/// Two unit tangents completing `n` to a right-handed orthonormal basis `(t1, t2, n)`.
pub fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = a.cross(n).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penetration_picks_the_nearest_face() {
        let half = Vector3::new(0.1, 0.2, 0.3);
        // Depths are differences of coordinates O(0.1): round-off only, 1e-12 below.
        let (d, n) = penetration(&Vector3::new(0.0, -0.19, 0.0), &half).unwrap();
        assert!((d - 0.01).abs() < 1e-12);
        assert_eq!(n, -Vector3::y());
        let (d, n) = penetration(&Vector3::new(0.05, 0.0, 0.29), &half).unwrap();
        assert!((d - 0.01).abs() < 1e-12);
        assert_eq!(n, Vector3::z());
        assert!(penetration(&Vector3::new(0.11, 0.0, 0.0), &half).is_none());
        assert!(penetration(&Vector3::new(0.1, 0.0, 0.0), &half).is_none());
    }

    #[test]
    fn normal_force_never_pulls() {
        assert_eq!(normal_force(-1e-3, 0.0, 1e4, 20.0), 0.0);
        // k d = 1e4 × 1e-3: one product's rounding.
        assert!((normal_force(1e-3, 0.0, 1e4, 20.0) - 10.0).abs() < 1e-12);
        // Separating fast: the damper would pull; the contact lets go instead.
        assert_eq!(normal_force(1e-3, -1.0, 1e4, 20.0), 0.0);
    }

    #[test]
    fn corners_and_tangents() {
        let c = box_corners(&Vector3::new(1.0, 2.0, 3.0));
        // Corners at ±1, ±2, ±3 and unit tangents: every check below is round-off on O(1).
        let sum: Vector3<f64> = c.iter().sum();
        assert!(sum.norm() < 1e-12);
        assert!(c
            .iter()
            .all(|p| (p.x.abs() - 1.0).abs() < 1e-12 && (p.z.abs() - 3.0).abs() < 1e-12));
        for n in [
            Vector3::z(),
            -Vector3::x(),
            Vector3::new(0.3, -0.4, 0.866).normalize(),
        ] {
            let (t1, t2) = tangents(&n);
            assert!(
                t1.dot(&n).abs() < 1e-12 && t2.dot(&n).abs() < 1e-12 && t1.dot(&t2).abs() < 1e-12
            );
            assert!((t1.cross(&t2) - n).norm() < 1e-12);
        }
        let (c8, s8) = (std::f64::consts::PI / 8.0).sin_cos();
        let _ = c8;
        // The constant against cos(π/8) computed here: a rounding of 0.92.
        assert!((s8 - OCTAGON_APOTHEM).abs() < 1e-15);
    }
}
