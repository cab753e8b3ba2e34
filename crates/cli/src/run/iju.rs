//! The Idealized Joint Unit experiments of section VI-A (Fig. 5) on the single-joint bench of
//! `gid-sim`: `iju-angle` (Fig. 5a) here and `iju-torque-step` (Fig. 5b) in
//! [`super::iju_step`], on the bench, settings and trace defined here.
//!
//! Each period (250 µs) the bench's sensors are read, the IJU computes its command, and the
//! bench advances by one period in substeps. The IJU sees only encoder counts and the torque
//! sensor reading; the checks use the bench's ground truth where the paper would use an
//! independent measurement (the link angle) and the simulated torque sensor where the paper
//! used its torque sensor (Fig. 5b).

use gid_iju::{Fault, Iju, Input, Mode, Params};
use gid_sim::actuator::{ActuatorParams, Load, SingleJoint};
use serde::{Deserialize, Serialize};
use toml::Table;

use super::error::RunError;
use super::output::{Check, Log, Metrics};
use super::plot::{Legend, Plot, Series};
use super::progress::Progress;
use super::scenario;
use super::{Context, Outcome};

/// The IJU's settings in a scenario (`[iju]`). The encoder resolution and the torque sensor's
/// full scale are not here: they are hardware facts the unit takes from `[plant]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IjuConfig {
    /// Control period [s].
    pub dt: f64,
    /// Assigned inertia `I_a` [kg·m²].
    pub inertia: f64,
    /// Assigned viscosity `ν_a` [N·m·s/rad].
    pub viscosity: f64,
    /// Observer's nominal inertia `J_n` [kg·m²].
    pub nominal_inertia: f64,
    /// Observer cut-off `g` [rad/s].
    pub observer_cutoff: f64,
    /// Velocity filter cut-off [rad/s].
    pub velocity_filter_cutoff: f64,
    /// Torque (current) limit [N·m].
    pub torque_limit: f64,
    /// Velocity limit [rad/s].
    pub velocity_limit: f64,
    /// Braking rate above the velocity limit [1/s].
    pub velocity_limit_gain: f64,
    /// Overspeed trip [rad/s].
    pub overspeed_trip: f64,
    /// Stuck-encoder torque threshold [N·m].
    pub stuck_torque: f64,
    /// Stuck-encoder time [s].
    pub stuck_time: f64,
    /// Safe-state damping [N·m·s/rad].
    pub safe_damping: f64,
}

impl Default for IjuConfig {
    fn default() -> Self {
        let p = Params::paper();
        IjuConfig {
            dt: p.dt,
            inertia: p.inertia,
            viscosity: p.viscosity,
            nominal_inertia: p.nominal_inertia,
            observer_cutoff: p.observer_cutoff,
            velocity_filter_cutoff: p.velocity_filter_cutoff,
            torque_limit: p.torque_limit,
            velocity_limit: p.velocity_limit,
            velocity_limit_gain: p.velocity_limit_gain,
            overspeed_trip: p.overspeed_trip,
            stuck_torque: p.stuck_torque,
            stuck_time: p.stuck_time,
            safe_damping: p.safe_damping,
        }
    }
}

/// The hidden plant (`[plant]`): the actuator parameters plus a factor on all its friction.
/// (No `deny_unknown_fields` here: serde does not combine it with `flatten`; unknown keys are
/// refused earlier, when the scenario is laid over the defaults.)
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Scales Coulomb, static and viscous friction together (1 = as documented).
    pub friction_scale: f64,
    /// The actuator plant, every field of [`ActuatorParams`] at the same level of `[plant]`.
    #[serde(flatten)]
    pub actuator: ActuatorParams,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            friction_scale: 1.0,
            actuator: ActuatorParams::harmonic_drive_joint(),
        }
    }
}

impl PlantConfig {
    fn actuator(&self) -> ActuatorParams {
        self.actuator.with_friction_scaled(self.friction_scale)
    }
}

