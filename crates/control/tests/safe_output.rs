//! The numerical failures that fall back to the safe output (`Status::Safe`): a singular mass
//! matrix, a real-force QP that stops at its iteration limit, and a contact set that cannot
//! carry the robot. Each is provoked by one cause (and shown to disappear without it), and the
//! output is checked against the safe output computed here from gid-rbd: `τ = g(q) − d ⊙ q̇`
//! on the actuated DOFs with `d_k = rate · H_kk(neutral)`, zero on the unactuated ones, no
//! contact wrench and no virtual torque.

mod common;

use common::*;
use gid_control::{
    Contact, ContactModel, Controller, ControllerBuilder, JointSet, Objective, Output,
    RealForceMethod, SafeReason, Settings, Space, Status, Task,
};
use gid_rbd::{crba, gravity, BaseKind, Data, Force, Inertia, Model, Rng, Se3};
use gid_solve::{QpSettings, QpStatus};
use nalgebra::DVector;

/// The safe output of `model` at `(q, v)`, from gid-rbd alone.
fn expected_safe(
    model: &Model,
    actuated: &[bool],
    rate: f64,
    q: &[f64],
    v: &[f64],
) -> DVector<f64> {
    let mut data = Data::new(model);
    let g = gravity(model, &mut data, q).clone();
    let h0 = crba(model, &mut data, &gid_rbd::neutral(model)).clone();
    DVector::from_fn(model.nv, |k, _| {
        if actuated[k] {
            g[k] - rate * h0[(k, k)] * v[k]
        } else {
            0.0
        }
    })
}

fn assert_safe(out: &Output, reason: SafeReason, want: &DVector<f64>) {
    assert_eq!(out.report.status, Status::Safe(reason));
    // Same operations on the same numbers in a different order: round-off of g (~1e2 N m).
    let err = (&out.tau - want).amax();
    assert!(
        err < 1e-10,
        "safe torque off by {err:e}: {} vs {want}",
        out.tau
    );
    assert!(out.virtual_tau.iter().all(|&x| x == 0.0));
    assert!(out.contact_wrenches.iter().all(|w| *w == Force::zero()));
    assert!(out
        .contact_wrenches_world
        .iter()
        .all(|w| *w == Force::zero()));
}

fn posture() -> Task {
    Task::new("posture", Space::Joints(JointSet::All)).objective(Objective::impedance(10.0, 5.0))
}

/// The Panda with massless fingers: their DOFs move nothing, so `H` is singular, unless the
/// fingers carry an armature (the assigned inertia on `H`'s diagonal).
#[test]
fn a_massless_subtree_without_armature_gives_the_safe_output() {
    let mut model = panda();
    for name in ["panda_finger_joint1", "panda_finger_joint2"] {
        let j = model.joint_id(name).unwrap();
        model.inertias[j] = Inertia::zero();
    }
    let mut rng = Rng::new(21);
    let q = gid_rbd::random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -0.5, 0.5);
    let mut ctrl = Controller::new(model.clone(), vec![posture()]).unwrap();
    let out = ctrl.compute(&q, &v).unwrap().clone();
    let rate = Settings::default().safe_damping_rate;
    let want = expected_safe(&model, ctrl.actuated(), rate, &q, &v);
    assert_safe(&out, SafeReason::SingularMassMatrix, &want);
    // The arm joints are damped (their H_kk > 0); the fingers' damping is zero (H_kk = 0).
    assert!((want[0] - out.tau[0]).abs() < 1e-10 && v[0] != 0.0);
    // With an armature on the fingers H is regular again and the cycle solves.
    let fixed = model
        .with_joint_dynamics("panda_finger_joint1", 0.01, 0.0)
        .unwrap()
        .with_joint_dynamics("panda_finger_joint2", 0.01, 0.0)
        .unwrap();
    let mut ctrl = Controller::new(fixed, vec![posture()]).unwrap();
    assert_eq!(ctrl.compute(&q, &v).unwrap().report.status, Status::Ok);
}

