//! The robot file's contact surfaces and inertial sensor: `[[sole]]` rectangles on links that
//! stand on the floor, and an `[imu]` on a link.
//!
//! ```toml
//! [[sole]]
//! name = "left_foot"
//! link = "left_sole"            # a link or fixed frame of the URDF
//! centre = [0.0, 0.0, 0.0]      # optional: the rectangle's centre in that frame [m]
//! size = [0.24, 0.13]           # along the frame's x and y; the face's normal is the frame's z
//! friction = 0.3                # Coulomb μ against the floor
//! stiffness = 1.0e5             # the floor's normal stiffness per corner [N/m]
//! damping = 1000.0              # and damping per corner [N·s/m]
//!
//! [imu]
//! link = "pelvis"
//! gyro_noise = 0.003            # rad/s, standard deviation per sample
//! gyro_bias = 0.002             # rad/s, largest constant bias per axis (seeded)
//! orientation_noise = 0.002     # rad, standard deviation per axis and sample
//! ```

use nalgebra::Vector3;
use serde::Deserialize;

/// `[[sole]]`: a rectangular contact face on a link, sampled at its four corners, that touches
/// the floor (z = 0) through a spring-damper with Coulomb friction.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sole {
    /// Its name, for reports and logs.
    pub name: String,
    /// The link (or fixed frame) it belongs to.
    pub link: String,
    /// The rectangle's centre in the frame of `link` [m].
    #[serde(default)]
    pub centre: [f64; 3],
    /// Edge lengths along the frame's x and y [m]; the face's outward normal is the frame's −z
    /// side facing the floor, i.e. the frame's z points away from the floor when standing.
    pub size: [f64; 2],
    /// Coulomb friction coefficient against the floor.
    pub friction: f64,
    /// Normal stiffness of the floor under each corner [N/m].
    pub stiffness: f64,
    /// Normal damping under each corner [N·s/m].
    pub damping: f64,
}

impl Sole {
    /// The four corners in the frame of `link` [m].
    pub fn corners(&self) -> [Vector3<f64>; 4] {
        let c = Vector3::from(self.centre);
        let (hx, hy) = (0.5 * self.size[0], 0.5 * self.size[1]);
        [
            c + Vector3::new(-hx, -hy, 0.0),
            c + Vector3::new(hx, -hy, 0.0),
            c + Vector3::new(hx, hy, 0.0),
            c + Vector3::new(-hx, hy, 0.0),
        ]
    }

    /// Why the values are not physical, naming the key.
    pub(crate) fn check(&self) -> Result<(), String> {
        let name = &self.name;
        if !(self.centre.iter().all(|x| x.is_finite())) {
            return Err(format!("[[sole]] '{name}': centre must be finite"));
        }
        for (key, x) in [
            ("size[0]", self.size[0]),
            ("size[1]", self.size[1]),
            ("friction", self.friction),
            ("stiffness", self.stiffness),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!(
                    "[[sole]] '{name}': {key} = {x} must be finite and > 0"
                ));
            }
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(format!(
                "[[sole]] '{name}': damping = {} must be finite and >= 0",
                self.damping
            ));
        }
        Ok(())
    }
}

/// `[imu]`: an inertial unit on a link, reading the link's orientation (world, as an onboard
/// attitude filter gives it) and angular velocity (link axes), with noise and a constant bias.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Imu {
    /// The link (or fixed frame) it is mounted on.
    pub link: String,
    /// Standard deviation of the gyro's white noise per sample [rad/s].
    #[serde(default)]
    pub gyro_noise: f64,
    /// Largest constant gyro bias per axis [rad/s]: each axis draws one uniformly in ±this.
    #[serde(default)]
    pub gyro_bias: f64,
    /// Standard deviation of the orientation's noise per axis and sample [rad].
    #[serde(default)]
    pub orientation_noise: f64,
}

impl Imu {
    /// Why the values are not physical, naming the key.
    pub(crate) fn check(&self) -> Result<(), String> {
        for (key, x) in [
            ("gyro_noise", self.gyro_noise),
            ("gyro_bias", self.gyro_bias),
            ("orientation_noise", self.orientation_noise),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("[imu] {key} = {x} must be finite and >= 0"));
            }
        }
        Ok(())
    }
}