/// The bench: controller and plant, validated together.
pub(super) struct Bench {
    pub(super) params: Params,
    pub(super) plant: ActuatorParams,
    pub(super) seed: u64,
}

impl Bench {
    pub(super) fn new(iju: &IjuConfig, plant: &PlantConfig, seed: i64) -> Result<Self, RunError> {
        let a = plant.actuator();
        a.validate().map_err(|e| RunError::invalid("plant", e))?;
        if !(plant.friction_scale.is_finite() && plant.friction_scale >= 0.0) {
            return Err(RunError::invalid("plant.friction_scale", "must be >= 0"));
        }
        let counts = plant.actuator.encoder_counts_per_rev as f64 * plant.actuator.gear_ratio;
        if counts.fract() != 0.0 || counts > u32::MAX as f64 {
            return Err(RunError::invalid(
                "plant.encoder_counts_per_rev",
                format!("times the gear ratio gives {counts} counts per joint turn, not an integer that fits 32 bits"),
            ));
        }
        let params = Params {
            dt: iju.dt,
            inertia: iju.inertia,
            viscosity: iju.viscosity,
            nominal_inertia: iju.nominal_inertia,
            observer_cutoff: iju.observer_cutoff,
            velocity_filter_cutoff: iju.velocity_filter_cutoff,
            encoder_counts_per_rev: counts as u32,
            torque_limit: iju.torque_limit,
            velocity_limit: iju.velocity_limit,
            velocity_limit_gain: iju.velocity_limit_gain,
            overspeed_trip: iju.overspeed_trip,
            torque_sensor_range: plant.actuator.sensor_range,
            stuck_torque: iju.stuck_torque,
            stuck_time: iju.stuck_time,
            safe_damping: iju.safe_damping,
        };
        params.validate().map_err(|e| RunError::invalid("iju", e))?;
        Ok(Bench {
            params,
            plant: a,
            seed: seed as u64,
        })
    }
}

/// One run of the bench, sampled at every control period (values at the period's start).
#[derive(Default)]
pub(super) struct Trace {
    pub(super) t: Vec<f64>,
    /// True link angle and velocity.
    pub(super) q: Vec<f64>,
    pub(super) qd: Vec<f64>,
    /// The unit's own angle (encoder) and filtered velocity.
    pub(super) q_encoder: Vec<f64>,
    pub(super) qd_encoder: Vec<f64>,
    /// Torque sensor reading and the true spring torque.
    pub(super) tau_sensor: Vec<f64>,
    pub(super) tau_spring: Vec<f64>,
    /// Command sent, observer estimate, motor torque produced.
    pub(super) tau_cmd: Vec<f64>,
    pub(super) disturbance: Vec<f64>,
    pub(super) tau_motor: Vec<f64>,
    pub(super) velocity_limited: Vec<bool>,
    pub(super) saturated: Vec<bool>,
    pub(super) fault: Option<(f64, Fault)>,
}