const FOOT: ContactModel = ContactModel::Surface {
    mu_t: 0.7,
    mu_r: 0.02,
    dx: 0.12,
    dy: 0.065,
};

fn humanoid_on_feet(settings: Settings, placement: Se3) -> (Model, Controller) {
    let model = humanoid(BaseKind::Free);
    let mut b = ControllerBuilder::new(model.clone());
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_task(
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        let mut c = Contact::new(name, frame, FOOT);
        c.placement = placement;
        b.add_contact(c);
    }
    b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::impedance(20.0, 9.0)),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    b.settings(settings);
    let mut ctrl = b.build().unwrap();
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0;
    ctrl.set_targets_from_state(&q).unwrap();
    (model, ctrl)
}

fn standing_state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let mut q = gid_rbd::neutral(model);
    q[2] = 1.0;
    let mut rng = Rng::new(8);
    (q, rng.vector(model.nv, -0.1, 0.1))
}

/// A sideways CoM acceleration makes the feet's minimum-norm moments exceed their support
/// polygons (eq. 10), so the QP needs inequality steps after its 6 equality rows (the base's
/// DOFs, which count as iterations too). A limit of 6 stops it: `QpFailed(MaxIterations)`, and
/// the safe output. With the default limit the same cycle solves, with more than 6 steps.
#[test]
fn a_qp_stopped_at_its_iteration_limit_gives_the_safe_output() {
    let few = Settings {
        qp: QpSettings {
            max_iterations: 6,
            ..QpSettings::default()
        },
        ..Settings::default()
    };
    let (model, mut ctrl) = humanoid_on_feet(few, Se3::identity());
    let com = ctrl.task("com").unwrap();
    ctrl.set_acceleration_target(com, &[0.0, 1.5, 0.0]).unwrap();
    let (q, v) = standing_state(&model);
    let out = ctrl.compute(&q, &v).unwrap().clone();
    let want = expected_safe(&model, ctrl.actuated(), few.safe_damping_rate, &q, &v);
    assert_safe(&out, SafeReason::QpFailed(QpStatus::MaxIterations), &want);
    assert_eq!(
        out.report.real_force.qp_status,
        Some(QpStatus::MaxIterations)
    );
    assert!(
        out.tau.rows(0, 6).iter().all(|&x| x == 0.0),
        "the free base is unactuated"
    );

    let (_, mut ctrl) = humanoid_on_feet(Settings::default(), Se3::identity());
    ctrl.set_acceleration_target(com, &[0.0, 1.5, 0.0]).unwrap();
    let out = ctrl.compute(&q, &v).unwrap();
    assert_eq!(out.report.status, Status::Ok);
    assert!(
        out.report.real_force.qp_iterations > 6,
        "the QP needs inequality steps: {}",
        out.report.real_force.qp_iterations
    );
}

/// Foot contacts whose normal points out of the sole (the floor could only pull): no wrench
/// under eq. 10 carries the weight. Without virtual-force adjustments (as the object GID of
/// grasping runs) the controller says `Infeasible` and gives the safe output; the same robot
/// with the normals into the soles solves.
#[test]
fn an_infeasible_contact_set_gives_the_safe_output() {
    let flipped = Se3::from_xyz_rpy([0.0; 3], [std::f64::consts::PI, 0.0, 0.0]);
    let strict = Settings {
        allow_adjustment: false,
        ..Settings::default()
    };
    let (model, mut ctrl) = humanoid_on_feet(strict, flipped);
    let (q, v) = standing_state(&model);
    let out = ctrl.compute(&q, &v).unwrap().clone();
    let want = expected_safe(&model, ctrl.actuated(), strict.safe_damping_rate, &q, &v);
    assert_safe(&out, SafeReason::Infeasible, &want);
    assert_eq!(out.report.real_force.qp_status, Some(QpStatus::Infeasible));

    let (_, mut ctrl) = humanoid_on_feet(strict, Se3::identity());
    let out = ctrl.compute(&q, &v).unwrap();
    assert_eq!(out.report.status, Status::Ok);
    assert_eq!(out.report.real_force.method, RealForceMethod::Qp);
}
