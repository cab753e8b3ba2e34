//! The real-force transformation (eq. 5-7) and grasp-force determination (section III-C):
//! contact wrenches under eq. 10, checked against independent statics and forward dynamics.

mod common;

use common::mobile21::Robot;
use common::*;
use gid_control::grasp::{GraspGid, ObjectSpec, OBJECT_FRAME};
use gid_control::{
    Contact, ContactModel, Controller, ControllerBuilder, JointSet, Objective, RealForceMethod,
    SafeReason, Settings, Space, Status, Task, TaskId,
};
use gid_rbd::{BaseKind, Force, Motion, ReferenceFrame, Se3};
use nalgebra::{Matrix3, Vector3};

/// The largest violation of eq. 10, written out here (not through the rows the QP is built
/// from): `|F_x|, |F_y| ≤ μ_t F_z`, `F_z ≥ 0`, `|M_x| ≤ d_y F_z`, `|M_y| ≤ d_x F_z`,
/// `|M_z| ≤ μ_r F_z`, and `F_z ≤ max` when given; `w = [M; F]` in the contact frame.
/// The checks below allow 1e-9 N: the QP holds each row to 1e-10 of its norm (`QpSettings`'
/// tolerance; rows of norm ≤ 1.2, d = 0 here), so 1e-9 is that with a margin for round-off.
fn contact_violation(model: &ContactModel, min: f64, max: Option<f64>, w: &[f64]) -> f64 {
    let ContactModel::Surface { mu_t, mu_r, dx, dy } = *model else {
        panic!("surface contacts only")
    };
    let (mx, my, mz, fx, fy, fz) = (w[0], w[1], w[2], w[3], w[4], w[5]);
    [
        fx.abs() - mu_t * fz,
        fy.abs() - mu_t * fz,
        min - fz,
        mx.abs() - dy * fz,
        my.abs() - dx * fz,
        mz.abs() - mu_r * fz,
        max.map_or(f64::NEG_INFINITY, |m| fz - m),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

const FOOT: ContactModel = ContactModel::Surface {
    mu_t: 0.7,
    mu_r: 0.02,
    dx: 0.12,
    dy: 0.065,
};

/// Humanoid38 on both soles (eq. 10 contacts `FOOT`), feet held at level 2, the CoM at level
/// 1 and the posture lowest; returns the controller and the CoM task.
fn on_two_feet(model: &gid_rbd::Model, settings: Settings) -> (Controller, TaskId) {
    let mut b = ControllerBuilder::new(model.clone());
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_task(
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        b.add_contact(Contact::new(name, frame, FOOT));
    }
    let com = b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::impedance(20.0, 9.0)),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    b.settings(settings);
    (b.build().unwrap(), com)
}

/// A humanoid (humanoid38, 38 DOF, free floating base) standing on both feet: feet held, CoM
/// impedance toward a shifted target, posture below. The QP of eq. 5-6 finds foot wrenches that
/// satisfy eq. 10 and realize the virtual forces exactly (Δf_v = 0): forward dynamics with the
/// output torques and the foot wrenches as external forces equal forward dynamics under the
/// virtual forces, so the CoM meets its target and the feet do not accelerate.
#[test]
fn humanoid_on_two_feet() {
    let model = humanoid(BaseKind::Free);
    let (mut ctrl, com) = on_two_feet(&model, Settings::default());
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0; // pelvis 1 m above the ground: soles on it
    ctrl.set_targets_from_state(&q).unwrap();
    let c0 = ctrl.task_pose(com, &q).unwrap().trans;
    ctrl.set_position_target(com, &(c0 + Vector3::new(0.02, -0.01, -0.01)))
        .unwrap();
    let mut rng = gid_rbd::Rng::new(4);
    let v: Vec<f64> = rng.vector(model.nv, -0.05, 0.05);
    let out = ctrl.compute(&q, &v).unwrap().clone();
    assert_eq!(out.report.status, Status::Ok, "{:?}", out.report);
    assert_eq!(out.report.real_force.method, RealForceMethod::Qp);
    assert!(out.tau.rows(0, 6).iter().all(|&x| x == 0.0));
    for w in &out.contact_wrenches {
        let wv = w.to_vector();
        // The QP's constraints hold to its solve's round-off (forces O(100) N): 1e-9 N.
        assert!(
            contact_violation(&FOOT, 0.0, None, wv.as_slice()) < 1e-9,
            "{wv}"
        );
        // Each foot carries a large share of the 890 N weight (standing evenly: ~445 N); 100 N
        // fails a foot unloaded.
        assert!(w.lin.z > 100.0, "each foot carries weight: {}", w.lin.z);
    }
    // Forward dynamics with the real forces = forward dynamics with the virtual ones.
    let mut fext = vec![Force::zero(); model.nbodies()];
    for (c, name) in ["left_sole", "right_sole"].iter().enumerate() {
        let (body, pl) = frame(&model, name);
        fext[body] += pl.act_force(&out.contact_wrenches[c]);
    }
    let qdd_real = forward_dynamics(&model, &q, &v, out.tau.as_slice(), Some(&fext));
    // Newton for the whole robot: the contact forces are the only external forces besides
    // gravity, so Σ F = M (c̈ − g), with c̈ from second differences of the centre of mass along
    // the motion q ⊕ (±h q̇ + h²/2 q̈) (exact to second order through the free joint's
    // exponential), independent of the controller's CoM Jacobian and bias.
    let mass = model.moving_mass();
    let h = 1e-4;
    let com_at = |s: f64| {
        let dq: Vec<f64> = (0..model.nv)
            .map(|k| s * h * v[k] + 0.5 * s * s * h * h * qdd_real[k])
            .collect();
        let mut qs = vec![0.0; model.nq];
        gid_rbd::integrate(&model, &q, &dq, &mut qs);
        let mut d = gid_rbd::Data::new(&model);
        gid_rbd::center_of_mass(&model, &mut d, &qs)
    };
    let c_dd = (com_at(1.0) - 2.0 * com_at(0.0) + com_at(-1.0)) / (h * h);
    let total: Vector3<f64> = out.contact_wrenches_world.iter().map(|w| w.lin).sum();
    let want = mass * (c_dd - model.gravity);
    // Second differences: truncation h² |c⁗| ~ 1e-8 m/s², round-off 1e-16 · 1 m / h² ~ 1e-8
    // m/s², times M ≈ 91 kg: ~1e-6 N on a weight of 890 N, so 1e-8 of the weight.
    let weight = mass * 9.81;
    assert!(
        (total - want).amax() < 1e-8 * weight,
        "Σ F = {total} vs M (c̈ − g) = {want}"
    );
    // The CoM target 1 cm below asks for a drop: the feet carry less than the weight.
    assert!(c_dd.z < 0.0 && total.z < weight, "Σ F_z = {}", total.z);
    let qdd_virtual = forward_dynamics(&model, &q, &v, out.virtual_tau.as_slice(), None);
    // Realized exactly (eq. 5-6): the QP's round-off on forces O(100) N, through ABA on the 91 kg
    // robot, ~1e-10 m/s²; 1e-7 bounds it.
    assert!(
        (&qdd_real - &qdd_virtual).amax() < 1e-7,
        "{}",
        (&qdd_real - &qdd_virtual).amax()
    );
    // And the top level (feet) is met: zero error and velocity targets → ẍ = −D ẋ.
    let (body, pl) = frame(&model, "left_sole");
    let xdd = frame_acceleration(
        &model,
        &q,
        &v,
        qdd_real.as_slice(),
        body,
        &pl,
        ReferenceFrame::LocalWorldAligned,
    );
    let mut data = gid_rbd::Data::new(&model);
    gid_rbd::forward_kinematics_velocity(&model, &mut data, &q, &v);
    let vel = gid_rbd::body_point_velocity(&data, body, &pl, ReferenceFrame::LocalWorldAligned)
        .to_vector();
    // ẍ = −20 ẋ through the QP's forces and ABA: as for the virtual and real q̈ above, the QP's
    // round-off on forces O(100) N over the 91 kg robot; 1e-7 m/s² bounds it.
    assert!(
        (xdd + 20.0 * vel).amax() < 1e-7,
        "{}",
        (xdd + 20.0 * vel).amax()
    );
}

/// Lifting a foot target out of reach of the contacts: a sideways CoM acceleration far beyond
/// what friction allows (μ = 0.05) cannot be realized by the feet alone: the QP adjusts the
/// virtual forces (Δf_v ≠ 0) and still satisfies eq. 10.
#[test]
fn humanoid_adjusts_virtual_forces_when_contacts_cannot_realize_them() {
    let model = humanoid(BaseKind::Free);
    let slippery = ContactModel::Surface {
        mu_t: 0.05,
        mu_r: 0.01,
        dx: 0.12,
        dy: 0.065,
    };
    let mut b = ControllerBuilder::new(model.clone());
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_contact(Contact::new(name, frame, slippery));
    }
    let com = b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::Acceleration),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    let mut ctrl = b.build().unwrap();
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0;
    ctrl.set_targets_from_state(&q).unwrap();
    ctrl.set_acceleration_target(com, &[0.0, 3.0, 0.0]).unwrap();
    let v = vec![0.0; model.nv];
    let out = ctrl.compute(&q, &v).unwrap();
    assert_eq!(out.report.status, Status::Ok);
    assert_eq!(out.report.real_force.method, RealForceMethod::QpAdjusted);
    // The adjustment moves forces by O(10..100) N when friction binds; 1 N is far above round-off.
    assert!(out.report.real_force.adjustment_norm > 1.0);
    for w in &out.contact_wrenches {
        // As above: the adjusted forces satisfy the cones to the QP's round-off.
        assert!(contact_violation(&slippery, 0.0, None, w.to_vector().as_slice()) < 1e-9);
    }
    let fy: f64 = out.contact_wrenches_world.iter().map(|w| w.lin.y).sum();
    let fz: f64 = out.contact_wrenches_world.iter().map(|w| w.lin.z).sum();
    // The soles are level at this posture, so each foot's pyramid |F_y| ≤ μ F_z (eq. 10) holds
    // in world axes and sums; the sideways push asked for (M · 3 m/s² ≈ 270 N) is far beyond it,
    // so the adjusted solution uses friction to its limit: |Σ F_y| = μ Σ F_z, to the QP's
    // feasibility tolerance (1e-10 relative, here 1e-9 of the ~900 N normal force).
    assert!(fz > 0.0);
    assert!(
        (fy - 0.05 * fz).abs() <= 1e-9 * fz,
        "Σ F_y = {fy}, μ Σ F_z = {}",
        0.05 * fz
    );
}

