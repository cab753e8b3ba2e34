//! `iju-torque-step` (Fig. 5b): the IJU's joint-torque response to a step of the commanded
//! torque against a fixed load, on the bench of [`super::iju`].

use gid_iju::Mode;
use gid_sim::actuator::Load;
use serde::{Deserialize, Serialize};
use toml::Table;

use super::error::RunError;
use super::iju::{check_duration, faults_check, points, simulate, Bench, IjuConfig, PlantConfig};
use super::output::{Check, Log, Metrics};
use super::plot::{Legend, Plot, Series};
use super::progress::Progress;
use super::scenario;
use super::{Context, Outcome};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepScenario {
    kind: String,
    description: String,
    duration: f64,
    seed: i64,
    iju: IjuConfig,
    plant: PlantConfig,
    command: StepCommand,
    checks: StepChecks,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepCommand {
    /// Target torque before the step [N·m].
    tau_before: f64,
    /// Target torque after the step [N·m].
    tau_after: f64,
    /// Time of the step [s].
    step_time: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepChecks {
    /// Largest steady-state error relative to the target.
    max_steady_state_error: f64,
    /// Largest 63.2 % rise time [s].
    max_time_constant: f64,
    /// Largest settling time into the band [s].
    max_settling_time: f64,
    /// Settling band, relative to the step size.
    settling_band: f64,
    /// Length of the final window that gives the steady state [s].
    final_window: f64,
    /// Moving average applied to the sensor reading before measuring [s].
    average_window: f64,
}

/// Defaults of `iju-torque-step`.
pub fn step_defaults() -> Table {
    scenario::to_table(&StepScenario {
        kind: "iju-torque-step".into(),
        description: String::new(),
        duration: 0.3,
        seed: 1,
        iju: IjuConfig::default(),
        plant: PlantConfig::default(),
        command: StepCommand {
            tau_before: 0.1,
            tau_after: 0.2,
            step_time: 0.1,
        },
        checks: StepChecks {
            max_steady_state_error: 0.01,
            max_time_constant: 0.010,
            max_settling_time: 0.050,
            settling_band: 0.02,
            final_window: 0.05,
            average_window: 0.001,
        },
    })
}

/// Figures of a step response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFigures {
    /// Mean before the step (over 10 ms).
    pub initial: f64,
    /// Mean over the final window.
    pub final_value: f64,
    /// Time from the step to 63.2 % of the change (linear interpolation) [s].
    pub time_constant: f64,
    /// Time from the step after which the signal stays within `band · |change|` of the final
    /// value [s].
    pub settling_time: f64,
    /// Largest excursion beyond the final value, relative to the change.
    pub overshoot: f64,
}

/// Moving average over the last `n` samples (fewer at the start).
pub fn trailing_mean(y: &[f64], n: usize) -> Vec<f64> {
    let n = n.max(1);
    let mut out = Vec::with_capacity(y.len());
    let mut sum = 0.0;
    for (i, v) in y.iter().enumerate() {
        sum += v;
        if i >= n {
            sum -= y[i - n];
        }
        out.push(sum / (i + 1).min(n) as f64);
    }
    out
}

/// Step-response figures of `y(t)` for a step at `step_time`.
pub fn step_figures(
    t: &[f64],
    y: &[f64],
    step_time: f64,
    final_window: f64,
    band: f64,
) -> StepFigures {
    let mean = |pred: &dyn Fn(f64) -> bool| {
        let (s, n) = t
            .iter()
            .zip(y)
            .filter(|(&t, _)| pred(t))
            .fold((0.0, 0usize), |(s, n), (_, &v)| (s + v, n + 1));
        if n == 0 {
            f64::NAN
        } else {
            s / n as f64
        }
    };
    let end = t.last().copied().unwrap_or(0.0);
    let initial = mean(&|t| t < step_time && t >= step_time - 0.01);
    let final_value = mean(&|t| t > end - final_window);
    let change = final_value - initial;
    let level = initial + (1.0 - (-1.0f64).exp()) * change;
    let mut time_constant = f64::NAN;
    let mut prev: Option<(f64, f64)> = None;
    for (&tk, &yk) in t.iter().zip(y) {
        if tk < step_time {
            continue;
        }
        if (yk - level) * change >= 0.0 {
            let crossing = match prev {
                Some((tp, yp)) if yp != yk => tp + (level - yp) / (yk - yp) * (tk - tp),
                _ => tk,
            };
            time_constant = crossing - step_time;
            break;
        }
        prev = Some((tk, yk));
    }
    let tol = band * change.abs();
    let mut settling_time = 0.0;
    let mut overshoot: f64 = 0.0;
    for k in 0..t.len() {
        if t[k] < step_time {
            continue;
        }
        if (y[k] - final_value).abs() > tol {
            let next = t.get(k + 1).copied().unwrap_or(t[k]);
            settling_time = next - step_time;
        }
        if change != 0.0 {
            overshoot = overshoot.max((y[k] - final_value) / change);
        }
    }
    if !change.is_finite() {
        settling_time = f64::NAN;
    }
    StepFigures {
        initial,
        final_value,
        time_constant,
        settling_time,
        overshoot,
    }
}

/// Runs `iju-torque-step`.
pub fn run_step(table: &Table, ctx: &Context) -> Result<Outcome, RunError> {
    let sc: StepScenario = scenario::from_table(table)?;
    check_duration(sc.duration)?;
    let bench = Bench::new(&sc.iju, &sc.plant, sc.seed)?;
    let c = &sc.command;
    let ch = &sc.checks;
    if !(c.step_time > 0.01 && c.step_time + ch.final_window < sc.duration) {
        return Err(RunError::invalid(
            "duration",
            format!(
                "must exceed command.step_time + checks.final_window = {} s, with step_time > 0.01 s",
                c.step_time + ch.final_window
            ),
        ));
    }
    if c.tau_after == c.tau_before || c.tau_after == 0.0 {
        return Err(RunError::invalid(
            "command",
            "tau_after must differ from tau_before and from zero",
        ));
    }
    let p = bench.params;
    let modes = [Mode::Iju, Mode::FeedForward];
    let mut progress = Progress::new(&ctx.name, sc.duration * modes.len() as f64);
    let target = |t: f64| {
        if t < c.step_time {
            c.tau_before
        } else {
            c.tau_after
        }
    };
    let stop = || ctx.interrupted();
    let traces = simulate(
        &bench,
        Load::Locked,
        &modes,
        sc.duration,
        &target,
        &mut progress,
        &stop,
    )?;
    progress.finish();
    let interrupted = ctx.interrupted();
    let (with, plain) = (&traces[0], &traces[1]);
    let t = &with.t;
    let reached = t.len() as f64 * p.dt;
    let n_avg = (ch.average_window / p.dt).round().max(1.0) as usize;
    let measured = trailing_mean(&with.tau_sensor, n_avg);
    let fig = step_figures(t, &measured, c.step_time, ch.final_window, ch.settling_band);
    let true_fig = step_figures(
        t,
        &with.tau_spring,
        c.step_time,
        ch.final_window,
        ch.settling_band,
    );
    let plain_measured = trailing_mean(&plain.tau_sensor, n_avg);
    let plain_fig = step_figures(
        t,
        &plain_measured,
        c.step_time,
        ch.final_window,
        ch.settling_band,
    );
    let ss_error = ((fig.final_value - c.tau_after) / c.tau_after).abs();

    let mut m = Metrics::default();
    m.set("steady_state_error", ss_error);
    m.set("time_constant_s", fig.time_constant);
    m.set("settling_time_s", fig.settling_time);
    m.set("overshoot", fig.overshoot);
    m.set("measured_before_step_n_m", fig.initial);
    m.set("measured_final_n_m", fig.final_value);
    m.set(
        "true_steady_state_error",
        ((true_fig.final_value - c.tau_after) / c.tau_after).abs(),
    );
    m.set(
        "feed_forward_steady_state_error",
        ((plain_fig.final_value - c.tau_after) / c.tau_after).abs(),
    );
    m.set("average_window_s", n_avg as f64 * p.dt);
    let mut checks = vec![
        Check::at_most(
            "steady_state_error_max",
            ss_error,
            ch.max_steady_state_error,
        ),
        Check::at_most(
            "time_constant_max_s",
            fig.time_constant,
            ch.max_time_constant,
        ),
        Check::at_most(
            "settling_time_max_s",
            fig.settling_time,
            ch.max_settling_time,
        ),
    ];
    // Stopped (SIGINT/SIGTERM) before the final window was reached: the step was not measured.
    if reached < c.step_time + ch.final_window {
        let why = format!(
            "not exercised: stopped at {reached:.4} s, before the final window ends the step ({} s)",
            c.step_time + ch.final_window
        );
        for c in &mut checks {
            c.not_exercised(&why);
        }
    }
    checks.push(faults_check("iju", with, &mut m));

    let mut log = Log::new([
        "t [s]",
        "tau_target [N·m]",
        "tau_sensor_iju [N·m]",
        "tau_sensor_iju_avg [N·m]",
        "tau_spring_iju [N·m]",
        "tau_cmd_iju [N·m]",
        "tau_motor_iju [N·m]",
        "disturbance_iju [N·m]",
        "theta_iju [rad]",
        "tau_sensor_feed_forward [N·m]",
        "tau_cmd_feed_forward [N·m]",
    ]);
    log.reserve(t.len());
    for k in 0..t.len() {
        log.push(&[
            t[k],
            target(t[k]),
            with.tau_sensor[k],
            measured[k],
            with.tau_spring[k],
            with.tau_cmd[k],
            with.tau_motor[k],
            with.disturbance[k],
            with.q_encoder[k],
            plain.tau_sensor[k],
            plain.tau_cmd[k],
        ])?;
    }
    let target_pts: Vec<(f64, f64)> = t.iter().map(|&t| (t, target(t))).collect();
    let zoom = |pts: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        pts.into_iter()
            .filter(|(t, _)| *t >= c.step_time - 0.01 && *t <= c.step_time + 0.08)
            .collect()
    };
    let series = |zoomed: bool| {
        let f = |pts: Vec<(f64, f64)>| if zoomed { zoom(pts) } else { pts };
        vec![
            Series::dashed("target torque τ_a", f(target_pts.clone())),
            Series::solid(
                "measured, IJU (torque sensor)",
                f(points(t, &with.tau_sensor)),
            ),
            Series::solid(
                "measured, plain feed-forward (torque sensor)",
                f(points(t, &plain.tau_sensor)),
            ),
        ]
    };
    let title = format!(
        "IJU torque step, output locked (Fig. 5b): I_a = {} kg·m², ν_a = {} N·m·s/rad, g = {} rad/s",
        p.inertia, p.viscosity, p.observer_cutoff
    );
    // Down to zero, where a joint that cannot break away stays (the plain feed-forward).
    let lo = c.tau_before.min(c.tau_after).min(0.0);
    let hi = c.tau_before.max(c.tau_after).max(0.0);
    let pad = 0.1 * (hi - lo);
    let plots = vec![
        Plot {
            file: "torque.png".into(),
            title: title.clone(),
            x_label: "t [s]".into(),
            y_label: "τ [N·m]".into(),
            series: series(false),
            y_range: Some((lo - pad, hi + pad)),
            legend: Legend::MiddleRight,
        },
        Plot {
            file: "torque_step.png".into(),
            title: format!(
                "Step detail: time constant {} ms, 2 % settling {} ms, steady-state error {} %",
                shown(fig.time_constant * 1e3, 1),
                shown(fig.settling_time * 1e3, 1),
                shown(ss_error * 100.0, 2)
            ),
            x_label: "t [s]".into(),
            y_label: "τ [N·m]".into(),
            series: series(true),
            y_range: Some((lo - pad, hi + pad)),
            legend: Legend::MiddleRight,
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

/// `x` with `digits` decimals, or "none" when it has no value (a step not reached).
fn shown(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "none".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_figures_of_a_first_order_response() {
        let tau = 0.008;
        let dt = 1e-5;
        let t: Vec<f64> = (0..30_000).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    1.0
                } else {
                    1.0 + 2.0 * (1.0 - (-(t - 0.1) / tau).exp())
                }
            })
            .collect();
        let f = step_figures(&t, &y, 0.1, 0.05, 0.02);
        // Before the step y is 1 exactly: a mean's round-off.
        assert!((f.initial - 1.0).abs() < 1e-12);
        // The last 50 ms start 0.15 s = 18.75 τ after the step: 2 e^{−18.75} = 1.4e-8 left; 1e-7.
        assert!((f.final_value - 3.0).abs() < 1e-7);
        // The 63.2 % crossing found on the 10 µs grid: within a sample or two.
        assert!(
            (f.time_constant - tau).abs() < 2.0 * dt,
            "{}",
            f.time_constant
        );
        // 2 % band of a first-order step: ln(50) time constants, on the grid (three samples).
        assert!(
            (f.settling_time - tau * 50f64.ln()).abs() < 3.0 * dt,
            "{}",
            f.settling_time
        );
        // A first-order response has none: what shows is the final value's 1e-8 above.
        assert!(f.overshoot.abs() < 1e-6);
    }
}
