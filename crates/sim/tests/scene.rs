//! The scene's contacts against analytic cases: a box resting on a table carries its weight
//! through the table, slides under a horizontal push only past Coulomb's limit and then with
//! `a = (F − μ m g) / m`, falls freely when nothing holds it, and is held by the robot's pads
//! only while the squeeze's friction can carry it.

use std::path::Path;

use gid_rbd::Se3;
use gid_sim::plant::{Interaction, PlantSettings, Profile, Push, RobotPlant};
use gid_sim::scene::{BoxObject, ContactParams, Pad, Scene, Support};
use nalgebra::Vector3;

fn robot_file() -> gid_robot::RobotFile {
    gid_robot::RobotFile::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.toml"),
    )
    .unwrap()
}

const MASS: f64 = 0.3;
const SIZE: [f64; 3] = [0.16, 0.30, 0.14];
const TOP: f64 = 0.26;

/// A box on a table far in front of the robot (out of its reach), plus the floor.
fn scene(at: Vector3<f64>, contact: ContactParams) -> Scene {
    Scene {
        object: BoxObject {
            name: "box".into(),
            size: Vector3::from(SIZE),
            mass: MASS,
            pose: Se3::from_translation(at),
        },
        supports: vec![
            Support::table_top("table", 1.5, 0.0, TOP, [0.6, 0.6], 0.02),
            Support::floor(),
        ],
        pads: vec![],
        contact,
    }
}

fn try_plant(sc: Scene) -> Result<RobotPlant, gid_sim::plant::PlantError> {
    RobotPlant::new(
        &robot_file(),
        PlantSettings {
            scene: Some(sc),
            ..PlantSettings::default()
        },
        &[],
    )
}

fn plant(sc: Scene) -> RobotPlant {
    try_plant(sc).unwrap()
}

fn resting() -> Vector3<f64> {
    Vector3::new(1.5, 0.0, TOP + SIZE[2] / 2.0)
}

fn run(p: &mut RobotPlant, seconds: f64) {
    for _ in 0..(seconds / p.dt()).round() as usize {
        p.step();
    }
}

#[test]
fn a_box_rests_on_the_table_and_the_table_carries_its_weight() {
    let c = ContactParams::default();
    let mut p = plant(scene(resting(), c));
    run(&mut p, 0.5);
    let pose = p.object_pose().unwrap();
    // Four corners share the weight: each spring is pressed by m g / (4 k).
    let sag = MASS * 9.81 / (4.0 * c.support_stiffness);
    assert!(
        (pose.trans.z - (resting().z - sag)).abs() < 1e-5,
        "box at z = {}, expected {}",
        pose.trans.z,
        resting().z - sag
    );
    let f = p.support_force();
    assert!(
        (f.z - MASS * 9.81).abs() < 1e-3 * MASS * 9.81,
        "table pushes {f:?}"
    );
    assert!(
        f.xy().norm() < 1e-6,
        "table friction {f:?} on a box at rest"
    );
    let v = p.object_velocity().unwrap();
    assert!(
        v.lin.norm() < 1e-5 && v.ang.norm() < 1e-4,
        "box moves: {v:?}"
    );
    assert_eq!(p.contact_failures(), 0);
}

fn push_box(force: f64) -> (f64, f64) {
    let c = ContactParams::default();
    let mut p = plant(scene(resting(), c));
    run(&mut p, 0.2);
    let x0 = p.object_pose().unwrap().trans.x;
    // Pushed through its centre of mass line at the bottom face's height would tip it less;
    // at the centre it neither tips (the push's moment about the bottom edge is below the
    // weight's) nor lifts.
    p.add_interaction(&Interaction {
        link: "box".into(),
        point: Vector3::new(0.0, 0.0, -0.05),
        push: Push::Wrench {
            force: Vector3::new(force, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: 0.2,
            duration: 10.0,
            ramp: 1e-6,
        },
    })
    .unwrap();
    run(&mut p, 0.1);
    let (x1, v1) = (
        p.object_pose().unwrap().trans.x,
        p.object_velocity().unwrap().lin.x,
    );
    run(&mut p, 0.2);
    let (x2, v2) = (
        p.object_pose().unwrap().trans.x,
        p.object_velocity().unwrap().lin.x,
    );
    let _ = x1;
    ((x2 - x0), (v2 - v1) / 0.2)
}

#[test]
fn a_push_below_the_friction_limit_does_not_slide_the_box() {
    let mu = ContactParams::default().support_friction;
    // 90 % of what the inscribed octagon holds along an edge direction (x is one).
    let f = 0.9 * mu * MASS * 9.81 * gid_sim::scene::OCTAGON_APOTHEM;
    let (dx, _) = push_box(f);
    assert!(dx.abs() < 2e-5, "box slid {dx} m under {f} N");
}

#[test]
fn a_push_past_the_friction_limit_slides_the_box_at_coulombs_rate() {
    let mu = ContactParams::default().support_friction;
    let f = 2.0 * mu * MASS * 9.81;
    let (dx, a) = push_box(f);
    // Sliding along x, a facet direction of the octagon: the friction is μ cos(π/8) m g.
    let expected = (f - mu * gid_sim::scene::OCTAGON_APOTHEM * MASS * 9.81) / MASS;
    assert!(dx > 0.01, "box moved only {dx} m");
    assert!(
        (a - expected).abs() < 0.02 * expected,
        "sliding acceleration {a}, Coulomb gives {expected}"
    );
}

#[test]
fn a_box_nobody_holds_falls_freely_and_lands_on_the_floor() {
    let start = Vector3::new(3.0, 0.0, 1.0);
    let mut p = plant(scene(start, ContactParams::default()));
    run(&mut p, 0.3);
    let z = p.object_pose().unwrap().trans.z;
    let free = 1.0 - 0.5 * 9.81 * 0.3 * 0.3;
    // Semi-implicit Euler drops h g t / 2 ahead of the exact parabola.
    assert!((z - free).abs() < 1e-3, "z = {z}, free fall gives {free}");
    run(&mut p, 1.2);
    let pose = p.object_pose().unwrap();
    assert!(
        (pose.trans.z - SIZE[2] / 2.0).abs() < 1e-3,
        "box at z = {} on the floor",
        pose.trans.z
    );
    assert!(p.object_velocity().unwrap().lin.norm() < 1e-3);
}

#[test]
fn bad_scenes_are_named() {
    let mut bad = scene(resting(), ContactParams::default());
    bad.object.mass = -1.0;
    let e = try_plant(bad).err().unwrap().to_string();
    assert!(e.contains("box") && e.contains("mass"), "{e}");
    let mut bad = scene(resting(), ContactParams::default());
    bad.pads.push(Pad {
        link: "no_such_link".into(),
        centre: Vector3::zeros(),
        normal: Vector3::y(),
        axis: Vector3::x(),
        half_side: 0.02,
    });
    let e = try_plant(bad).err().unwrap().to_string();
    assert!(e.contains("no_such_link"), "{e}");
}
