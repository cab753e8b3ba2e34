//! Controllers from TOML files that name the links of any URDF.

mod common;

use common::*;
use gid_control::spec::{load_controller, ControllerSpec};
use gid_control::{Compensation, ConfigError, Status};
use gid_rbd::ReferenceFrame;
use nalgebra::Vector6;

const PANDA: &str = r#"
urdf = "panda.urdf"
base = "fixed"

[settings]
compensation = "gravity"

[[task]]
name = "hand"
level = 1
space = "pose"
frame = "panda_hand"
offset = [0.0, 0.0, 0.1]
objective = "acceleration"
max_force = [10.0, 10.0, 10.0, 100.0, 100.0, 100.0]

[[task]]
name = "posture"
space = "joints"
joints = "all"
objective = "position"
bandwidth = 2.0
"#;

#[test]
fn panda_spec_builds_and_meets_its_top_task() {
    let file = robot_path("controller.toml"); // relative paths resolve beside it
    let spec = ControllerSpec::from_toml_str(PANDA, &file).unwrap();
    assert_eq!(spec.settings().unwrap().compensation, Compensation::Gravity);
    let mut ctrl = spec.build_with_own_model().unwrap();
    let model = ctrl.model().clone();
    let hand = ctrl.task("hand").unwrap();
    assert_eq!(ctrl.task_dim(hand).unwrap(), 6);
    let mut rng = gid_rbd::Rng::new(8);
    let q = gid_rbd::random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.2, 0.2);
    let target = [0.1, -0.2, 0.3, 0.5, -0.4, 0.2];
    ctrl.set_acceleration_target(hand, &target).unwrap();
    let out = ctrl.compute(&q, &v).unwrap().clone();
    assert_eq!(out.report.status, Status::Ok);
    assert_eq!(out.report.levels.len(), 2);
    let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
    let (body, pl) = frame(&model, "panda_hand");
    let pl = pl.compose(&gid_rbd::Se3::from_translation(nalgebra::Vector3::new(
        0.0, 0.0, 0.1,
    )));
    let xdd = frame_acceleration(
        &model,
        &q,
        &v,
        qdd.as_slice(),
        body,
        &pl,
        ReferenceFrame::LocalWorldAligned,
    );
    // Through ABA: round-off (~1e-12); 1e-9 leaves margin.
    assert!((xdd - Vector6::from_column_slice(&target)).amax() < 1e-9);
}

#[test]
fn robot_spec_with_contacts_and_file_errors() {
    let text = r#"
robot = "mobile21.toml"
[[task]]
name = "head"
level = 1
space = "orientation"
frame = "head"
axes = "local"
select = [1, 2]
objective = "impedance"
stiffness = 30.0
damping = [10.0, 10.0, 10.0]
[[contact]]
name = "push"
frame = "l_palm"
kind = "point"
mu = 0.5
max_normal = 10.0
"#;
    let spec = ControllerSpec::from_toml_str(text, robot_path("c.toml")).unwrap();
    let mut ctrl = spec.build_with_own_model().unwrap();
    assert_eq!(ctrl.model().nv, 21);
    let q = gid_rbd::neutral(ctrl.model());
    let out = ctrl.compute(&q, &[0.0; 21]).unwrap();
    assert!(out.wheel_torques.is_some());
    assert_eq!(out.contact_wrenches.len(), 1);
    // A file naming a link the URDF lacks, and a missing file.
    let bad = text.replace("frame = \"head\"", "frame = \"hed\"");
    let err = ControllerSpec::from_toml_str(&bad, robot_path("c.toml"))
        .unwrap()
        .build_with_own_model()
        .unwrap_err();
    assert!(
        matches!(err, ConfigError::UnknownName { ref name, .. } if name == "hed"),
        "{err}"
    );
    // A robot file names its URDF: a second one beside it is refused, not silently ignored.
    let both = format!("urdf = \"mobile21.urdf\"\n{text}");
    let err = ControllerSpec::from_toml_str(&both, robot_path("c.toml"))
        .unwrap()
        .build_with_own_model()
        .unwrap_err();
    assert!(
        err.to_string().contains("`robot` and `urdf` at once"),
        "{err}"
    );
    let err = load_controller(robot_path("no_such_controller.toml")).unwrap_err();
    assert!(matches!(err, ConfigError::Io { .. }));
    let err = ControllerSpec::from_toml_str(
        "[[task]]\nname = 'x'\nspace = 'pose'\nframe = 'head'\nobjective = 'impedance'\n",
        "c.toml",
    )
    .unwrap()
    .tasks()
    .unwrap_err();
    assert!(err.to_string().contains("stiffness"), "{err}");
}
