//! The lowest priority's compensation `τ₀` (paper III-A: Newton-Euler at the lowest priority)
//! while the robot moves, so that Coriolis and centrifugal terms matter: each kind against
//! gid-rbd's RNEA on a copy of the model and against forward dynamics of the output.
//! A task with no objective and no force adds nothing, so the output is `τ₀` itself.

mod common;

use common::*;
use gid_control::{Compensation, ControllerBuilder, Objective, Settings, Space, Status, Task};
use gid_rbd::{gravity, rnea, BaseKind, Data, Model, Rng, UrdfOptions};
use nalgebra::DVector;

fn models() -> Vec<Model> {
    let mobile = Model::from_urdf_file(
        robot_path("mobile21.urdf"),
        &UrdfOptions {
            base: BaseKind::Planar,
            locked_joints: vec!["l_wheel_joint".into(), "r_wheel_joint".into()],
        },
    )
    .unwrap();
    let mut out = Vec::new();
    for mut m in [panda(), mobile] {
        // Armature and viscosity on every joint (eq. 11), and no effort limits (the clamp is
        // not the subject here).
        let names: Vec<String> = m.joints.iter().skip(1).map(|j| j.name.clone()).collect();
        for (k, n) in names.iter().enumerate() {
            m = m
                .with_joint_dynamics(n, 0.01 + 0.002 * k as f64, 0.05 + 0.01 * k as f64)
                .unwrap();
        }
        for j in m.joints.iter_mut() {
            j.effort = None;
        }
        out.push(m);
    }
    out
}

fn tau0(model: &Model, c: Compensation, q: &[f64], v: &[f64]) -> DVector<f64> {
    let mut b = ControllerBuilder::new(model.clone());
    b.add_task(
        Task::new("idle", Space::pose(&model.frames.last().unwrap().name))
            .objective(Objective::None),
    );
    b.settings(Settings {
        compensation: c,
        ..Settings::default()
    });
    let mut ctrl = b.build().unwrap();
    let out = ctrl.compute(q, v).unwrap();
    assert_eq!(out.report.status, Status::Ok);
    out.tau.clone()
}

#[test]
fn gravity_coriolis_compensation_while_moving_is_rnea_at_zero_acceleration() {
    for model in models() {
        // The rigid bodies alone: the same model without viscosity.
        let mut rigid = model.clone();
        rigid.damping.fill(0.0);
        let mut data = Data::new(&rigid);
        let mut rng = Rng::new(12);
        for _ in 0..5 {
            let q = gid_rbd::random_configuration(&model, &mut rng);
            let v = rng.vector(model.nv, -2.0, 2.0);
            let zero = vec![0.0; model.nv];
            let b_rigid = rnea(&rigid, &mut data, &q, &v, &zero).clone();
            let g = gravity(&rigid, &mut data, &q).clone();
            // The motion matters: Coriolis and centrifugal torques (≥ 0.1 N m, against the
            // 1e-10 tolerances below) are not negligible.
            assert!((&b_rigid - &g).amax() > 0.1, "{}", model.name);
            let visc = DVector::from_fn(model.nv, |k, _| model.damping[k] * v[k]);
            // Round-off of torques ~1e2 N m through the same recursions: 1e-10.
            let tol = 1e-10;

            let t = tau0(&model, Compensation::GravityCoriolis, &q, &v);
            assert!(
                (&t - &b_rigid).amax() < tol,
                "{}: GravityCoriolis vs RNEA(q, v, 0)",
                model.name
            );
            // Forward dynamics: the joints keep only their assigned damping, H q̈ = −ν q̇.
            let qdd = forward_dynamics(&model, &q, &v, t.as_slice(), None);
            let mut d = Data::new(&model);
            let h = gid_rbd::crba(&model, &mut d, &q).clone();
            let resid = (&h * &qdd + &visc).amax();
            // q̈ from ABA carries ε · cond(H) · |q̈|; H q̈ back to torques: 1e-9.
            assert!(resid < 1e-9, "{}: H q̈ + ν q̇ = {resid:e}", model.name);

            let t = tau0(&model, Compensation::Full, &q, &v);
            assert!((&t - &b_rigid - &visc).amax() < tol, "{}: Full", model.name);
            let qdd = forward_dynamics(&model, &q, &v, t.as_slice(), None);
            // ABA's round-off on q̈ ≈ 0 (ε · cond(H) · torque / inertia): 1e-9.
            assert!(
                qdd.amax() < 1e-9,
                "{}: Full leaves q̈ = {}",
                model.name,
                qdd.amax()
            );

            let t = tau0(&model, Compensation::Gravity, &q, &v);
            assert!((&t - &g).amax() < tol, "{}: Gravity", model.name);

            let t = tau0(&model, Compensation::None, &q, &v);
            assert!(t.amax() == 0.0, "{}: None", model.name);
        }
    }
}
