//! With the observer, a joint whose true inertia and friction differ from the nominal model
//! responds as eq. 11 says: `I_a q̈ = τ_a + τ_e − ν_a q̇`. The reference is the analytic solution
//! of eq. 11 (or its right-hand side), computed independently of the controller.

mod common;

use common::{params, RigidJoint};
use gid_iju::{Iju, Mode, Params};

/// A joint 10 % heavier than nominal with Coulomb and viscous friction the unit does not know.
fn hidden_joint(p: &Params) -> RigidJoint {
    let mut j = RigidJoint::new(1.1 * p.nominal_inertia, p.encoder_counts_per_rev);
    j.coulomb = 0.2;
    j.viscous = 0.03;
    j
}

#[test]
fn step_in_external_torque_gives_the_eq11_acceleration() {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    let mut joint = hidden_joint(&p);
    let tau_a = 0.3;
    let step = 0.5;
    let k0 = 400;
    let mut checked = 0;
    for k in 0..k0 + 400 {
        joint.tau_ext = if k >= k0 { step } else { 0.0 };
        let out = iju.step(&joint.input(tau_a, 0.0));
        assert_eq!(out.fault, None);
        let v0 = joint.v;
        joint.advance(out.torque, p.dt);
        let accel = (joint.v - v0) / p.dt;
        let v_mid = 0.5 * (joint.v + v0);
        // eq. 11 with the true velocity and the external torque actually applied.
        let predicted = (tau_a + joint.tau_ext - p.viscosity * v_mid) / p.inertia;
        let t_since = (k as f64 - k0 as f64) * p.dt;
        if t_since >= 10.0 / p.observer_cutoff {
            let jump = step / p.inertia;
            // 1 % of the step's acceleration: ten observer time constants after the step its
            // residual is e^-10 of it; what is left, the estimate's one-period lag and the
            // encoder's quantization of q̇, stays well below 1 %, while a unit without the observer
            // is off by the hidden joint's 10 % inertia error.
            assert!(
                (accel - predicted).abs() < 0.01 * jump,
                "at {t_since} s after the step: q̈ = {accel}, eq. 11 gives {predicted}"
            );
            checked += 1;
        }
        if k == k0 - 1 {
            // Before the step, too, eq. 11 holds (here with τ_e = 0).
            assert!(
                (accel - predicted).abs() < 0.01 * predicted.abs(),
                "{accel} vs {predicted}"
            );
        }
    }
    assert!(checked > 300);
}

/// Analytic solution of eq. 11 from rest with constant `τ`: `q̇ = τ/ν (1 − e^{−t/T})`,
/// `q = τ/ν (t − T (1 − e^{−t/T}))`, `T = I_a/ν_a`.
fn analytic_q(p: &Params, tau: f64, t: f64) -> f64 {
    let tc = p.inertia / p.viscosity;
    tau / p.viscosity * (t - tc * (1.0 - (-t / tc).exp()))
}

fn rms_error(mode: Mode) -> f64 {
    let p = params();
    let mut iju = Iju::new(p).unwrap();
    iju.set_mode(mode);
    let mut joint = hidden_joint(&p);
    let tau_a = 1.0;
    let (mut se, mut sa) = (0.0, 0.0);
    // 0.25 s: the analytic velocity stays below the 8.5 rad/s velocity limit.
    for k in 0..1000 {
        let out = iju.step(&joint.input(tau_a, 0.0));
        joint.advance(out.torque, p.dt);
        let qa = analytic_q(&p, tau_a, (k + 1) as f64 * p.dt);
        se += (joint.q - qa).powi(2);
        sa += qa * qa;
    }
    (se / sa).sqrt()
}

#[test]
fn free_motion_follows_the_analytic_solution_only_with_the_observer() {
    let with = rms_error(Mode::Iju);
    let without = rms_error(Mode::ObserverOff);
    let plain = rms_error(Mode::FeedForward);
    // 1 % with the observer (what it leaves: lag and quantization, as above) against > 20 % without
    // it (the hidden joint is 10 % heavier and has friction the unit does not model): the bounds
    // separate the two by a factor 20.
    assert!(
        with < 0.01,
        "relative RMS angle error with the observer: {with}"
    );
    assert!(without > 0.2, "without the observer: {without}");
    assert!(plain > 0.2, "plain feed-forward: {plain}");
}
