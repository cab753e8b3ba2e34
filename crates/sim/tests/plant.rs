//! The whole-robot plant on its own: standing still under gravity-holding commands, the floor
//! carries the robot's weight; pushed, it rolls on its wheels without slipping sideways.

use std::path::Path;

use gid_sim::plant::{Interaction, PlantSettings, Profile, Push, RobotPlant};
use nalgebra::Vector3;

fn robot_file() -> gid_robot::RobotFile {
    gid_robot::RobotFile::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.toml"),
    )
    .unwrap()
}

fn hold_commands(p: &RobotPlant) -> Vec<f64> {
    p.drive_torques().collect()
}

#[test]
fn standing_robot_rests_on_its_wheels_and_casters() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    let mass: f64 = p.model().inertias.iter().map(|i| i.mass).sum();
    // Hold the preload: the spring torques that balance gravity at the start.
    let steps = (0.5 / p.dt()) as usize;
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        p.step();
    }
    eprintln!("{steps} steps in {:?}", t0.elapsed());
    let normal: f64 = p.contact_forces().iter().map(|f| f.x).sum();
    // Newton on the whole robot: Σ F_n = M (g + c̈_z). Started at the preload's equilibrium it
    // stays at rest (measured 7e-8 of the weight): 1e-4 of it (c̈_z ~ 1 mm/s²) leaves margin,
    // and any weight the floor does not carry (a body's mass missed, a caster's force not
    // counted) is far more.
    assert!(
        (normal - mass * 9.81).abs() < 1e-4 * mass * 9.81,
        "floor carries {normal} N of {} N",
        mass * 9.81
    );
    let q = p.q().to_vec();
    // The wheels' contacts are hard (velocity level, the gap corrected over a step): the axle
    // stays at R = 0.07 m to the contact QP's regularization (measured 3e-9 m); 1 µm. A wheel
    // sinking into the floor, or one lifted by the casters' springs, is off by far more.
    assert!((q[2] - 0.07).abs() < 1e-6, "base height {}", q[2]);
    // Nothing pushes it: the base creeps only while the drives' springs and the casters'
    // suspension settle from the start (measured 13 µm along x, 1e-20 m along y, the robot
    // being mirror-symmetric); 0.1 mm leaves margin, 1 mm would let a 2 mm/s creep pass.
    assert!(
        q[0].abs() < 1e-4 && q[1].abs() < 1e-4,
        "base drifted to {:?}",
        &q[..2]
    );
    assert_eq!(p.contact_failures(), 0);
    let _ = hold_commands(&p);
}

/// The travel at time `t_end` of the robot rolled as one rigid body by a forward push
/// `force · profile(t)`: its mass `M` plus the spin inertia of both wheels and their rotors
/// reflected to the axle, `2 (I_w + N² J_m) / R²`, against both wheel drives' Coulomb and
/// viscous friction, `2 τ_c / R` and `2 ν / R² · ẋ` (robots/mobile21.toml), integrated here.
fn predicted_travel(p: &RobotPlant, profile: &Profile, force: f64, t_end: f64) -> f64 {
    let rf = robot_file();
    let w = rf.wheels().unwrap();
    let m = p.model();
    let mass: f64 = m.inertias.iter().map(|i| i.mass).sum();
    let wheel = rf.actuator_of(&w.left_joint).unwrap();
    let r = w.radius;
    let spin: f64 = [&w.left_joint, &w.right_joint]
        .iter()
        .map(|n| {
            let j = m.joint_id(n).unwrap();
            // Inertia about the axle (y, through the wheel's centre of mass).
            m.inertias[j].rot[(1, 1)] + wheel.gear_ratio.powi(2) * wheel.rotor_inertia
        })
        .sum();
    let m_eff = mass + spin / (r * r);
    let coulomb = 2.0 * wheel.coulomb_friction / r;
    let viscous = 2.0 * wheel.viscous_friction / (r * r);
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let h = 1e-5;
    for k in 0..(t_end / h).round() as usize {
        let f = force * profile.at(k as f64 * h);
        let a = if v == 0.0 && f.abs() <= coulomb {
            0.0
        } else {
            let s = if v != 0.0 { v.signum() } else { f.signum() };
            (f - s * coulomb - viscous * v) / m_eff
        };
        let v1 = v + h * a;
        // Coulomb friction stops the robot rather than reversing it.
        let v1 = if v != 0.0 && v1 * v < 0.0 { 0.0 } else { v1 };
        x += 0.5 * (v + v1) * h;
        v = v1;
    }
    x
}

