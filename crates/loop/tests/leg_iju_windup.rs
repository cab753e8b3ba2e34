//! Why humanoid38's leg IJUs chattered with both feet on the floor (issue 16), reduced to what
//! shows it.
//!
//! Each drive is a rotor behind the gear and sensor spring `k`; its encoder reads the rotor's
//! angle `θ = q + τ_s/k`, not the link's `q`. With both soles on the floor the leg links are
//! held, and a leg rotor can still move on its spring: that wind-up is a motion the controller's
//! rigid model does not have. Read from the encoders, the base estimate (the soles standing
//! still under the leg kinematics) takes the wind-up for a motion of the pelvis, hence of the
//! centre of mass, and GID's task damping answers it. The answer is not a damping of the
//! wind-up: along the legs' pitch joints (hip, knee, ankle pitch of both legs together) the
//! torques GID returns push *along* the motion, the CoM task's 1143 N s/m (12.6 /s on
//! 90.7 kg) being most of it. The drives' own damping (the sensor spring's, and the IJU's
//! `ν_a`) is several times too small to absorb that power, so the legs ring on their springs.
//! A current drive's Coulomb friction (5 to 8 N m) caps the ringing at a small limit cycle
//! (the run was at a ±9 N m, 25 Hz knee torque ripple with current-driven legs); an IJU's
//! observer cancels that friction, and at a small assigned inertia `I_a` its command
//! `τ̂_d + (J_n/I_a)(τ_a − τ_s − ν_a q̇)` multiplies every torque error by `J_n/I_a` (9 at
//! 0.1 × N² J_m): the boards saturate.
//!
//! The cure is where the error is: the legs' estimate on the link side, `θ − τ_s/k` from the
//! torque sensors GID already needs ([loop] `link_side_joints`). The wind-up then is invisible
//! to GID, and each IJU closes it locally as eq. 11 says.

use std::path::{Path, PathBuf};

use gid_loop::scenario::{build, build_controller, Scenario};
use gid_rbd::{body_point_velocity, forward_kinematics_velocity, Data, ReferenceFrame};
use gid_robot::RobotFile;
use gid_sim::robot::actuator_params;
use nalgebra::Vector3;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario() -> Scenario {
    Scenario::from_file(root().join("scenarios/humanoid-stand.toml")).unwrap()
}

/// The legs' pitch joints (hip, knee, ankle pitch) of both legs.
const PITCH: [&str; 6] = [
    "leg_left_3_joint",
    "leg_left_4_joint",
    "leg_left_5_joint",
    "leg_right_3_joint",
    "leg_right_4_joint",
    "leg_right_5_joint",
];

/// The power [W] GID's torques put into the leg rotors when they wind up along `mode` (rad/s
/// per joint of `PITCH`, small: GID's answer is linear there, no bound active) with the links
/// held, as the encoder-side estimate reads it: the joint
/// velocities are the mode's, the pelvis's linear velocity is the base estimate's (the soles
/// standing still under the leg kinematics), its angular velocity the IMU's (zero).
fn windup_power(sc: &Scenario, mode: &[f64; 6]) -> f64 {
    let st = build_controller(sc).unwrap();
    let mut ctrl = st.ctrl;
    let q0 = st.q0;
    let m = ctrl.model().clone();
    let mut v = vec![0.0; m.nv];
    let tau0 = ctrl.compute(&q0, &v).unwrap().tau.clone();
    for (name, w) in PITCH.iter().zip(mode) {
        v[m.joints[m.joint_id(name).unwrap()].v_index] = *w;
    }
    let mut data = Data::new(&m);
    forward_kinematics_velocity(&m, &mut data, &q0, &v);
    let mut vel = Vector3::zeros();
    for sole in ["left_sole", "right_sole"] {
        let f = &m.frames[m.frame_id(sole).unwrap()];
        vel -= body_point_velocity(
            &data,
            f.body,
            &f.placement,
            ReferenceFrame::LocalWorldAligned,
        )
        .lin / 2.0;
    }
    // The base starts level: its linear velocity in its own axes is the world's.
    v[3..6].copy_from_slice(vel.as_slice());
    let tau = ctrl.compute(&q0, &v).unwrap().tau.clone();
    PITCH
        .iter()
        .zip(mode)
        .map(|(name, w)| {
            let iv = m.joints[m.joint_id(name).unwrap()].v_index;
            (tau[iv] - tau0[iv]) * w
        })
        .sum()
}

