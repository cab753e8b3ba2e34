//! Priority levels and their LCPs (eq. 1-4), checked through forward dynamics: the torques the
//! controller outputs, fed to ABA (an algorithm the controller does not use to compute them),
//! must produce the operational accelerations the levels asked for.

mod common;

use common::*;
use gid_control::{Compensation, Controller, ControllerBuilder, Objective, Settings, Space, Task};
use gid_rbd::{random_configuration, ReferenceFrame, Rng};
use gid_solve::ActiveBound;
use nalgebra::{Vector3, Vector6};

fn settings(c: Compensation) -> Settings {
    Settings {
        compensation: c,
        ..Settings::default()
    }
}

/// A single 6D acceleration objective on the Panda's hand, at an offset point: ABA under the
/// computed τ gives exactly the target ẍ, for random states and targets.
#[test]
fn single_acceleration_objective_is_met_exactly() {
    let model = panda();
    let offset = Vector3::new(0.02, -0.01, 0.1);
    let mut rng = Rng::new(7);
    for trial in 0..20 {
        let mut b = ControllerBuilder::new(model.clone());
        let id = b.add_task(
            Task::new("hand", Space::pose("panda_hand").at(offset))
                .objective(Objective::Acceleration),
        );
        b.settings(settings(if trial % 2 == 0 {
            Compensation::GravityCoriolis
        } else {
            Compensation::Gravity
        }));
        let mut ctrl = b.build().unwrap();
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let target = rng.vector(6, -1.0, 1.0);
        ctrl.set_acceleration_target(id, &target).unwrap();
        let out = ctrl.compute(&q, &v).unwrap();
        assert_eq!(out.report.status, gid_control::Status::Ok);
        assert!(
            out.report.saturations.is_empty(),
            "{:?}",
            out.report.saturations
        );
        let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
        let (body, pl) = frame(&model, "panda_hand");
        let pl = pl.compose(&gid_rbd::Se3::from_translation(offset));
        let xdd = frame_acceleration(
            &model,
            &q,
            &v,
            qdd.as_slice(),
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
        );
        let err = (xdd - Vector6::from_column_slice(&target)).amax();
        // Through ABA: the controller's Λ⁻¹ and LCP and ABA agree to round-off (~1e-12 on O(1..10)
        // accelerations); 1e-9 leaves margin.
        assert!(err < 1e-9, "trial {trial}: |ẍ − target| = {err:e}");
    }
}

/// Local axes: the target is the acceleration expressed in the frame's moving axes, Rᵀ p̈.
#[test]
fn local_axes_acceleration_objective_is_met() {
    let model = panda();
    let mut rng = Rng::new(11);
    let mut ctrl = Controller::new(
        model.clone(),
        vec![
            Task::new("hand", Space::pose("panda_hand").local()).objective(Objective::Acceleration)
        ],
    )
    .unwrap();
    let id = ctrl.task("hand").unwrap();
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.5, 0.5);
    let target = rng.vector(6, -1.0, 1.0);
    ctrl.set_acceleration_target(id, &target).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
    let (body, pl) = frame(&model, "panda_hand");
    let world = frame_acceleration(
        &model,
        &q,
        &v,
        qdd.as_slice(),
        body,
        &pl,
        ReferenceFrame::LocalWorldAligned,
    );
    let pose = ctrl.task_pose(id, &q).unwrap();
    let rt = pose.rot.transpose();
    let local = [rt * world.fixed_rows::<3>(0), rt * world.fixed_rows::<3>(3)];
    // As above, through a rotation: round-off.
    for i in 0..3 {
        assert!((local[0][i] - target[i]).abs() < 1e-9);
        assert!((local[1][i] - target[3 + i]).abs() < 1e-9);
    }
}