/// Eq. 10's support polygon, computed here from each foot's wrench rather than through the rows
/// the QP is built from: the centre of pressure `p = (−M_y, M_x) / F_z` (sole frame) lies in the
/// sole's rectangle `±d_x × ±d_y`. A sideways CoM acceleration asks for more roll moment than
/// the feet's minimum-norm wrenches keep inside their soles (the QP needs inequality steps,
/// `safe_output.rs`), so the polygon binds: a centre of pressure on an edge, where a wrong or
/// swapped half-length would show as a centre of pressure off the sole.
#[test]
fn humanoid_feet_centres_of_pressure_stay_on_the_soles() {
    let model = humanoid(BaseKind::Free);
    let (mut ctrl, com) = on_two_feet(&model, Settings::default());
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0;
    ctrl.set_targets_from_state(&q).unwrap();
    ctrl.set_acceleration_target(com, &[0.0, 1.5, 0.0]).unwrap();
    let v = vec![0.0; model.nv];
    let out = ctrl.compute(&q, &v).unwrap();
    assert_eq!(out.report.status, Status::Ok, "{:?}", out.report);
    let ContactModel::Surface { dx, dy, .. } = FOOT else {
        unreachable!()
    };
    let mut edge = 0.0f64;
    for (c, w) in out.contact_wrenches.iter().enumerate() {
        let fz = w.lin.z;
        let cop = [-w.ang.y / fz, w.ang.x / fz];
        // Pressed (the sideways push unloads one foot to ~90 N of the 890 N weight).
        assert!(fz > 10.0, "foot {c} carries weight: {fz} N");
        // The QP holds |M| ≤ d F_z to 1e-9 N m, as above: 1e-9 / F_z of centre of pressure,
        // 1.2e-11 m on the lighter foot's 86 N (measured 2e-17 m); 2e-11 m.
        assert!(
            cop[0].abs() <= dx + 2e-11 && cop[1].abs() <= dy + 2e-11,
            "foot {c}: centre of pressure {cop:?} off the {dx} × {dy} sole"
        );
        edge = edge.max(cop[0].abs() / dx).max(cop[1].abs() / dy);
    }
    // On an edge (measured: both feet at |p_y| = d_y, the lighter one in a corner), to the
    // same 2e-11 m over the sole's 0.065 m.
    assert!(
        edge > 1.0 - 1e-9,
        "no centre of pressure on an edge: {edge}"
    );
}

