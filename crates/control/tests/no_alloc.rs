//! The per-cycle calls never touch the heap: a counting global allocator sees zero allocations
//! across many cycles of the robot's section VI-B controller (with target, force and gain
//! updates and an invalid state), the humanoid's QP path and the object GID of grasping.
//! Only the counting thread's allocations count (tests/common/counting_alloc.rs in gid-rbd).

mod common;
#[path = "../../rbd/tests/common/counting_alloc.rs"]
mod counting_alloc;

use common::mobile21::Robot;
use common::*;
use counting_alloc::{assert_counter_counts, count};
use gid_control::grasp::{GraspGid, ObjectSpec, OBJECT_FRAME};
use gid_control::{Contact, ContactModel, ControllerBuilder, JointSet, Objective, Space, Task};
use gid_rbd::{BaseKind, Motion, Rng, Se3};
use nalgebra::{Matrix3, Vector3};

#[test]
fn per_cycle_calls_do_not_allocate() {
    // The counter sees allocations (so a zero below means something).
    assert_counter_counts();
    // The robot with the section VI-B task set.
    let r = Robot::load(robot_path("mobile21.urdf"), robot_path("mobile21.toml")).unwrap();
    let q0 = r.reaching_posture();
    let (mut ctrl, ids) = r.interaction_controller(&q0).unwrap();
    let nv = r.model.nv;
    let mut rng = Rng::new(5);
    let states: Vec<(Vec<f64>, Vec<f64>)> = (0..50)
        .map(|_| {
            let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
            (q, rng.vector(nv, -0.3, 0.3))
        })
        .collect();
    let head0 = ctrl.task_pose(ids.head, &q0).unwrap();
    let bad_q = vec![f64::NAN; q0.len()];
    ctrl.compute(&states[0].0, &states[0].1).unwrap();
    let n = count(|| {
        for (i, (q, v)) in states.iter().enumerate() {
            let mut target = head0;
            target.trans.x += 0.001 * i as f64;
            ctrl.set_pose_target(ids.head, &target).unwrap();
            ctrl.set_force(ids.left_hand, &[0.0, 0.0, 0.0, 0.0, -1.0, 0.5])
                .unwrap();
            ctrl.set_gains(ids.posture, &[4.0; 19], &[4.0; 19]).unwrap();
            let out = ctrl.compute(q, v).unwrap();
            assert!(out.tau[0].is_finite());
            if i == 10 {
                assert!(ctrl.compute(&bad_q, v).is_err());
            }
        }
    });
    assert_eq!(n, 0, "robot cycle: {n} allocations");

    // A floating-base humanoid on two feet: the QP of eq. 5-6.
    let model = humanoid(BaseKind::Free);
    let foot = ContactModel::Surface {
        mu_t: 0.7,
        mu_r: 0.02,
        dx: 0.12,
        dy: 0.065,
    };
    let mut b = ControllerBuilder::new(model.clone());
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_task(
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        b.add_contact(Contact::new(name, frame, foot));
    }
    b.add_task(
        Task::new(
            "hands",
            Space::relative_position("right_hand_tool", "left_hand_tool"),
        )
        .level(1)
        .objective(Objective::impedance(50.0, 14.0)),
    );
    b.add_task(
        Task::new("com", Space::CenterOfMass)
            .level(1)
            .objective(Objective::impedance(20.0, 9.0)),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    let mut hum = b.build().unwrap();
    let mut q = gid_rbd::neutral(&model);
    q[2] = 1.0;
    hum.set_targets_from_state(&q).unwrap();
    let v: Vec<f64> = rng.vector(model.nv, -0.05, 0.05);
    hum.compute(&q, &v).unwrap();
    let n = count(|| {
        for _ in 0..20 {
            let out = hum.compute(&q, &v).unwrap();
            assert!(out.contact_wrenches[0].lin.z > 0.0);
        }
    });
    assert_eq!(n, 0, "humanoid QP cycle: {n} allocations");

    // The object GID, feasible and not.
    let mut contacts = Vec::new();
    for (name, side) in [("left", 1.0f64), ("right", -1.0)] {
        let z = Vector3::new(0.0, -side, 0.0);
        let x = Vector3::x();
        let mut c = Contact::new(
            name,
            OBJECT_FRAME,
            ContactModel::Surface {
                mu_t: 0.5,
                mu_r: 0.01,
                dx: 0.03,
                dy: 0.03,
            },
        );
        c.placement = Se3::new(
            Matrix3::from_columns(&[x, z.cross(&x), z]),
            Vector3::new(0.0, side * 0.075, 0.0),
        );
        c.max_normal_force = Some(20.0);
        contacts.push(c);
    }
    let mut g = GraspGid::new(
        &ObjectSpec::uniform_box(0.3, [0.2, 0.15, 0.1]),
        contacts,
        20.0,
        9.0,
    )
    .unwrap();
    let pose = Se3::from_translation(Vector3::new(0.3, 0.0, 0.4));
    g.set_target(&pose).unwrap();
    g.solve(&pose, &Motion::zero()).unwrap();
    let n = count(|| {
        for i in 0..20 {
            let mut p = pose;
            p.trans.z -= 0.001 * i as f64;
            g.solve(&p, &Motion::zero()).unwrap();
            assert!(g.hand_force_objective(0).is_some());
        }
    });
    assert_eq!(n, 0, "grasp GID: {n} allocations");
}
