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
    // Four corners share the weight: each spring is pressed by m g / (4 k). Its ringing
    // (ω = √(4k / m) = 365 rad/s, ζ = 4c / 2√(4k m) = 0.27) is down by e^{−ζωt} = e^{−49} after
    // 0.5 s: what is left is round-off (measured 1e-16 m of a 74 µm sag); 1e-9 m.
    let sag = MASS * 9.81 / (4.0 * c.support_stiffness);
    assert!(
        (pose.trans.z - (resting().z - sag)).abs() < 1e-9,
        "box at z = {}, expected {}",
        pose.trans.z,
        resting().z - sag
    );
    let f = p.support_force();
    // At rest, as above: the table carries m g to round-off (measured exactly), and no
    // friction acts (measured 2e-15 N).
    assert!(
        (f.z - MASS * 9.81).abs() < 1e-9 * MASS * 9.81,
        "table pushes {f:?}"
    );
    assert!(
        f.xy().norm() < 1e-9,
        "table friction {f:?} on a box at rest"
    );
    let v = p.object_velocity().unwrap();
    // The ringing's e^{−49} of the sag's ω · 74 µm ≈ 27 mm/s: round-off (measured 6e-14 m/s).
    assert!(
        v.lin.norm() < 1e-9 && v.ang.norm() < 1e-9,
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
    // It sticks; what moves is the box tilting on its corner springs under the push's moment
    // about the bottom face, F (0.07 − 0.05) / (4 k · 0.08²) = 7.7e-5 rad, which carries its
    // centre 0.07 m up by 5.4 µm (measured 5.4 µm): 2e-5 m. A slide would be centimetres.
    assert!(dx.abs() < 2e-5, "box slid {dx} m under {f} N");
}