fn palm(side: f64) -> Se3 {
    // Contact frame on the ±y face of the box, z into the object (∓y), x forward.
    let z = Vector3::new(0.0, -side, 0.0);
    let x = Vector3::x();
    let y = z.cross(&x);
    Se3::new(
        Matrix3::from_columns(&[x, y, z]),
        Vector3::new(0.0, side * 0.075, 0.0),
    )
}

fn grasp(mu: f64) -> GraspGid {
    let hand = ContactModel::Surface {
        mu_t: mu,
        mu_r: 0.01,
        dx: 0.03,
        dy: 0.03,
    };
    let mut contacts = Vec::new();
    for (name, side) in [("left", 1.0), ("right", -1.0)] {
        let mut c = Contact::new(name, OBJECT_FRAME, hand);
        c.placement = palm(side);
        c.max_normal_force = Some(20.0); // the most a palm may squeeze
        contacts.push(c);
    }
    GraspGid::new(
        &ObjectSpec::uniform_box(0.3, [0.2, 0.15, 0.1]),
        contacts,
        20.0,
        9.0,
    )
    .unwrap()
}

/// The paper's 300 g box held between two palms: the wrenches satisfy eq. 10 and sum to the
/// wrench the object needs (hand-computed: its weight at rest; plus m K e for a position error).
#[test]
fn grasp_wrenches_satisfy_eq10_and_sum_to_the_required_wrench() {
    let mut g = grasp(0.5);
    let pose = Se3::from_translation(Vector3::new(0.3, 0.0, 0.4));
    for (dx, label) in [(0.0, "at rest on target"), (0.01, "1 cm behind target")] {
        let target = Se3::from_translation(pose.trans + Vector3::new(dx, 0.0, 0.0));
        g.set_target(&target).unwrap();
        let out = g.solve(&pose, &Motion::zero()).unwrap().clone();
        assert_eq!(out.report.status, Status::Ok, "{label}");
        let hand = ContactModel::Surface {
            mu_t: 0.5,
            mu_r: 0.01,
            dx: 0.03,
            dy: 0.03,
        };
        let mut total = Force::zero();
        for c in 0..2 {
            let w = out.contact_wrenches[c].to_vector();
            // As above.
            assert!(
                contact_violation(&hand, 0.0, Some(20.0), w.as_slice()) < 1e-9,
                "{label}: {w}"
            );
            // Moved to the object origin, world axes (object axes = world here).
            let p = palm(if c == 0 { 1.0 } else { -1.0 });
            total += p.act_force(&out.contact_wrenches[c]);
        }
        let m = 0.3;
        let want = Vector3::new(m * 20.0 * dx, 0.0, m * 9.81);
        // Newton's law on a 0.3 kg object: the QP's equality holds to round-off (~1e-12 N).
        assert!(
            (total.lin - want).norm() < 1e-9,
            "{label}: Σ F = {}",
            total.lin
        );
        // As above, moments about the object's centre.
        assert!(total.ang.norm() < 1e-9, "{label}: Σ M = {}", total.ang);
        // The palms press horizontally, so only friction lifts the box: the two squeezes'
        // friction bounds together carry its weight, μ (N_l + N_r) ≥ m g (hand statics, not
        // through the rows above), to the QP's 1e-9 N as above.
        let squeeze = out.contact_wrenches[0].lin.z + out.contact_wrenches[1].lin.z;
        assert!(
            0.5 * squeeze >= m * 9.81 - 1e-9,
            "{label}: μ Σ N = {} < m g",
            0.5 * squeeze
        );
        let h = g.hand_force_objective(0).unwrap();
        assert_eq!(h, out.contact_wrenches_world[0]);
    }
}

