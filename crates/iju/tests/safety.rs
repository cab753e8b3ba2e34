//! The unit's limits and its latched safe state on sensor faults.

mod common;

use common::{params, RigidJoint};
use gid_iju::{Fault, Iju, Input, Mode, ParamError, Params};

fn input(tau_a: f64, counts: i32, torque: f64) -> Input {
    Input {
        tau_a,
        encoder_counts: counts,
        joint_torque: torque,
    }
}

#[test]
fn every_parameter_is_validated_and_named() {
    type Setter = fn(&mut Params, f64);
    let fields: [(&str, Setter); 13] = [
        ("dt", |p, v| p.dt = v),
        ("inertia", |p, v| p.inertia = v),
        ("nominal_inertia", |p, v| p.nominal_inertia = v),
        ("observer_cutoff", |p, v| p.observer_cutoff = v),
        ("velocity_filter_cutoff", |p, v| {
            p.velocity_filter_cutoff = v
        }),
        ("torque_limit", |p, v| p.torque_limit = v),
        ("velocity_limit", |p, v| p.velocity_limit = v),
        ("velocity_limit_gain", |p, v| p.velocity_limit_gain = v),
        ("overspeed_trip", |p, v| p.overspeed_trip = v),
        ("torque_sensor_range", |p, v| p.torque_sensor_range = v),
        ("stuck_torque", |p, v| p.stuck_torque = v),
        ("stuck_time", |p, v| p.stuck_time = v),
        ("viscosity", |p, v| p.viscosity = v),
    ];
    for (name, set) in fields {
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let mut p = Params::paper();
            set(&mut p, bad);
            let err = Iju::new(p).expect_err(name);
            let named = match err {
                ParamError::NotFinite { name, .. }
                | ParamError::NotPositive { name, .. }
                | ParamError::Negative { name, .. } => name,
                other => panic!("{name} = {bad}: unexpected {other:?}"),
            };
            assert_eq!(named, name);
            assert!(err.to_string().contains(name));
        }
    }
    // Zero is refused where a value must be positive, accepted where it may be zero.
    let mut p = Params::paper();
    p.inertia = 0.0;
    assert!(matches!(
        Iju::new(p),
        Err(ParamError::NotPositive {
            name: "inertia",
            ..
        })
    ));
    let mut p = Params::paper();
    p.viscosity = 0.0;
    p.safe_damping = 0.0;
    assert!(Iju::new(p).is_ok());
    let mut p = Params::paper();
    p.encoder_counts_per_rev = 0;
    assert_eq!(Iju::new(p).unwrap_err(), ParamError::ZeroEncoderCounts);
    let mut p = Params::paper();
    p.observer_cutoff = 5000.0;
    assert!(matches!(
        Iju::new(p),
        Err(ParamError::ObserverTooFast { .. })
    ));
    let mut p = Params::paper();
    p.overspeed_trip = p.velocity_limit;
    assert!(matches!(
        Iju::new(p),
        Err(ParamError::OverspeedBelowLimit { .. })
    ));
    let mut p = Params::paper();
    p.stuck_time = 0.5 * p.dt;
    assert!(matches!(
        Iju::new(p),
        Err(ParamError::StuckTimeBelowPeriod { .. })
    ));
}

#[test]
fn torque_limit_saturates_reports_and_does_not_wind_up() {
    let p = Params {
        torque_limit: 0.5,
        ..params()
    };
    let mut iju = Iju::new(p).unwrap();
    let mut joint = RigidJoint::new(p.nominal_inertia, p.encoder_counts_per_rev);
    joint.coulomb = 0.1;
    // A demand far beyond the limit: the command is clipped and the flag raised.
    for _ in 0..200 {
        let out = iju.step(&joint.input(5.0, 0.0));
        assert!(out.saturated);
        assert_eq!(out.torque, 0.5);
        joint.advance(out.torque, p.dt);
        // The observer sees the applied torque, so its estimate stays the true disturbance
        // (friction 0.1 N·m) instead of integrating the unmet demand.
        assert!(out.disturbance < 0.2, "estimate {}", out.disturbance);
    }
    // Back within the limit, the next periods are unsaturated at once.
    let mut unsaturated = 0;
    for _ in 0..40 {
        let out = iju.step(&joint.input(0.0, 0.0));
        joint.advance(out.torque, p.dt);
        if !out.saturated {
            unsaturated += 1;
        }
    }
    assert!(unsaturated >= 39);
}

