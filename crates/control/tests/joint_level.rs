//! A joint-space level without force bounds is solved as `f = Λ (ẍ − c)` with `Λ = H` (every
//! DOF) or its Schur complement (a subset, e.g. the actuated joints of a free base), without
//! forming `Λ⁻¹`. Checked against physics (ABA: the commanded joint accelerations are met) and
//! against the general path (`always_lcp`: the dense `Λ⁻¹` through the box LCP).

mod common;

use common::*;
use gid_control::{
    Contact, ContactModel, ControllerBuilder, JointSet, Objective, Settings, Space, Status, Task,
};
use gid_rbd::{random_configuration, BaseKind, Model, Rng};

fn posture_only(model: &Model, set: JointSet, always_lcp: bool) -> gid_control::Controller {
    posture_with_feet(model, set, always_lcp, false)
}

/// A posture-only controller, on both soles as surface contacts when `feet` (so that a free
/// base's real-force stage can realize the levels' torques instead of ending in the safe output).
fn posture_with_feet(
    model: &Model,
    set: JointSet,
    always_lcp: bool,
    feet: bool,
) -> gid_control::Controller {
    let mut b = ControllerBuilder::new(model.clone());
    b.add_task(
        Task::new("posture", Space::Joints(set)).objective(Objective::impedance(30.0, 11.0)),
    );
    if feet {
        for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
            b.add_contact(Contact::new(
                name,
                frame,
                ContactModel::Surface {
                    mu_t: 0.7,
                    mu_r: 0.02,
                    dx: 0.12,
                    dy: 0.065,
                },
            ));
        }
    }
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
    // On both feet: without contacts a free base cannot realize any virtual torque, the cycle
    // ends in the safe output and both would report zero virtual torques.
    let mut fast = posture_with_feet(&model, JointSet::Actuated, false, true);
    let mut general = posture_with_feet(&model, JointSet::Actuated, true, true);
    let mut target = gid_rbd::neutral(&model);
    target[2] = 1.0;
    fast.set_targets_from_state(&target).unwrap();
    general.set_targets_from_state(&target).unwrap();
    for _ in 0..5 {
        // Standing near the neutral posture (soles facing the floor, so the contacts can carry
        // the body): the joints within ±0.05 rad of it, the base upright.
        let mut q = gid_rbd::neutral(&model);
        q[..3].copy_from_slice(&[0.1, -0.2, 1.0]);
        for x in q[7..].iter_mut() {
            *x += rng.uniform(-0.05, 0.05);
        }
        let v = rng.vector(model.nv, -0.05, 0.05);
        let a = fast.compute(&q, &v).unwrap().virtual_tau.clone();
        let b = general.compute(&q, &v).unwrap().virtual_tau.clone();
        for c in [&fast, &general] {
            let status = c.output().report.status;
            assert!(!matches!(status, Status::Safe(_)), "{status:?}");
        }
        // Full compensation puts the legs' gravity torques in it, O(10..100 N m), and the
        // posture's force on top, O(1 N m) for 0.05 rad at 30 /s²; zero only in the safe output.
        assert!(b.amax() > 1.0, "no virtual torque: {b}");
        let scale = b.amax().max(1.0);
        // Two exact ways to the same torque (Schur complement vs dense Λ⁻¹ and LCP): round-off of
        // two factorizations, ~1e-12 relative; 1e-9 bounds it.
        assert!((&a - &b).amax() <= 1e-9 * scale, "{a} vs {b}");
        assert_eq!(fast.output().report.levels[0].iterations, 0);
        assert!(general.output().report.levels[0].iterations > 0);
        // The fast path reports its residual from the same round-off (measured ≤ 2.2e-17 of the
        // scale); 1e-12 of it, far below a wrong force (O(scale)).
        assert!(fast.output().report.levels[0].max_residual < 1e-12 * scale);
    }
}

/// The humanoid on a fixed base with an assigned inertia on every joint (as IJUs give),
/// seeded per joint.
fn humanoid_with_armature(rng: &mut Rng) -> Model {
    let mut model = humanoid(BaseKind::Fixed);
    let names: Vec<String> = (1..model.nbodies())
        .filter(|&j| model.joints[j].nv() > 0)
        .map(|j| model.joints[j].name.clone())
        .collect();
    for n in names {
        model = model
            .with_joint_dynamics(&n, rng.uniform(0.01, 0.5), 0.0)
            .unwrap();
    }
    model
}

#[test]
fn armature_proved_level_agrees_with_the_general_path() {
    // With armature on every row the joint-space path skips Λ⁻¹ altogether (its rows are
    // proved kept from H's diagonal and the armature): the same torques as the dense Λ⁻¹
    // through the box LCP, on seeded states. Posture on every joint but the torso's, so that
    // the level is solved through H_RR of the two torso DOFs, ancestors of arms and head.
    let mut rng = Rng::new(11);
    let model = humanoid_with_armature(&mut rng);
    let set = JointSet::Named(
        (1..model.nbodies())
            .map(|j| model.joints[j].name.clone())
            .filter(|n| !n.starts_with("torso") && !n.is_empty())
            .filter(|n| model.joint_id(n).is_some_and(|j| model.joints[j].nv() > 0))
            .collect(),
    );
    let mut fast = posture_only(&model, set.clone(), false);
    let mut general = posture_only(&model, set, true);
    let target = gid_rbd::neutral(&model);
    fast.set_targets_from_state(&target).unwrap();
    general.set_targets_from_state(&target).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let q = random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv, -0.5, 0.5);
        let a = fast.compute(&q, &v).unwrap().virtual_tau.clone();
        let b = general.compute(&q, &v).unwrap().virtual_tau.clone();
        assert_eq!(fast.output().report.status, Status::Ok);
        assert_eq!(general.output().report.status, Status::Ok);
        let scale = b.amax().max(1.0);
        worst = worst.max((&a - &b).amax() / scale);
        assert_eq!(fast.output().report.levels[0].iterations, 0);
        assert_eq!(fast.output().report.levels[0].dependent_rows, 0);
        assert!(general.output().report.levels[0].iterations > 0);
        // The fast path's residual is its Cholesky solve's round-off on forces of this scale
        // (measured ≤ 1.1e-15 relative); 1e-12 of the scale.
        assert!(fast.output().report.levels[0].max_residual < 1e-12 * scale);
    }
    println!("armature-proved joint level vs general path: worst relative difference {worst:e}");
    // Two exact ways to the same forces, differing by the round-off of their factorizations;
    // a wrong force or a dropped row would be O(1).
    assert!(worst <= 1e-12, "{worst:e}");
}
