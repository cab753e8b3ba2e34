//! Helpers shared by the integration tests: model paths and an independent evaluation of the
//! operational acceleration `ẍ = J q̈ + J̇ q̇` from gid-rbd alone.
#![allow(dead_code)]

pub mod mobile21;

use gid_rbd::{
    aba, body_point_bias_acceleration, body_point_jacobian, compute_joint_jacobians,
    forward_kinematics_with, BaseKind, Data, Force, Model, ReferenceFrame, Se3, UrdfOptions,
};
use nalgebra::{DVector, Matrix6xX, Vector6};

pub fn robot_path(file: &str) -> String {
    format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"))
}

pub fn panda() -> Model {
    Model::from_urdf_file(robot_path("panda.urdf"), &UrdfOptions::default()).unwrap()
}

pub fn humanoid(base: BaseKind) -> Model {
    Model::from_urdf_file(
        robot_path("humanoid38.urdf"),
        &UrdfOptions {
            base,
            locked_joints: vec![],
        },
    )
    .unwrap()
}

/// Issue 16's humanoid task set, `specs/humanoid38-stand.toml`, built on its own model (its
/// `[initial]` table, for `gid control bench`, left out: the controller file is the rest).
pub fn humanoid_stand_controller() -> gid_control::Controller {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../specs/humanoid38-stand.toml"
    );
    let text = std::fs::read_to_string(spec).unwrap();
    let (head, rest) = text.split_once("[initial]").unwrap();
    let tail = &rest[rest.find("[[").unwrap()..];
    gid_control::spec::ControllerSpec::from_toml_str(&format!("{head}{tail}"), spec)
        .unwrap()
        .build_with_own_model()
        .unwrap()
}

/// `q̈` from ABA for the torques `tau` (and external forces on bodies, body frames).
pub fn forward_dynamics(
    model: &Model,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force]>,
) -> DVector<f64> {
    let mut data = Data::new(model);
    aba(model, &mut data, q, v, tau, fext).clone()
}

/// The 6 × nv Jacobian `[angular; linear]` at `placement` on `body`, in `rf`, at `q`, from
/// gid-rbd alone.
pub fn point_jacobian(
    model: &Model,
    q: &[f64],
    body: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Matrix6xX<f64> {
    let mut data = Data::new(model);
    compute_joint_jacobians(model, &mut data, q);
    let mut j = Matrix6xX::zeros(model.nv);
    body_point_jacobian(model, &data, body, placement, rf, &mut j);
    j
}

/// The 6D acceleration `[ω̇; p̈]` (world axes, classical, at `placement` on `body`) for `q̈`.
pub fn frame_acceleration(
    model: &Model,
    q: &[f64],
    v: &[f64],
    qdd: &[f64],
    body: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Vector6<f64> {
    let j = point_jacobian(model, q, body, placement, rf);
    let mut data = Data::new(model);
    let zeros = vec![0.0; model.nv];
    forward_kinematics_with(model, &mut data, q, v, &zeros);
    let bias = body_point_bias_acceleration(&data, body, placement, rf).to_vector();
    j * DVector::from_column_slice(qdd) + bias
}

/// The body and placement of a frame name.
pub fn frame(model: &Model, name: &str) -> (usize, Se3) {
    let f = &model.frames[model.frame_id(name).unwrap()];
    (f.body, f.placement)
}
