//! `gid run` end to end on the IJU scenarios (Fig. 5 of the paper), through the built binary:
//! the output files in the shapes of DESIGN.md section 5, the checks, and the exit statuses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn temp_dir(tag: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("gid-run-test-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn gid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .output()
        .expect("the gid binary runs")
}

fn run(scenario: &str, dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", scenario, "--out", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    gid(&args)
}

fn summary(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn metric(s: &Value, name: &str) -> f64 {
    s["metrics"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("metric {name} missing in {s}"))
}

/// The summary has exactly the keys of DESIGN.md section 5, checks in their shape.
fn assert_summary_shape(s: &Value, scenario: &str) {
    let obj = s.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "checks",
            "duration_s",
            "metrics",
            "real_time_factor",
            "scenario",
            "wall_time_s"
        ]
    );
    assert_eq!(s["scenario"], scenario);
    assert!(s["duration_s"].as_f64().unwrap() > 0.0);
    assert!(s["wall_time_s"].as_f64().unwrap() > 0.0);
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
    assert!(s["metrics"].is_object());
    let checks = s["checks"].as_array().unwrap();
    assert!(!checks.is_empty());
    for c in checks {
        let mut k: Vec<&str> = c.as_object().unwrap().keys().map(String::as_str).collect();
        k.sort();
        assert_eq!(k, ["name", "pass", "threshold", "value"], "{c}");
        assert!(c["pass"].is_boolean());
    }
}

fn assert_all_pass(s: &Value) {
    for c in s["checks"].as_array().unwrap() {
        assert_eq!(c["pass"], true, "check failed: {c}");
    }
}

