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
    // Decimal values from the URDF, parsed and added once: a rounding.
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

fn load_with(text: &str, checks: UrdfChecks) -> Result<UrdfModel, ModelError> {
    parse_urdf_with(
        text,
        Path::new("bad.urdf"),
        &UrdfOptions::default(),
        &checks,
    )
}

#[test]
fn a_loop_detached_from_the_root_is_named_not_dropped() {
    // c1 and c2 are each other's parent: both have a parent joint, so `base` is the only root
    // and a walk from it never reaches them.
    let t = ARM.replace(
        "</robot>",
        r#"<link name="c1"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c2"/>
  <joint name="ca" type="fixed"><parent link="c1"/><child link="c2"/></joint>
  <joint name="cb" type="continuous"><parent link="c2"/><child link="c1"/></joint>
</robot>"#,
    );
    expect_err(
        &t,
        &[
            "'c1'",
            "'c2'",
            "cannot be reached",
            "'base'",
            "'ca'",
            "'cb'",
        ],
    );
}

#[test]
fn a_joint_from_a_link_to_itself_is_named() {
    // A leaf whose only joint is to itself (it would be silently dropped).
    let t = ARM.replace(
        "</robot>",
        r#"<link name="lonely"/><joint name="selfie" type="fixed"><parent link="lonely"/><child link="lonely"/></joint></robot>"#,
    );
    expect_err(&t, &["joint 'selfie'", "'lonely'", "to itself"]);
    // A link with a real parent and a self-joint besides.
    let t = ARM.replace(
        "</robot>",
        r#"<joint name="selfie" type="revolute"><parent link="l1"/><child link="l1"/><limit lower="-1" upper="1"/></joint></robot>"#,
    );
    expect_err(&t, &["joint 'selfie'", "'l1'", "to itself"]);
    // The root's self-joint: every link then has a parent.
    let t = ARM.replace(
        "</robot>",
        r#"<joint name="selfie" type="fixed"><parent link="base"/><child link="base"/></joint></robot>"#,
    );
    expect_err(&t, &["joint 'selfie'", "to itself"]);
}

#[test]
fn a_root_loop_names_its_links() {
    let t = ARM.replace(
        "</robot>",
        r#"<joint name="back" type="fixed"><parent link="tool"/><child link="base"/></joint></robot>"#,
    );
    expect_err(&t, &["loop", "base", "l1", "tool"]);
}

/// A link whose rotational inertia is `ixx iyy izz ixy ixz iyz` as given.
fn arm_with_inertia(ixx: &str, iyy: &str, izz: &str, ixy: &str, ixz: &str, iyz: &str) -> String {
    ARM.replacen(
        r#"<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>"#,
        &format!(
            r#"<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>"#
        ),
        2,
    )
}

#[test]
fn round_off_inertias_load_as_written() {
    // iCub's exporter: a massless link whose zero inertia has round-off in an off-diagonal
    // entry, principal moments (2.4e-35, -2.4e-35, 0).
    let t = arm_with_inertia("0", "0", "0", "2.407e-35", "0", "0");
    let um = load_with(&t, UrdfChecks::default()).expect("round-off of zero loads");
    assert!(um.inertia_repairs.is_empty());
    // Round-off relative to the largest moment: -1e-12 next to 0.05.
    let t = arm_with_inertia("0.05", "0.05", "-1e-12", "0", "0", "0");
    load_with(&t, UrdfChecks::default()).expect("relative round-off loads");
}

#[test]
fn an_indefinite_inertia_is_refused_with_the_fix_named() {
    let t = arm_with_inertia("-0.001", "0.01", "0.02", "0", "0", "0");
    let e = load_with(&t, UrdfChecks::default())
        .unwrap_err()
        .to_string();
    for n in [
        "link 'base'",
        "positive semidefinite",
        "--inertia repair",
        "InertiaPolicy::Repair",
    ] {
        assert!(e.contains(n), "'{e}' should mention '{n}'");
    }
}