#[test]
fn velocity_limit_brakes_and_holds_the_joint_at_the_limit() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut joint = RigidJoint::new(p.nominal_inertia, p.encoder_counts_per_rev);
    let mut limited = 0;
    let mut vmax: f64 = 0.0;
    // eq. 11 would settle at τ/ν = 20 rad/s, far above the 8.5 rad/s limit.
    for _ in 0..8000 {
        let out = iju.step(&joint.input(2.0, 0.0));
        assert_eq!(out.fault, None);
        joint.advance(out.torque, p.dt);
        vmax = vmax.max(joint.v);
        if out.velocity_limited {
            limited += 1;
        }
    }
    assert!(limited > 1000);
    // 3 % of the limit: the limiter caps q̈ at 100/s · (v_lim − q̇), a 10 ms first-order approach
    // without overshoot in eq. 11; 3 % covers the observer's lag behind it, while without the
    // limit the joint would settle at 20 rad/s, 235 % of it.
    assert!(vmax < 1.03 * p.velocity_limit, "peak velocity {vmax}");
    assert!(
        (joint.v - p.velocity_limit).abs() < 0.03 * p.velocity_limit,
        "v = {}",
        joint.v
    );
}

#[test]
fn nan_torque_reading_latches_damping_safe_state_until_reset() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut counts = 0i32;
    // Moving at 2 rad/s when the sensor fails.
    let per_period =
        (2.0 * p.dt / (std::f64::consts::TAU / p.encoder_counts_per_rev as f64)) as i32;
    for _ in 0..100 {
        counts += per_period;
        iju.step(&input(0.2, counts, 0.0));
    }
    counts += per_period;
    let out = iju.step(&input(0.2, counts, f64::NAN));
    assert_eq!(out.fault, Some(Fault::TorqueSensorNotFinite));
    assert_eq!(out.fault.unwrap().code(), 1);
    assert!(
        out.torque < 0.0,
        "damping opposes the motion: {}",
        out.torque
    );
    // The safe torque is −d q̇ from the same two numbers: a rounding at most.
    assert!((out.torque + p.safe_damping * out.qd).abs() < 1e-12);
    // Latched: good readings do not clear it.
    for _ in 0..10 {
        counts += per_period;
        let out = iju.step(&input(0.2, counts, 0.0));
        assert_eq!(out.fault, Some(Fault::TorqueSensorNotFinite));
        // As above.
        assert!((out.torque + p.safe_damping * out.qd).abs() < 1e-12);
    }
    iju.reset();
    let out = iju.step(&input(0.2, counts, 0.0));
    assert_eq!(out.fault, None);
}

#[test]
fn out_of_range_torque_reading_faults() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    iju.step(&input(0.0, 0, 0.0));
    let out = iju.step(&input(0.0, 0, -p.torque_sensor_range));
    assert_eq!(out.fault, Some(Fault::TorqueSensorOutOfRange));
    assert_eq!(
        out.torque, 0.0,
        "at rest the damping safe state gives no torque"
    );
}

#[test]
fn non_finite_command_faults() {
    let mut iju = Iju::new(params()).unwrap();
    let out = iju.step(&input(f64::INFINITY, 0, 0.0));
    assert_eq!(out.fault, Some(Fault::CommandNotFinite));
    assert_eq!(out.torque, 0.0);
}

#[test]
fn encoder_jump_faults_with_zero_torque() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    iju.step(&input(0.5, 1000, 0.0));
    let out = iju.step(&input(0.5, 1000 + 50_000_000, 0.0));
    assert_eq!(out.fault, Some(Fault::EncoderJump));
    assert_eq!(out.torque, 0.0);
    // Counter wrap-around is not a jump.
    let mut iju = Iju::new(p).unwrap();
    iju.step(&input(0.0, i32::MAX - 10, 0.0));
    let out = iju.step(&input(0.0, i32::MIN + 10, 0.0));
    assert_eq!(out.fault, None);
    assert!(out.q > 0.0);
}

