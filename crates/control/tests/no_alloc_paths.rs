//! Every per-cycle path of the controller runs without touching the heap, counted by a global
//! allocator: a fixed base (eq. 7) with every space kind, bound LCPs, saturation and every
//! per-cycle setter; the wheel-equivalent base with eq. 9 and wheel saturation; the free
//! floating base through the real-force QP (realized exactly, adjusted, infeasible, failed,
//! an infeasible contact set); and every safe output (`SafeReason`). Models come from the
//! repository's URDFs. Each path first runs once outside the count (the warm-up a real loop
//! has too) and asserts that it is the path meant, so a zero below is about that path.
//! Only the counting thread's allocations count (tests/common/counting_alloc.rs in gid-rbd).

mod common;
#[path = "../../rbd/tests/common/counting_alloc.rs"]
mod counting_alloc;

use common::*;
use counting_alloc::{assert_counter_counts, count};
use gid_control::{
    Compensation, Contact, ContactModel, Controller, ControllerBuilder, JointSet, Objective,
    RealForceMethod, SafeReason, Settings, Space, Status, Task, WheelConfig, WheelGeometry,
};
use gid_rbd::{BaseKind, Inertia, Model, Rng, Se3, UrdfOptions};
use gid_solve::{QpSettings, QpStatus};
use nalgebra::Vector3;

/// Runs `cycle` once to warm up (and to let it assert which path it takes), then counts the
/// allocations of 10 more runs.
fn assert_no_alloc<F: FnMut(usize)>(what: &str, mut cycle: F) {
    cycle(0);
    let n = count(|| {
        for i in 1..=10 {
            cycle(i);
        }
    });
    assert_eq!(n, 0, "{what}: {n} allocations in 10 cycles");
}

const FOOT: ContactModel = ContactModel::Surface {
    mu_t: 0.7,
    mu_r: 0.02,
    dx: 0.12,
    dy: 0.065,
};

/// The humanoid on both feet with a CoM and a hands task; `contact` sets the foot contacts.
fn humanoid_controller(settings: Settings, contact: ContactModel, flip: bool) -> Controller {
    let model = humanoid(BaseKind::Free);
    let mut b = ControllerBuilder::new(model);
    for (name, frame) in [("lf", "left_sole"), ("rf", "right_sole")] {
        b.add_task(
            Task::new(name, Space::pose(frame))
                .level(2)
                .objective(Objective::impedance(100.0, 20.0)),
        );
        let mut c = Contact::new(name, frame, contact);
        if flip {
            // Normal pointing out of the foot: the floor could only pull it down.
            c.placement = Se3::from_xyz_rpy([0.0; 3], [std::f64::consts::PI, 0.0, 0.0]);
        }
        b.add_contact(c);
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
            .objective(Objective::Acceleration),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Actuated))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    b.settings(settings);
    b.build().unwrap()
}

fn standing(model: &Model) -> Vec<f64> {
    let mut q = gid_rbd::neutral(model);
    q[2] = 1.0;
    q
}

