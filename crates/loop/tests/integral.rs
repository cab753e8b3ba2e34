//! The integral supervisor (`PoseIntegral`): it moves a pose task's target by `rate · ∫e dt`
//! against the controller's own estimate of the error, and its anti-windup clamp bounds every
//! row's shift.

mod common;

use gid_loop::PoseIntegral;
use nalgebra::Vector3;

fn controller() -> (gid_control::Controller, Vec<f64>) {
    common::panda_controller(&common::panda_robot())
}

#[test]
fn the_shift_integrates_the_error_then_stops_at_its_limit() {
    let (mut ctrl, q0) = controller();
    let id = ctrl.task("hand").unwrap();
    let (rate, limit) = ([0.0, 0.0, 0.0, 2.0, 2.0, 2.0], [0.05, 0.004]);
    let mut integral = PoseIntegral::new(&mut ctrl, id, &q0, rate, limit).unwrap();
    // The hand displaced by turning joint 1: a steady error e = target − pose.
    let mut q = q0.clone();
    q[0] += 0.02;
    let target = ctrl.task_pose(id, &q0).unwrap();
    let e = target.trans - ctrl.task_pose(id, &q).unwrap().trans;
    let dt = 1e-3;
    integral.update(&mut ctrl, &q, dt);
    // One step: rate · e · dt on each position row, nothing on the orientation rows (rate 0).
    let s = integral.shift();
    for i in 0..3 {
        // e from the same poses as the supervisor's (O(1) m, rounded to ~1e-16 m) times
        // rate · dt = 2e-3: ~1e-18 on a shift of ~1e-5; 1e-15 leaves margin.
        assert!((s[3 + i] - 2.0 * e[i] * dt).abs() < 1e-15, "{s:?} {e:?}");
        assert_eq!(s[i], 0.0);
    }
    // Long enough for rate · |e| · t to pass the limit on the largest row: every row ends at
    // most at the limit, the largest exactly there, and the target moved by the shift.
    for _ in 0..20_000 {
        integral.update(&mut ctrl, &q, dt);
    }
    let s = integral.shift();
    let big = (0..3)
        .max_by(|a, b| e[*a].abs().total_cmp(&e[*b].abs()))
        .unwrap();
    assert!(
        2.0 * e[big].abs() * 20.0 > limit[1],
        "the test must reach the clamp"
    );
    assert_eq!(s[3 + big].abs(), limit[1]);
    assert_eq!(s[3 + big].signum(), e[big].signum());
    for i in 0..3 {
        assert!(s[3 + i].abs() <= limit[1]);
    }
    // The controller's target is the task's own target moved by the shift: its cycle is, to
    // the last bit, that of a controller given that target directly (the shift's rotation is
    // zero, so the rotation is the target's exactly), and not that of the unshifted one.
    let v = vec![0.0; q.len()];
    let (mut direct, _) = controller();
    let mut moved = target;
    moved.trans += Vector3::new(s[3], s[4], s[5]);
    direct.set_pose_target(id, &moved).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    assert_eq!(tau, direct.compute(&q, &v).unwrap().tau);
    let (mut unshifted, _) = controller();
    assert_ne!(tau, unshifted.compute(&q, &v).unwrap().tau);
    // Anti-windup: the clamp holds the integral itself, not only its output. With the error
    // reversed, the clamped row leaves its limit at the first step, by rate · e' · dt from it
    // (an integral wound up over the 20 s to 2 |e| · 20 s, far past the limit, would stay
    // there for as long again).
    let mut back = q0.clone();
    back[0] -= 0.02;
    let e_back = target.trans - ctrl.task_pose(id, &back).unwrap().trans;
    assert!(
        e_back[big].signum() != e[big].signum(),
        "the error must reverse"
    );
    integral.update(&mut ctrl, &back, dt);
    let s_back = integral.shift();
    // One step as the first one above: rate · dt = 2e-3 times an O(1 cm) error, added to the
    // limit 0.004 m (rounded to ~1e-18 m); 1e-15 leaves margin.
    let want = s[3 + big] + 2.0 * e_back[big] * dt;
    assert!(want.abs() < limit[1]);
    assert!(
        (s_back[3 + big] - want).abs() < 1e-15,
        "{s_back:?}, want {want}"
    );
}

#[test]
fn negative_or_non_finite_rates_and_limits_are_refused() {
    let (mut ctrl, q0) = controller();
    let id = ctrl.task("hand").unwrap();
    for (rate, limit) in [
        ([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.1, 0.1]),
        ([0.0; 6], [f64::NAN, 0.1]),
    ] {
        let e = PoseIntegral::new(&mut ctrl, id, &q0, rate, limit).unwrap_err();
        assert!(e.to_string().contains("integral"), "{e}");
    }
}

/// A task with a position only: the mean of two points of the arm, and the CoM.
const POSITIONAL: &str = r#"
    [[task]]
    name = "pair"
    level = 2
    space = "points"
    points = [{ frame = "panda_hand", weight = 0.5 }, { frame = "panda_link4", weight = 0.5 }]
    objective = "impedance"
    stiffness = 50.0
    damping = 14.1
    [[task]]
    name = "com"
    level = 2
    space = "com"
    objective = "impedance"
    stiffness = 50.0
    damping = 14.1
"#;

#[test]
fn a_position_only_task_integrates_its_translation() {
    let (mut ctrl, q0) = common::panda_controller_with(&common::panda_robot(), POSITIONAL);
    let mut q = q0.clone();
    q[0] += 0.02;
    q[1] += 0.03;
    for name in ["pair", "com"] {
        let id = ctrl.task(name).unwrap();
        let rate = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0];
        let mut integral = PoseIntegral::new(&mut ctrl, id, &q0, rate, [0.0, 1.0]).unwrap();
        let e = ctrl.task_pose(id, &q0).unwrap().trans - ctrl.task_pose(id, &q).unwrap().trans;
        // 0.02 rad and 0.03 rad of joints 1 and 2 move these points by centimetres: 1 mm is
        // far below that and far above round-off.
        assert!(e.norm() > 1e-3, "{name}: the test needs an error, {e:?}");
        let dt = 1e-3;
        for _ in 0..10 {
            integral.update(&mut ctrl, &q, dt);
        }
        // Ten steps of a steady error: 10 · rate · e · dt per row.
        let s = integral.shift();
        for i in 0..3 {
            let want = 10.0 * rate[3 + i] * e[i] * dt;
            // Ten sums of the step above, rate ≤ 3: ~1e-17 of round-off; 1e-15 leaves margin.
            assert!((s[3 + i] - want).abs() < 1e-15, "{name}: {s:?} {e:?}");
            assert_eq!(s[i], 0.0);
        }
    }
}

#[test]
fn a_position_only_task_refuses_rotation_rates() {
    let (mut ctrl, q0) = common::panda_controller_with(&common::panda_robot(), POSITIONAL);
    let id = ctrl.task("pair").unwrap();
    let e = PoseIntegral::new(
        &mut ctrl,
        id,
        &q0,
        [0.5, 0.0, 0.0, 1.0, 1.0, 1.0],
        [0.1, 0.1],
    )
    .unwrap_err();
    assert!(e.to_string().contains("rotation rates"), "{e}");
}

#[test]
fn a_joint_task_is_refused() {
    let (mut ctrl, q0) = controller();
    let id = ctrl.task("posture").unwrap();
    let e = PoseIntegral::new(
        &mut ctrl,
        id,
        &q0,
        [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        [0.1, 0.1],
    )
    .unwrap_err();
    assert!(e.to_string().contains("integral"), "{e}");
}