/// A friction coefficient too small to hold the weight: with μ = 0.01 each palm would have to
/// squeeze mg / (2μ) = 147 N, beyond its 20 N maximum. The QP reports infeasibility and the
/// output carries no wrench, instead of a wrench that violates eq. 10.
#[test]
fn too_little_friction_is_reported_infeasible() {
    let mut g = grasp(0.01);
    let pose = Se3::from_translation(Vector3::new(0.3, 0.0, 0.4));
    g.set_target(&pose).unwrap();
    let out = g.solve(&pose, &Motion::zero()).unwrap();
    assert_eq!(out.report.status, Status::Safe(SafeReason::Infeasible));
    assert!(out.contact_wrenches.iter().all(|w| *w == Force::zero()));
    assert!(!g.feasible());
    assert!(g.hand_force_objective(0).is_none());
    assert!(g.hand_force_objective(1).is_none());
}

/// Grasp wrenches become force objectives on the robot's hands: the joint torques change by
/// exactly Jᵀ w (added after the top level's LCP, paper III-A).
#[test]
fn hand_force_objective_adds_jacobian_transpose_wrench() {
    let r = Robot::load(robot_path("mobile21.urdf"), robot_path("mobile21.toml")).unwrap();
    let q0 = r.reaching_posture();
    let (mut ctrl, ids) = r.interaction_controller(&q0).unwrap();
    let v = vec![0.0; r.model.nv];
    let before = ctrl.compute(&q0, &v).unwrap().tau.clone();
    let w = Force::new(
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.0, -2.0, 1.5),
    );
    ctrl.set_force(ids.left_hand, w.to_vector().as_slice())
        .unwrap();
    let after = ctrl.compute(&q0, &v).unwrap().tau.clone();
    let mut data = gid_rbd::Data::new(&r.model);
    gid_rbd::compute_joint_jacobians(&r.model, &mut data, &q0);
    let mut j = nalgebra::Matrix6xX::zeros(r.model.nv);
    gid_rbd::frame_jacobian(
        &r.model,
        &data,
        r.model.frame_id("l_palm").unwrap(),
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    );
    let expect = j.transpose() * w.to_vector();
    // Jᵀ w added to the torques: the same product, round-off only.
    assert!((after - before - expect).amax() < 1e-12);
}