fn assert_log(dir: &Path, first: &[&str]) {
    let text = std::fs::read_to_string(dir.join("log.csv")).expect("log.csv written");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..first.len()], first);
    for h in &header {
        assert!(
            h.ends_with(']') && h.contains(" ["),
            "header `{h}` has no unit"
        );
    }
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 100);
    for r in rows.iter().take(50) {
        let values: Vec<f64> = r.split(',').map(|v| v.parse().expect("numeric")).collect();
        assert_eq!(values.len(), header.len());
    }
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|_| panic!("{} missing", path.display()));
    assert!(
        bytes.len() > 10_000,
        "{} suspiciously small",
        path.display()
    );
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn iju_angle_follows_eq11_and_writes_its_outputs() {
    let dir = temp_dir("angle");
    let out = run("iju-angle", &dir, &[]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(&dir);
    assert_summary_shape(&s, "iju-angle");
    assert_all_pass(&s);
    // The file's own thresholds (scenarios/iju-angle.toml [checks]: 2 % with the observer,
    // 20 % without), read back from the summary's values; crates/sim/tests/actuator_iju.rs
    // says where they come from (measured there 0.7 % and 27 %).
    assert!(metric(&s, "angle_rms_error") < 0.02);
    assert!(metric(&s, "observer_off_rms_error") > 0.2);
    assert_log(
        &dir,
        &[
            "t [s]",
            "q_analytic [rad]",
            "qd_analytic [rad/s]",
            "q_iju [rad]",
        ],
    );
    for f in ["angle.png", "velocity.png", "torque.png"] {
        assert_png(&dir.join(f));
    }
    assert!(dir.join("scenario.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn iju_torque_step_tracks_the_target_and_writes_its_outputs() {
    let dir = temp_dir("step");
    let out = run("iju-torque-step", &dir, &[]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(&dir);
    assert_summary_shape(&s, "iju-torque-step");
    assert_all_pass(&s);
    // The file's own thresholds (scenarios/iju-torque-step.toml [checks]: 1 %, 10 ms, 50 ms),
    // read back from the summary's values.
    assert!(metric(&s, "steady_state_error") < 0.01);
    assert!(metric(&s, "time_constant_s") <= 0.010);
    assert!(metric(&s, "settling_time_s") <= 0.050);
    // Without the observer the stalled motor never breaks away: the sensor stays near zero,
    // an error near 100 % of the step; 50 % tells the two apart.
    assert!(metric(&s, "feed_forward_steady_state_error") > 0.5);
    assert_log(&dir, &["t [s]", "tau_target [N·m]", "tau_sensor_iju [N·m]"]);
    for f in ["torque.png", "torque_step.png"] {
        assert_png(&dir.join(f));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hidden_friction_changed_by_half_keeps_the_iju_angle_error_within_bounds() {
    for scale in ["0.5", "1.5"] {
        let dir = temp_dir("friction");
        let set = format!("plant.friction_scale={scale}");
        let out = run("iju-angle", &dir, &["--set", &set]);
        // The observer-off check may pass or fail (less friction, smaller miss); the IJU's
        // own error must stay within its bound either way.
        assert!(matches!(out.status.code(), Some(0 | 1)));
        let s = summary(&dir);
        let e = metric(&s, "angle_rms_error");
        // The file's 2 % (measured on the bench, crates/sim/tests/actuator_iju.rs: 0.5 % and
        // 0.9 % for ×0.5 and ×1.5).
        assert!(e < 0.02, "friction x{scale}: relative RMS error {e}");
        let scenario = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
        assert!(
            scenario.contains(&format!("friction_scale = {scale}")),
            "{scenario}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn the_same_scenario_twice_gives_identical_logs() {
    let a = temp_dir("det-a");
    let b = temp_dir("det-b");
    assert_eq!(run("iju-torque-step", &a, &[]).status.code(), Some(0));
    assert_eq!(run("iju-torque-step", &b, &[]).status.code(), Some(0));
    let la = std::fs::read(a.join("log.csv")).unwrap();
    let lb = std::fs::read(b.join("log.csv")).unwrap();
    assert!(la == lb, "logs differ between identical runs");
    // A different noise seed gives a different (but still passing) run.
    let c = temp_dir("det-c");
    assert_eq!(
        run("iju-torque-step", &c, &["--set", "seed=2"])
            .status
            .code(),
        Some(0)
    );
    assert!(std::fs::read(c.join("log.csv")).unwrap() != la);
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn hidden_friction_changed_by_half_keeps_the_torque_step_within_its_checks() {
    for scale in ["0.5", "1.5"] {
        let dir = temp_dir("step-friction");
        let set = format!("plant.friction_scale={scale}");
        let out = run("iju-torque-step", &dir, &["--set", &set]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "friction x{scale}: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_failing_check_exits_with_status_one() {
    let dir = temp_dir("fail");
    let out = run("iju-angle", &dir, &["--set", "checks.max_rms_error=1e-6"]);
    assert_eq!(out.status.code(), Some(1));
    let s = summary(&dir);
    assert_eq!(s["checks"][0]["pass"], false);
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_file_and_duration_are_accepted() {
    let dir = temp_dir("file");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("my-angle.toml");
    std::fs::write(&file, "kind = \"iju-angle\"\n[command]\ntau_a = 0.5\n").unwrap();
    let out_dir = dir.join("out");
    let out = run(file.to_str().unwrap(), &out_dir, &["--duration", "0.2"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(&out_dir);
    assert_eq!(s["scenario"], "my-angle");
    assert_eq!(s["duration_s"], 0.2);
    let _ = std::fs::remove_dir_all(&dir);
}

fn assert_bad_input(out: &Output, mention: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(mention),
        "stderr `{err}` does not mention `{mention}`"
    );
}

#[test]
fn bad_input_exits_with_status_two_and_names_the_fault() {
    let dir = temp_dir("bad");
    assert_bad_input(&run("no-such-scenario", &dir, &[]), "no-such-scenario");
    assert_bad_input(
        &run("iju-angle", &dir, &["--set", "plant.no_such_key=1"]),
        "plant.no_such_key",
    );
    assert_bad_input(
        &run("iju-angle", &dir, &["--set", "iju.inertia=heavy"]),
        "iju.inertia",
    );
    assert_bad_input(
        &run("iju-angle", &dir, &["--set", "iju.inertia"]),
        "KEY=VALUE",
    );
    assert_bad_input(
        &run("iju-angle", &dir, &["--set", "iju.inertia=-1"]),
        "inertia",
    );
    assert_bad_input(&run("iju-angle", &dir, &["--duration", "0"]), "duration");
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "kind = \"iju-angle\"\nduration = [").unwrap();
    assert_bad_input(&run(broken.to_str().unwrap(), &dir, &[]), "not valid TOML");
    let typo = dir.join("typo.toml");
    std::fs::write(
        &typo,
        "kind = \"iju-angle\"\n[plant]\nfriction_scal = 2.0\n",
    )
    .unwrap();
    assert_bad_input(
        &run(typo.to_str().unwrap(), &dir, &[]),
        "plant.friction_scal",
    );
    let unknown = dir.join("unknown.toml");
    std::fs::write(&unknown, "kind = \"juggling\"\n").unwrap();
    assert_bad_input(&run(unknown.to_str().unwrap(), &dir, &[]), "juggling");
    assert!(!dir.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scenarios_lists_the_builtins() {
    let out = gid(&["scenarios"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(
        names.contains(&"iju-angle") && names.contains(&"iju-torque-step"),
        "{text}"
    );
    for line in text.lines() {
        assert!(
            line.split_whitespace().count() > 3,
            "no description: `{line}`"
        );
    }
}

/// Issue 14's rows for the bench: a non-finite command or threshold is refused before the run,
/// naming its key (it used to run and log NaN); a torque too large for eq. 11's comparison
/// window blames the torque, not the duration; an unbounded duration is refused, not
/// allocated.
#[test]
fn bad_bench_inputs_exit_2_naming_the_key() {
    let dir = temp_dir("bad-inputs");
    for (scenario, set, key) in [
        ("iju-angle", "command.tau_a=nan", "command.tau_a"),
        (
            "iju-torque-step",
            "command.tau_after=nan",
            "command.tau_after",
        ),
        (
            "iju-angle",
            "checks.max_rms_error=nan",
            "checks.max_rms_error",
        ),
        ("iju-angle", "command.tau_a=1e6", "command.tau_a"),
    ] {
        let out = run(scenario, &dir, &["--set", set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{scenario} --set {set}: {err}");
        assert!(
            err.contains(key),
            "{scenario} --set {set} does not name {key}: {err}"
        );
        assert!(
            !dir.join("log.csv").exists(),
            "{scenario} --set {set} wrote a log"
        );
    }
    let out = run("iju-angle", &dir, &["--set", "command.tau_a=1e6"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("velocity limit"), "the 1e6 N·m message: {err}");
    for d in ["1e9", "0", "nan"] {
        let out = run("iju-torque-step", &dir, &["--duration", d]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--duration {d}: {err}");
        assert!(
            err.contains("duration") && !err.contains("Some("),
            "--duration {d}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
