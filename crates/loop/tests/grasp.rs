//! The grasp supervisor on its own (no plant): two free-floating pads on a box's ±y faces.
//! Analytic checks of the object's GID (paper III-C): the pads' wrenches balance the box's
//! weight and the target's commanded acceleration (and the impedance's pull toward it), each
//! inside its friction cone and squeeze limits; a grasp the friction cannot hold is aborted
//! with no force and never lifts the box.

use gid_control::grasp::ObjectSpec;
use gid_control::{Controller, ControllerBuilder, Objective, Space, Task};
use gid_loop::trajectory::Segment;
use gid_loop::{GraspHand, GraspLimits, GraspSettings, GraspState, GraspSupervisor};
use gid_rbd::{Inertia, JointKind, ModelBuilder, Se3};
use nalgebra::Vector3;

const HALF_Y: f64 = 0.15;
const G: f64 = 9.81;

/// Two pad bodies on free joints, a pose task on each (about its origin: the pad's centre).
fn controller() -> Controller {
    let mut mb = ModelBuilder::new("pads", "world");
    for name in ["l_pad", "r_pad"] {
        mb.add_body(
            0,
            &format!("{name}_joint"),
            JointKind::Free,
            Se3::identity(),
            name,
            Inertia::solid_box(0.1, [0.02, 0.02, 0.02]),
        )
        .unwrap();
    }
    let mut b = ControllerBuilder::new(mb.build().unwrap());
    for name in ["l_pad", "r_pad"] {
        b.add_task(Task::new(name, Space::pose(name)).objective(Objective::impedance(100.0, 20.0)));
    }
    b.build().unwrap()
}

/// The pads on the box's faces, lifted by `z`.
fn q_at(z: f64) -> Vec<f64> {
    let mut q = Vec::new();
    for y in [HALF_Y, -HALF_Y] {
        q.extend([0.0, y, z, 0.0, 0.0, 0.0, 1.0]);
    }
    q
}

fn settings(mass: f64) -> GraspSettings {
    GraspSettings {
        object: ObjectSpec::uniform_box(mass, [0.16, 0.3, 0.14]),
        pose: Se3::identity(),
        pad_half_side: 0.02,
        limits: GraspLimits {
            friction: 0.5,
            friction_margin: 0.8,
            torsional_friction: 0.005,
            min_normal_force: 2.0,
            max_normal_force: 18.0,
            stiffness: 50.0,
            damping: 14.1,
            squeeze: 1.0,
            release_distance: 0.03,
            release_time: 1.5,
        },
    }
}

fn supervisor(ctrl: &mut Controller, mass: f64) -> GraspSupervisor {
    let hand = |name: &str, normal: f64| GraspHand {
        task: ctrl.task(name).unwrap(),
        link: name.into(),
        centre: Vector3::zeros(),
        normal: Vector3::new(0.0, normal, 0.0),
    };
    let hands = [hand("l_pad", -1.0), hand("r_pad", 1.0)];
    GraspSupervisor::new(ctrl, &q_at(0.0), &hands, settings(mass)).unwrap()
}

