//! The whole-robot plant on its own: standing still under gravity-holding commands, the floor
//! carries the robot's weight; pushed, it rolls on its wheels without slipping sideways.

use std::path::Path;

use gid_sim::plant::{Interaction, PlantSettings, Profile, Push, RobotPlant};
use nalgebra::Vector3;

fn robot_file() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.toml")
}

fn hold_commands(p: &RobotPlant) -> Vec<f64> {
    p.drive_torques().collect()
}

#[test]
fn standing_robot_rests_on_its_wheels_and_casters() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    let mass: f64 = p.model().inertias.iter().map(|i| i.mass).sum();
    // Hold the preload: the spring torques that balance gravity at the start.
    let steps = (0.5 / p.dt()) as usize;
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        p.step();
    }
    eprintln!("{steps} steps in {:?}", t0.elapsed());
    let normal: f64 = p.contact_forces().iter().map(|f| f.x).sum();
    assert!(
        (normal - mass * 9.81).abs() < 0.02 * mass * 9.81,
        "floor carries {normal} N of {} N",
        mass * 9.81
    );
    let q = p.q().to_vec();
    assert!((q[2] - 0.07).abs() < 2e-3, "base height {}", q[2]);
    assert!(
        q[0].abs() < 1e-3 && q[1].abs() < 1e-3,
        "base drifted to {:?}",
        &q[..2]
    );
    assert_eq!(p.contact_failures(), 0);
    let _ = hold_commands(&p);
}

#[test]
fn a_push_rolls_the_base_forward_without_sideslip() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    p.add_interaction(&Interaction {
        link: "base_link".into(),
        point: Vector3::new(0.15, 0.0, 0.05),
        push: Push::Wrench {
            force: Vector3::new(30.0, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: 0.05,
            duration: 0.5,
            ramp: 0.05,
        },
    })
    .unwrap();
    let steps = (0.8 / p.dt()) as usize;
    for _ in 0..steps {
        p.step();
    }
    let q = p.q();
    assert!(q[0] > 0.05, "the push moves the base forward: x = {}", q[0]);
    assert!(q[1].abs() < 2e-3, "no sideslip: y = {}", q[1]);
    assert_eq!(p.contact_failures(), 0);
}
