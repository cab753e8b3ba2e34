//! Eq. 9 and its inverse, with hand-computed numbers for R = 0.07 m, W = 0.12 m.

mod common;

use common::mobile21::Robot;
use gid_control::{Controller, Objective, Space, Task, WheelGeometry};

const G: WheelGeometry = WheelGeometry {
    radius: 0.07,
    half_track: 0.12,
};

#[test]
fn eq9_hand_numbers() {
    // Pure forward force: f_x = 10 N shared equally, τ = R f_x / 2 = 0.35 N m each.
    let t = G.wheel_torques([0.0, 10.0]);
    // Hand numbers, exact in decimal: a rounding or two.
    assert!((t[0] - 0.35).abs() < 1e-15 && (t[1] - 0.35).abs() < 1e-15);
    // Pure yaw: m_z = 1.2 N m → τ_R = −τ_L = R m_z / (2W) = 0.35 N m.
    let t = G.wheel_torques([1.2, 0.0]);
    // As above.
    assert!((t[0] + 0.35).abs() < 1e-15 && (t[1] - 0.35).abs() < 1e-15);
    // Both: the left wheel idles, the right one pushes 0.7 N m.
    let t = G.wheel_torques([1.2, 10.0]);
    // As above.
    assert!(t[0].abs() < 1e-15 && (t[1] - 0.7).abs() < 1e-15);
    // Statics: each wheel pushes τ/R forward at y = ±W.
    let (tl, tr) = (0.2, 0.5);
    let [m_z, f_x] = G.base_force([tl, tr]);
    // As above.
    assert!((f_x - (tl + tr) / 0.07).abs() < 1e-12);
    assert!((m_z - 0.12 * (tr - tl) / 0.07).abs() < 1e-12);
}

#[test]
fn eq9_round_trips_and_is_power_consistent() {
    let mut x = 0.3f64;
    for _ in 0..100 {
        x = (x * 3.7).fract();
        let base = [x * 4.0 - 2.0, (x * 13.0).fract() * 40.0 - 20.0];
        let back = G.base_force(G.wheel_torques(base));
        // The wheel map and its inverse on 2x2 matrices with entries O(10): a few roundings.
        assert!((back[0] - base[0]).abs() < 1e-12 && (back[1] - base[1]).abs() < 1e-12);
        let wheels = [base[1] * 0.01, base[0] * 0.1];
        let back = G.wheel_torques(G.base_force(wheels));
        // As above: the inverse map, a few roundings.
        assert!((back[0] - wheels[0]).abs() < 1e-12 && (back[1] - wheels[1]).abs() < 1e-12);
        // Power: τ_L φ̇_L + τ_R φ̇_R = m_z ω_z + f_x v_x for any velocity.
        let vel = [x - 0.5, 1.0 - x];
        let sp = G.wheel_speeds(vel);
        let t = G.wheel_torques(base);
        let p_w = t[0] * sp[0] + t[1] * sp[1];
        let p_b = base[0] * vel[0] + base[1] * vel[1];
        // Power is invariant under the map: a few roundings on O(10) W.
        assert!((p_w - p_b).abs() < 1e-12);
        let v2 = G.base_velocity(sp);
        // As above.
        assert!((v2[0] - vel[0]).abs() < 1e-12 && (v2[1] - vel[1]).abs() < 1e-12);
    }
}

/// Statics of the base by hand: accelerate the whole robot forward at 1 m/s² with every body
/// joint held (joint accelerations zero, in the same level, so the robot moves as one rigid
/// body), from rest at the zero posture. The base joint must push (M + armature_vx) · a with
/// M = 19.217 kg (robots/README.md), shared by the wheels: τ_L = τ_R = R/2 · f_x, and no yaw
/// moment since the robot is mirror-symmetric about its xz plane.
#[test]
fn base_acceleration_statics() {
    let r = Robot::load(
        common::robot_path("mobile21.urdf"),
        common::robot_path("mobile21.toml"),
    )
    .unwrap();
    let m = &r.model;
    let mut b = r.builder();
    let base = b.add_task(
        Task::new("base", Space::joints(&["root_joint"]))
            .level(0)
            .objective(Objective::Acceleration),
    );
    let body = b.add_task(
        Task::new("body", Space::Joints(gid_control::JointSet::Body))
            .level(0)
            .objective(Objective::Acceleration),
    );
    let mut ctrl: Controller = b.build().unwrap();
    ctrl.set_acceleration_target(base, &[0.0, 1.0]).unwrap();
    ctrl.set_acceleration_target(body, &[0.0; 19]).unwrap();
    let q = gid_rbd::neutral(m);
    let v = vec![0.0; m.nv];
    let out = ctrl.compute(&q, &v).unwrap();
    // Every moving body of the model (wheels and casters merged into the base): robots/README.md
    // gives 19.2 kg, its mass table 19.217 kg (rounded to the gram: ±5e-4 kg).
    let mass = m.moving_mass();
    assert!((mass - 19.217).abs() < 5e-4, "model mass {mass}");
    let f_x = out.tau[1];
    // The model is exact and the robot moves as one rigid body: f_x = (M + I_a,x) · 1 m/s² to
    // round-off (1e-12 of ~20 N).
    assert!(
        (f_x - (mass + m.armature[1]) * 1.0).abs() < 1e-12 * mass,
        "f_x = {f_x}"
    );
    let [tl, tr] = out.wheel_torques.unwrap();
    // Each wheel's torque is r times its force share: a rounding.
    assert!((tl + tr - 0.07 * f_x).abs() < 1e-12);
    // As above.
    assert!((tr - tl - 0.07 * out.tau[0] / 0.12).abs() < 1e-12);
    // The robot is mirror-symmetric about its xz plane: no yaw moment is needed.
    assert!(out.tau[0].abs() < 1e-9, "m_z = {}", out.tau[0]);
    // Symmetric robot: each wheel carries half of f_x, to the controller's round-off.
    assert!((tl - 0.035 * f_x).abs() < 1e-9);
}
