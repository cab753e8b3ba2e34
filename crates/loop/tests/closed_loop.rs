//! The closed-loop library on its own: each interaction kind acts on the plant, the controller
//! gets sensors only, and two runs of the same loop are bit-identical.

mod common;

use common::{panda_controller, panda_robot, root};
use gid_control::spec::ControllerSpec;
use gid_loop::{ClosedLoop, FrictionObserverSettings, LoopSettings};
use gid_robot::RobotFile;
use gid_sim::plant::{Interaction, Profile, Push};
use nalgebra::Vector3;

/// The shared Panda in closed loop.
fn panda_loop() -> ClosedLoop {
    let robot = panda_robot();
    let (ctrl, q0) = panda_controller(&robot);
    ClosedLoop::new(&robot, ctrl, &q0, LoopSettings::default()).unwrap()
}

fn hand(lp: &mut ClosedLoop) -> Vector3<f64> {
    let f = lp.plant().model().frame_id("panda_hand").unwrap();
    lp.plant().frame_pose(f).trans
}

fn run_for(lp: &mut ClosedLoop, seconds: f64) {
    let n = (seconds / lp.board_dt()).round() as usize;
    for _ in 0..n {
        lp.tick();
    }
}

#[test]
fn with_nothing_acting_the_held_hand_stays_put() {
    let mut lp = panda_loop();
    let h0 = hand(&mut lp);
    run_for(&mut lp, 1.0);
    // The IJUs cancel the drives' friction and the controller compensates gravity with its own
    // model (equal to the plant's here). What is left is the gear springs: the encoders sit on
    // the motors, so the links sag by τ/k behind them unseen (joint 4 holds ~22 N m on
    // 1e4 N m/rad, 2.2 mrad, about 1 mm at the hand 0.5 m out; joint 2 ~4 N m, 0.4 mrad;
    // measured 1.3 mm), downward and under 3 mm; the rest (encoder resolution 7.9 µrad a
    // count, sensor noise) is well under that.
    let d = hand(&mut lp) - h0;
    assert!(
        d.norm() < 3e-3 && d.z < 0.0 && d.z.abs() > d.x.abs().max(d.y.abs()),
        "{d:?}"
    );
}

