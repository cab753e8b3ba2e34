//! A joint-space level without force bounds is solved as `f = Λ (ẍ − c)` with `Λ = H` (every
//! DOF) or its Schur complement (a subset, e.g. the actuated joints of a free base), without
//! forming `Λ⁻¹`. Checked against physics (ABA: the commanded joint accelerations are met) and
//! against the general path (`always_lcp`: the dense `Λ⁻¹` through the box LCP).

mod common;

use common::*;
use gid_control::{ControllerBuilder, JointSet, Objective, Settings, Space, Task};
use gid_rbd::{random_configuration, BaseKind, Model, Rng};

fn posture_only(model: &Model, set: JointSet, always_lcp: bool) -> gid_control::Controller {
    let mut b = ControllerBuilder::new(model.clone());
    b.add_task(
        Task::new("posture", Space::Joints(set)).objective(Objective::impedance(30.0, 11.0)),
    );
    b.settings(Settings {
        always_lcp,
        compensation: gid_control::Compensation::Full,
        ..Settings::default()
    });
    b.build().unwrap()
}

#[test]
fn every_dof_level_meets_its_accelerations() {
    // Panda, posture on all 9 DOFs, full compensation: τ = b + H ẍ_d, so ABA returns ẍ_d.
    let model = panda();
    let mut rng = Rng::new(3);
    let mut ctrl = posture_only(&model, JointSet::All, false);
    let target = random_configuration(&model, &mut rng);
    ctrl.set_targets_from_state(&target).unwrap();
    for _ in 0..5 {
        let q: Vec<f64> = target.iter().map(|x| x + rng.uniform(-0.2, 0.2)).collect();
        let v = rng.vector(model.nv, -0.5, 0.5);
        let tau = ctrl.compute(&q, &v).unwrap().virtual_tau.clone();
        let qdd = forward_dynamics(&model, &q, &v, tau.as_slice(), None);
        for k in 0..model.nv {
            let want = 30.0 * (target[k] - q[k]) - 11.0 * v[k];
            // Through ABA: exact up to the round-off of the controller's factorizations and ABA
            // (~1e-11 on accelerations O(10)); 1e-8 relative leaves margin.
            assert!(
                (qdd[k] - want).abs() <= 1e-8 * (1.0 + want.abs()),
                "dof {k}: {} vs {want}",
                qdd[k]
            );
        }
        // The LCP's residual on a feasible, unbounded level: its solve's round-off only.
        assert!(ctrl.output().report.levels[0].max_residual < 1e-9);
    }
}

#[test]
fn subset_level_agrees_with_the_general_path() {
    // Free-base humanoid, posture on the 32 actuated joints (Λ the Schur complement over the
    // base): the same virtual torques as the dense Λ⁻¹ and its LCP.
    let model = humanoid(BaseKind::Free);
    let mut rng = Rng::new(5);
    let mut fast = posture_only(&model, JointSet::Actuated, false);
    let mut general = posture_only(&model, JointSet::Actuated, true);
    let mut target = gid_rbd::neutral(&model);
    target[2] = 1.0;
    fast.set_targets_from_state(&target).unwrap();
    general.set_targets_from_state(&target).unwrap();
    for _ in 0..5 {
        let mut q = random_configuration(&model, &mut rng);
        q[..3].copy_from_slice(&[0.1, -0.2, 1.0]);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let a = fast.compute(&q, &v).unwrap().virtual_tau.clone();
        let b = general.compute(&q, &v).unwrap().virtual_tau.clone();
        let scale = b.amax().max(1.0);
        // Two exact ways to the same torque (Schur complement vs dense Λ⁻¹ and LCP): round-off of
        // two factorizations, ~1e-12 relative; 1e-9 bounds it.
        assert!((&a - &b).amax() <= 1e-9 * scale, "{a} vs {b}");
        assert_eq!(fast.output().report.levels[0].iterations, 0);
        assert!(general.output().report.levels[0].iterations > 0);
        // The fast path reports its residual from the same round-off: 1e-6 of the scale is loose
        // but still fails a wrong force (O(scale)).
        assert!(fast.output().report.levels[0].max_residual < 1e-6 * scale);
    }
}
