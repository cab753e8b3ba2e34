//! The robot (mobile21): its controller model from URDF + TOML, the section VI-B task set with
//! its singular top level, a centre-of-mass objective, torque limits, and the wheel map.

mod common;

use common::mobile21::Robot;
use common::*;
use gid_control::{Objective, Saturation, Space, Status, Task, WheelGeometry};
use gid_rbd::{ReferenceFrame, Rng};
use nalgebra::Vector6;

fn robot() -> Robot {
    Robot::load(robot_path("mobile21.urdf"), robot_path("mobile21.toml")).unwrap()
}

#[test]
fn loader_sets_joint_dynamics_from_the_toml() {
    let r = robot();
    let m = &r.model;
    assert_eq!(m.nv, 21);
    let dof = |n: &str| m.joints[m.joint_id(n).unwrap()].v_index;
    // IJU: the assigned values of the TOML.
    assert_eq!(m.armature[dof("l_shoulder_pitch")], 0.015);
    assert_eq!(m.damping[dof("l_shoulder_pitch")], 0.1);
    assert_eq!(m.armature[dof("r_wrist_roll")], 0.0015);
    // Geared non-IJU joints: reflected rotor inertia N² J_m of their class, no viscosity.
    let text = std::fs::read_to_string(robot_path("mobile21.toml")).unwrap();
    let t: toml::Value = toml::from_str(&text).unwrap();
    let reflected = |class: &str| {
        let a = &t["actuators"][class];
        a["gear_ratio"].as_float().unwrap().powi(2) * a["rotor_inertia"].as_float().unwrap()
    };
    // N² J_m from the same two TOML numbers: one product's rounding.
    assert!((m.armature[dof("waist_pitch")] - reflected("waist_drive")).abs() < 1e-12);
    assert_eq!(m.damping[dof("waist_pitch")], 0.0);
    // As above, on a prismatic drive whose reflected mass is O(10) kg: 1e-9 of it allows a few
    // roundings.
    assert!((m.armature[dof("l_gripper")] - reflected("gripper_drive")).abs() < 1e-9);
    // Base: both wheels' spin inertia through eq. 9; ratio ω/v_x armature is W².
    let (aw, ax) = (m.armature[0], m.armature[1]);
    assert!(
        ax > 2.0 * reflected("wheel_drive") / 0.07f64.powi(2),
        "v_x armature {ax}"
    );
    // The ratio of two entries built from the same numbers: a few roundings.
    assert!((aw / ax - 0.12f64.powi(2)).abs() < 1e-12);
    assert_eq!(
        r.wheels.geometry,
        WheelGeometry {
            radius: 0.07,
            half_track: 0.12
        }
    );
    assert_eq!(r.wheels.max_torque, Some(5.0));
}