#[test]
fn inertia_repair_makes_the_nearest_consistent_inertia_and_says_so() {
    // A rotated indefinite inertia on `base` and `l1` (the same text twice), a consistent one
    // elsewhere.
    let t = arm_with_inertia("0.004", "0.004", "0.02", "0.006", "0", "0");
    let um = load_with(
        &t,
        UrdfChecks {
            inertia: InertiaPolicy::Repair,
            ..Default::default()
        },
    )
    .expect("repair loads");
    // Principal moments of [[0.004, 0.006], [0.006, 0.004]] ⊕ 0.02: -0.002, 0.01, 0.02.
    assert_eq!(um.inertia_repairs.len(), 2, "{:?}", um.inertia_repairs);
    let r = &um.inertia_repairs[0];
    assert_eq!(r.link, "base");
    for (a, b) in r.before.iter().zip([-0.002, 0.01, 0.02]) {
        // The principal moments of a 2x2 block, exact in decimal: an eigen solver's round-off
        // (~1e-17).
        assert!((a - b).abs() < 1e-12, "{:?}", r.before);
    }
    // The result is physically consistent...
    let [a, b, c] = r.after;
    // The triangle inequalities, up to one rounding of the sum.
    assert!(
        a >= 0.0 && a + b >= c - 1e-15 && a + c >= b && b + c >= a,
        "{:?}",
        r.after
    );
    // ...and no consistent moments are nearer the originals (a grid of candidates).
    let dist = |m: [f64; 3]| {
        m.iter()
            .zip(r.before)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
    };
    let d = dist(r.after);
    let steps = 60;
    for i in 0..=steps {
        for j in 0..=steps {
            for k in 0..=steps {
                let m = [i, j, k].map(|s| 0.03 * s as f64 / steps as f64);
                if is_physically_consistent(&m) {
                    // The repair is a minimizer: nothing on the grid is nearer by more than
                    // round-off.
                    assert!(dist(m) >= d - 1e-12, "{m:?} is nearer than {:?}", r.after);
                }
            }
        }
    }
    // The model holds the repaired inertia: principal moments `after` about the same axes.
    let base = um.model.inertias[0];
    let (moments, axes) = principal_moments(&base.rot);
    // The eigen solver's round-off on moments O(0.01) kg m², the tensor rebuilt from them and
    // decomposed again (measured 0); 1e-12.
    for (x, y) in moments.iter().zip(r.after) {
        assert!((x - y).abs() < 1e-12, "{moments:?} vs {:?}", r.after);
    }
    for k in 0..3 {
        let cos = axes.column(k).dot(&r.axes.column(k)).abs();
        // Only the moments were repaired: axes unchanged to the eigen solver's round-off (cos²
        // error ~1e-16).
        assert!((cos - 1.0).abs() < 1e-9, "axis {k} moved");
    }
    let text = r.to_string();
    assert!(
        text.contains("link 'base'") && text.contains("-2.0"),
        "{text}"
    );
}

#[test]
fn nearest_consistent_moments_is_a_projection() {
    // Consistent moments are kept; the projection of a point is its own projection.
    assert_eq!(
        nearest_consistent_moments(&[0.1, 0.2, 0.25]),
        [0.1, 0.2, 0.25]
    );
    let mut rng = Rng::new(7);
    for _ in 0..2000 {
        let l = [
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ];
        let p = nearest_consistent_moments(&l);
        assert!(is_physically_consistent(&p), "{l:?} -> {p:?}");
        let p2 = nearest_consistent_moments(&p);
        for k in 0..3 {
            // A projection is idempotent: a consistent input comes back to round-off.
            assert!((p[k] - p2[k]).abs() < 1e-12);
        }
        // The residual is normal to the cone: no random consistent point is nearer.
        let d = |m: &[f64; 3]| (0..3).map(|k| (m[k] - l[k]).powi(2)).sum::<f64>();
        for _ in 0..20 {
            let s = [
                rng.uniform(0.0, 1.0),
                rng.uniform(0.0, 1.0),
                rng.uniform(0.0, 1.0),
            ];
            let m = [s[1] + s[2], s[0] + s[2], s[0] + s[1]];
            // The projection is the nearest consistent point: no sample nearer beyond round-off.
            assert!(d(&m) >= d(&p) - 1e-12, "{m:?} nearer {l:?} than {p:?}");
        }
    }
}