/// A force bound that binds (eq. 3): f sits on it, w has the sign complementarity requires,
/// and the other rows are still met exactly.
#[test]
fn binding_force_bound_holds_complementarity() {
    let model = panda();
    let mut rng = Rng::new(3);
    let q = random_configuration(&model, &mut rng);
    let v = vec![0.0; model.nv];
    let f_max = 2.0;
    // Only the z force of the hand position task is bounded; the target asks for much more.
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("hand", Space::position("panda_hand"))
            .objective(Objective::Acceleration)
            .bounds(
                vec![f64::NEG_INFINITY, f64::NEG_INFINITY, -f_max],
                vec![f64::INFINITY, f64::INFINITY, f_max],
            )],
    )
    .unwrap();
    let id = ctrl.task("hand").unwrap();
    for sign in [1.0, -1.0] {
        let target = [0.3, -0.2, sign * 20.0];
        ctrl.set_acceleration_target(id, &target).unwrap();
        let out = ctrl.compute(&q, &v).unwrap().clone();
        let lv = &out.report.levels[0];
        assert_eq!(lv.bound_rows, 1);
        let expect = if sign > 0.0 {
            ActiveBound::Upper
        } else {
            ActiveBound::Lower
        };
        assert_eq!(lv.active[2], expect);
        let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
        let (body, pl) = frame(&model, "panda_hand");
        let xdd = frame_acceleration(
            &model,
            &q,
            &v,
            qdd.as_slice(),
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
        );
        // Free rows met; the bound row falls short in the direction of the target (w·sign < 0).
        assert!((xdd[3] - target[0]).abs() < 1e-9 && (xdd[4] - target[1]).abs() < 1e-9);
        let w = xdd[5] - target[2];
        // The bound row falls short by the bound's excess over the force needed (O(1) m/s²): 1e-3
        // is far above round-off.
        assert!(w * sign < -1e-3, "w = {w}");
        // Reconstruct f: the torque beyond gravity compensation is Jᵀ f; its z part is ±f_max.
        let mut c2 = Controller::new(model.clone(), vec![]).unwrap();
        let tau0 = c2.compute(&q, &v).unwrap().tau.clone();
        let j = point_jacobian(&model, &q, body, &pl, ReferenceFrame::LocalWorldAligned);
        let jl = j.fixed_rows::<3>(3).into_owned();
        let f = (&jl * jl.transpose()).try_inverse().unwrap() * (&jl * (&out.tau - &tau0));
        // The force recovered by least squares from the torques: round-off of the controller and of
        // the 3x3 solve, on forces O(10) N.
        assert!((f[2] - sign * f_max).abs() < 1e-8, "f = {f}");
        // A bound that binds leaves a residual of the order of the unmet acceleration (O(1)); 1e-3
        // is far above round-off.
        assert!(out.report.levels[0].max_residual > 1e-3);
    }
}

/// Two conflicting objectives in two levels: the higher is met to 1e-9, the lower yields.
#[test]
fn higher_level_wins_conflict() {
    let model = panda();
    let mut rng = Rng::new(5);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.3, 0.3);
    let tasks = vec![
        Task::new("low", Space::position("panda_hand"))
            .level(0)
            .objective(Objective::Acceleration),
        Task::new("high", Space::position("panda_hand"))
            .level(1)
            .objective(Objective::Acceleration),
    ];
    let mut ctrl = Controller::new(model.clone(), tasks).unwrap();
    let (lo, hi) = (ctrl.task("low").unwrap(), ctrl.task("high").unwrap());
    ctrl.set_acceleration_target(lo, &[1.0, 0.0, 0.0]).unwrap();
    ctrl.set_acceleration_target(hi, &[-1.0, 0.5, 0.2]).unwrap();
    let out = ctrl.compute(&q, &v).unwrap().clone();
    let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
    let (body, pl) = frame(&model, "panda_hand");
    let xdd = frame_acceleration(
        &model,
        &q,
        &v,
        qdd.as_slice(),
        body,
        &pl,
        ReferenceFrame::LocalWorldAligned,
    );
    let high = [-1.0, 0.5, 0.2];
    // Through ABA, as above: round-off.
    for i in 0..3 {
        assert!((xdd[3 + i] - high[i]).abs() < 1e-9, "{xdd}");
    }
    // The lower level's target differs from what the higher level imposes by more than 1 m/s².
    assert!((xdd[3] - 1.0).abs() > 1.0, "the lower level must yield");
    // The lower level was met on its own (its LCP residual is zero): it yielded to the higher.
    assert!(out.report.levels[0].max_residual < 1e-9);
}

