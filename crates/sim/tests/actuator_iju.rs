//! The IJU closed around the actuator plant it cannot see: eq. 11 holds whatever the hidden
//! friction (±50 %), the plain feed-forward does not, and the unit's safe state catches the
//! plant's sensor faults.

use gid_iju::{Fault, Iju, Input, Mode, Params};
use gid_sim::actuator::{ActuatorParams, Load, SensorFault, SingleJoint};

/// Analytic angle of eq. 11 from rest under a constant torque.
fn analytic(p: &Params, tau: f64, t: f64) -> (f64, f64) {
    let tc = p.inertia / p.viscosity;
    let v = tau / p.viscosity * (1.0 - (-t / tc).exp());
    (tau / p.viscosity * (t - tc * (1.0 - (-t / tc).exp())), v)
}

/// Fig. 5a on the bench: relative RMS error of the link angle against eq. 11 while the analytic
/// velocity is below the unit's velocity limit.
fn angle_error(mode: Mode, friction: f64) -> f64 {
    let p = Params::paper();
    let plant = ActuatorParams::harmonic_drive_joint().with_friction_scaled(friction);
    let mut bench = SingleJoint::new(
        plant,
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        3,
    )
    .unwrap();
    let mut iju = Iju::new(p).unwrap();
    iju.set_mode(mode);
    let (mut se, mut sa) = (0.0, 0.0);
    for k in 0.. {
        let r = bench.read();
        let out = iju.step(&Input {
            tau_a: 1.0,
            encoder_counts: r.encoder_counts,
            joint_torque: r.joint_torque,
        });
        assert_eq!(out.fault, None);
        bench.step(out.torque, p.dt);
        let (qa, va) = analytic(&p, 1.0, (k + 1) as f64 * p.dt);
        if va > p.velocity_limit {
            break;
        }
        se += (bench.truth().q - qa).powi(2);
        sa += qa * qa;
    }
    (se / sa).sqrt()
}

#[test]
fn hidden_friction_changed_by_half_leaves_eq11_error_small() {
    for friction in [0.5, 1.0, 1.5] {
        let e = angle_error(Mode::Iju, friction);
        // What the observer leaves: each disturbance (the hidden friction, the plant's 0.022 vs
        // the unit's 0.020 kg m² nominal inertia, the sensor spring's ringing) acts for ~1/g =
        // 1.6 ms before it is cancelled, so the error grows with the friction (measured 0.5 %,
        // 0.7 %, 0.9 % for ×0.5, ×1, ×1.5): 2 %, ten times under the > 20 % without it.
        assert!(e < 0.02, "friction x{friction}: relative RMS error {e}");
    }
}

#[test]
fn without_the_observer_the_joint_misses_eq11() {
    let off = angle_error(Mode::ObserverOff, 1.0);
    let plain = angle_error(Mode::FeedForward, 1.0);
    // Without the observer the plant's own inertia (0.022 kg m² against eq. 11's 0.015) and
    // its friction (0.2 N m against the 1 N m command) show in full: ~25 % (measured 27 % and
    // 24 %); 20 % is ten times the bound with it.
    assert!(off > 0.2, "observer off: {off}");
    assert!(plain > 0.2, "plain feed-forward: {plain}");
}

fn free_bench() -> SingleJoint {
    SingleJoint::new(
        ActuatorParams::harmonic_drive_joint(),
        Load::Free {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        5,
    )
    .unwrap()
}

fn run(iju: &mut Iju, bench: &mut SingleJoint, tau_a: f64, periods: usize) -> Option<Fault> {
    let dt = iju.params().dt;
    for _ in 0..periods {
        let r = bench.read();
        let out = iju.step(&Input {
            tau_a,
            encoder_counts: r.encoder_counts,
            joint_torque: r.joint_torque,
        });
        bench.step(out.torque, dt);
        if out.fault.is_some() {
            return out.fault;
        }
    }
    None
}

#[test]
fn stuck_encoder_on_the_plant_is_caught_and_the_motor_let_go() {
    let mut bench = free_bench();
    let mut iju = Iju::new(Params::paper()).unwrap();
    assert_eq!(run(&mut iju, &mut bench, 1.0, 200), None);
    bench.inject(SensorFault::EncoderStuck);
    let fault = run(&mut iju, &mut bench, 1.0, 400);
    assert_eq!(fault, Some(Fault::EncoderStuck));
    // Zero torque from then on: friction brings the joint to rest.
    for _ in 0..8000 {
        assert_eq!(run(&mut iju, &mut bench, 1.0, 1), Some(Fault::EncoderStuck));
    }
    assert_eq!(bench.truth().theta_d, 0.0);
}

#[test]
fn nan_torque_sensor_on_the_plant_brakes_the_joint() {
    let mut bench = free_bench();
    let mut iju = Iju::new(Params::paper()).unwrap();
    assert_eq!(run(&mut iju, &mut bench, 1.0, 800), None);
    let v = bench.truth().qd;
    // Moving fast enough for braking to show: eq. 11 gives 7.4 rad/s after 0.2 s of 1 N m.
    assert!(v > 2.0);
    bench.inject(SensorFault::TorqueNaN);
    assert_eq!(
        run(&mut iju, &mut bench, 1.0, 10),
        Some(Fault::TorqueSensorNotFinite)
    );
    for _ in 0..400 {
        run(&mut iju, &mut bench, 1.0, 1);
    }
    // The safe state's 0.5 N m s/rad on the plant's 0.022 kg m² alone leaves e^{−c t / J} =
    // 0.10 of the speed after the 0.1 s; the friction brakes it further (measured 0.04): 0.15.
    assert!(
        bench.truth().qd < 0.15 * v,
        "damping safe state slows the joint"
    );
}