/// Runs the bench once per mode for `duration`, the modes side by side one control period at a
/// time, so that a stop (`stop()` true, checked every period) leaves every trace with the same
/// samples. Each mode has its own joint and unit from the same seed: the traces are those of
/// separate runs.
pub(super) fn simulate(
    bench: &Bench,
    load: Load,
    modes: &[Mode],
    duration: f64,
    tau_a: &dyn Fn(f64) -> f64,
    progress: &mut Progress,
    stop: &dyn Fn() -> bool,
) -> Result<Vec<Trace>, RunError> {
    let dt = bench.params.dt;
    let mut runs = Vec::with_capacity(modes.len());
    for &mode in modes {
        let joint = SingleJoint::new(bench.plant, load, bench.seed)
            .map_err(|e| RunError::invalid("load", e))?;
        let mut iju = Iju::new(bench.params).map_err(|e| RunError::invalid("iju", e))?;
        iju.set_mode(mode);
        runs.push((joint, iju, Trace::default()));
    }
    // The duration is bounded where it enters (MAX_DURATION_S); the traces grow as they go.
    let n = (duration / dt).round() as usize;
    for k in 0..n {
        if stop() {
            break;
        }
        let t = k as f64 * dt;
        for (joint, iju, tr) in &mut runs {
            let reading = joint.read();
            let truth = joint.truth();
            let out = iju.step(&Input {
                tau_a: tau_a(t),
                encoder_counts: reading.encoder_counts,
                joint_torque: reading.joint_torque,
            });
            if let (Some(f), None) = (out.fault, tr.fault) {
                tr.fault = Some((t, f));
            }
            tr.t.push(t);
            tr.q.push(truth.q);
            tr.qd.push(truth.qd);
            tr.q_encoder.push(out.q);
            tr.qd_encoder.push(out.qd);
            tr.tau_sensor.push(reading.joint_torque);
            tr.tau_spring.push(truth.spring_torque);
            tr.tau_cmd.push(out.torque);
            tr.disturbance.push(out.disturbance);
            tr.tau_motor.push(truth.motor_torque);
            tr.velocity_limited.push(out.velocity_limited);
            tr.saturated.push(out.saturated);
            joint.step(out.torque, dt);
        }
        progress.advance(dt * modes.len() as f64);
    }
    Ok(runs.into_iter().map(|(_, _, tr)| tr).collect())
}

/// The longest bench run [s]. Every period of every mode is kept in memory for the checks and
/// the log, about 1.5 MB per simulated second at 4 kHz; the paper's experiments last under 2 s.
pub const MAX_DURATION_S: f64 = 100.0;

pub(super) fn check_duration(d: f64) -> Result<(), RunError> {
    if d.is_finite() && d > 0.0 && d <= MAX_DURATION_S {
        return Ok(());
    }
    Err(RunError::invalid(
        "duration",
        format!("{d} s must be in (0, {MAX_DURATION_S}] for the bench (its traces are kept whole in memory)"),
    ))
}

pub(super) fn fraction(flags: &[bool]) -> f64 {
    flags.iter().filter(|&&b| b).count() as f64 / flags.len().max(1) as f64
}

pub(super) fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

pub(super) fn faults_check(name: &str, trace: &Trace, metrics: &mut Metrics) -> Check {
    let count = trace.fault.map_or(0.0, |_| 1.0);
    if let Some((t, f)) = trace.fault {
        metrics.set_value(
            &format!("{name}_fault"),
            serde_json::json!({"time_s": t, "code": f.code(), "fault": format!("{f:?}")}),
        );
    }
    Check::at_most(format!("{name}_faults"), count, 0.0)
}

// ---------------------------------------------------------------------------------------------
// iju-angle (Fig. 5a)

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleScenario {
    kind: String,
    description: String,
    duration: f64,
    seed: i64,
    iju: IjuConfig,
    plant: PlantConfig,
    load: FreeLoad,
    command: AngleCommand,
    checks: AngleChecks,
}