#[test]
fn pad_wrenches_balance_weight_and_commanded_acceleration_inside_the_cones() {
    let mass = 0.3;
    let mut ctrl = controller();
    let mut sup = supervisor(&mut ctrl, mass);
    let v0 = vec![0.0; 12];
    sup.close();
    sup.update(&mut ctrl, &q_at(0.0), &v0, 0.0);
    assert_eq!(sup.state(), GraspState::Closed(0.0));
    // At rest and on target: the pads carry the weight only.
    let check = |sup: &GraspSupervisor, expected: Vector3<f64>| {
        let mut sum = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for k in 0..2 {
            let w = sup.object().object_wrench(k).unwrap();
            let at = Vector3::new(0.0, if k == 0 { HALF_Y } else { -HALF_Y }, 0.0);
            sum += w.lin;
            moment += w.ang + at.cross(&w.lin);
            // Inside the cone the GID was told (μ 0.5 × 0.8) and the squeeze limits: the QP holds
            // each row to 1e-10 of its norm (`QpSettings`' tolerance, forces O(10) N), so 1e-9 N.
            let n = Vector3::new(0.0, if k == 0 { -1.0 } else { 1.0 }, 0.0);
            let fn_ = w.lin.dot(&n);
            let ft = (w.lin - n * fn_).norm();
            assert!(
                (2.0 - 1e-9..=18.0 + 1e-9).contains(&fn_),
                "pad {k}: f_n = {fn_}"
            );
            assert!(ft <= 0.4 * fn_ + 1e-9, "pad {k}: f_t = {ft}, f_n = {fn_}");
        }
        // Newton's law on the 0.3 kg box: the QP's equality rows hold to round-off on forces
        // O(1..10) N (measured 1e-15 N); 1e-9 leaves margin.
        assert!((sum - expected).norm() < 1e-9, "{sum:?} vs {expected:?}");
        // Euler's law about the centre, lever arms 0.15 m: round-off, as above.
        assert!(moment.norm() < 1e-9, "moment about the centre {moment:?}");
    };
    check(&sup, Vector3::new(0.0, 0.0, mass * G));
    // Lift 10 cm in 2 s. A quarter in, the target accelerates up; with the pads (the estimate)
    // left where they were, the impedance pulls toward the target too:
    // Σ f = m (a + k e + d ė + g), e and ė of the target from the estimate.
    sup.move_object(Vector3::new(0.0, 0.0, 0.1), 2.0, 0.0);
    let t = 0.5;
    sup.update(&mut ctrl, &q_at(0.0), &v0, t);
    let seg = Segment {
        a: Se3::identity(),
        b: Se3::from_translation(Vector3::new(0.0, 0.0, 0.1)),
        t0: 0.0,
        duration: 2.0,
    };
    let (p, v, a) = seg.at(t);
    assert!(a[5] > 0.0);
    let fz = mass * (a[5] + 50.0 * p.trans.z + 14.1 * v[5] + G);
    check(&sup, Vector3::new(0.0, 0.0, fz));
    // On the target with its velocity: weight and m a alone.
    let mut vel = vec![0.0; 12];
    vel[5] = v[5]; // free joints' velocity: body twist [ω; v], body axes = world here
    vel[11] = v[5];
    sup.update(&mut ctrl, &q_at(p.trans.z), &vel, t);
    check(&sup, Vector3::new(0.0, 0.0, mass * (a[5] + G)));
    // The hands are told the same wrench, ramped in over the squeeze (half of it at 0.5 s).
    for k in 0..2 {
        let w = sup.object().object_wrench(k).unwrap();
        let n = Vector3::new(0.0, if k == 0 { -1.0 } else { 1.0 }, 0.0);
        let (cn, ct) = sup.commanded_force(k);
        // The ramp's factor times the same wrench: a product's rounding on O(1) N; 1e-9 allows
        // the squeeze's time arithmetic too.
        assert!((cn - 0.5 * w.lin.dot(&n)).abs() < 1e-9, "{cn}");
        assert!(
            (ct - 0.5 * (w.lin - n * w.lin.dot(&n)).norm()).abs() < 1e-9,
            "{ct}"
        );
    }
}

#[test]
fn a_box_the_friction_cannot_hold_is_let_go_and_never_lifted() {
    // 2 pads × μ 0.4 × 18 N hold 14.4 N: 1.47 kg at most.
    let mut ctrl = controller();
    let mut sup = supervisor(&mut ctrl, 1.6);
    let v0 = vec![0.0; 12];
    sup.close();
    sup.update(&mut ctrl, &q_at(0.0), &v0, 1.0);
    assert_eq!(sup.state(), GraspState::Aborted(1.0));
    assert!(sup.infeasible_cycles() >= 1);
    sup.move_object(Vector3::new(0.0, 0.0, 0.1), 2.0, 1.1);
    sup.update(&mut ctrl, &q_at(0.0), &v0, 3.5);
    assert_eq!(sup.target().trans, Vector3::zeros(), "never lifted");
    for k in 0..2 {
        assert_eq!(sup.commanded_force(k), (0.0, 0.0));
    }
    // The same box 1.4 kg light is held.
    let mut ctrl = controller();
    let mut sup = supervisor(&mut ctrl, 1.4);
    sup.close();
    sup.update(&mut ctrl, &q_at(0.0), &v0, 1.0);
    assert_eq!(sup.state(), GraspState::Closed(1.0));
}

#[test]
fn a_hand_task_off_the_pad_centre_is_refused_by_name() {
    let mut ctrl = controller();
    let hands = [GraspHand {
        task: ctrl.task("l_pad").unwrap(),
        link: "l_pad".into(),
        centre: Vector3::new(0.0, 0.01, 0.0),
        normal: -Vector3::y(),
    }];
    let e = GraspSupervisor::new(&mut ctrl, &q_at(0.0), &hands, settings(0.3))
        .unwrap_err()
        .to_string();
    assert!(e.contains("l_pad") && e.contains("offset"), "{e}");
    let mut bad = settings(0.3);
    bad.limits.friction_margin = 1.5;
    let e = GraspSupervisor::new(&mut ctrl, &q_at(0.0), &hands[..0], bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("grasp.friction_margin"), "{e}");
}