/// The VI-B task set: the head's 6D task has only 5 DOFs (base yaw and x, waist pitch, neck yaw
/// and pitch), so the top level's Λ⁻¹ is singular. Dependent rows are set aside and yield; the
/// hands' 6D accelerations are still met exactly, as ABA shows, with no torque saturated.
#[test]
fn interaction_task_set_handles_the_singular_top_level() {
    let r = robot();
    let m = &r.model;
    let q0 = r.reaching_posture();
    let (mut ctrl, ids) = r.interaction_controller(&q0).unwrap();
    let mut rng = Rng::new(9);
    for _ in 0..5 {
        let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.02, 0.02)).collect();
        let v = rng.vector(m.nv, -0.05, 0.05);
        let out = ctrl.compute(&q, &v).unwrap().clone();
        assert_eq!(out.report.status, Status::Ok);
        let top = out.report.levels.last().unwrap();
        assert_eq!(top.rows, 18);
        // At least one head row is dependent (5 DOFs under a 6D task); near the upright posture
        // the head origin sits on the base's yaw axis above the waist axis, so its lateral and
        // vertical rows move almost nothing and are set aside too.
        assert!(
            (1..=3).contains(&top.dependent_rows),
            "{}",
            top.dependent_rows
        );
        assert!(out.tau.iter().all(|x| x.is_finite()));
        assert!(
            out.report.saturations.is_empty(),
            "{:?}",
            out.report.saturations
        );
        let qdd = forward_dynamics(m, &q, &v, out.tau.as_slice(), None);
        for (id, frame_name) in [(ids.left_hand, "l_palm"), (ids.right_hand, "r_palm")] {
            let (body, pl) = frame(m, frame_name);
            let xdd = frame_acceleration(
                m,
                &q,
                &v,
                qdd.as_slice(),
                body,
                &pl,
                ReferenceFrame::LocalWorldAligned,
            );
            // Eq. 4 with the targets set from q0.
            let target = ctrl.task_pose(id, &q0).unwrap();
            let now = ctrl.task_pose(id, &q).unwrap();
            let e_rot = gid_control::log3(&(target.rot * now.rot.transpose()));
            let e_pos = target.trans - now.trans;
            let mut data = gid_rbd::Data::new(m);
            gid_rbd::forward_kinematics_velocity(m, &mut data, &q, &v);
            let vel =
                gid_rbd::body_point_velocity(&data, body, &pl, ReferenceFrame::LocalWorldAligned)
                    .to_vector();
            let mut want = Vector6::zeros();
            for i in 0..3 {
                want[i] = 50.0 * e_rot[i] - 14.0 * vel[i];
                want[3 + i] = 50.0 * e_pos[i] - 14.0 * vel[3 + i];
            }
            let err = (xdd - want).amax();
            // Through ABA on 21 DOF with gains 50 and 14: round-off ~1e-11 on O(1..10)
            // accelerations; 1e-8 leaves margin.
            assert!(err < 1e-8, "{frame_name}: {err:e}");
        }
    }
}

/// A centre-of-mass acceleration objective (momentum space) on the robot: met exactly, the
/// CoM acceleration computed independently as the rate of change of linear momentum over the
/// mass, by finite differences of the CoM velocity along the ABA motion.
#[test]
fn com_acceleration_target_is_met() {
    let r = robot();
    let m = r.model.clone();
    let mut b = r.builder();
    let com = b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::Acceleration),
    );
    b.add_task(
        Task::new("posture", Space::Joints(gid_control::JointSet::Body))
            .objective(Objective::impedance(4.0, 4.0)),
    );
    let mut ctrl = b.build().unwrap();
    let q = r.reaching_posture();
    let mut rng = Rng::new(2);
    let v = rng.vector(m.nv, -0.2, 0.2);
    let target = [0.4, -0.1, 0.3];
    ctrl.set_acceleration_target(com, &target).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    let qdd = forward_dynamics(&m, &q, &v, tau.as_slice(), None);
    // c̈ by central differences of ċ = J_c(q) q̇ along q(t) = q ⊕ (v t + ½ q̈ t²).
    let h = 1e-5;
    let com_vel = |t: f64| {
        let dq: Vec<f64> = (0..m.nv).map(|k| v[k] * t + 0.5 * qdd[k] * t * t).collect();
        let vt: Vec<f64> = (0..m.nv).map(|k| v[k] + qdd[k] * t).collect();
        let mut qt = q.clone();
        gid_rbd::integrate(&m, &q, &dq, &mut qt);
        let mut data = gid_rbd::Data::new(&m);
        let j = gid_rbd::jacobian_center_of_mass(&m, &mut data, &qt).clone();
        j * nalgebra::DVector::from_vec(vt)
    };
    let cdd = (com_vel(h) - com_vel(-h)) / (2.0 * h);
    for i in 0..3 {
        // Central differences with h = 1e-5 of ċ (O(1) m/s): truncation h² · c⃛ ≈ 1e-10, round-off
        // 1e-16 / h ≈ 1e-11, the integration of q(t) ~1e-9; 1e-5 is loose but far below a missed
        // target (O(0.1)).
        assert!((cdd[i] - target[i]).abs() < 1e-5, "c̈ = {cdd}");
    }
    // And the linear momentum rate equals M c̈ through the centroidal bias (momentum space).
    let mut b = r.builder();
    let mom = b.add_task(
        Task::new("momentum", Space::Momentum)
            .select(&[3, 4, 5])
            .level(1)
            .objective(Objective::Acceleration),
    );
    let mut ctrl2 = b.build().unwrap();
    let mass = m.moving_mass();
    ctrl2
        .set_acceleration_target(
            mom,
            &[
                0.0,
                0.0,
                0.0,
                mass * target[0],
                mass * target[1],
                mass * target[2],
            ],
        )
        .unwrap();
    let tau2 = ctrl2.compute(&q, &v).unwrap().tau.clone();
    let qdd2 = forward_dynamics(&m, &q, &v, tau2.as_slice(), None);
    let mut data = gid_rbd::Data::new(&m);
    let j = gid_rbd::jacobian_center_of_mass(&m, &mut data, &q).clone();
    let hb = gid_rbd::centroidal_momentum_bias(&m, &mut data, &q, &v);
    let cdd2 = j * qdd2 + hb.lin / mass;
    for i in 0..3 {
        // The same c̈ from J_c q̈ + the momentum bias: round-off only.
        assert!(
            (cdd2[i] - target[i]).abs() < 1e-9,
            "momentum space c̈ = {cdd2}"
        );
    }
}

