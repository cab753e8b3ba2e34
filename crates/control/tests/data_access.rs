//! `Controller::data()` holds what its documentation promises at the end of a cycle: the
//! placements, the joint Jacobians, `H` and `b` of the state the cycle was given, against
//! gid-rbd's own algorithms on a fresh `Data`. On the humanoid with two sole contacts, the
//! centre of mass and the real-force QP, and on the Panda with a momentum task (whose bias
//! rewrites the body velocities in the middle of the kinematics).

mod common;

use common::*;
use gid_control::{Controller, ControllerBuilder, Objective, Space, Status, Task};
use gid_rbd::{
    compute_joint_jacobians, crba, nonlinear_effects, random_configuration, Data, Model, Rng,
};

/// Every promised field of `ctrl.data()` against gid-rbd at `(q, v)`.
fn check(ctrl: &Controller, q: &[f64], v: &[f64], what: &str) {
    let model: &Model = ctrl.model();
    let mut d = Data::new(model);
    let b = nonlinear_effects(model, &mut d, q, v).clone();
    let h = crba(model, &mut d, q).clone();
    compute_joint_jacobians(model, &mut d, q);
    let got = ctrl.data();
    // The controller's H and b come from its own kinematics pass (the same operations in
    // another order: round-off of entries up to about 1e2).
    let rel = |x: f64, scale: f64| x / scale.max(1.0);
    let eh = rel((&got.mass_matrix - &h).amax(), h.amax());
    let eb = rel((&got.nle - &b).amax(), b.amax());
    let ej = (&got.joint_jacobian - &d.joint_jacobian).amax();
    assert!(eh < 1e-12, "{what}: H off by {eh:e}");
    assert!(eb < 1e-12, "{what}: b off by {eb:e}");
    assert!(ej < 1e-12, "{what}: joint Jacobians off by {ej:e}");
    for i in 1..model.nbodies() {
        let (a, e) = (&got.o_m_i[i], &d.o_m_i[i]);
        let err = (a.rot - e.rot).amax().max((a.trans - e.trans).amax());
        assert!(err < 1e-12, "{what}: body {i} placed {err:e} off");
    }
}

#[test]
fn the_controllers_data_holds_h_b_and_the_kinematics_of_the_cycles_state() {
    let mut rng = Rng::new(21);
    // The humanoid's task set of issue 16.
    let mut ctrl = humanoid_stand_controller();
    let model = ctrl.model().clone();
    let mut q0 = gid_rbd::neutral(&model);
    q0[2] = 1.0;
    ctrl.set_targets_from_state(&q0).unwrap();
    let mut checked = 0;
    for _ in 0..5 {
        let dq = rng.vector(model.nv, -0.05, 0.05);
        let mut q = vec![0.0; model.nq];
        gid_rbd::integrate(&model, &q0, &dq, &mut q);
        let v = rng.vector(model.nv, -0.3, 0.3);
        let out = ctrl.compute(&q, &v).unwrap();
        if out.report.status == Status::Ok {
            check(&ctrl, &q, &v, "humanoid38-stand");
            checked += 1;
        }
    }
    assert!(checked >= 3, "only {checked} cycles ended Ok");

    // The Panda with the momentum among its tasks.
    let model = panda();
    let mut b = ControllerBuilder::new(model.clone());
    b.add_task(
        Task::new("hand", Space::pose("panda_hand"))
            .level(1)
            .objective(Objective::impedance(50.0, 14.0)),
    );
    b.add_task(
        Task::new("momentum", Space::Momentum)
            .level(1)
            .select(&[2])
            .objective(Objective::Velocity { gain: 1.0.into() }),
    );
    b.add_task(
        Task::new("posture", Space::Joints(gid_control::JointSet::All))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    let mut ctrl = b.build().unwrap();
    for _ in 0..5 {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -1.0, 1.0);
        let out = ctrl.compute(&q, &v).unwrap();
        assert!(
            matches!(out.report.status, Status::Ok | Status::Degraded),
            "{:?}",
            out.report.status
        );
        check(&ctrl, &q, &v, "panda with momentum");
    }
}
