//! `gid-rbd`: rigid-body dynamics of branched robots, in Featherstone's spatial algebra.
//!
//! A [`Model`] (from a URDF or a [`ModelBuilder`]) is immutable; a [`Data`] made once by
//! [`Data::new`] holds every buffer the algorithms write, so no algorithm allocates. Each
//! algorithm is a free function over `(&Model, &mut Data, q, v, ...)` named as in the textbook:
//! [`rnea`], [`crba`], [`aba`], [`compute_joint_jacobians`] and [`frame_jacobian`],
//! [`center_of_mass`], [`centroidal_momentum_matrix`], and the operational-space quantities of
//! [`OperationalSpace`].
//!
//! Conventions: SI units, world z up, spatial vectors `[angular; linear]`, `parent(i) < i`,
//! joint kinds revolute, prismatic, free (6-DOF, unit quaternion) and the wheel-equivalent planar
//! joint of eq. 8 ([`JointKind::Planar`]).
#![warn(missing_docs)]

mod aba;
mod com;
mod config;
mod crba;
mod data;
mod error;
mod jacobian;
mod joint;
mod kinematics;
mod model;
mod osim;
mod rnea;
pub mod spatial;
mod urdf;

pub use aba::aba;
pub use com::{
    center_of_mass, centroidal_momentum, centroidal_momentum_bias, centroidal_momentum_matrix,
    jacobian_center_of_mass, kinetic_energy, potential_energy,
};
pub use config::{difference, integrate, neutral, normalize, random_configuration, Rng};
pub use crba::{crba, crba_from_kinematics, factorize_mass_matrix, solve_mass_matrix};
pub use data::Data;
pub use error::{check_vector, Location, ModelError, StateError};
pub use jacobian::{
    body_point_bias_acceleration, body_point_jacobian, body_point_velocity,
    compute_joint_jacobians, fill_joint_jacobians, frame_jacobian, ReferenceFrame,
};
pub use joint::{quaternion_from_rotation, JointKind};
pub use kinematics::{
    forward_kinematics, forward_kinematics_velocity, forward_kinematics_with,
    update_frame_placements,
};
pub use model::{check_inertia, Frame, FrameKind, Joint, Model, ModelBuilder, NO_DOF};
pub use osim::OperationalSpace;
pub use rnea::{
    gravity, nonlinear_effects, nonlinear_effects_from_kinematics, rnea, rnea_with_forces,
};
pub use spatial::{Force, Inertia, Motion, Se3};
pub use urdf::{parse_urdf, read_urdf_file, BaseKind, Collision, Shape, UrdfModel, UrdfOptions};

/// Checks `q` and `v` (and optionally `a`/`tau`, same size as `v`) against the model's sizes and
/// for finite entries: the check to run at an API boundary before the infallible algorithms.
pub fn check_state(model: &Model, q: &[f64], v: &[f64]) -> Result<(), StateError> {
    check_vector("q", q, model.nq)?;
    check_vector("v", v, model.nv)
}
