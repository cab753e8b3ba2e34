//! The disturbance observer's estimate of a constant disturbance rises as a first-order system
//! of time constant `1/g` (section IV: the low-pass of cut-off `g` in Fig. 2), and it does so
//! whatever the joint is commanded to do.

mod common;

use common::{params, RigidJoint};
use gid_iju::{DisturbanceObserver, Iju, Input, Mode};

const G: f64 = 630.0;
const DT: f64 = 250e-6;

/// Drives the nominal plant `J_n v̇ = τ − d` exactly (piecewise-constant torque, so the mean
/// velocity of each period is exact) and returns the observer's estimate at each period.
fn open_loop_estimates(j_n: f64, d: f64, torque: impl Fn(usize) -> f64, n: usize) -> Vec<f64> {
    let mut obs = DisturbanceObserver::new(j_n, G, DT).unwrap();
    let mut v = 0.0;
    let mut mean = 0.0;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        out.push(obs.update(mean));
        let tau = torque(k);
        obs.push_torque(tau);
        let acc = (tau - d) / j_n;
        mean = v + 0.5 * acc * DT;
        v += acc * DT;
    }
    out
}

/// Linear interpolation of the first time `e(t)` falls below `level`.
fn crossing(e: &[f64], level: f64) -> f64 {
    for k in 1..e.len() {
        if e[k] <= level {
            let frac = (e[k - 1] - level) / (e[k - 1] - e[k]);
            return (k as f64 - 1.0 + frac) * DT;
        }
    }
    f64::INFINITY
}

#[test]
fn constant_disturbance_estimate_has_time_constant_one_over_g() {
    let d = 0.3;
    for torque in [
        Box::new(|_| 0.0) as Box<dyn Fn(usize) -> f64>,
        Box::new(|k| 0.8 * (k as f64 * 0.05).sin()),
    ] {
        let est = open_loop_estimates(0.02, d, torque, 400);
        let err: Vec<f64> = est.iter().map(|x| 1.0 - x / d).collect();
        // The disturbance acts from t = 0; the first period's mean velocity sees half of it, so
        // the discrete response is the continuous one delayed by half a period.
        let t63 = crossing(&err, (-1.0f64).exp());
        // A quarter period: the crossing is found by linear interpolation between periods, and the
        // half-period delay is exact.
        assert!(
            (t63 - (1.0 / G + 0.5 * DT)).abs() < 0.25 * DT,
            "63 % point at {t63} s, expected 1/g + dt/2 = {} s",
            1.0 / G + 0.5 * DT
        );
        // First order: the error decays by exactly exp(-g dt) per period after the first.
        for k in 3..40 {
            // The decay is geometric in exact arithmetic; the ratio of two small errors loses a few
            // digits: 1e-9.
            let ratio = err[k + 1] / err[k];
            assert!(
                (ratio - (-G * DT).exp()).abs() < 1e-9,
                "decay ratio {ratio} at period {k}"
            );
        }
        // After 400 periods the exact exponential decay has converged to round-off.
        assert!(
            (est[399] - d).abs() < 1e-9 * d,
            "final estimate {}",
            est[399]
        );
    }
}

#[test]
fn closed_loop_estimate_converges_to_injected_disturbance() {
    // The IJU on a rigid joint whose true inertia equals J_n, with a constant disturbance torque
    // (an external torque the sensor does not see, like friction) switched on at t0.
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut joint = RigidJoint::new(p.nominal_inertia, p.encoder_counts_per_rev);
    let d = 0.25;
    let k0 = 400;
    let mut est = Vec::new();
    for k in 0..1200 {
        let input = Input {
            tau_a: 0.5,
            encoder_counts: joint.counts(),
            joint_torque: 0.0,
        };
        let out = iju.step(&input);
        assert_eq!(out.fault, None);
        // The disturbance opposes the motion: tau_ext = -d.
        joint.tau_ext = if k >= k0 { -d } else { 0.0 };
        joint.advance(out.torque, p.dt);
        if k >= k0 {
            est.push(out.disturbance);
        }
    }
    let err: Vec<f64> = est.iter().map(|x| 1.0 - x / d).collect();
    let t63 = crossing(&err, (-1.0f64).exp());
    // Same timing as open loop (the loop does not enter the estimate when J = J_n); the
    // tolerance covers the encoder's quantization.
    assert!(
        (t63 - (1.0 / G + 0.5 * DT)).abs() < 0.25 * DT,
        "63 % point {t63} s"
    );
    // In closed loop the encoder's quantization enters the estimate: 0.1 % of d bounds it.
    assert!((est.last().unwrap() - d).abs() < 1e-3 * d);
    assert_eq!(iju.mode(), Mode::Iju);
}
