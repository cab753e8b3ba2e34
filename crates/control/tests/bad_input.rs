//! Bad input never panics and never yields NaN torques: typed errors at build and on targets,
//! and a safe output (gravity compensation and damping) for bad states and infeasible problems.

mod common;

use common::mobile21::Robot;
use common::*;
use gid_control::spec::ControllerSpec;
use gid_control::{
    ConfigError, Controller, CycleError, Objective, SafeReason, Space, Status, Task,
};
use gid_rbd::StateError;

#[test]
fn unknown_names_are_config_errors() {
    let model = panda();
    let err = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::pose("no_such_link"))],
    )
    .unwrap_err();
    match &err {
        ConfigError::UnknownName {
            owner, what, name, ..
        } => {
            assert_eq!(
                (owner.as_str(), *what, name.as_str()),
                ("t", "frame", "no_such_link")
            );
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().contains("no_such_link"));
    let err = Controller::new(
        model.clone(),
        vec![Task::new("j", Space::joints(&["elbow"]))],
    )
    .unwrap_err();
    assert!(
        matches!(err, ConfigError::UnknownName { what: "joint", .. }),
        "{err}"
    );
    // Wrong gain size, crossed bounds, momentum with a position objective.
    let err = Controller::new(
        model.clone(),
        vec![
            Task::new("t", Space::pose("panda_hand")).objective(Objective::Impedance {
                stiffness: vec![1.0, 2.0].into(),
                damping: 1.0.into(),
            }),
        ],
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ConfigError::Size {
                expected: 6,
                found: 2,
                ..
            }
        ),
        "{err}"
    );
    let err = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::position("panda_hand")).bounds(1.0, 2.0)],
    )
    .unwrap_err();
    assert!(matches!(err, ConfigError::Invalid { .. }), "{err}");
    let err = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::Momentum).objective(Objective::impedance(1.0, 1.0))],
    )
    .unwrap_err();
    assert!(err.to_string().contains("momentum"), "{err}");
    let err = ControllerSpec::from_toml_str(
        "[[task]]\nname = 'a'\nspace = 'pose'\nfram = 'x'\n",
        "c.toml",
    )
    .unwrap_err();
    assert!(
        matches!(err, ConfigError::Toml { .. }) && err.to_string().contains("fram"),
        "{err}"
    );
    let err = Robot::load(robot_path("mobile21.urdf"), robot_path("missing.toml")).unwrap_err();
    assert!(
        matches!(err, ConfigError::Robot(gid_robot::RobotError::Io { .. }))
            && err.to_string().contains("missing.toml"),
        "{err}"
    );
}

#[test]
fn bad_targets_are_rejected_and_the_old_ones_kept() {
    let model = panda();
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::pose("panda_hand")).objective(Objective::Acceleration)],
    )
    .unwrap();
    let id = ctrl.task("t").unwrap();
    assert!(matches!(
        ctrl.set_acceleration_target(id, &[1.0, 2.0]),
        Err(CycleError::Size {
            expected: 6,
            found: 2,
            ..
        })
    ));
    assert!(matches!(
        ctrl.set_acceleration_target(id, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(CycleError::NotFinite { index: 1, .. })
    ));
    assert!(matches!(
        ctrl.set_joint_target(id, &[0.0]),
        Err(CycleError::WrongKind { .. })
    ));
    assert!(matches!(
        ctrl.set_gains(id, &[-1.0; 6], &[1.0; 6]),
        Err(CycleError::Negative { .. })
    ));
    // The messages name the task as the spec does, not by its handle.
    assert_eq!(
        ctrl.set_acceleration_target(id, &[1.0, 2.0])
            .unwrap_err()
            .to_string(),
        "task 't': acceleration target has 2 entries; expected 6"
    );
    assert_eq!(
        ctrl.set_joint_target(id, &[0.0]).unwrap_err().to_string(),
        "task 't': a joint target does not fit this task's space"
    );
    // The previous (zero) target is still in force: the output is finite.
    let q = gid_rbd::neutral(&model);
    let out = ctrl.compute(&q, &vec![0.0; model.nv]).unwrap();
    assert!(out.tau.iter().all(|x| x.is_finite()));
}