#[test]
fn stuck_encoder_on_a_moving_joint_faults_with_zero_torque() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut joint = RigidJoint::new(p.nominal_inertia, p.encoder_counts_per_rev);
    for _ in 0..100 {
        let out = iju.step(&joint.input(1.0, 0.0));
        joint.advance(out.torque, p.dt);
    }
    let frozen = joint.counts();
    let mut tripped_after = None;
    for k in 0..400 {
        let out = iju.step(&Input {
            tau_a: 1.0,
            encoder_counts: frozen,
            joint_torque: 0.0,
        });
        joint.advance(out.torque, p.dt);
        if let Some(f) = out.fault {
            assert_eq!(f, Fault::EncoderStuck);
            assert_eq!(out.torque, 0.0);
            tripped_after = Some(k as f64 * p.dt);
            break;
        }
    }
    let t = tripped_after.expect("stuck encoder not detected");
    // The counts stop changing from the first frozen period on (k = 0 still sees the last
    // motion, or not), and the detector needs round(stuck_time / dt) periods in a row: it may
    // trip neither before stuck_time − dt (an instant trip fails) nor later than stuck_time + dt.
    assert!(
        t >= p.stuck_time - p.dt - 1e-12 && t <= p.stuck_time + p.dt + 1e-12,
        "detected after {t} s, stuck_time {} s",
        p.stuck_time
    );
}

#[test]
fn locked_joint_is_not_mistaken_for_a_stuck_encoder() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut joint = RigidJoint::new(p.nominal_inertia, p.encoder_counts_per_rev);
    joint.locked = true;
    joint.coulomb = 0.3;
    let mut torque = 0.0;
    // Two seconds pressing 1 N·m against a lock: the encoder never moves, yet no fault.
    for _ in 0..8000 {
        let out = iju.step(&joint.input(1.0, torque));
        assert_eq!(out.fault, None);
        torque = out.torque;
    }
}

#[test]
fn overspeed_trips_with_damping() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let res = std::f64::consts::TAU / p.encoder_counts_per_rev as f64;
    let per_period = (1.2 * p.overspeed_trip * p.dt / res) as i32;
    let mut counts = 0;
    let mut fault = None;
    for _ in 0..100 {
        counts += per_period;
        let out = iju.step(&input(0.0, counts, 0.0));
        if out.fault.is_some() {
            fault = out.fault;
            assert!(out.torque < 0.0);
            break;
        }
    }
    assert_eq!(fault, Some(Fault::Overspeed));
}

#[test]
fn modes_send_what_they_say() {
    let p = params();
    // Feed-forward: the command itself, whatever the joint does.
    let mut iju = Iju::new(p).unwrap();
    iju.set_mode(Mode::FeedForward);
    let mut joint = RigidJoint::new(1.3 * p.nominal_inertia, p.encoder_counts_per_rev);
    joint.coulomb = 0.1;
    for _ in 0..200 {
        let out = iju.step(&joint.input(0.4, 0.0));
        assert_eq!(out.torque, 0.4);
        joint.advance(out.torque, p.dt);
    }
    // Observer off: J_n times eq. 11's acceleration, written out here from the inputs. The
    // encoder turns at exactly `per_period` counts a period, so once the velocity filter has
    // settled (pole e^{−ω_f dt} ≈ 0.61 per period: 0.61^200 ≈ 1e-43) the unit's velocity is the
    // count rate ω; the torque sensor reads τ_s, so τ_e = −τ_s.
    let mut iju = Iju::new(p).unwrap();
    iju.set_mode(Mode::ObserverOff);
    let res = std::f64::consts::TAU / p.encoder_counts_per_rev as f64;
    let per_period = 85_000i32;
    let omega = per_period as f64 * res / p.dt;
    assert!(omega > 1.0 && omega < 0.5 * p.velocity_limit, "ω = {omega}");
    let (tau_a, tau_s) = (0.4, 0.15);
    let mut counts = 0i32;
    let mut torque = 0.0;
    for _ in 0..200 {
        counts = counts.wrapping_add(per_period);
        torque = iju.step(&input(tau_a, counts, tau_s)).torque;
    }
    let want = p.nominal_inertia * (tau_a - tau_s - p.viscosity * omega) / p.inertia;
    // Round-off of a few operations on O(1) values.
    assert!(
        (torque - want).abs() < 1e-12,
        "torque {torque}, eq. 11 gives {want}"
    );
    // The viscosity term matters (else ω could be anything).
    assert!(p.viscosity * omega > 0.1 * (tau_a - tau_s));
}