/// The adjusting QP reduced to `f_e` (`Settings::reduced_qp`, `Δf_v` eliminated in closed form)
/// has the optimum of the whole QP: issue 16's humanoid task set (both soles as eq. 10 contacts
/// held at 5 Hz, CoM and both hands 6D above, posture lowest), on seeded states near the
/// knees-bent posture where the contacts alone cannot realize the virtual forces, gives the
/// same torques and contact wrenches as the same controller solving the whole 71-variable QP
/// every time. Tight torque limits then make the reduced answer break a limit: the whole QP
/// is solved instead (reported), and its answer keeps the limits.
#[test]
fn reduced_adjusting_qp_equals_the_whole_qp() {
    use gid_rbd::{integrate, Rng};
    let base_model = humanoid(BaseKind::Free);
    let build = |model: &gid_rbd::Model, reduced_qp: bool| -> Controller {
        let mut b = ControllerBuilder::new(model.clone());
        for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
            let mut c = Contact::new(name, frame, FOOT);
            c.min_normal_force = 10.0;
            b.add_contact(c);
            b.add_task(
                Task::new(name, Space::pose(frame))
                    .level(3)
                    .objective(Objective::impedance(990.0, 62.9)),
            );
        }
        b.add_task(
            Task::new("com", Space::CenterOfMass)
                .level(2)
                .objective(Objective::impedance(39.5, 12.6)),
        );
        for frame in ["left_hand_tool", "right_hand_tool"] {
            b.add_task(
                Task::new(frame, Space::pose(frame))
                    .level(2)
                    .objective(Objective::impedance(158.0, 25.1)),
            );
        }
        b.add_task(
            Task::new("posture", Space::Joints(JointSet::Actuated))
                .objective(Objective::impedance(9.9, 6.3)),
        );
        b.settings(Settings {
            reduced_qp,
            ..Settings::default()
        });
        b.build().unwrap()
    };
    let mut q0 = gid_rbd::neutral(&base_model);
    for (joint, x) in [
        ("leg_left_3_joint", -0.3),
        ("leg_left_4_joint", 0.6),
        ("leg_left_5_joint", -0.3),
        ("leg_right_3_joint", -0.3),
        ("leg_right_4_joint", 0.6),
        ("leg_right_5_joint", -0.3),
        ("arm_left_4_joint", -1.0),
        ("arm_right_4_joint", -1.0),
    ] {
        let id = base_model.joint_id(joint).unwrap();
        q0[base_model.joints[id].q_index] = x;
    }
    q0[2] = 0.9674;
    let mut rng = Rng::new(16);
    let states: Vec<(Vec<f64>, Vec<f64>)> = (0..40)
        .map(|_| {
            let dq = rng.vector(base_model.nv, -0.05, 0.05);
            let mut q = vec![0.0; base_model.nq];
            integrate(&base_model, &q0, &dq, &mut q);
            (q, rng.vector(base_model.nv, -0.3, 0.3))
        })
        .collect();
    // Compares the two controllers on every state; returns how many states each path served.
    let worst = std::cell::Cell::new(0.0f64);
    let compare = |model: &gid_rbd::Model, tight: Option<(usize, f64)>| -> (usize, usize, usize) {
        let (mut fast, mut whole) = (build(model, true), build(model, false));
        let (mut reduced, mut fell_back, mut first) = (0, 0, 0);
        for (q, v) in &states {
            fast.set_targets_from_state(&q0).unwrap();
            whole.set_targets_from_state(&q0).unwrap();
            let a = fast.compute(q, v).unwrap().clone();
            let b = whole.compute(q, v).unwrap();
            assert_eq!(a.report.status, b.report.status);
            assert_eq!(a.report.real_force.method, b.report.real_force.method);
            assert!(!b.report.real_force.reduced);
            if a.report.real_force.method == RealForceMethod::Qp {
                first += 1;
            } else if a.report.real_force.reduced {
                reduced += 1;
            } else {
                fell_back += 1;
            }
            // The same strictly convex QP solved two ways: the forces agree to the round-off
            // of solving it with Q₂'s weights spread over 1e-3 … 1e6, which the reduced QP's
            // elimination of y_U puts into one block (W_e + CᵀC, condition about 1e6: module
            // documentation of realforce.rs). Measured: 3.6e-12 of the largest torque in the
            // nominal part, 8.2e-10 where a tightened limit binds (~170 N m largest); 2e-9
            // leaves a factor of 2.4 over the worst.
            let scale = b.tau.amax().max(1.0);
            let dtau = (&a.tau - &b.tau).amax();
            assert!(dtau <= 2e-9 * scale, "τ differs by {dtau} (scale {scale})");
            worst.set(worst.get().max(dtau / scale));
            if let Some((dof, e)) = tight {
                // The limit binds: |τ| = e to the QP's feasibility tolerance (1e-10 of the row
                // and its bound, here a few N m: 1e-9 relative leaves round-off room).
                assert!(
                    (a.tau[dof].abs() - e).abs() <= 1e-9 * e.max(1.0),
                    "{} vs {e}",
                    a.tau[dof]
                );
            }
            for (wa, wb) in a.contact_wrenches.iter().zip(&b.contact_wrenches) {
                let d = (wa.to_vector() - wb.to_vector()).amax();
                assert!(d <= 2e-9 * scale, "contact wrench differs by {d}");
            }
        }
        (reduced, fell_back, first)
    };
    let (reduced, fell_back, first) = compare(&base_model, None);
    // Not vacuous: the perturbed feet leave most states needing Δf_v, which the reduced QP
    // serves, with about half the URDF's effort limits binding; the rest are realized by the
    // first QP (its torque limits generated the same way).
    assert!(
        reduced >= 20 && fell_back == 0 && first >= 3,
        "{reduced} reduced, {fell_back} whole, {first} first QP"
    );
    println!("worst torque difference {:.2e} of the largest", worst.get());

    // A left shoulder limited to half the smallest torque it gets: the limit binds in every
    // adjusted state, so the reduced QP carries that DOF in K (module documentation of
    // realforce) and still equals the whole QP, which holds the limit.
    let joint = base_model.joint_id("arm_left_1_joint").unwrap();
    let dof = base_model.joints[joint].v_index;
    let mut probe = build(&base_model, true);
    let mut smallest = f64::INFINITY;
    for (q, v) in &states {
        probe.set_targets_from_state(&q0).unwrap();
        smallest = smallest.min(probe.compute(q, v).unwrap().tau[dof].abs());
    }
    let mut tight = base_model.clone();
    tight.joints[joint].effort = Some(0.5 * smallest);
    let (reduced, fell_back, _) = compare(&tight, Some((dof, 0.5 * smallest)));
    assert!(
        reduced >= 20 && fell_back == 0,
        "{reduced} reduced, {fell_back} whole"
    );

    // A left knee limited just below what it carries where the contacts alone realize the
    // forces: the feet can shift the load (the knee is in the contact chain), so the first QP
    // keeps the limit by the contact forces alone, with the limit in its generated rows, in
    // some of those states, and equals the first QP solved with every limit.
    let joint = base_model.joint_id("leg_left_4_joint").unwrap();
    let dof = base_model.joints[joint].v_index;
    let mut probe = build(&base_model, true);
    let mut smallest = f64::INFINITY;
    for (q, v) in &states {
        probe.set_targets_from_state(&q0).unwrap();
        let out = probe.compute(q, v).unwrap();
        if out.report.real_force.method == RealForceMethod::Qp {
            smallest = smallest.min(out.tau[dof].abs());
        }
    }
    let mut tight = base_model.clone();
    tight.joints[joint].effort = Some(0.9 * smallest);
    let (_, fell_back, first) = compare(&tight, None);
    assert!(
        fell_back == 0 && first >= 1,
        "{fell_back} whole, {first} first QP"
    );
    let mut ctrl = build(&tight, true);
    let binding = states
        .iter()
        .filter(|(q, v)| {
            ctrl.set_targets_from_state(&q0).unwrap();
            let out = ctrl.compute(q, v).unwrap();
            out.report.real_force.method == RealForceMethod::Qp
                && (out.tau[dof].abs() - 0.9 * smallest).abs() <= 1e-9 * smallest
        })
        .count();
    assert!(binding >= 1, "the knee's limit binds in no first-QP state");
    println!("worst torque difference {:.2e} of the largest", worst.get());
}