#[test]
fn a_wrench_on_the_hand_moves_it_along_the_force_and_is_reported_applied() {
    let mut lp = panda_loop();
    let h0 = hand(&mut lp);
    let push = Interaction {
        link: "panda_hand".into(),
        point: Vector3::zeros(),
        push: Push::Wrench {
            force: Vector3::new(20.0, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: 0.1,
            duration: 1.5,
            ramp: 0.1,
        },
    };
    lp.add_interaction("push", &push).unwrap();
    assert!(
        lp.add_interaction("push", &push).is_err(),
        "names are unique"
    );
    run_for(&mut lp, 1.0);
    let (f, _) = lp.interaction_wrench("push").unwrap();
    assert_eq!(f, Vector3::new(20.0, 0.0, 0.0));
    let d = hand(&mut lp) - h0;
    // Static deflection F / (Λ k) with Λ ≈ 4.5 kg, k = 150: about 3 cm (measured 2.8 cm), to
    // within a third either way for Λ's estimate and the gear springs' mm; along the force
    // mostly (the hand's operational inertia is not isotropic, hence the loose side bound).
    assert!(
        d.x > 0.02 && d.x < 0.04 && d.x > 3.0 * d.y.abs() && d.x > 3.0 * d.z.abs(),
        "{d:?}"
    );
    // Removed, it no longer acts; the hand comes back.
    assert!(lp.remove_interaction("push"));
    assert!(!lp.remove_interaction("push"));
    assert!(lp.interaction_wrench("push").is_none());
    run_for(&mut lp, 3.0);
    // Back where the hand stood with nothing acting: the gear springs' sag (under 3 mm, as in
    // the test above) plus what is left of the return, the hand's critically damped
    // ω = √150 = 12 /s leaving e^{-37} of the 3 cm: 3 mm.
    assert!((hand(&mut lp) - h0).norm() < 3e-3);
}

#[test]
fn a_spring_drags_the_hand_toward_its_target() {
    let mut lp = panda_loop();
    let h0 = hand(&mut lp);
    lp.add_interaction(
        "drag",
        &Interaction {
            link: "panda_hand".into(),
            point: Vector3::zeros(),
            push: Push::Spring {
                offset: Vector3::new(0.0, 0.1, 0.0),
                velocity: Vector3::zeros(),
                stiffness: 200.0,
                damping: 10.0,
            },
            profile: Profile {
                start: 0.05,
                duration: 5.0,
                ramp: 0.1,
            },
        },
    )
    .unwrap();
    run_for(&mut lp, 2.0);
    let d = hand(&mut lp) - h0;
    // Two springs in series toward +y: the person's 200 N/m and the hand's Λk ≈ 700 N/m, so
    // the hand settles about 0.1 × 200 / 900 ≈ 2 cm toward the target (measured 3.0 cm: Λ_y is
    // lower than Λ_x); 1.5 cm to 5 cm is the same series spring with Λ k from 1100 N/m down to
    // 200 N/m, and 10 cm would be past the target.
    assert!(d.y > 0.015 && d.y < 0.05, "{d:?}");
    let (f, _) = lp.interaction_wrench("drag").unwrap();
    // The reported force is the person's spring on the hand's offset: what differs is its
    // damping, 10 N s/m times the hand's speed 2 s in (settled: well under 5 mm/s; measured
    // 2e-4 N in all), and a tick's motion: 0.05 N.
    assert!(
        f.y > 0.0 && (f.y - 200.0 * (0.1 - d.y)).abs() < 0.05,
        "{f:?} {d:?}"
    );
}

#[test]
fn the_controller_sees_the_encoders_not_the_plant() {
    let mut lp = panda_loop();
    run_for(&mut lp, 0.3);
    let est = lp.estimated_q().to_vec();
    let truth = lp.plant().q().to_vec();
    // The estimate is the encoder counts times the angle per count: it differs from the
    // true link angle (behind the gear's spring) and is a whole number of counts.
    let robot = panda_robot();
    let class = robot.actuator_of("panda_joint2").unwrap();
    let per_count = std::f64::consts::TAU / (class.encoder_counts as f64 * class.gear_ratio);
    let counts = est[1] / per_count;
    // ~1e5 counts: the product and quotient round to ~1e-11 of a count; 1e-9 leaves margin.
    assert!((counts - counts.round()).abs() < 1e-9, "{counts}");
    assert_ne!(est[1], truth[1]);
    // The gear spring's twist τ/k, at most the rated 87 N m over 1e4 N m/rad = 8.7 mrad in any
    // posture (here ~4 N m, 0.4 mrad), plus a count (7.9 µrad): 1e-2.
    assert!((est[1] - truth[1]).abs() < 1e-2);
    // The counts read are the sensors': one product's rounding on 0.8 rad.
    let c = lp.sensors().encoder_counts[1] as f64;
    assert!((c * per_count - est[1]).abs() < 1e-12);
}

#[test]
fn two_runs_of_the_same_loop_are_bit_identical() {
    let trace = || {
        let mut lp = panda_loop();
        lp.add_interaction(
            "push",
            &Interaction {
                link: "panda_link4".into(),
                point: Vector3::zeros(),
                push: Push::Wrench {
                    force: Vector3::new(0.0, 20.0, 0.0),
                    torque: Vector3::zeros(),
                },
                profile: Profile {
                    start: 0.1,
                    duration: 0.5,
                    ramp: 0.1,
                },
            },
        )
        .unwrap();
        run_for(&mut lp, 0.8);
        (lp.plant().q().to_vec(), lp.gid_torques().to_vec())
    };
    assert_eq!(trace(), trace());
}

/// The two-armed robot with a weak posture on its body's joints, held where it starts.
fn mobile21_with_a_weak_posture() -> (RobotFile, gid_control::Controller, Vec<f64>) {
    let robot = RobotFile::load(root().join("robots/mobile21.toml")).unwrap();
    let spec = ControllerSpec::from_toml_str(
        r#"
        [[task]]
        name = "posture"
        space = "joints"
        joints = "body"
        objective = "impedance"
        stiffness = 5.0
        damping = 4.5
        "#,
        "<test>",
    )
    .unwrap();
    let mut ctrl = spec
        .build_for_robot(&robot.controller_model().unwrap())
        .unwrap();
    let q0 = gid_rbd::neutral(ctrl.model());
    ctrl.set_targets_from_state(&q0).unwrap();
    (robot, ctrl, q0)
}

#[test]
fn a_wheeled_robot_gets_odometry_that_follows_its_base() {
    let (robot, ctrl, q0) = mobile21_with_a_weak_posture();
    let settings = LoopSettings {
        friction_compensation: 0.7,
        ..LoopSettings::default()
    };
    let mut lp = ClosedLoop::new(&robot, ctrl, &q0, settings).unwrap();
    // The controller's world is the floor plane at the axle height.
    assert_eq!(lp.controller_to_world().trans.z, 0.07);
    lp.add_interaction(
        "push",
        &Interaction {
            link: "base_link".into(),
            point: Vector3::new(0.2, 0.0, 0.05),
            push: Push::Wrench {
                force: Vector3::new(40.0, 0.0, 0.0),
                torque: Vector3::zeros(),
            },
            profile: Profile {
                start: 0.1,
                duration: 1.0,
                ramp: 0.1,
            },
        },
    )
    .unwrap();
    run_for(&mut lp, 1.5);
    let q = lp.plant().q().to_vec();
    let e = lp.estimated_q().to_vec();
    // The push's 36 N s (40 N, trapezoid 0.1 s to 1.1 s) on the 19.2 kg robot would carry a
    // free point mass 1.69 m by 1.5 s; the wheels' spin inertia (~0.8 kg at the rim) and the
    // drives' friction left uncompensated (30 % of 0.1 N m, ~1 N at the rims) take a few per
    // cent (measured 1.58 m). Between 1.4 m and 1.7 m: a base braked or pushed by the
    // controller would not be.
    assert!(q[0] > 1.4 && q[0] < 1.7, "the base moved: {}", q[0]);
    // Rolling without slipping: odometry within 2 mm of the truth after 1.6 m of travel. The
    // gear springs twist by τ/k ≤ 5 N m / 2000 N m/rad, 0.18 mm at the rim, a count is
    // 5.5 µm; measured 0.4 mm along x: 2 mm, ~1e-3 of the travel.
    assert!(
        (q[0] - e[0]).abs() < 2e-3 && (q[1] - e[1]).abs() < 2e-3,
        "{e:?} vs {q:?}"
    );
}

/// The friction observer's settings are checked against the robot: each error names what is
/// wrong (no joint, an unknown joint, a joint that is not a drive of its own, an IJU, a name
/// given twice, an unknown frame, a frame without enough torque-sensed joints on its chain, a
/// bandwidth that is not positive or past the control rate's Nyquist frequency, a limit that
/// is negative or not a number, hands without the IJUs' observers).
#[test]
fn friction_observer_settings_are_checked_against_the_robot() {
    let build_with = |fo: FrictionObserverSettings, observer: bool| {
        let (robot, ctrl, q0) = mobile21_with_a_weak_posture();
        let settings = LoopSettings {
            friction_observer: Some(fo),
            observer,
            ..LoopSettings::default()
        };
        ClosedLoop::new(&robot, ctrl, &q0, settings).map(|_| ())
    };
    let build = |fo: FrictionObserverSettings| build_with(fo, true);
    let good = FrictionObserverSettings {
        joints: vec!["waist_pitch".into()],
        hands: vec!["l_palm".into(), "r_palm".into()],
        bandwidth: 40.0,
        limit: 2.0,
    };
    build(good.clone()).unwrap();
    let with = |f: &dyn Fn(&mut FrictionObserverSettings)| {
        let mut fo = good.clone();
        f(&mut fo);
        fo
    };
    let cases = [
        (with(&|f| f.joints.clear()), "names no joints"),
        (
            with(&|f| f.joints = vec!["root_joint".into()]),
            "'root_joint' is not a 1-DOF joint",
        ),
        (
            with(&|f| f.joints.push("waist_pitch".into())),
            "joint 'waist_pitch' is named twice",
        ),
        (
            with(&|f| f.hands.push("l_palm".into())),
            "frame 'l_palm' is named twice",
        ),
        (
            with(&|f| f.hands = vec!["l_hand_link".into()]),
            "no frame 'l_hand_link'",
        ),
        (with(&|f| f.bandwidth = 0.0), "bandwidth 0 rad/s"),
        (with(&|f| f.bandwidth = f64::NAN), "bandwidth NaN rad/s"),
        (with(&|f| f.limit = f64::NAN), "limit NaN N m"),
        (
            FrictionObserverSettings {
                joints: vec!["hip".into()],
                ..good.clone()
            },
            "no joint 'hip'",
        ),
        (
            FrictionObserverSettings {
                joints: vec!["r_elbow_pitch".into()],
                ..good.clone()
            },
            "'r_elbow_pitch' is an IJU",
        ),
        (
            FrictionObserverSettings {
                hands: vec!["head".into()],
                ..good.clone()
            },
            "frame 'head' has 2 joints with torque sensors",
        ),
        (
            FrictionObserverSettings {
                bandwidth: 5000.0,
                ..good.clone()
            },
            "Nyquist",
        ),
        (
            FrictionObserverSettings {
                limit: -1.0,
                ..good.clone()
            },
            "limit -1 N m",
        ),
    ];
    for (fo, want) in cases {
        let err = build(fo).unwrap_err().to_string();
        assert!(
            err.contains("friction_observer") && err.contains(want),
            "{err} (want '{want}')"
        );
    }
    let err = build_with(good.clone(), false).unwrap_err().to_string();
    assert!(err.contains("hands need the IJUs' observers"), "{err}");
    build_with(
        FrictionObserverSettings {
            hands: Vec::new(),
            ..good
        },
        false,
    )
    .unwrap();
}
