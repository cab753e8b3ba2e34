//! The actuator plant obeys the physics it claims: momentum under a known torque, the current
//! loop's first-order rise, stiction and breakaway, the back-EMF speed limit, the spring's static
//! balance, the encoder's resolution and the sensor's statistics, deterministically.

use gid_sim::actuator::{
    Actuator, ActuatorError, ActuatorParams, Load, Rng, SensorFault, SingleJoint,
};

const DT: f64 = 250e-6;

fn frictionless() -> ActuatorParams {
    ActuatorParams {
        coulomb_friction: 0.0,
        static_friction: 0.0,
        viscous_friction: 0.0,
        sensor_noise: 0.0,
        sensor_bias: 0.0,
        sensor_resolution: 0.0,
        ..ActuatorParams::harmonic_drive_joint()
    }
}

#[test]
fn constant_torque_accelerates_rotor_and_link_together() {
    // No friction: after the current loop and the spring transients the whole chain accelerates
    // as one body, (J_m N² + I_l) q̈ = τ; the angle after time t (from the impulse) checks it.
    let p = frictionless();
    let load_inertia = 0.01;
    let mut bench = SingleJoint::new(
        p,
        Load::Free {
            inertia: load_inertia,
            viscosity: 0.0,
        },
        1,
    )
    .unwrap();
    let tau = 1.0;
    let steps = 400;
    for _ in 0..steps {
        bench.step(tau, DT);
    }
    let t = steps as f64 * DT;
    let total = p.reflected_inertia() + load_inertia;
    // Momentum: the impulse of the motor torque (lagging the command by 1/ω_c) over total inertia.
    let impulse = tau * (t - (1.0 - (-p.current_bandwidth * t).exp()) / p.current_bandwidth);
    let truth = bench.truth();
    let momentum = p.reflected_inertia() * truth.theta_d + load_inertia * truth.qd;
    // No friction, the spring internal: momentum is the impulse exactly (the current loop's
    // exponential is integrated exactly), up to 400 steps' round-off, ~1e-13 (measured 4e-15).
    assert!(
        (momentum - impulse).abs() < 1e-12 * impulse,
        "momentum {momentum}, impulse {impulse}"
    );
    let mean_v = momentum / total;
    // The link rings about the mean on the sensor spring: the rotor–link mode (ω = √(k / μ) =
    // 660 rad/s, μ = 6.9e-3 kg m², ζ = c / 2√(k μ) = 0.022) started by the torque step with a
    // deflection I_l a / k = 1e-4 rad, left at e^{−ζωt} = 0.23 after 0.1 s: the link's share
    // (0.69) of 1e-4 × 660 × 0.23 is 0.011 rad/s, 3.6e-3 of the 3.1 rad/s (measured 1.8e-4,
    // by its phase): 0.5 %.
    assert!(
        (truth.qd - mean_v).abs() < 0.005 * mean_v,
        "link {} vs {mean_v}",
        truth.qd
    );
}

#[test]
fn current_loop_is_first_order_with_its_bandwidth() {
    let p = frictionless();
    let mut bench = SingleJoint::new(p, Load::Locked, 1).unwrap();
    let tc = 1.0 / p.current_bandwidth;
    bench.step(1.0, tc);
    let reached = bench.actuator().current();
    // One step of the exact first-order solution, 1 − e^{−1}: round-off.
    assert!(
        (reached - (1.0 - (-1.0f64).exp())).abs() < 1e-12,
        "{reached}"
    );
}

#[test]
fn stiction_holds_below_breakaway_and_releases_above() {
    let p = ActuatorParams::harmonic_drive_joint();
    let load = Load::Free {
        inertia: 1e-4,
        viscosity: 0.0,
    };
    let breakaway = p.static_friction * p.gear_ratio;
    let mut held = SingleJoint::new(p, load, 1).unwrap();
    for _ in 0..400 {
        held.step(0.95 * breakaway, DT);
    }
    assert_eq!(held.truth().theta_d, 0.0);
    assert!(held.actuator().is_stuck());
    // The rotor is held, so the link (free, no external torque) stays at rest too: no torque
    // reaches it (measured exactly 0); 1e-9 rad would allow round-off.
    assert!(held.truth().q.abs() < 1e-9);

    let mut moving = SingleJoint::new(p, load, 1).unwrap();
    for _ in 0..400 {
        moving.step(1.05 * breakaway, DT);
    }
    assert!(moving.truth().theta_d > 0.0);
    assert!(!moving.actuator().is_stuck());
}

