//! URDF loading: the robots of `robots/` load with the sizes they should have, and every kind of
//! bad input gets an error naming the file, the line and the link or joint at fault.

use gid_rbd::*;
use std::path::Path;

fn robot(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
}

fn load(text: &str) -> Result<Model, ModelError> {
    Model::from_urdf_str(text, "bad.urdf", &UrdfOptions::default())
}

const ARM: &str = r#"<robot name="arm">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://nowhere/l1.stl"/></geometry></visual></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/></joint>
  <joint name="fix" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
</robot>"#;

#[test]
fn a_small_arm_loads_with_meshes_that_do_not_exist() {
    let m = load(ARM).unwrap();
    assert_eq!((m.nq, m.nv), (1, 1));
    assert_eq!(m.joints[1].name, "j1");
    assert_eq!(
        (m.joints[1].lower, m.joints[1].effort),
        (Some(-1.0), Some(5.0))
    );
    // The fixed child is a frame on l1's body, 0.3 m up.
    let tool = m.frame_id("tool").unwrap();
    assert_eq!(m.frames[tool].body, 1);
    assert!((m.frames[tool].placement.trans.z - 0.3).abs() < 1e-15);
    assert!((m.total_mass() - 1.5).abs() < 1e-15);
}

fn expect_err(text: &str, needles: &[&str]) {
    let e = load(text).expect_err("must fail").to_string();
    for n in needles {
        assert!(e.contains(n), "error '{e}' should mention '{n}'");
    }
}

#[test]
fn malformed_xml_names_file_and_line() {
    expect_err(
        "<robot name=\"x\">\n<link name=\"a\">\n</robot>",
        &["bad.urdf:3", "malformed XML"],
    );
}

#[test]
fn a_missing_parent_link_is_named() {
    let t = ARM.replace("<parent link=\"base\"/>", "<parent link=\"nowhere\"/>");
    expect_err(&t, &["bad.urdf:6", "joint 'j1'", "parent link 'nowhere'"]);
}

#[test]
fn a_loop_is_reported() {
    let t = ARM.replace("</robot>", "<joint name=\"back\" type=\"fixed\"><parent link=\"tool\"/><child link=\"base\"/></joint></robot>");
    expect_err(&t, &["loop"]);
    let t2 = ARM.replace("</robot>", "<joint name=\"twice\" type=\"fixed\"><parent link=\"base\"/><child link=\"tool\"/></joint></robot>");
    expect_err(&t2, &["tool", "child of both"]);
}

#[test]
fn a_non_physical_inertia_is_named() {
    let t = ARM.replacen(
        "ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\"",
        "ixx=\"-0.01\" iyy=\"0.01\" izz=\"0.01\"",
        1,
    );
    expect_err(&t, &["bad.urdf:2", "link 'base'", "positive semidefinite"]);
    let t = ARM.replacen("<mass value=\"1\"/>", "<mass value=\"-1\"/>", 1);
    expect_err(&t, &["link 'base'", "negative"]);
}

#[test]
fn a_zero_axis_is_named() {
    let t = ARM.replace("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>");
    expect_err(&t, &["bad.urdf:6", "joint 'j1'", "axis"]);
}

#[test]
fn nan_and_garbage_numbers_are_named() {
    let t = ARM.replace("<origin xyz=\"0 0 0.2\"/>", "<origin xyz=\"0 nan 0.2\"/>");
    expect_err(&t, &["bad.urdf:6", "joint 'j1'", "not finite"]);
    let t = ARM.replace("effort=\"5\"", "effort=\"five\"");
    expect_err(&t, &["joint 'j1'", "effort", "not a number"]);
}

#[test]
fn an_unknown_locked_joint_is_named() {
    let e = Model::from_urdf_str(
        ARM,
        "x.urdf",
        &UrdfOptions {
            base: BaseKind::Fixed,
            locked_joints: vec!["nope".into()],
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("nope"), "{e}");
}

#[test]
fn a_missing_file_is_named() {
    let e = Model::from_urdf_file("/no/such/robot.urdf", &UrdfOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/no/such/robot.urdf"), "{e}");
}

#[test]
fn the_robot_of_the_paper_has_21_dof_on_its_wheel_equivalent_base() {
    let opts = UrdfOptions {
        base: BaseKind::Planar,
        locked_joints: vec!["l_wheel_joint".into(), "r_wheel_joint".into()],
    };
    let m = Model::from_urdf_file(robot("mobile21.urdf"), &opts).unwrap();
    assert_eq!(m.nv, 21, "19 body joints + the 2-DOF base of eq. 8");
    assert_eq!(m.nq, 22);
    assert_eq!(m.joints[1].kind, JointKind::Planar);
    for name in [
        "head", "l_hand", "r_hand", "l_palm", "r_palm", "torso", "l_wheel", "r_wheel",
    ] {
        assert!(m.frame_id(name).is_some(), "frame {name}");
    }
    // Fixed base: the 19 body joints and the two wheels.
    let f = Model::from_urdf_file(robot("mobile21.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!(f.nv, 21);
}

#[test]
fn reference_models_load() {
    let humanoid = Model::from_urdf_file(
        robot("humanoid38.urdf"),
        &UrdfOptions {
            base: BaseKind::Free,
            ..Default::default()
        },
    )
    .unwrap();
    // 32 revolute joints on a free base: TALOS's topology.
    assert_eq!((humanoid.nq, humanoid.nv), (39, 38));
    for name in [
        "pelvis",
        "torso_2_link",
        "head_2_link",
        "arm_left_7_link",
        "arm_right_7_link",
        "left_sole",
        "right_sole",
        "left_hand_tool",
        "right_hand_tool",
    ] {
        assert!(humanoid.frame_id(name).is_some(), "frame {name}");
    }
    let panda = Model::from_urdf_file(robot("panda.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!((panda.nq, panda.nv), (9, 9));
}
