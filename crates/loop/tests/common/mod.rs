//! The Panda the loop's tests share: `robots/panda.toml` with its hand held by a 6D impedance
//! over a weak joint posture, at the arm's "ready" posture.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use gid_control::spec::ControllerSpec;
use gid_control::Controller;
use gid_robot::RobotFile;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn panda_robot() -> RobotFile {
    RobotFile::load(root().join("robots/panda.toml")).unwrap()
}

/// The controller of `panda_robot()` and its initial configuration, targets set from it.
pub fn panda_controller(robot: &RobotFile) -> (Controller, Vec<f64>) {
    panda_controller_with(robot, "")
}

/// As [`panda_controller`], with `extra` (more `[[task]]` tables) appended to the spec.
pub fn panda_controller_with(robot: &RobotFile, extra: &str) -> (Controller, Vec<f64>) {
    let spec = ControllerSpec::from_toml_str(
        &(r#"
        [settings]
        compensation = "gravity_coriolis"
        [[task]]
        name = "hand"
        level = 2
        space = "pose"
        frame = "panda_hand"
        objective = "impedance"
        stiffness = 150.0
        damping = 24.5
        [[task]]
        name = "posture"
        level = 1
        space = "joints"
        joints = "all"
        objective = "impedance"
        stiffness = 10.0
        damping = 6.3
        "#
        .to_owned()
            + extra),
        "<test>",
    )
    .unwrap();
    let mut ctrl = spec
        .build_for_robot(&robot.controller_model().unwrap())
        .unwrap();
    let mut q0 = gid_rbd::neutral(ctrl.model());
    q0[1] = -0.785;
    q0[3] = -2.356;
    q0[5] = 1.571;
    q0[6] = 0.785;
    ctrl.set_targets_from_state(&q0).unwrap();
    (ctrl, q0)
}