/// Torque limits are never exceeded, and every clamp is reported.
#[test]
fn torque_limits_clamp_and_report() {
    let r = robot();
    let m = &r.model;
    let mut b = r.builder();
    let hand = b.add_task(
        Task::new("hand", Space::position("l_palm"))
            .level(1)
            .objective(Objective::Acceleration),
    );
    let mut ctrl = b.build().unwrap();
    let q = r.reaching_posture();
    let v = vec![0.0; m.nv];
    ctrl.set_acceleration_target(hand, &[0.0, 0.0, 500.0])
        .unwrap();
    let out = ctrl.compute(&q, &v).unwrap();
    assert!(!out.report.saturations.is_empty());
    for s in &out.report.saturations {
        assert!(s.applied.abs() < s.requested.abs());
        if s.dof < m.nv {
            assert_eq!(out.tau[s.dof], s.applied);
        }
    }
    for j in m.joints.iter().skip(1) {
        if let Some(e) = j.effort {
            // The clamp's output at its bound, and a rounding.
            assert!(
                out.tau[j.v_index].abs() <= e + 1e-12,
                "{}: {}",
                j.name,
                out.tau[j.v_index]
            );
        }
    }
    let [tl, tr] = out.wheel_torques.unwrap();
    // As above: the wheel torques are clamped at 5 N·m.
    assert!(tl.abs() <= 5.0 + 1e-12 && tr.abs() <= 5.0 + 1e-12);
    let _ = Saturation::LEFT_WHEEL;
}

/// The state map reads the body joints from a plant model by name (here the robot's URDF with
/// a free base and its wheels, as a simulator has it) and the base from odometry.
#[test]
fn state_map_from_a_free_base_plant() {
    let r = robot();
    let plant = gid_rbd::Model::from_urdf_file(
        robot_path("mobile21.urdf"),
        &gid_rbd::UrdfOptions {
            base: gid_rbd::BaseKind::Free,
            locked_joints: vec![],
        },
    )
    .unwrap();
    assert_eq!(plant.nv, 27);
    let map = common::mobile21::StateMap::new(&plant, &r.model).unwrap();
    let mut rng = Rng::new(3);
    let pq = rng.vector(plant.nq, -1.0, 1.0);
    let pv = rng.vector(plant.nv, -1.0, 1.0);
    let odo = common::mobile21::Odometry {
        pose: [1.0, 2.0, 0.3],
        velocity: [0.1, 0.4],
    };
    let (mut q, mut v) = (vec![0.0; r.model.nq], vec![0.0; r.model.nv]);
    assert!(map.fill(&pq, &pv, &odo, &mut q, &mut v));
    assert_eq!(&q[..3], &[1.0, 2.0, 0.3]);
    assert_eq!(&v[..2], &[0.1, 0.4]);
    for j in r.model.joints.iter().skip(2) {
        let p = &plant.joints[plant.joint_id(&j.name).unwrap()];
        assert_eq!(q[j.q_index], pq[p.q_index], "{}", j.name);
        assert_eq!(v[j.v_index], pv[p.v_index], "{}", j.name);
    }
    assert!(!map.fill(&pq[..3], &pv, &odo, &mut q, &mut v));
}