/// The paper's soft form of eq. 6 (`Settings::residual_weight = Some(w₁)`): the unmet part `ε`
/// of the upper row of eq. 5 is penalized by `½ w₁ ‖ε‖²` instead of held at zero. For a stance
/// the contacts can realize (no bound binding), the minimizer of `½ f_eᵀ W f_e + ½ w₁ ‖A f_e −
/// d‖²` has `ε = −(I + w₁ A W⁻¹ Aᵀ)⁻¹ d`, so `w₁ ε` tends to a constant, `−(A W⁻¹ Aᵀ)⁻¹ d`:
/// the residual falls as `1 / w₁`, and the contact wrenches tend to the hard form's. The
/// generated torque limits (`reduced_qp`) give the same answer as every row.
#[test]
fn soft_residual_falls_as_one_over_its_weight() {
    let model = humanoid(BaseKind::Free);
    let build = |residual_weight: Option<f64>, reduced_qp: bool| {
        let settings = Settings {
            residual_weight,
            reduced_qp,
            ..Settings::default()
        };
        on_two_feet(&model, settings).0
    };
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0;
    let mut rng = gid_rbd::Rng::new(4);
    let v: Vec<f64> = rng.vector(model.nv, -0.05, 0.05);
    let run = |residual_weight: Option<f64>, reduced_qp: bool| {
        let mut ctrl = build(residual_weight, reduced_qp);
        ctrl.set_targets_from_state(&q).unwrap();
        let out = ctrl.compute(&q, &v).unwrap().clone();
        assert_eq!(out.report.status, Status::Ok, "{:?}", out.report);
        assert_eq!(out.report.real_force.method, RealForceMethod::Qp);
        out
    };
    let hard = run(None, true);
    let eps: Vec<f64> = [1e4, 1e6]
        .iter()
        .map(|&w| {
            let a = run(Some(w), true);
            let b = run(Some(w), false);
            // The same QP with its limit rows generated or all present (none binds here):
            // round-off of forces O(500) N, 1e-9 relative.
            assert!((&a.tau - &b.tau).amax() <= 1e-9 * a.tau.amax());
            a.report.real_force.residual_norm
        })
        .collect();
    // ε(1e4) / ε(1e6) = 100 up to the next order of the expansion in 1 / w₁ (measured
    // 100·(1 − 2e-7)); 1e-5 bounds it and fails any other power of w₁.
    assert!(eps[1] > 0.0, "{eps:?}");
    let ratio = eps[0] / eps[1];
    assert!(
        (ratio / 100.0 - 1.0).abs() < 1e-5,
        "ε ratio {ratio} ({eps:?})"
    );
    // The wrenches approach the hard form's at the same rate: their distance falls 100 × per
    // 100 × of w₁ (measured 0.219, 2.19e-3, 2.21e-5 N at w₁ = 1, 1e2, 1e4; 2 % on the ratios).
    // From w₁ ≈ 1e6 on it stays at a round-off floor of a few 1e-5 N: G = W + w₁ AᵀA then has
    // a condition number near 1e12 (W = 1e-3), which the solve multiplies by 1e-16.
    let gap = |w: f64| {
        let soft = run(Some(w), true);
        soft.contact_wrenches
            .iter()
            .zip(&hard.contact_wrenches)
            .map(|(s, h)| (s.to_vector() - h.to_vector()).amax())
            .fold(0.0, f64::max)
    };
    let g: Vec<f64> = [1.0, 1e2, 1e4].iter().map(|&w| gap(w)).collect();
    for pair in g.windows(2) {
        let r = pair[0] / pair[1];
        assert!((r / 100.0 - 1.0).abs() < 2e-2, "gap ratio {r} ({g:?})");
    }
}