#[test]
fn every_per_cycle_path_does_not_allocate() {
    // The counter sees allocations (so a zero below means something).
    assert_counter_counts();
    let mut rng = Rng::new(9);

    // --- Fixed base (Panda): every space kind, every setter, bounds that bind (the LCP),
    // saturated torques, local axes, the LCP forced on every level.
    for always_lcp in [false, true] {
        let model = panda();
        let mut b = ControllerBuilder::new(model.clone());
        let hand = b.add_task(
            Task::new(
                "hand",
                Space::pose("panda_hand").at(Vector3::new(0.0, 0.0, 0.1)),
            )
            .level(3)
            .objective(Objective::impedance(50.0, 14.0))
            .max_force(vec![5.0, 5.0, 5.0, 20.0, 20.0, 20.0]),
        );
        let elbow = b.add_task(
            Task::new("elbow", Space::position("panda_link4").local())
                .level(2)
                .objective(Objective::Position { bandwidth: 8.0 }),
        );
        let fingers = b.add_task(
            Task::new(
                "fingers",
                Space::relative_position("panda_leftfinger", "panda_rightfinger"),
            )
            .level(2)
            .select(&[1])
            .objective(Objective::Velocity { gain: 10.0.into() }),
        );
        let com = b.add_task(
            Task::new("com", Space::CenterOfMass)
                .level(1)
                .objective(Objective::impedance(5.0, 4.0)),
        );
        let momentum = b.add_task(
            Task::new("momentum", Space::Momentum)
                .level(1)
                .select(&[2])
                .objective(Objective::Velocity { gain: 1.0.into() }),
        );
        let posture = b.add_task(
            Task::new("posture", Space::Joints(JointSet::All))
                .objective(Objective::impedance(10.0, 6.0)),
        );
        // Physical gains: a stiffness row scaled by its mobility, a task of two rows in a
        // stiffness block, a spring as a force.
        b.add_task(
            Task::new("wrist", Space::position("panda_link6"))
                .level(3)
                .select(&[2])
                .objective(Objective::Stiffness {
                    stiffness: 200.0.into(),
                    damping: 20.0.into(),
                }),
        );
        b.add_task(
            Task::new("flange", Space::position("panda_link7"))
                .level(3)
                .select(&[0, 1])
                .objective(Objective::Stiffness {
                    stiffness: 100.0.into(),
                    damping: 10.0.into(),
                })
                .stiffness_block("flange"),
        );
        b.add_task(
            Task::new("wrist_spring", Space::orientation("panda_link7"))
                .level(1)
                .objective(Objective::Spring {
                    stiffness: 2.0.into(),
                    damping: 0.2.into(),
                }),
        );
        b.settings(Settings {
            always_lcp,
            ..Settings::default()
        });
        let mut ctrl = b.build().unwrap();
        let q0: Vec<f64> = vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8, 0.02, 0.02];
        let states: Vec<(Vec<f64>, Vec<f64>)> = (0..11)
            .map(|_| {
                let q: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
                (q, rng.vector(model.nv, -0.3, 0.3))
            })
            .collect();
        ctrl.set_targets_from_state(&q0).unwrap();
        let hand0 = ctrl.task_pose(hand, &q0).unwrap();
        let big = [1e3; 9];
        assert_no_alloc("panda, every setter", |i| {
            let (q, v) = &states[i];
            let mut t = hand0;
            // A target 0.4 m away: the hand's bounded forces bind.
            t.trans.x += 0.4 + 0.001 * i as f64;
            ctrl.set_pose_target(hand, &t).unwrap();
            ctrl.set_velocity_target(hand, &[0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
                .unwrap();
            ctrl.set_acceleration_target(hand, &[0.0; 6]).unwrap();
            ctrl.set_gains(hand, &[50.0; 6], &[14.0; 6]).unwrap();
            ctrl.set_position_target(elbow, &(hand0.trans * 0.5))
                .unwrap();
            ctrl.set_velocity_target(fingers, &[0.0, 0.01, 0.0])
                .unwrap();
            ctrl.set_position_target(com, &Vector3::new(0.0, 0.0, 0.3))
                .unwrap();
            ctrl.set_force(momentum, &[0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
                .unwrap();
            ctrl.set_joint_target(posture, &q0).unwrap();
            ctrl.set_force(posture, &[0.01; 9]).unwrap();
            ctrl.set_enabled(elbow, i % 2 == 0).unwrap();
            assert_eq!(ctrl.enabled(elbow).unwrap(), i % 2 == 0);
            let _ = ctrl.task_pose(com, q).unwrap();
            let _ = ctrl.task_dim(hand).unwrap();
            let out = ctrl.compute(q, v).unwrap();
            assert_eq!(out.report.status, Status::Ok);
            assert!(
                out.report.levels[3].bound_rows > 0,
                "the hand's bounds bind"
            );
        });
        // Saturation: a posture far away and stiff drives every joint past its effort limit.
        let far: Vec<Vec<f64>> = states
            .iter()
            .map(|(q, _)| q.iter().map(|x| x + 2.0).collect())
            .collect();
        assert_no_alloc("panda, saturated", |i| {
            let (q, v) = &states[i];
            ctrl.set_gains(posture, &big, &[0.0; 9]).unwrap();
            ctrl.set_joint_target(posture, &far[i]).unwrap();
            let out = ctrl.compute(q, v).unwrap();
            assert!(!out.report.saturations.is_empty());
        });
        ctrl.set_targets_from_state(&q0).unwrap();
    }

    // --- Safe outputs on the fixed base: an invalid state of each kind, and non-finite
    // torques from absurd (but finite) gains and targets.
    let model = panda();
    let mut ctrl = Controller::new(
        model.clone(),
        vec![
            Task::new("hand", Space::position("panda_hand"))
                .level(1)
                .objective(Objective::impedance(10.0, 5.0)),
            Task::new("posture", Space::Joints(JointSet::All))
                .objective(Objective::impedance(10.0, 5.0)),
        ],
    )
    .unwrap();
    let hand = ctrl.task("hand").unwrap();
    let q = gid_rbd::neutral(&model);
    let v = rng.vector(model.nv, -0.3, 0.3);
    let (nan_q, nan_v, short_v) = (
        vec![f64::NAN; model.nq],
        vec![f64::NAN; model.nv],
        vec![0.0; 3],
    );
    ctrl.compute(&q, &v).unwrap();
    assert_no_alloc("panda, invalid states", |_| {
        assert!(ctrl.compute(&nan_q, &v).is_err());
        assert!(ctrl.compute(&q, &nan_v).is_err());
        assert!(ctrl.compute(&q, &short_v).is_err());
        assert!(ctrl.compute(&q[..4], &v).is_err());
        assert_eq!(
            ctrl.output().report.status,
            Status::Safe(SafeReason::InvalidState)
        );
        // Setters refusing bad input do not allocate either.
        assert!(ctrl.set_gains(hand, &[-1.0; 3], &[1.0; 3]).is_err());
        assert!(ctrl
            .set_position_target(hand, &Vector3::new(f64::NAN, 0.0, 0.0))
            .is_err());
        assert!(ctrl.set_force(hand, &[0.0; 2]).is_err());
    });
    ctrl.set_position_target(hand, &Vector3::new(1e300, 0.0, 0.0))
        .unwrap();
    ctrl.set_gains(hand, &[1e300; 3], &[0.0; 3]).unwrap();
    assert_no_alloc("panda, non-finite", |_| {
        let out = ctrl.compute(&q, &v).unwrap();
        assert_eq!(out.report.status, Status::Safe(SafeReason::NonFinite));
    });

    // A singular mass matrix: the Panda's fingers without mass or armature.
    let mut massless = panda();
    for name in ["panda_finger_joint1", "panda_finger_joint2"] {
        let j = massless.joint_id(name).unwrap();
        massless.inertias[j] = Inertia::zero();
    }
    let mut ctrl = Controller::new(
        massless.clone(),
        vec![Task::new("posture", Space::Joints(JointSet::All))
            .objective(Objective::impedance(10.0, 5.0))],
    )
    .unwrap();
    assert_no_alloc("panda, singular mass matrix", |_| {
        let out = ctrl.compute(&q, &v).unwrap();
        assert_eq!(
            out.report.status,
            Status::Safe(SafeReason::SingularMassMatrix)
        );
    });

    // --- The wheel-equivalent base (mobile21): eq. 9 with the wheel torques saturated.
    let model = Model::from_urdf_file(
        robot_path("mobile21.urdf"),
        &UrdfOptions {
            base: BaseKind::Planar,
            locked_joints: vec!["l_wheel_joint".into(), "r_wheel_joint".into()],
        },
    )
    .unwrap();
    let mut b = ControllerBuilder::new(model.clone());
    let base = b.add_task(
        Task::new("base", Space::joints(&["root_joint"]))
            .level(1)
            .objective(Objective::Acceleration),
    );
    b.add_task(
        Task::new("head", Space::orientation("head"))
            .level(1)
            .objective(Objective::impedance(20.0, 9.0)),
    );
    b.add_task(
        Task::new("posture", Space::Joints(JointSet::Body))
            .objective(Objective::impedance(10.0, 6.0)),
    );
    b.wheels(WheelConfig {
        geometry: WheelGeometry {
            radius: 0.07,
            half_track: 0.12,
        },
        max_torque: Some(0.5),
    });
    let mut ctrl = b.build().unwrap();
    let q = gid_rbd::neutral(&model);
    let v = rng.vector(model.nv, -0.3, 0.3);
    assert_no_alloc("planar base, wheels saturated", |i| {
        ctrl.set_acceleration_target(base, &[0.5, 2.0 + 0.1 * i as f64])
            .unwrap();
        let out = ctrl.compute(&q, &v).unwrap();
        assert_eq!(out.report.status, Status::Ok);
        assert!(out.wheel_torques.is_some());
        assert!(!out.report.saturations.is_empty(), "the wheels saturate");
    });

    // --- The free floating base: the QP of eq. 5-6 on every outcome.
    let hmodel = humanoid(BaseKind::Free);
    let hq = standing(&hmodel);
    let hv = rng.vector(hmodel.nv, -0.05, 0.05);
    let set_q = |c: &mut Controller| {
        c.set_targets_from_state(&hq).unwrap();
    };
    // Realized exactly (Δf_v = 0), with the contact frames moved each cycle.
    let mut ctrl = humanoid_controller(Settings::default(), FOOT, false);
    set_q(&mut ctrl);
    let lf = ctrl.contact("lf").unwrap();
    assert_no_alloc("humanoid, QP", |i| {
        let p = Se3::from_translation(Vector3::new(0.001 * i as f64, 0.0, 0.0));
        ctrl.set_contact_placement(lf, &p).unwrap();
        let out = ctrl.compute(&hq, &hv).unwrap();
        assert_eq!(out.report.status, Status::Ok);
        assert_eq!(out.report.real_force.method, RealForceMethod::Qp);
    });
    // Adjusted: a sideways CoM acceleration friction cannot give.
    let slippery = ContactModel::Surface {
        mu_t: 0.05,
        mu_r: 0.01,
        dx: 0.12,
        dy: 0.065,
    };
    // Reduced (`Settings::reduced_qp`) and through the whole QP.
    for reduced_qp in [true, false] {
        let settings = Settings {
            reduced_qp,
            ..Settings::default()
        };
        let mut ctrl = humanoid_controller(settings, slippery, false);
        set_q(&mut ctrl);
        let com = ctrl.task("com").unwrap();
        ctrl.set_acceleration_target(com, &[0.0, 3.0, 0.0]).unwrap();
        assert_no_alloc("humanoid, QP adjusted", |_| {
            let out = ctrl.compute(&hq, &hv).unwrap();
            assert_eq!(out.report.status, Status::Ok);
            assert_eq!(out.report.real_force.method, RealForceMethod::QpAdjusted);
            assert_eq!(out.report.real_force.reduced, reduced_qp);
        });
    }
    // Issue 16's task set on states whose feet are off target by up to 5 cm: torque limits
    // bind, different ones in each state, so the reduced QP's set K of carried limits grows
    // and shrinks from cycle to cycle.
    let mut ctrl = humanoid_stand_controller();
    let smodel = ctrl.model().clone();
    let sq = standing(&smodel);
    ctrl.set_targets_from_state(&sq).unwrap();
    let sstates: Vec<(Vec<f64>, Vec<f64>)> = (0..11)
        .map(|_| {
            let dq = rng.vector(smodel.nv, -0.05, 0.05);
            let mut q = vec![0.0; smodel.nq];
            gid_rbd::integrate(&smodel, &sq, &dq, &mut q);
            (q, rng.vector(smodel.nv, -0.3, 0.3))
        })
        .collect();
    let mut binding = 0;
    assert_no_alloc("humanoid spec, reduced QP with torque limits", |i| {
        let (q, v) = &sstates[i];
        let out = ctrl.compute(q, v).unwrap();
        assert_eq!(out.report.status, Status::Ok);
        if out.report.real_force.reduced {
            // A limit binds when |τ| is at the URDF's effort (to the QP's 1e-10 tolerance).
            binding += (6..smodel.nv)
                .filter(|&k| {
                    let e = smodel.joints[smodel.dof_body[k]]
                        .effort
                        .unwrap_or(f64::INFINITY);
                    (out.tau[k].abs() - e).abs() <= 1e-9 * e
                })
                .count();
        }
    });
    assert!(
        binding > 10,
        "only {binding} binding limits: the path is not exercised"
    );
    // Infeasible: the same without adjustments.
    let mut ctrl = humanoid_controller(
        Settings {
            allow_adjustment: false,
            ..Settings::default()
        },
        slippery,
        false,
    );
    set_q(&mut ctrl);
    let com = ctrl.task("com").unwrap();
    ctrl.set_acceleration_target(com, &[0.0, 3.0, 0.0]).unwrap();
    assert_no_alloc("humanoid, QP infeasible", |_| {
        let out = ctrl.compute(&hq, &hv).unwrap();
        assert_eq!(out.report.status, Status::Safe(SafeReason::Infeasible));
    });
    // An infeasible contact set: normals pointing out of the feet cannot carry the weight.
    let mut ctrl = humanoid_controller(
        Settings {
            allow_adjustment: false,
            ..Settings::default()
        },
        FOOT,
        true,
    );
    set_q(&mut ctrl);
    assert_no_alloc("humanoid, infeasible contact set", |_| {
        let out = ctrl.compute(&hq, &hv).unwrap();
        assert_eq!(out.report.status, Status::Safe(SafeReason::Infeasible));
    });
    // Failed: an iteration limit below what the QPs need (the first and the whole QP's 6
    // equality rows count too; the reduced QP has none, and this case needs more than 3
    // inequality steps of it).
    let mut ctrl = humanoid_controller(
        Settings {
            qp: QpSettings {
                max_iterations: 3,
                ..QpSettings::default()
            },
            compensation: Compensation::Gravity,
            ..Settings::default()
        },
        FOOT,
        false,
    );
    set_q(&mut ctrl);
    // A sideways CoM acceleration: the feet's minimum-norm moments exceed their support
    // polygons (eq. 10), so the QP needs inequality steps beyond its 6 equality rows.
    let com = ctrl.task("com").unwrap();
    ctrl.set_acceleration_target(com, &[0.0, 1.5, 0.0]).unwrap();
    assert_no_alloc("humanoid, QP failed", |_| {
        let out = ctrl.compute(&hq, &hv).unwrap();
        assert_eq!(
            out.report.status,
            Status::Safe(SafeReason::QpFailed(QpStatus::MaxIterations))
        );
    });
}