/// Gravity compensation alone holds every configuration still (ABA gives q̈ = 0); with
/// `Compensation::Full` also when moving.
#[test]
fn gravity_compensation_holds_still() {
    let mut rng = Rng::new(1);
    let models = [panda(), humanoid(gid_rbd::BaseKind::Fixed)];
    for model in &models {
        let mut ctrl = Controller::new(model.clone(), vec![]).unwrap();
        let mut full = ControllerBuilder::new(model.clone());
        full.settings(settings(Compensation::Full));
        let mut full = full.build().unwrap();
        for _ in 0..10 {
            let q = random_configuration(model, &mut rng);
            let zero = vec![0.0; model.nv];
            let tau = ctrl.compute(&q, &zero).unwrap().tau.clone();
            let qdd = forward_dynamics(model, &q, &zero, tau.as_slice(), None);
            // Gravity compensation at rest: q̈ is round-off of g(q) through ABA (~1e-13).
            assert!(qdd.amax() < 1e-9, "{}: q̈ = {}", model.name, qdd.amax());
            let v = rng.vector(model.nv, -1.0, 1.0);
            let tau = full.compute(&q, &v).unwrap().tau.clone();
            let qdd = forward_dynamics(model, &q, &v, tau.as_slice(), None);
            // Full compensation while moving: round-off, as above.
            assert!(
                qdd.amax() < 1e-9,
                "{}: moving q̈ = {}",
                model.name,
                qdd.amax()
            );
        }
    }
}

/// Redundant and conflicting rows in one level make Λ⁻¹ singular. Redundant consistent rows
/// are all met; of two conflicting ones, one is set aside (force zero, it yields) and the other
/// is met exactly; torques stay finite and the report counts the dependent rows.
#[test]
fn singular_level_redundant_and_conflicting_rows() {
    let model = panda();
    let mut rng = Rng::new(21);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.3, 0.3);
    let tasks = vec![
        Task::new("a", Space::position("panda_hand")).objective(Objective::Acceleration),
        Task::new("b", Space::position("panda_hand")).objective(Objective::Acceleration),
    ];
    let mut ctrl = Controller::new(model.clone(), tasks).unwrap();
    let (a, b) = (ctrl.task("a").unwrap(), ctrl.task("b").unwrap());
    let (body, pl) = frame(&model, "panda_hand");
    for (ta, tb) in [
        ([0.5, -0.2, 0.1], [0.5, -0.2, 0.1]),
        ([0.5, -0.2, 0.1], [-1.0, 0.3, 0.0]),
    ] {
        ctrl.set_acceleration_target(a, &ta).unwrap();
        ctrl.set_acceleration_target(b, &tb).unwrap();
        let out = ctrl.compute(&q, &v).unwrap().clone();
        assert_eq!(out.report.status, gid_control::Status::Ok);
        assert_eq!(out.report.levels[0].dependent_rows, 3);
        assert!(out.tau.iter().all(|x| x.is_finite()));
        let qdd = forward_dynamics(&model, &q, &v, out.tau.as_slice(), None);
        let xdd = frame_acceleration(
            &model,
            &q,
            &v,
            qdd.as_slice(),
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
        );
        let err_a = (0..3)
            .map(|i| (xdd[3 + i] - ta[i]).abs())
            .fold(0.0, f64::max);
        let err_b = (0..3)
            .map(|i| (xdd[3 + i] - tb[i]).abs())
            .fold(0.0, f64::max);
        // The higher-priority target is met to round-off (as above); a conflicting one misses by
        // the difference of the targets (O(1), > 0.1).
        assert!(
            err_a.min(err_b) < 1e-9,
            "one of the two is met: {err_a:e} {err_b:e}"
        );
        if ta == tb {
            // Equal targets: both met to round-off.
            assert!(err_a.max(err_b) < 1e-9);
        } else {
            // Conflicting targets differ by O(1) m/s²: the lower one misses by more than 0.1.
            assert!(err_a.max(err_b) > 0.1);
            assert!(out.report.levels[0].max_residual > 0.1);
        }
    }
}