#[test]
fn coulomb_friction_decelerates_and_sticks() {
    // Spin up, then cut the torque: the rotor decelerates at about (F_c N)/(J + I_l) and stops
    // for good (no creeping through zero).
    let p = ActuatorParams::harmonic_drive_joint();
    let mut bench = SingleJoint::new(
        p,
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        1,
    )
    .unwrap();
    for _ in 0..400 {
        bench.step(1.0, DT);
    }
    let v0 = bench.truth().theta_d;
    assert!(v0 > 1.0);
    let mut stop_time = None;
    for k in 0..4000 {
        bench.step(0.0, DT);
        if bench.truth().theta_d == 0.0 && stop_time.is_none() {
            stop_time = Some(k as f64 * DT);
        }
    }
    let expected = v0 * (p.reflected_inertia() + 1e-4)
        / (p.coulomb_friction * p.gear_ratio
            + 0.5 * p.viscous_friction * p.gear_ratio.powi(2) * v0);
    let t = stop_time.expect("never stopped");
    // Viscous friction shortens it, approximated by its mean over the deceleration above: for
    // these numbers (B v₀ / C = 0.5) 1.3 % short of the exact J / B · ln(1 + B v₀ / C); the
    // stiction's capture near zero speed and the 250 µs step move it by less (measured
    // +0.35 %): 3 %.
    assert!(
        (t - expected).abs() < 0.03 * expected,
        "stopped after {t} s, expected about {expected}"
    );
    assert_eq!(bench.truth().theta_d, 0.0);
}

#[test]
fn back_emf_limits_speed_below_no_load_speed() {
    let p = frictionless();
    let mut bench = SingleJoint::new(
        p,
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        1,
    )
    .unwrap();
    for _ in 0..8000 {
        bench.step(p.joint_peak_torque(), DT);
    }
    let v = bench.truth().theta_d;
    let v0 = p.joint_no_load_speed();
    // Near v₀ the voltage-limited torque N τ_stall (1 − v / v₀) drives the speed to v₀ with
    // the time constant J v₀ / (N τ_stall) = 8.3 ms: 2 s is 240 of them, so the speed is v₀
    // to round-off (measured 4e-14); never above it.
    assert!((v / v0 - 1.0).abs() < 1e-9, "speed {v}, no-load {v0}");
}

#[test]
fn locked_output_spring_balances_motor_torque() {
    let p = frictionless();
    let mut bench = SingleJoint::new(p, Load::Locked, 1).unwrap();
    for _ in 0..20_000 {
        bench.step(0.2, DT);
    }
    let t = bench.truth();
    // Static balance k θ = τ_m (the sensor damping lets the resonance die out): the rotor on
    // the spring (ω = √(k / N² J_m) = 369 rad/s, ζ = 0.012) decays by e^{−ζωt} = 1.4e-10 in
    // 5 s, ~3e-11 N m of the 0.2 N m step (measured 6e-13): 1e-9 N m.
    assert!(
        (t.spring_torque - 0.2).abs() < 1e-9,
        "spring {}",
        t.spring_torque
    );
    // The same residual over k = 3000 N m/rad: 3e-13 rad; 1e-12.
    assert!((t.theta - 0.2 / p.sensor_stiffness).abs() < 1e-12);
    assert_eq!(bench.read().joint_torque, t.spring_torque.clamp(-5.0, 5.0));
}

#[test]
fn encoder_counts_motor_turns_at_its_resolution() {
    let p = ActuatorParams::harmonic_drive_joint();
    let mut bench = SingleJoint::new(
        p,
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        1,
    )
    .unwrap();
    for _ in 0..800 {
        bench.step(1.0, DT);
    }
    let theta = bench.truth().theta;
    let counts = bench.read().encoder_counts as f64;
    let per_rad = p.joint_counts_per_rev() / std::f64::consts::TAU;
    // The counts are the angle's floor: within one count below it, exactly.
    assert!(counts <= theta * per_rad && theta * per_rad < counts + 1.0);
}