/// When no level reaches the floating base (a posture task alone, in joint space), `Δf_v`
/// cannot touch the upper row of eq. 5: the reduced QP's `Mᵀ W_d⁻¹ M` is singular, it hands
/// the problem to the whole QP, and both settings give the same outcome on every state: the
/// first QP's exact realization where the feet can carry the robot, and otherwise the same
/// report (never a different answer).
#[test]
fn reduced_qp_falls_back_when_no_level_reaches_the_base() {
    let model = humanoid(BaseKind::Free);
    let build = |reduced_qp: bool| {
        let mut b = ControllerBuilder::new(model.clone());
        for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
            b.add_contact(Contact::new(name, frame, FOOT));
        }
        b.add_task(
            Task::new("posture", Space::Joints(JointSet::Actuated))
                .objective(Objective::impedance(100.0, 20.0)),
        );
        b.settings(Settings {
            reduced_qp,
            ..Settings::default()
        });
        b.build().unwrap()
    };
    let (mut fast, mut whole) = (build(true), build(false));
    let mut q0 = gid_rbd::neutral(&model);
    q0[2] = 1.0;
    let mut rng = gid_rbd::Rng::new(11);
    let mut statuses = std::collections::BTreeSet::new();
    for _ in 0..20 {
        let dq = rng.vector(model.nv, -0.2, 0.2);
        let mut q = vec![0.0; model.nq];
        gid_rbd::integrate(&model, &q0, &dq, &mut q);
        let v = rng.vector(model.nv, -0.5, 0.5);
        fast.set_targets_from_state(&q0).unwrap();
        whole.set_targets_from_state(&q0).unwrap();
        let a = fast.compute(&q, &v).unwrap().clone();
        let b = whole.compute(&q, &v).unwrap();
        assert_eq!(a.report.status, b.report.status);
        assert_eq!(a.report.real_force.method, b.report.real_force.method);
        assert!(!a.report.real_force.reduced);
        // The same QP, or the same safe output: round-off of forces O(500) N.
        assert!((&a.tau - &b.tau).amax() <= 1e-9 * b.tau.amax().max(1.0));
        statuses.insert(format!("{:?}", a.report.status));
    }
    // Not vacuous: the posture's pull on the base is met by the feet in some states and by no
    // contact force in others.
    assert!(statuses.len() >= 2, "{statuses:?}");
}