/// The direct solve taken when no bound binds gives the LCP's answer: the same torques with
/// `always_lcp`, on states where the head's moment bound binds and where it does not.
#[test]
fn direct_solve_equals_the_lcp() {
    let r = robot();
    let q0 = r.reaching_posture();
    let build = |always_lcp| {
        let (mut b, _) = r.interaction_builder(&common::mobile21::InteractionGains::default());
        b.settings(gid_control::Settings {
            always_lcp,
            ..Default::default()
        });
        let mut c = b.build().unwrap();
        c.set_targets_from_state(&q0).unwrap();
        c
    };
    let (mut fast, mut lcp) = (build(false), build(true));
    let mut rng = Rng::new(17);
    let mut bound_seen = false;
    for k in 0..20 {
        let amp = if k % 2 == 0 { 0.002 } else { 0.05 };
        let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-amp, amp)).collect();
        let v = rng.vector(21, -amp, amp);
        let a = fast.compute(&q, &v).unwrap().clone();
        let b = lcp.compute(&q, &v).unwrap().clone();
        bound_seen |= b.report.levels[1].bound_rows > 0;
        let scale = 1.0 + b.tau.amax();
        // The same level solved by two LCP settings that reach the same active set: round-off,
        // relative.
        assert!(
            (&a.tau - &b.tau).amax() < 1e-9 * scale,
            "state {k}: {}",
            (&a.tau - &b.tau).amax()
        );
    }
    assert!(bound_seen, "some state must make a bound bind");
}

/// Closed loop on the controller's own model (ABA at 1 kHz, semi-implicit Euler): the section
/// VI-B controller with a 20 N push on the base for 0.3 s. The base gives way while the hands
/// stay near their world targets, and once released everything settles back: bounded, finite,
/// hands within a micrometre of their targets after 3 s.
#[test]
fn interaction_closed_loop_on_the_model_is_stable() {
    let r = robot();
    let m = &r.model;
    let q0 = r.reaching_posture();
    let (mut ctrl, ids) = r.interaction_controller(&q0).unwrap();
    let base_body = m
        .joints
        .iter()
        .position(|j| j.name == "root_joint")
        .unwrap();
    let mut q = q0.clone();
    let mut v = vec![0.0; m.nv];
    let dt = 1e-3;
    let hand_target = ctrl.task_pose(ids.left_hand, &q0).unwrap().trans;
    let mut max_hand_err = 0.0f64;
    let mut base_moved = 0.0f64;
    for step in 0..3000 {
        let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
        let mut fext = vec![gid_rbd::Force::zero(); m.nbodies()];
        if (100..400).contains(&step) {
            // 20 N forward on the base, at its origin, in its own frame.
            fext[base_body] = gid_rbd::Force::new(
                nalgebra::Vector3::zeros(),
                nalgebra::Vector3::new(20.0, 0.0, 0.0),
            );
        }
        let qdd = forward_dynamics(m, &q, &v, tau.as_slice(), Some(&fext));
        for k in 0..m.nv {
            v[k] += dt * qdd[k];
        }
        let dq: Vec<f64> = v.iter().map(|x| x * dt).collect();
        let mut next = q.clone();
        gid_rbd::integrate(m, &q, &dq, &mut next);
        q = next;
        assert!(q.iter().chain(&v).all(|x| x.is_finite()), "step {step}");
        let e = (ctrl.task_pose(ids.left_hand, &q).unwrap().trans - hand_target).norm();
        max_hand_err = max_hand_err.max(e);
        base_moved = base_moved.max(q[0].abs());
    }
    let e_end = (ctrl.task_pose(ids.left_hand, &q).unwrap().trans - hand_target).norm();
    println!(
        "base moved {base_moved:.4} m, hand error max {max_hand_err:.4} m, final {e_end:.2e} m"
    );
    // A free body of the robot's M = 19.2 kg would travel ½ (F/M) t² = 4.7 cm during the push;
    // the weak base objective lets the base go, a base held stiff would not move: 5 mm is a
    // tenth of the free travel.
    assert!(
        base_moved > 0.005,
        "the base gives way to the push: {base_moved}"
    );
    // The hands are the top level: the push reaches them only as an acceleration the
    // controller does not know, of the order of the whole robot's F/M = 1.04 m/s², which their
    // k = 50 /s² spring holds at F/(M k) = 2.1 cm (measured: ~5 mm); a hand carried along with
    // the base would be off by the base's travel, 2.5 cm.
    assert!(
        max_hand_err < 0.021,
        "hands held softly during the push: {max_hand_err}"
    );
    // After the push the hand's error decays on its own (strict priority: the lower levels do
    // not reach it), critically damped at ω = √50 = 7.1 /s: by (1 + ωt) e^{−ωt} ≈ 2e-7 in the
    // 2.6 s left, from at most 2.1 cm to ~4 nm; 1 µm leaves margin.
    let e = (ctrl.task_pose(ids.left_hand, &q).unwrap().trans - hand_target).norm();
    assert!(e < 1e-6, "hand back on target: {e}");
    // The slowest level, the posture (k = d = 4: critically damped at ω = 2 /s), decays by
    // (1 + ωt) e^{−ωt} ≈ 0.03 in 2.6 s: joint speeds O(1) during the push fall below 0.05.
    assert!(v.iter().all(|x| x.abs() < 0.05), "settled: {v:?}");
}