#[test]
fn sensor_noise_has_its_bias_and_deviation_and_is_seeded() {
    let p = ActuatorParams::harmonic_drive_joint();
    let mut bench = SingleJoint::new(p, Load::Locked, 7).unwrap();
    let n = 20_000;
    let xs: Vec<f64> = (0..n).map(|_| bench.read().joint_torque).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    // Five standard errors of the mean, σ / √n (seeded: the draw is fixed; measured 2.3).
    assert!((mean - p.sensor_bias).abs() < 5.0 * p.sensor_noise / (n as f64).sqrt());
    // The ADC step adds step²/12 of variance.
    let expected = p.sensor_noise.powi(2) + p.sensor_resolution.powi(2) / 12.0;
    // The sample variance's relative standard error √(2 / (n − 1)) = 1 %: five of them
    // (measured 0.66 %).
    assert!(
        (var / expected - 1.0).abs() < 0.05,
        "variance {var}, expected {expected}"
    );
    let mut same = SingleJoint::new(p, Load::Locked, 7).unwrap();
    let mut other = SingleJoint::new(p, Load::Locked, 8).unwrap();
    let ys: Vec<f64> = (0..n).map(|_| same.read().joint_torque).collect();
    let zs: Vec<f64> = (0..100).map(|_| other.read().joint_torque).collect();
    assert_eq!(xs, ys);
    assert_ne!(&xs[..100], &zs[..]);
}

#[test]
fn uniform_generator_is_uniform() {
    let mut rng = Rng::new(0);
    let n = 100_000;
    let mut bins = [0usize; 10];
    for _ in 0..n {
        let u = rng.uniform();
        assert!(u > 0.0 && u < 1.0);
        bins[(u * 10.0) as usize] += 1;
    }
    for b in bins {
        // A bin's binomial standard deviation √(0.1 · 0.9 / n) = 9.5e-4: 0.005 is 5.3 of them
        // (measured at most 1.9).
        assert!((b as f64 / n as f64 - 0.1).abs() < 0.005, "{bins:?}");
    }
}

#[test]
fn injected_faults_reach_the_readings() {
    let p = ActuatorParams::harmonic_drive_joint();
    let mut bench = SingleJoint::new(
        p,
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        1,
    )
    .unwrap();
    for _ in 0..100 {
        bench.step(1.0, DT);
    }
    bench.inject(SensorFault::EncoderStuck);
    let frozen = bench.read().encoder_counts;
    for _ in 0..100 {
        bench.step(1.0, DT);
    }
    assert_eq!(bench.read().encoder_counts, frozen);
    assert!(bench.actuator().encoder_counts() > frozen);
    bench.inject(SensorFault::TorqueNaN);
    assert!(bench.read().joint_torque.is_nan());
}

#[test]
fn invalid_parameters_are_named() {
    let mut p = ActuatorParams::harmonic_drive_joint();
    p.rotor_inertia = 0.0;
    let err = Actuator::new(p).unwrap_err();
    assert_eq!(
        err,
        ActuatorError::NotPositive {
            name: "rotor_inertia",
            value: 0.0
        }
    );
    assert!(err.to_string().contains("rotor_inertia"));
    let mut p = ActuatorParams::harmonic_drive_joint();
    p.static_friction = 0.5 * p.coulomb_friction;
    assert!(matches!(
        Actuator::new(p),
        Err(ActuatorError::StaticBelowCoulomb { .. })
    ));
    let mut p = ActuatorParams::harmonic_drive_joint();
    p.sensor_bias = f64::NAN;
    assert!(matches!(
        Actuator::new(p),
        Err(ActuatorError::NotFinite {
            name: "sensor_bias",
            ..
        })
    ));
    assert_eq!(
        SingleJoint::new(
            ActuatorParams::harmonic_drive_joint(),
            Load::Free {
                inertia: -1.0,
                viscosity: 0.0
            },
            0
        )
        .unwrap_err(),
        ActuatorError::LoadInertia(-1.0)
    );
}