/// The link on the output: its inertia and bearing viscosity.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FreeLoad {
    inertia: f64,
    viscosity: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleCommand {
    /// Constant `τ_a` from t = 0 [N·m].
    tau_a: f64,
    /// Constant `τ_e` in the analytic solution; the IJU uses its measured `τ_e` [N·m].
    tau_e: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleChecks {
    /// Largest relative RMS angle error with the observer.
    max_rms_error: f64,
    /// Smallest relative RMS angle error with the observer off.
    min_observer_off_error: f64,
}

/// Defaults of `iju-angle`.
pub fn angle_defaults() -> Table {
    scenario::to_table(&AngleScenario {
        kind: "iju-angle".into(),
        description: String::new(),
        duration: 0.5,
        seed: 1,
        iju: IjuConfig::default(),
        plant: PlantConfig::default(),
        load: FreeLoad {
            inertia: 1e-4,
            viscosity: 0.0,
        },
        command: AngleCommand {
            tau_a: 1.0,
            tau_e: 0.0,
        },
        checks: AngleChecks {
            max_rms_error: 0.02,
            min_observer_off_error: 0.20,
        },
    })
}

/// The analytic solution of eq. 11 from rest under constant torque `τ`:
/// `q̇ = τ/ν (1 − e^{−t/T})`, `q = τ/ν (t − T (1 − e^{−t/T}))`, `T = I_a/ν_a`
/// (for `ν_a = 0`: `q = τ t²/(2 I_a)`).
pub fn eq11_from_rest(inertia: f64, viscosity: f64, tau: f64, t: f64) -> (f64, f64) {
    if viscosity == 0.0 {
        return (0.5 * tau * t * t / inertia, tau * t / inertia);
    }
    let tc = inertia / viscosity;
    let decay = (-t / tc).exp();
    (
        tau / viscosity * (t - tc * (1.0 - decay)),
        tau / viscosity * (1.0 - decay),
    )
}

/// `sqrt(Σ (y − r)²) / sqrt(Σ r²)` over the first `n` samples.
pub fn relative_rms(y: &[f64], reference: &[f64], n: usize) -> f64 {
    let (mut se, mut sr) = (0.0, 0.0);
    for (a, r) in y.iter().zip(reference).take(n) {
        se += (a - r).powi(2);
        sr += r * r;
    }
    if sr == 0.0 {
        return f64::NAN;
    }
    (se / sr).sqrt()
}

/// Runs `iju-angle`.
pub fn run_angle(table: &Table, ctx: &Context) -> Result<Outcome, RunError> {
    let sc: AngleScenario = scenario::from_table(table)?;
    check_duration(sc.duration)?;
    let bench = Bench::new(&sc.iju, &sc.plant, sc.seed)?;
    if !(sc.load.inertia.is_finite() && sc.load.inertia > 0.0) {
        return Err(RunError::invalid("load.inertia", "must be > 0"));
    }
    let load = Load::Free {
        inertia: sc.load.inertia,
        viscosity: sc.load.viscosity,
    };
    if sc.command.tau_a + sc.command.tau_e == 0.0 {
        return Err(RunError::invalid(
            "command.tau_a",
            format!(
                "{} N·m with command.tau_e = {} N·m gives a net torque of zero: eq. 11's angle stays 0 and the relative error has no meaning",
                sc.command.tau_a, sc.command.tau_e
            ),
        ));
    }
    let p = bench.params;
    let modes = [Mode::Iju, Mode::ObserverOff, Mode::FeedForward];
    let mut progress = Progress::new(&ctx.name, sc.duration * modes.len() as f64);
    let tau_a = sc.command.tau_a;
    let stop = || ctx.interrupted();
    let traces = simulate(
        &bench,
        load,
        &modes,
        sc.duration,
        &|_| tau_a,
        &mut progress,
        &stop,
    )?;
    progress.finish();
    let interrupted = ctx.interrupted();
    let (with, off, plain) = (&traces[0], &traces[1], &traces[2]);
    let t = &with.t;
    let reached = t.len() as f64 * p.dt;
    let (qa, va): (Vec<f64>, Vec<f64>) = t
        .iter()
        .map(|&t| eq11_from_rest(p.inertia, p.viscosity, tau_a + sc.command.tau_e, t))
        .unzip();
    // The comparison window: while the analytic velocity is below the unit's velocity limit
    // (beyond it the real joint cannot follow eq. 11, as in the paper's Fig. 5a).
    let limited = va.iter().position(|&v| v.abs() > p.velocity_limit);
    let window = limited.unwrap_or(t.len());
    if window < 10 && !interrupted {
        return Err(match limited {
            Some(k) => RunError::invalid(
                "command.tau_a",
                format!(
                    "{tau_a} N·m (with command.tau_e = {} N·m) drives the analytic velocity past the unit's velocity limit ({} rad/s, iju.velocity_limit) after {k} samples ({:.2e} s): the comparison with eq. 11 needs at least 10; lower the torque or raise the limit",
                    sc.command.tau_e,
                    p.velocity_limit,
                    k as f64 * p.dt
                ),
            ),
            None => RunError::invalid(
                "duration",
                format!(
                    "{} s is too short: the comparison window has {window} samples, fewer than 10",
                    sc.duration
                ),
            ),
        });
    }
    // Stopped (SIGINT/SIGTERM) before the window held 10 samples: nothing is compared.
    let exercised = window >= 10;
    let err_with = relative_rms(&with.q, &qa, window);
    let err_off = relative_rms(&off.q, &qa, window);
    let err_plain = relative_rms(&plain.q, &qa, window);

    let mut m = Metrics::default();
    m.set("window_end_s", window as f64 * p.dt);
    m.set("window_velocity_rad_s", p.velocity_limit);
    m.set("angle_rms_error", err_with);
    m.set("observer_off_rms_error", err_off);
    m.set("feed_forward_rms_error", err_plain);
    if exercised {
        m.set("analytic_angle_at_window_end_rad", qa[window - 1]);
        m.set("iju_angle_at_window_end_rad", with.q[window - 1]);
        m.set("observer_off_angle_at_window_end_rad", off.q[window - 1]);
    }
    m.set(
        "iju_max_velocity_rad_s",
        with.qd.iter().cloned().fold(f64::NAN, f64::max),
    );
    m.set(
        "iju_velocity_limited_fraction",
        fraction(&with.velocity_limited),
    );
    m.set("iju_saturated_fraction", fraction(&with.saturated));
    m.set("reflected_rotor_inertia", bench.plant.reflected_inertia());
    m.set(
        "joint_coulomb_friction",
        bench.plant.coulomb_friction * bench.plant.gear_ratio,
    );
    m.set(
        "joint_viscous_friction",
        bench.plant.viscous_friction * bench.plant.gear_ratio.powi(2),
    );
    let mut checks = vec![
        Check::at_most("angle_rms_error_max", err_with, sc.checks.max_rms_error),
        Check::at_least(
            "observer_off_rms_error_min",
            err_off,
            sc.checks.min_observer_off_error,
        ),
    ];
    if !exercised {
        let why = format!(
            "not exercised: stopped at {reached:.4} s, before 10 samples of the comparison window"
        );
        for c in &mut checks {
            c.not_exercised(&why);
        }
    }
    checks.push(faults_check("iju", with, &mut m));

    let mut log = Log::new([
        "t [s]",
        "q_analytic [rad]",
        "qd_analytic [rad/s]",
        "q_iju [rad]",
        "qd_iju [rad/s]",
        "q_iju_encoder [rad]",
        "qd_iju_encoder [rad/s]",
        "tau_cmd_iju [N·m]",
        "tau_motor_iju [N·m]",
        "disturbance_iju [N·m]",
        "tau_sensor_iju [N·m]",
        "velocity_limited_iju [1]",
        "q_observer_off [rad]",
        "qd_observer_off [rad/s]",
        "tau_cmd_observer_off [N·m]",
        "q_feed_forward [rad]",
        "qd_feed_forward [rad/s]",
    ]);
    for k in 0..t.len() {
        log.push(&[
            t[k],
            qa[k],
            va[k],
            with.q[k],
            with.qd[k],
            with.q_encoder[k],
            with.qd_encoder[k],
            with.tau_cmd[k],
            with.tau_motor[k],
            with.disturbance[k],
            with.tau_sensor[k],
            with.velocity_limited[k] as u8 as f64,
            off.q[k],
            off.qd[k],
            off.tau_cmd[k],
            plain.q[k],
            plain.qd[k],
        ])?;
    }

    let title = format!(
        "IJU angle response (Fig. 5a): I_a = {} kg·m², ν_a = {} N·m·s/rad, τ_a = {} N·m, g = {} rad/s",
        p.inertia, p.viscosity, tau_a, p.observer_cutoff
    );
    let window_line = |lo: f64, hi: f64| {
        let tw = window as f64 * p.dt;
        vec![(tw, lo), (tw, hi)]
    };
    let qmax = qa.iter().chain(&with.q).cloned().fold(0.0, f64::max);
    let plots = vec![
        Plot {
            file: "angle.png".into(),
            title: title.clone(),
            x_label: "t [s]".into(),
            y_label: "q [rad]".into(),
            series: vec![
                Series::dashed("analytic solution of eq. 11", points(t, &qa)),
                Series::solid("with observer (IJU)", points(t, &with.q)),
                Series::solid("without observer", points(t, &off.q)),
                Series::dashed(
                    "end of comparison window (velocity limit)",
                    window_line(0.0, qmax),
                ),
            ],
            y_range: None,
            legend: Legend::UpperLeft,
        },
        Plot {
            file: "velocity.png".into(),
            title: "IJU velocity response (Fig. 5a)".into(),
            x_label: "t [s]".into(),
            y_label: "dq/dt [rad/s]".into(),
            series: vec![
                Series::dashed("analytic solution of eq. 11", points(t, &va)),
                Series::solid("with observer (IJU)", points(t, &with.qd)),
                Series::solid("without observer", points(t, &off.qd)),
                Series::dashed(
                    "velocity limit",
                    vec![(0.0, p.velocity_limit), (sc.duration, p.velocity_limit)],
                ),
            ],
            y_range: None,
            legend: Legend::LowerRight,
        },
        Plot {
            file: "torque.png".into(),
            title: "IJU torques (with observer)".into(),
            x_label: "t [s]".into(),
            y_label: "τ [N·m]".into(),
            series: vec![
                Series::solid("motor torque command", points(t, &with.tau_cmd)),
                Series::solid(
                    "observer estimate of the disturbance τ_d",
                    points(t, &with.disturbance),
                ),
                Series::solid("torque sensor reading", points(t, &with.tau_sensor)),
            ],
            y_range: None,
            legend: Legend::UpperRight,
        },
    ];
    Ok(Outcome {
        metrics: m,
        checks,
        log,
        plots,
        simulated_s: progress.simulated(),
        time_reached_s: reached,
        interrupted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::iju_step::trailing_mean;

    #[test]
    fn eq11_solution_satisfies_the_ode() {
        let (i, nu, tau) = (0.015, 0.1, 1.0);
        let h = 1e-6;
        for &t in &[0.01, 0.1, 0.3] {
            let (q0, v0) = eq11_from_rest(i, nu, tau, t - h);
            let (q1, v1) = eq11_from_rest(i, nu, tau, t + h);
            let (_, v) = eq11_from_rest(i, nu, tau, t);
            let acc = (v1 - v0) / (2.0 * h);
            // Central differences, h = 1e-6: round-off a few ε / h on v ≤ 10 rad/s and q ≤ 3 rad
            // (~1e-9 rad/s² times I = 0.015, ~1e-9 rad/s), truncation h² / 6 times the third
            // derivative (≤ 3e3): 1e-9 N m and 1e-8 rad/s.
            assert!((i * acc - (tau - nu * v)).abs() < 1e-9);
            assert!(((q1 - q0) / (2.0 * h) - v).abs() < 1e-8);
        }
        assert_eq!(eq11_from_rest(i, nu, tau, 0.0), (0.0, 0.0));
        let (q, _) = eq11_from_rest(i, 0.0, tau, 0.1);
        // No viscosity: the parabola τ t² / 2I, round-off.
        assert!((q - 0.5 * 0.01 / i).abs() < 1e-12);
    }

    #[test]
    fn relative_rms_and_trailing_mean() {
        // 10 % on both samples, exactly up to the decimals' rounding.
        assert!((relative_rms(&[1.1, 2.2], &[1.0, 2.0], 2) - 0.1).abs() < 1e-12);
        assert!(relative_rms(&[1.0], &[0.0], 1).is_nan());
        assert_eq!(
            trailing_mean(&[1.0, 3.0, 5.0, 7.0], 2),
            vec![1.0, 2.0, 4.0, 6.0]
        );
    }
}