#[test]
fn mimic_joints_are_listed_or_refused_never_silent() {
    let um = read_urdf_file(robot("panda.urdf"), &UrdfOptions::default()).unwrap();
    assert_eq!(
        um.mimic_joints,
        vec![MimicJoint {
            joint: "panda_finger_joint2".into(),
            leader: "panda_finger_joint1".into(),
            multiplier: 1.0,
            offset: 0.0,
        }]
    );
    let e = read_urdf_file_with(
        robot("panda.urdf"),
        &UrdfOptions::default(),
        &UrdfChecks {
            mimic: MimicPolicy::Refuse,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    for n in [
        "panda_finger_joint2",
        "panda_finger_joint1",
        "mimic",
        "--mimic independent",
    ] {
        assert!(e.contains(n), "'{e}' should mention '{n}'");
    }
    // Locked, the follower does not move: nothing to warn about.
    let um = read_urdf_file(
        robot("panda.urdf"),
        &UrdfOptions {
            base: BaseKind::Fixed,
            locked_joints: vec!["panda_finger_joint2".into()],
        },
    )
    .unwrap();
    assert!(um.mimic_joints.is_empty());
    // A mimic of a joint that does not exist, or of itself, is a broken reference.
    let t = ARM.replace(
        "<limit lower=\"-1\"",
        "<mimic joint=\"nobody\" multiplier=\"2\"/><limit lower=\"-1\"",
    );
    expect_err(&t, &["joint 'j1'", "nobody", "does not exist"]);
    let t = ARM.replace(
        "<limit lower=\"-1\"",
        "<mimic joint=\"j1\"/><limit lower=\"-1\"",
    );
    expect_err(&t, &["joint 'j1'", "itself"]);
    let t = ARM.replace(
        "<limit lower=\"-1\"",
        "<mimic joint=\"fix\" multiplier=\"nan\"/><limit lower=\"-1\"",
    );
    expect_err(&t, &["joint 'j1'", "multiplier", "not finite"]);
}

#[test]
fn out_of_range_numbers_name_the_link_and_the_range() {
    let t = ARM.replacen("<mass value=\"1\"/>", "<mass value=\"1e300\"/>", 1);
    expect_err(&t, &["bad.urdf:2", "link 'base'", "out of range", "1e9 kg"]);
    let t = ARM.replace("<origin xyz=\"0 0 0.2\"/>", "<origin xyz=\"0 1e200 0.2\"/>");
    expect_err(&t, &["joint 'j1'", "xyz", "out of range", "1e6 m"]);
    let t = ARM.replace("effort=\"5\"", "effort=\"-5\"");
    expect_err(&t, &["joint 'j1'", "effort", "negative", "effort ≥ 0 N·m"]);
    let t = ARM.replace("velocity=\"2\"", "velocity=\"-2\"");
    expect_err(&t, &["joint 'j1'", "velocity", "negative"]);
    let t = ARM.replace(
        "<link name=\"tool\"/>",
        "<link name=\"tool\"><collision><geometry><sphere radius=\"-0.1\"/></geometry></collision></link>",
    );
    expect_err(&t, &["link 'tool' collision", "radius", "negative"]);
    let t = ARM.replacen("ixx=\"0.01\"", "ixx=\"1e20\"", 1);
    expect_err(&t, &["link 'base'", "ixx", "out of range"]);
}

#[test]
fn overflowing_limits_still_give_finite_random_states() {
    let t = ARM.replace(
        "lower=\"-1\" upper=\"1\"",
        "lower=\"-1e308\" upper=\"1e308\"",
    );
    let m = load(&t).unwrap();
    let mut rng = Rng::new(3);
    for _ in 0..10 {
        let q = random_configuration(&m, &mut rng);
        assert!(q.iter().all(|x| x.is_finite()), "{q:?}");
    }
}