/// The power [W] the drives themselves dissipate along `mode`: the gear and sensor spring's
/// damping (the plant's, rotor against a held link) and the IJU's assigned viscosity `ν_a`.
fn drives_dissipation(robot: &RobotFile, mode: &[f64; 6]) -> f64 {
    PITCH
        .iter()
        .zip(mode)
        .map(|(name, w)| {
            let entry = &robot.joints[*name];
            let c = actuator_params(&robot.actuators[&entry.actuator], 1.0).sensor_damping;
            (c + entry.viscosity.unwrap_or(0.0)) * w * w
        })
        .sum()
}

#[test]
fn read_from_the_encoders_the_legs_wind_up_is_pumped_by_the_com_damping() {
    let sc = scenario();
    let robot = RobotFile::load(sc.robot_path()).unwrap();
    // 1 mrad/s of wind-up along all six pitch joints together (the mode of the most negative
    // eigenvalue of the symmetric part of GID's velocity-to-torque map on the legs).
    let mode = [0.44, 0.41, 0.38, 0.44, 0.41, 0.38].map(|x| 1e-3 * x);
    let pumped = windup_power(&sc, &mode);
    let dissipated = drives_dissipation(&robot, &mode);
    eprintln!("along the wind-up: GID puts in {pumped:.3e} W, the drives take {dissipated:.3e} W");
    // GID's torques push along the wind-up: it gains energy, more than 3 x what the drives
    // dissipate along it.
    assert!(
        pumped > 3.0 * dissipated,
        "GID {pumped} W, drives -{dissipated} W"
    );
    // The CoM task's damping is most of it: without it, the drives dissipate more than GID
    // puts in.
    let mut no_com = scenario();
    for t in &mut no_com.controller.tasks {
        if t.name == "com" {
            t.damping = Some(0.0.into());
        }
    }
    let pumped_without = windup_power(&no_com, &mode);
    eprintln!("without the CoM task's damping: GID puts in {pumped_without:.3e} W");
    assert!(
        pumped_without < dissipated,
        "without the CoM damping: GID {pumped_without} W, drives -{dissipated} W"
    );
}

/// Stands humanoid38 still for 1 s (no push) and returns the board periods in which some IJU
/// saturated and the RMS of the legs' true joint speeds over the last half second [rad/s].
fn stand_still(link_side: bool) -> (u64, f64) {
    let mut sc = scenario();
    sc.events.clear();
    if !link_side {
        sc.loop_.link_side_joints.clear();
    }
    let (_, mut b) = build(&sc).unwrap();
    let model = b.lp.plant().model().clone();
    let legs: Vec<usize> = model
        .joints
        .iter()
        .filter(|j| j.name.starts_with("leg_"))
        .map(|j| j.v_index)
        .collect();
    assert_eq!(legs.len(), 12);
    let (mut sq, mut n) = (0.0, 0.0);
    for k in 0..4000 {
        b.tick();
        if k >= 2000 {
            let v = b.lp.plant().v();
            sq += legs.iter().map(|&i| v[i] * v[i]).sum::<f64>() / 12.0;
            n += 1.0;
        }
    }
    (b.lp.stats().iju_saturations, (sq / n).sqrt())
}

#[test]
fn on_the_link_side_the_legs_ijus_hold_the_robot_still() {
    let (sat_link, rms_link) = stand_still(true);
    let (sat_enc, rms_enc) = stand_still(false);
    eprintln!("link side: {sat_link} saturated periods, legs {rms_link} rad/s RMS");
    eprintln!("encoder side: {sat_enc} saturated periods, legs {rms_enc} rad/s RMS");
    // The first board period only (the arms' IJUs meeting GID's first torques).
    assert!(sat_link <= 1, "{sat_link}");
    // From the encoders, the same legs ring: several times the motion, and the boards
    // saturate in a tenth of the periods or more.
    assert!(sat_enc > 400, "{sat_enc}");
    assert!(rms_enc > 3.0 * rms_link, "{rms_enc} vs {rms_link}");
}

#[test]
fn link_side_joints_must_name_joints_with_a_torque_sensor() {
    let mut sc = scenario();
    sc.loop_.link_side_joints = vec!["leg_left_9_joint".into()];
    let err = build(&sc)
        .err()
        .expect("an unknown joint is refused")
        .to_string();
    assert!(
        err.contains("leg_left_9_joint") && err.contains("humanoid38.toml"),
        "{err}"
    );
    sc.loop_.link_side_joints = vec!["gripper_left_joint".into()];
    let err = build(&sc)
        .err()
        .expect("a joint without a torque sensor is refused")
        .to_string();
    assert!(
        err.contains("gripper_left_joint") && err.contains("no torque sensor"),
        "{err}"
    );
}