#[test]
fn bad_states_give_an_error_and_a_safe_finite_output() {
    let r = Robot::load(robot_path("mobile21.urdf"), robot_path("mobile21.toml")).unwrap();
    let q0 = r.reaching_posture();
    let (mut ctrl, _) = r.interaction_controller(&q0).unwrap();
    let nv = r.model.nv;
    let v = vec![0.1; nv];
    let good = ctrl.compute(&q0, &v).unwrap().tau.clone();
    let mut q = q0.clone();
    q[4] = f64::NAN;
    let e = ctrl.compute(&q, &v).unwrap_err();
    assert!(
        matches!(
            e,
            CycleError::State(StateError::NotFinite {
                what: "q",
                index: 4,
                ..
            })
        ),
        "{e}"
    );
    let out = ctrl.output();
    assert_eq!(out.report.status, Status::Safe(SafeReason::InvalidState));
    assert!(out.tau.iter().all(|x| x.is_finite()));
    assert!(out.wheel_torques.unwrap().iter().all(|x| x.is_finite()));
    let e = ctrl.compute(&q0[..5], &v).unwrap_err();
    assert!(
        matches!(e, CycleError::State(StateError::Size { what: "q", .. })),
        "{e}"
    );
    let e = ctrl.compute(&q0, &[f64::INFINITY; 21]).unwrap_err();
    assert!(matches!(e, CycleError::State(_)));
    assert!(ctrl.output().tau.iter().all(|x| x.is_finite()));
    // Back to a valid state: back to normal.
    let again = ctrl.compute(&q0, &v).unwrap();
    assert_eq!(again.report.status, Status::Ok);
    // The same state as before the bad one, the same solve: bit-for-bit in practice; a rounding
    // allowed.
    assert!((&again.tau - &good).amax() < 1e-12);
}

/// A state that is not valid is answered with the gravity compensation of the last valid
/// configuration (zero before there was one), whatever happened in between.
#[test]
fn a_bad_state_holds_the_last_valid_configurations_gravity() {
    let model = panda();
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::position("panda_hand")).objective(Objective::None)],
    )
    .unwrap();
    let (nq, nv) = (model.nq, model.nv);
    let zero = vec![0.0; nv];
    let mut bad = gid_rbd::neutral(&model);
    bad[1] = f64::NAN;
    // Before any valid state there is no gravity to hold.
    assert!(ctrl.compute(&bad, &zero).is_err());
    assert!(ctrl.output().tau.iter().all(|&x| x == 0.0));
    let mut rng = gid_rbd::Rng::new(9);
    let mut data = gid_rbd::Data::new(&model);
    for _ in 0..3 {
        let q = gid_rbd::random_configuration(&model, &mut rng);
        assert_eq!(ctrl.compute(&q, &zero).unwrap().report.status, Status::Ok);
        let g = gid_rbd::gravity(&model, &mut data, &q).clone();
        // Not vacuous: the arm's shoulder carries the arm's weight.
        assert!(g.amax() > 1.0, "{g}");
        // A bad state, then another one of a different kind: both hold g(q).
        for (qb, vb) in [(&bad[..], &zero[..]), (&q.as_slice()[..nq - 1], &zero[..])] {
            assert!(ctrl.compute(qb, vb).is_err());
            assert_eq!(
                ctrl.output().report.status,
                Status::Safe(SafeReason::InvalidState)
            );
            for k in 0..nv {
                let mut want = g[k];
                if let Some(e) = model.joints[model.dof_body[k]].effort {
                    want = want.clamp(-e, e);
                }
                // The same recursion on the same numbers: a rounding at most.
                let got = ctrl.output().tau[k];
                assert!((got - want).abs() < 1e-12, "dof {k}: {got} vs {want}");
            }
        }
    }
}

/// Absurd gains make torques that are not finite: the cycle falls back to gravity
/// compensation with damping, says why, and the torques stay finite.
#[test]
fn non_finite_results_fall_back_to_the_safe_output() {
    let model = panda();
    let mut ctrl = Controller::new(
        model.clone(),
        vec![Task::new("t", Space::position("panda_hand"))
            .objective(Objective::impedance(1e308, 0.0))],
    )
    .unwrap();
    let id = ctrl.task("t").unwrap();
    ctrl.set_position_target(id, &nalgebra::Vector3::new(10.0, 10.0, 10.0))
        .unwrap();
    let q = gid_rbd::neutral(&model);
    let v = vec![0.2; model.nv];
    let out = ctrl.compute(&q, &v).unwrap().clone();
    assert_eq!(out.report.status, Status::Safe(SafeReason::NonFinite));
    // Gravity compensation and damping: τ = g(q) − d ⊙ q̇ with d_k = 10 s⁻¹ · H_kk(neutral),
    // within the effort limits.
    let mut data = gid_rbd::Data::new(&model);
    let h = gid_rbd::crba(&model, &mut data, &gid_rbd::neutral(&model)).clone();
    let g = gid_rbd::gravity(&model, &mut data, &q).clone();
    for k in 0..model.nv {
        let mut want = g[k] - 10.0 * h[(k, k)] * v[k];
        if let Some(e) = model.joints[model.dof_body[k]].effort {
            want = want.clamp(-e, e);
        }
        // The same formula on the same numbers as the controller's safe output: a rounding at most.
        assert!(
            (out.tau[k] - want).abs() < 1e-12,
            "dof {k}: {} vs {want}",
            out.tau[k]
        );
    }
}