#[test]
fn a_push_past_the_friction_limit_slides_the_box_at_coulombs_rate() {
    let mu = ContactParams::default().support_friction;
    let f = 2.0 * mu * MASS * 9.81;
    let (dx, a) = push_box(f);
    // Sliding along x, a facet direction of the octagon: the friction is μ cos(π/8) m g.
    let expected = (f - mu * gid_sim::scene::OCTAGON_APOTHEM * MASS * 9.81) / MASS;
    // 0.3 s of sliding from rest at `expected` (4.2 m/s²): ½ a t² = 19 cm; semi-implicit
    // Euler is ahead by h v / 2 = 0.16 mm and breaking away takes a step or two (measured
    // 0.09 mm short): 1 mm.
    assert!(
        (dx - 0.5 * expected * 0.3 * 0.3).abs() < 1e-3,
        "box moved {dx} m"
    );
    // Constant force against constant Coulomb friction: the velocity grows linearly, exact in
    // Euler's update; round-off (measured 3e-11 relative), 1e-8.
    assert!(
        (a - expected).abs() < 1e-8 * expected,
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
    // Semi-implicit Euler drops h g t / 2 ahead of the exact parabola, exactly (the sum of
    // n (n + 1) / 2 steps): 0.37 mm, and the rest is round-off (nothing else acts).
    let euler = free - 0.5 * p.dt() * 9.81 * 0.3;
    assert!((z - euler).abs() < 1e-9, "z = {z}, free fall gives {euler}");
    run(&mut p, 1.2);
    let pose = p.object_pose().unwrap();
    // Half its height up, less the floor springs' sag m g / 4k = 74 µm (measured so: the
    // landing's ringing, ω = 365 rad/s at ζ = 0.27, is gone in the second on the floor):
    // 0.1 mm, and at rest to round-off (measured 1e-14 m/s).
    assert!(
        (pose.trans.z - SIZE[2] / 2.0).abs() < 1e-4,
        "box at z = {} on the floor",
        pose.trans.z
    );
    assert!(p.object_velocity().unwrap().lin.norm() < 1e-9);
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

/// A box between the palms of the hanging arms, touching both, each palm a square pad. Every
/// drive is commanded its gravity torque at the start, the shoulder rolls `squeeze` N·m more
/// towards the body. Returns the plant after `seconds`.
fn squeezed_box(squeeze: f64, seconds: f64) -> RobotPlant {
    let pads = || {
        ["l_palm", "r_palm"]
            .iter()
            .map(|link| Pad {
                link: link.to_string(),
                centre: Vector3::zeros(),
                // The palm frame's z is its outward normal (robots/README.md).
                normal: Vector3::z(),
                axis: Vector3::x(),
                half_side: 0.02,
            })
            .collect::<Vec<_>>()
    };
    // Where the palms are at the zero posture: from a plant whose box is out of reach.
    let mut probe = plant(Scene {
        pads: pads(),
        ..scene(Vector3::new(3.0, 0.0, 1.0), ContactParams::default())
    });
    let mut centres = [Vector3::zeros(); 2];
    assert_eq!(probe.pad_centres(&mut centres), 2);
    let gap = (centres[0] - centres[1]).norm();
    let mid = 0.5 * (centres[0] + centres[1]);
    // The arms are mirror images at the zero posture: their palms differ along y only, to
    // round-off (measured exactly).
    assert!(
        (centres[0].y - centres[1].y - gap).abs() < 1e-9,
        "palms face along y"
    );
    let sc = Scene {
        object: BoxObject {
            name: "box".into(),
            // Exactly as wide as the gap: touching, no squeeze before the arms push.
            size: Vector3::new(0.10, gap, 0.10),
            mass: MASS,
            pose: Se3::from_translation(mid),
        },
        supports: vec![Support::floor()],
        pads: pads(),
        contact: ContactParams::default(),
    };
    let mut p = plant(sc);
    let names: Vec<String> = p.drive_names().iter().map(|s| s.to_string()).collect();
    let mut data = gid_rbd::Data::new(p.model());
    let g = gid_rbd::gravity(p.model(), &mut data, p.q()).clone();
    let commands: Vec<f64> = names
        .iter()
        .map(|n| {
            let j = p.model().joint_id(n).unwrap();
            let hold = g[p.model().joints[j].v_index];
            // Positive roll abducts the left arm; the right arm is its mirror image.
            hold + match n.as_str() {
                "l_shoulder_roll" => -squeeze,
                "r_shoulder_roll" => squeeze,
                _ => 0.0,
            }
        })
        .collect();
    for _ in 0..(seconds / p.dt()).round() as usize {
        p.set_commands(&commands);
        p.step();
    }
    p
}

#[test]
fn the_pads_hold_the_box_only_while_the_squeeze_can_carry_it() {
    let mu = ContactParams::default().pad_friction;
    let weight = MASS * 9.81;
    // A squeeze of 3 N·m at ~0.32 m of arm (robots/README.md: 0.14 + 0.13 + 0.05 m) presses each
    // palm with ~9 N, less what the shoulder's 0.6 N·m of gear friction takes (6.7 N seen):
    // 2 μ N ≈ 8 N of friction for a 2.9 N box.
    let p = squeezed_box(3.0, 1.0);
    let pose = p.object_pose().unwrap();
    let v = p.object_velocity().unwrap();
    let start = squeezed_box(3.0, 0.0).object_pose().unwrap().trans;
    // Held: it may slip while the squeeze builds up (the drives answer in ~10 ms, in which a
    // free box falls 0.5 mm), then stops (the arms settle within the second; at 0.5 s it still
    // creeps at 9 mm/s): within 5 mm of where it started, at rest (measured 3.5 mm down at
    // 0.5 s, 0.5 mm up at 1 s, 3e-7 m/s; 1 mm/s tells rest from that creep).
    assert!(
        (pose.trans.z - start.z).abs() < 5e-3,
        "box moved from z = {} to {}",
        start.z,
        pose.trans.z
    );
    assert!(v.lin.norm() < 1e-3, "box still moves: {v:?}");
    let pf = p.pad_forces();
    assert_eq!(pf.len(), 2);
    let lift: f64 = pf.iter().map(|f| f.force.z).sum();
    // At rest (|v| < 1e-3 m/s, asserted above; 3e-7 seen) the pads carry the weight:
    // Σ F_z = m g, up to the box's residual acceleration, m |Δv| / dt ≤ 1e-3 m g at the ~1e-7 m/s
    // changes per step of a box at rest.
    assert!(
        (lift - weight).abs() < 1e-3 * weight,
        "pads lift {lift} N of {weight} N"
    );
    for f in pf {
        assert!(
            f.normal > weight / (2.0 * mu),
            "squeeze {} N too weak to be the cause",
            f.normal
        );
        // Coulomb: the friction never exceeds μ N (the octagon lies inside the circle; 1e-9
        // relative for round-off).
        assert!(f.tangential.norm() <= mu * f.normal * (1.0 + 1e-9));
    }

    // No squeeze: the palms only touch, friction has no normal force to work with, and the box
    // falls to the floor.
    let p = squeezed_box(0.0, 1.0);
    let pose = p.object_pose().unwrap();
    // On the floor its centre is half its height up, less the floor springs' sag (m g / 4k,
    // 0.07 mm): 0.1 mm as in the free-fall test.
    assert!(
        (pose.trans.z - 0.05).abs() < 1e-4,
        "box at z = {}, on the floor at 0.05",
        pose.trans.z
    );
}