#[test]
fn a_push_rolls_the_base_forward_without_sideslip() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    // The base rolls as predicted from its mass, its wheels' inertia and friction.
    let profile = Profile {
        start: 0.05,
        duration: 0.5,
        ramp: 0.05,
    };
    p.add_interaction(&Interaction {
        link: "base_link".into(),
        point: Vector3::new(0.15, 0.0, 0.05),
        push: Push::Wrench {
            force: Vector3::new(30.0, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile,
    })
    .unwrap();
    // The body's joints held at their start by a stiff joint-space PD on the true state (left
    // alone, the upper body is an inverted pendulum on a free waist and falls backward under
    // the push), the wheels free: the robot rolls as one body.
    let m = p.model().clone();
    let mut data = gid_rbd::Data::new(&m);
    let hold = gid_rbd::gravity(&m, &mut data, p.q()).clone();
    let drives: Vec<(usize, usize, bool)> = p
        .drive_names()
        .iter()
        .map(|n| {
            let j = &m.joints[m.joint_id(n).unwrap()];
            (j.q_index, j.v_index, n.contains("wheel"))
        })
        .collect();
    let q0 = p.q().to_vec();
    let steps = (0.8 / p.dt()) as usize;
    let mut commands = vec![0.0; drives.len()];
    for _ in 0..steps {
        for (c, &(iq, iv, wheel)) in commands.iter_mut().zip(&drives) {
            *c = if wheel {
                0.0
            } else {
                hold[iv] + 300.0 * (q0[iq] - p.q()[iq]) - 10.0 * p.v()[iv]
            };
        }
        p.set_commands(&commands);
        p.step();
    }
    let q = p.q();
    let x_pred = predicted_travel(&p, &profile, 30.0, 0.8);
    let lean = drives
        .iter()
        .filter(|d| !d.2)
        .map(|&(iq, _, _)| (q[iq] - q0[iq]).abs())
        .fold(0.0, f64::max);
    // The rigid model leaves out the casters' sprung contacts, the drives' spring twist and the
    // body's lean under the PD (1.4 mrad): 1.2 % seen, 3 % allowed. Without the wheel drives'
    // friction the prediction would be 20 % longer, so the friction the plant has is seen.
    // The lean: the push's reaction on the body's PD of 300 N m/rad, measured 1.4 mrad; 5 mrad
    // bounds it, the lean the 3 % above allows for.
    assert!(lean < 5e-3, "the body leaned by {lean} rad");
    assert!(
        (q[0] - x_pred).abs() < 0.03 * x_pred,
        "the push moved the base to x = {}, the rigid robot on its wheels goes {x_pred}",
        q[0]
    );
    // The robot is mirror-symmetric about its x-z plane and pushed in that plane: y is
    // round-off (measured 1e-18 m); 1 µm. A wheel slipping sideways moves it by millimetres.
    assert!(q[1].abs() < 1e-6, "no sideslip: y = {}", q[1]);
    assert_eq!(p.contact_failures(), 0);
}

#[test]
fn wheel_encoders_agree_with_the_rolling_base() {
    // Rolling without slipping: the wheel contact points stay at rest, so the base's forward
    // speed is R times the mean wheel speed, and odometry integrated from the wheel encoders
    // follows the true path (up to the counts and the drives' spring twist).
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    p.add_interaction(&Interaction {
        link: "base_link".into(),
        point: Vector3::new(0.15, 0.0, 0.05),
        push: Push::Wrench {
            force: Vector3::new(40.0, 0.0, 0.0),
            torque: Vector3::new(0.0, 0.0, 2.0),
        },
        profile: Profile {
            start: 0.05,
            duration: 1.0,
            ramp: 0.05,
        },
    })
    .unwrap();
    let names = p
        .drive_names()
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>();
    let il = names.iter().position(|n| n == "l_wheel_joint").unwrap();
    let ir = names.iter().position(|n| n == "r_wheel_joint").unwrap();
    let jl = p.model().joint_id("l_wheel_joint").unwrap();
    let jr = p.model().joint_id("r_wheel_joint").unwrap();
    let (vl, vr) = (p.model().joints[jl].v_index, p.model().joints[jr].v_index);
    let per_count = std::f64::consts::TAU / (8000.0 * 10.0);
    let (r, w) = (0.07, 0.12);
    let mut prev = (
        p.sensors().encoder_counts[il],
        p.sensors().encoder_counts[ir],
    );
    let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
    let mut worst: f64 = 0.0;
    for _ in 0..(1.5 / p.dt()) as usize {
        p.step();
        let v = p.v();
        // The wheels turn with the base's pitch rate too (v[1], body frame).
        worst = worst.max((v[3] - r * (v[vl] + v[vr] + 2.0 * v[1]) / 2.0).abs());
        let c = (
            p.sensors().encoder_counts[il],
            p.sensors().encoder_counts[ir],
        );
        let (dl, dr) = (
            (c.0 - prev.0) as f64 * per_count,
            (c.1 - prev.1) as f64 * per_count,
        );
        prev = c;
        let (ds, dth) = (r * (dl + dr) / 2.0, r * (dr - dl) / (2.0 * w));
        x += ds * (th + 0.5 * dth).cos();
        y += ds * (th + 0.5 * dth).sin();
        th += dth;
    }
    // The contact QP's regularization εI leaves each contact point a residual speed of order
    // ε λ (measured 1.4e-6 m/s): 1e-5 m/s, against speeds of 1 m/s.
    assert!(
        worst < 1e-5,
        "contact points slip: forward speed differs from R·ω by {worst} m/s"
    );
    let q = p.q();
    let yaw = 2.0 * q[5].atan2(q[6]);
    let err = ((q[0] - x).powi(2) + (q[1] - y).powi(2)).sqrt();
    // 40 N for 1 s on ~20 kg: about 1 m (measured 1.1 m); half of it is a push that moved it.
    assert!(q[0] > 0.5, "the push moves the robot: x = {}", q[0]);
    // Odometry's errors: a count (5.5 µm at the rim; positions telescope, counts do not add
    // up), the yaw's error below times the 1.1 m path (~4e-5 m), the base's pitch on its
    // caster springs, which turns the wheels against the base (R × 0.5 mrad, 4e-5 m), and the
    // contacts' residual slip (~2 µm): measured 0.12 mm, 0.5 mm allowed.
    assert!(
        err < 5e-4,
        "odometry ({x}, {y}) vs true ({}, {})",
        q[0],
        q[1]
    );
    // The yaw is R (n_r − n_l) per_count / 2W of the total counts: a count on each wheel is
    // 2 × 5.5 µm / 0.24 m = 4.6e-5 rad, the slip above adds ~1e-5 (measured 3.2e-5): 1e-4.
    assert!((yaw - th).abs() < 1e-4, "odometry yaw {th} vs true {yaw}");
}

#[test]
fn the_wrist_force_sensor_reads_the_hand_weight_and_a_pull() {
    // Standing still, the wrist passes the weight of the hand and finger; pulled at the palm with
    // 15 N, it passes the pull as well: statics of the subtree beyond the wrist.
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    let hand = p.model().frame_id("r_hand").unwrap();
    let body = p.model().frames[hand].body;
    let mass: f64 = (body..p.model().nbodies())
        .filter(|&b| p.model().is_ancestor(body, b))
        .map(|b| p.model().inertias[b].mass)
        .sum();
    for _ in 0..2000 {
        p.step();
    }
    let pose = p.frame_pose(hand);
    let w = pose.rot * p.force_sensor(hand).lin;
    // Statics of the 0.365 kg subtree at rest: m (g + a), with the residual accelerations of
    // the robot standing still (see above; measured 1.5e-10 of the weight, 8e-7 N sideways).
    // 1e-4 of the weight, and 1e-4 N sideways (a ~ 3e-4 m/s²), leave margin.
    assert!(
        (w.z - mass * 9.81).abs() < 1e-4 * mass * 9.81,
        "wrist carries {w:?} for {mass} kg"
    );
    assert!(w.x.abs() < 1e-4 && w.y.abs() < 1e-4, "{w:?}");
    p.add_interaction(&Interaction {
        link: "r_palm".into(),
        point: Vector3::zeros(),
        push: Push::Wrench {
            force: Vector3::new(15.0, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: p.time(),
            duration: 10.0,
            ramp: 0.001,
        },
    })
    .unwrap();
    for _ in 0..20 {
        p.step();
    }
    let pose = p.frame_pose(hand);
    let w2 = pose.rot * p.force_sensor(hand).lin;
    // The hand accelerates with the arm, so the wrist passes the pull less the hand's own
    // inertial force: most of it, against the pull's direction. 15 (1 − m / Λ) with the
    // palm's operational mass Λ (measured 11.1 N: Λ ≈ 1.4 kg); half the pull is Λ = 2 m =
    // 0.73 kg. Never more than the pull (world x: the weight has no part in it), which would
    // take the subtree's centre of mass accelerating against it; 0.1 N for the hand's swing.
    assert!(
        w2.x < -0.5 * 15.0 && w2.x > -15.0 - 0.1,
        "the wrist resists the pull: {w2:?}"
    );
}

/// A state that has left physics counts as diverged while it is still finite: a 1 MN shove
/// throws the base far beyond any speed a robot reaches, long before anything overflows.
#[test]
fn an_absurd_speed_counts_as_diverged_before_anything_overflows() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    assert!(!p.has_diverged());
    p.add_interaction(&Interaction {
        link: "base_link".into(),
        point: Vector3::new(0.0, 0.0, 0.3),
        push: Push::Wrench {
            force: Vector3::new(1e6, 0.0, 0.0),
            torque: Vector3::zeros(),
        },
        profile: Profile {
            start: 0.0,
            duration: 0.1,
            ramp: 0.0,
        },
    })
    .unwrap();
    let mut diverged_at = None;
    for k in 0..40 {
        p.step();
        if p.has_diverged() {
            diverged_at = Some(k);
            break;
        }
    }
    assert!(diverged_at.is_some(), "10 ms of a 1 MN push is not flagged");
    assert!(p.is_finite(), "flagged only once it overflowed");
}

/// The gear springs act on their links implicitly, so the step is stable for them at any step
/// size: at 1 ms, four times the default, the robot still stands still, though the light yaw
/// links of the arms on their 1500 N·m/rad springs have `h² k / m` up to 10 (the explicit bound
/// is 4) and the gripper's gear damping `h c / m` is beyond its explicit bound of 2.
#[test]
fn light_links_on_stiff_gear_springs_stay_still_at_a_long_step() {
    let settings = PlantSettings {
        dt: 1e-3,
        ..PlantSettings::default()
    };
    let mut p = RobotPlant::new(&robot_file(), settings, &[]).unwrap();
    let hold = hold_commands(&p);
    for _ in 0..1000 {
        p.set_commands(&hold);
        p.step();
        assert!(!p.has_diverged(), "diverged at t = {}", p.time());
    }
    let ke = p.kinetic_energy();
    // Held at its equilibrium the robot stays at rest to round-off (measured 1e-19 J); an
    // unstable mode grows by orders of magnitude a step. 1e-9 J is ~10 µm/s on 20 kg.
    assert!(ke < 1e-9, "kinetic energy after 1 s standing: {ke} J");
}

/// A spring toward a moving target (a person walking off with the robot in tow): once the
/// transient is over the base rolls at the target's speed, and the spring's force is what the
/// plant reports applying, `k (p̄ − p) + c (v̄ − ṗ)`, with a lag that holds the rolling friction.
#[test]
fn a_spring_toward_a_moving_target_tows_the_base_at_its_speed() {
    let mut p = RobotPlant::new(&robot_file(), PlantSettings::default(), &[]).unwrap();
    let (k, c, speed) = (400.0, 60.0, 0.1);
    let point = Vector3::new(0.0, 0.0, 0.05);
    p.add_interaction(&Interaction {
        link: "base_link".into(),
        point,
        push: Push::Spring {
            offset: Vector3::zeros(),
            velocity: Vector3::new(speed, 0.0, 0.0),
            stiffness: k,
            damping: c,
        },
        profile: Profile {
            start: 0.1,
            duration: 10.0,
            ramp: 0.0,
        },
    })
    .unwrap();
    let hold = hold_commands(&p);
    let base = p.model().frame_id("base_link").unwrap();
    let x0 = p.frame_pose(base).act_point(&point);
    let dt = p.dt();
    let steps = (4.0 / dt) as usize;
    let mut x_prev = 0.0;
    for n in 0..steps {
        p.set_commands(&hold);
        p.step();
        if n == 10 {
            assert_eq!(
                p.interaction_wrench(0).unwrap().0.norm(),
                0.0,
                "before the start"
            );
        }
        if n + 2 == steps {
            x_prev = p.q()[0];
        }
    }
    let vx = (p.q()[0] - x_prev) / dt;
    // The tow's transient: k = 400 N/m, c = 60 N s/m on ~20 kg, ζ = 0.34 at ω = 4.5 /s,
    // decays by e^{−ζωt} = 3e-3 in the 3.9 s after the start (measured 0.34 %): 1 %.
    assert!(
        (vx - speed).abs() < 0.01 * speed,
        "the base rolls at {vx} m/s behind a target at {speed} m/s"
    );
    // The force the plant applied in its last step, from the target's position then.
    let t = p.time() - dt;
    let target = x0.x + speed * (t - 0.1);
    let here = p.frame_pose(base).act_point(&point);
    let (f, m) = p.interaction_wrench(0).unwrap();
    let lag = target - here.x;
    assert!(lag > 0.0 && f.x > 0.0, "lag {lag} m, force {f:?}");
    // f = k · lag + c (v̄ − ẋ): the damping term is 60 N s/m times the speed error the check
    // above allows, 1 mm/s, 0.06 N (measured 0.018 N); 0.1 N with the point's pitch motion.
    assert!(
        (f.x - k * lag).abs() < 0.1,
        "force {} N against k · lag = {} N",
        f.x,
        k * lag
    );
    assert_eq!(m, Vector3::zeros());
    assert!(p
        .add_interaction(&Interaction {
            link: "base_link".into(),
            point,
            push: Push::Spring {
                offset: Vector3::zeros(),
                velocity: Vector3::zeros(),
                stiffness: -1.0,
                damping: 0.0,
            },
            profile: Profile {
                start: 0.0,
                duration: 1.0,
                ramp: 0.1,
            },
        })
        .unwrap_err()
        .to_string()
        .contains("stiffness"));
}