/// A disabled task is as good as absent: the torques equal those of a controller built without
/// it, for any state; enabled again, it acts again.
#[test]
fn a_disabled_task_is_as_if_it_were_not_there() {
    let r = robot();
    let m = &r.model;
    let q0 = r.reaching_posture();
    let tasks = |with_base: bool| {
        let mut b = r.builder();
        let hand = b.add_task(
            Task::new("l_hand", Space::pose("l_palm"))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        b.add_task(
            Task::new("posture", Space::Joints(gid_control::JointSet::Body))
                .level(1)
                .objective(Objective::impedance(9.0, 6.0)),
        );
        let base = with_base.then(|| {
            b.add_task(
                Task::new("base", Space::joints(&["root_joint"]))
                    .level(1)
                    .objective(Objective::impedance(4.0, 4.0)),
            )
        });
        let mut c = b.build().unwrap();
        c.set_targets_from_state(&q0).unwrap();
        (c, hand, base)
    };
    let (mut with, hand, base) = tasks(true);
    let base = base.unwrap();
    let (mut without, hand2, _) = tasks(false);
    let mut rng = Rng::new(5);
    let mut q = q0.clone();
    // Move the base away from its target so that its objective matters.
    q[0] += 0.1;
    q[2] += 0.2;
    let v: Vec<f64> = (0..m.nv).map(|_| rng.uniform(-0.5, 0.5)).collect();
    for c in [&mut with, &mut without] {
        let f = [0.0, 0.0, 0.0, 0.0, -1.0, 2.0];
        let id = c.task("l_hand").unwrap();
        c.set_force(id, &f).unwrap();
    }
    let _ = (hand, hand2);
    let on = with.compute(&q, &v).unwrap().tau.clone();
    with.set_enabled(base, false).unwrap();
    assert!(!with.enabled(base).unwrap());
    let off = with.compute(&q, &v).unwrap().tau.clone();
    let reference = without.compute(&q, &v).unwrap().tau.clone();
    let diff = (&off - &reference).amax();
    // A disabled task contributes exactly nothing: what differs is the rows' order in the solve,
    // round-off.
    assert!(
        diff < 1e-9 * reference.amax().max(1.0),
        "disabled differs by {diff}"
    );
    assert!(
        // Enabled, the base task changes torques by O(1) N·m: 1e-3 is far above round-off.
        (&on - &reference).amax() > 1e-3,
        "the base task did nothing when enabled"
    );
    with.set_enabled(base, true).unwrap();
    let again = with.compute(&q, &v).unwrap().tau.clone();
    // Re-enabled: the same solve as before, round-off.
    assert!((&again - &on).amax() < 1e-9 * on.amax().max(1.0));
    // A disabled task's force objective is dropped too.
    let lh = with.task("l_hand").unwrap();
    with.set_enabled(lh, false).unwrap();
    let no_hand = with.compute(&q, &v).unwrap().tau.clone();
    with.set_force(lh, &[0.0, 0.0, 0.0, 0.0, 5.0, 5.0]).unwrap();
    let no_hand2 = with.compute(&q, &v).unwrap().tau.clone();
    // A disabled task's force objective is ignored: only round-off could differ.
    assert!((&no_hand - &no_hand2).amax() < 1e-12);
}
