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
mod urdf_types;

pub use aba::{aba, aba_checked, ABA_ABS_TOL, ABA_REL_TOL};
pub use com::{
    center_of_mass, centroidal_momentum, centroidal_momentum_bias, centroidal_momentum_matrix,
    jacobian_center_of_mass, jacobian_center_of_mass_from_kinematics, kinetic_energy,
    linear_momentum_bias_from_kinematics, potential_energy,
};
pub use config::{difference, integrate, neutral, normalize, random_configuration, Rng};
pub use crba::{crba, crba_from_kinematics, factorize_mass_matrix, solve_mass_matrix};
pub use data::Data;
pub use error::{
    check_vector, Location, ModelError, SingularInertia, StateError, QUATERNION_NORM_TOL,
};
pub use jacobian::{
    body_point_bias_acceleration, body_point_jacobian, body_point_velocity,
    compute_joint_jacobians, express_column, fill_joint_jacobians, frame_jacobian,
    world_subspace_column, ReferenceFrame,
};
pub use joint::{quaternion_from_rotation, JointKind};
pub use kinematics::{
    forward_kinematics, forward_kinematics_velocity, forward_kinematics_with,
    update_frame_placements,
};
pub use model::{
    check_inertia, inertia_tolerance, is_physically_consistent, nearest_consistent_moments,
    principal_moments, repair_rotational_inertia, Frame, FrameKind, Joint, Model, ModelBuilder,
    INERTIA_ABS_TOL, INERTIA_REL_TOL, NO_DOF,
};
pub use osim::OperationalSpace;
pub use rnea::{
    gravity, nonlinear_effects, nonlinear_effects_from_kinematics, rnea, rnea_with_forces,
};
pub use spatial::{Force, Inertia, Motion, Se3};
pub use urdf::{
    parse_urdf, parse_urdf_with, read_urdf_file, read_urdf_file_with, BaseKind, Collision,
    InertiaPolicy, InertiaRepair, MimicJoint, MimicPolicy, Shape, UrdfChecks, UrdfModel,
    UrdfOptions, URDF_MAX_ANGLE, URDF_MAX_INERTIA, URDF_MAX_LENGTH, URDF_MAX_MASS, URDF_MAX_MIMIC,
};

/// Checks a configuration `q`: its size, finite entries, and every free joint's quaternion a unit
/// one within [`QUATERNION_NORM_TOL`] (a zero, non-finite or scaled quaternion is an error naming
/// the joint and the index).
pub fn check_configuration(model: &Model, q: &[f64]) -> Result<(), StateError> {
    check_vector("q", q, model.nq)?;
    for j in model.joints.iter().skip(1) {
        if j.kind == JointKind::Free {
            let i = j.q_index + 3;
            let quat = &q[i..i + 4];
            // Scaled before squaring, so that 1e200 entries do not overflow to a false norm.
            let m = quat.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let norm = if m > 0.0 && m.is_finite() {
                m * quat.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
            } else {
                m
            };
            if norm.is_nan() || (norm - 1.0).abs() > QUATERNION_NORM_TOL {
                return Err(StateError::Quaternion {
                    joint: j.name.clone(),
                    index: i,
                    norm,
                });
            }
        }
    }
    Ok(())
}

/// Checks `q` and `v` (and optionally `a`/`tau`, same size as `v`) against the model's sizes and
/// for finite entries: the check to run at an API boundary before the infallible algorithms.
pub fn check_state(model: &Model, q: &[f64], v: &[f64]) -> Result<(), StateError> {
    check_vector("q", q, model.nq)?;
    check_vector("v", v, model.nv)
}