/// Orientation errors are the log map of SO(3): a target rotated by θ about an axis gives,
/// from rest with zero damping and no velocity, the angular acceleration K θ · axis, even for
/// θ near π (where Euler angles or the matrix skew part break down).
#[test]
fn orientation_error_is_the_so3_log() {
    let model = panda();
    let mut rng = Rng::new(13);
    let q = random_configuration(&model, &mut rng);
    let v = vec![0.0; model.nv];
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("rot", Space::orientation("panda_hand"))
            .objective(Objective::impedance(10.0, 0.0))],
    )
    .unwrap();
    let id = ctrl.task("rot").unwrap();
    let now = ctrl.task_pose(id, &q).unwrap();
    let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    for theta in [0.2, 1.5, 3.1] {
        let r = nalgebra::Rotation3::from_axis_angle(&axis, theta);
        let target = gid_rbd::Se3::new(r.matrix() * now.rot, now.trans);
        ctrl.set_pose_target(id, &target).unwrap();
        let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
        let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
        let (body, pl) = frame(&model, "panda_hand");
        let xdd = frame_acceleration(
            &model,
            &q,
            &v,
            qdd.as_slice(),
            body,
            &pl,
            ReferenceFrame::LocalWorldAligned,
        );
        let want = axis.into_inner() * (10.0 * theta);
        for i in 0..3 {
            assert!(
                // Through ABA with targets O(10): round-off ~1e-11; 1e-8 leaves margin.
                (xdd[i] - want[i]).abs() < 1e-8,
                "θ = {theta}: {} vs {want}",
                xdd.fixed_rows::<3>(0)
            );
        }
    }
}

/// Velocity and position objectives in joint space (eq. 4 and its kin): `q̈ = K_v (v̄ − q̇)` and
/// `q̈ = ā + ω² (q̄ − q) + 2ω (v̄ − q̇)`, checked joint by joint through ABA.
#[test]
fn velocity_and_position_objectives() {
    let model = panda();
    let names: Vec<String> = model
        .joints
        .iter()
        .skip(1)
        .map(|j| j.name.clone())
        .collect();
    let mut rng = Rng::new(31);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.5, 0.5);
    let vbar = rng.vector(model.nv, -0.5, 0.5);
    let abar = rng.vector(model.nv, -0.5, 0.5);
    let qbar: Vec<f64> = q.iter().map(|x| x + rng.uniform(-0.1, 0.1)).collect();
    // Velocity objective, gain 3.
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("v", Space::joints(&names))
            .objective(Objective::Velocity { gain: 3.0.into() })],
    )
    .unwrap();
    let id = ctrl.task("v").unwrap();
    ctrl.set_velocity_target(id, &vbar).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
    for k in 0..model.nv {
        // Through ABA, accelerations O(1..10): round-off; 1e-8 leaves margin.
        assert!((qdd[k] - 3.0 * (vbar[k] - v[k])).abs() < 1e-8, "dof {k}");
    }
    // Position objective, bandwidth 5 rad/s, with feed-forward.
    let mut ctrl = Controller::new(
        model.clone(),
        vec![
            Task::new("p", Space::joints(&names)).objective(Objective::Position { bandwidth: 5.0 })
        ],
    )
    .unwrap();
    let id = ctrl.task("p").unwrap();
    ctrl.set_joint_target(id, &qbar).unwrap();
    ctrl.set_velocity_target(id, &vbar).unwrap();
    ctrl.set_acceleration_target(id, &abar).unwrap();
    let tau = ctrl.compute(&q, &v).unwrap().tau.clone();
    let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
    for k in 0..model.nv {
        let want = abar[k] + 25.0 * (qbar[k] - q[k]) + 10.0 * (vbar[k] - v[k]);
        // As above.
        assert!(
            (qdd[k] - want).abs() < 1e-8,
            "dof {k}: {} vs {want}",
            qdd[k]
        );
    }
}
