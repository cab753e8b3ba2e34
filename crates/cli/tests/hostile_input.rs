//! Issue 14's table, the `gid run` rows: input a careless or hostile user gives (huge, zero or
//! non-finite durations and steps, negative event times, zero log rates, strings where numbers
//! belong) exits 2 naming the key before anything runs; a run too short for its events fails
//! the checks it could not exercise, with no NaN or null number in any output; a run shows
//! progress on a terminal (nothing on a pipe) and, stopped by SIGINT, writes what it ran and
//! exits 130, whatever its kind.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use common::{assert_no_null_or_nan, gid, root, Terminal};
use serde_json::Value;

/// A fresh directory per call: the tests run in parallel threads of one process, and a
/// directory shared by tag was removed by one test while another was writing into it.
fn tmp(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("gid-hostile-{tag}-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `gid run SCENARIO --out DIR args...`: exit status and stderr; asserts that a refusal wrote
/// no log and never panicked.
fn refused(scenario: &str, args: &[&str], needles: &[&str]) {
    let out = tmp("refused");
    let dir = out.to_str().unwrap();
    let mut all = vec!["run", scenario, "--out", dir];
    all.extend_from_slice(args);
    let (code, _, err) = gid(&all);
    assert_eq!(code, 2, "{scenario} {args:?}: {err}");
    assert!(!err.contains("panicked"), "{scenario} {args:?}: {err}");
    assert!(
        !err.contains("Some("),
        "{scenario} {args:?} leaks Rust: {err}"
    );
    for n in needles {
        assert!(
            err.contains(n),
            "{scenario} {args:?} should name `{n}`: {err}"
        );
    }
    assert!(!out.join("log.csv").exists(), "{scenario} {args:?} ran");
    std::fs::remove_dir_all(&out).ok();
}

const BUILTINS: [&str; 5] = [
    "iju-angle",
    "iju-torque-step",
    "panda-impedance",
    "interaction",
    "grasp",
];

#[test]
fn huge_zero_negative_and_nan_durations_exit_2_for_every_scenario() {
    // 1e9 s used to abort allocating the pre-sized log, 1e300 s to panic on capacity overflow.
    for s in BUILTINS {
        for d in ["1e9", "1e300", "0", "-1", "nan", "inf"] {
            refused(s, &["--duration", d], &["duration"]);
        }
    }
}

#[test]
fn a_zero_negative_or_nan_step_exits_2_naming_it() {
    // `plant.dt = 0` used to hang (infinitely many steps), NaN to run with IJU faults.
    for s in ["interaction", "grasp", "panda-impedance"] {
        for dt in ["0", "-0.001", "nan"] {
            refused(s, &["--set", &format!("plant.dt={dt}")], &["dt"]);
        }
    }
    for dt in ["0", "nan"] {
        refused("iju-angle", &["--set", &format!("iju.dt={dt}")], &["dt"]);
    }
}

#[test]
fn negative_event_times_and_non_positive_log_rates_exit_2_naming_the_key() {
    refused(
        "interaction",
        &["--set", "events.push.start=-5"],
        &["events.push", "start"],
    );
    // `log_rate = -1` used to log every tick silently.
    for r in ["0", "-1", "nan", "1e9"] {
        refused(
            "interaction",
            &["--set", &format!("log_rate={r}")],
            &["log_rate"],
        );
    }
}

/// Writes `interaction.toml` with `edit` applied (its robot by absolute path) into a
/// directory of its own.
fn variant(tag: &str, edit: impl Fn(&mut String)) -> PathBuf {
    let dir = tmp(tag);
    let mut text = std::fs::read_to_string(root().join("scenarios/interaction.toml")).unwrap();
    let robot = root().join("robots/mobile21.toml");
    text = text.replace(
        "robot = \"../robots/mobile21.toml\"",
        &format!("robot = {:?}", robot.to_str().unwrap()),
    );
    edit(&mut text);
    let f = dir.join("mine.toml");
    std::fs::write(&f, text).unwrap();
    f
}

#[test]
fn a_string_where_a_number_belongs_names_the_key() {
    refused("interaction", &["--set", "plant.dt=abc"], &["plant.dt"]);
    refused("interaction", &["--set", "plant.dt=\"abc\""], &["plant.dt"]);
    refused(
        "iju-angle",
        &["--set", "command.tau_a=abc"],
        &["command.tau_a"],
    );
    let cases: [(&str, &str, &str, &str); 3] = [
        (
            "log_rate",
            "log_rate = 100.0",
            "log_rate = \"fast\"",
            "log_rate",
        ),
        (
            "stiffness",
            "stiffness = [0.0, 400.0,",
            "stiffness = [\"x\", 400.0,",
            "controller.task[0].stiffness",
        ),
        ("plant", "dt = 250e-6", "dt = \"abc\"", "plant.dt"),
    ];
    for (tag, from, to, key) in cases {
        let f = variant(tag, |t| {
            assert!(t.contains(from), "interaction.toml has `{from}`");
            *t = t.replacen(from, to, 1);
        });
        refused(f.to_str().unwrap(), &[], &["mine", key]);
        std::fs::remove_dir_all(f.parent().unwrap()).ok();
    }
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn assert_log_is_numbers(dir: &Path) -> Vec<Vec<f64>> {
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    log.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| {
                    let v: f64 = x.parse().unwrap_or_else(|_| panic!("cell `{x}` in `{l}`"));
                    assert!(v.is_finite(), "{l}");
                    v
                })
                .collect()
        })
        .collect()
}

#[test]
fn a_run_shorter_than_its_events_fails_the_unexercised_checks_without_nan() {
    // The interaction's events start at 1 s, 6 s and 11 s: a 2 s run exercises only the push.
    // A metric on the pull (beside the file's checks) is then unmeasured.
    let f = variant("short-file", |t| {
        t.push_str(
            "\n[metrics.pull_base_probe_m]\nmetric = \"travel\"\nevent = \"pull\"\nlink = \"base_link\"\n",
        )
    });
    let out = tmp("short");
    let (code, stdout, err) = gid(&[
        "run",
        f.to_str().unwrap(),
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    // A check whose window is empty used to print `PASS ... 0.000000`.
    assert!(!stdout.contains("NaN"), "{stdout}");
    for line in stdout.lines().filter(|l| l.contains("not exercised")) {
        assert!(line.trim_start().starts_with("FAIL"), "{line}");
    }
    let s = summary(&out);
    let checks = s["checks"].as_array().unwrap();
    let mut unexercised = 0;
    for c in checks {
        if c["value"].is_null() {
            unexercised += 1;
            assert_eq!(c["pass"], false, "{c}");
            assert!(c["note"].as_str().unwrap().contains("not exercised"), "{c}");
            assert!(
                !c["name"].as_str().unwrap().starts_with("push_")
                    || c["name"].as_str().unwrap().contains("after_return")
                    || c["name"].as_str().unwrap().contains("kinetic_energy"),
                "{c}: the push ran"
            );
        } else {
            assert!(c["value"].as_f64().unwrap().is_finite(), "{c}");
        }
    }
    assert!(unexercised > 10, "{unexercised} checks not exercised");
    let mut rest = s.clone();
    for c in rest["checks"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("value");
    }
    assert_no_null_or_nan(&rest, "summary");
    // A figure the run could not measure is named in `unmeasured`, not given as null.
    let unmeasured: Vec<&str> = s["unmeasured"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(unmeasured.contains(&"pull_base_probe_m"), "{unmeasured:?}");
    for name in &unmeasured {
        assert!(s["metrics"].get(*name).is_none(), "{name}");
    }
    let rows = assert_log_is_numbers(&out);
    assert!(rows.len() > 100);
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(f.parent().unwrap()).ok();
}

/// Runs `gid run SCENARIO --duration DURATION` on a terminal into `out`, waits for its progress,
/// sends SIGINT: the run must exit 130 saying it was interrupted. Returns its summary.json.
fn interrupted_on_a_terminal(scenario: &str, duration: &str, out: &Path) -> Value {
    let mut term = Terminal::start(&[
        "run",
        scenario,
        "--duration",
        duration,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        term.wait_for("s simulated", Duration::from_secs(120)),
        "no progress shown: {}",
        term.text
    );
    term.signal(libc::SIGINT);
    let (code, text) = term.finish();
    assert_eq!(code, 130, "{text}");
    assert!(text.contains("interrupted"), "{text}");
    let s = summary(out);
    assert_eq!(s["interrupted"], true);
    s
}

#[test]
fn a_closed_loop_run_shows_progress_on_a_terminal_and_stops_on_sigint() {
    let out = tmp("pty-loop");
    let s = interrupted_on_a_terminal("interaction", "3600", &out);
    let reached = s["time_reached_s"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 3600.0, "{reached}");
    let rows = assert_log_is_numbers(&out);
    let last = rows.last().unwrap()[0];
    // The log's rows are 10 ms apart: the last is within one of them, and a board tick, of
    // where the run stopped.
    assert!((last - reached).abs() < 0.011, "{last} vs {reached}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_bench_run_shows_progress_on_a_terminal_and_stops_on_sigint() {
    // The IJU kinds used to be killed by SIGINT, leaving only scenario.toml.
    let out = tmp("pty-iju");
    let s = interrupted_on_a_terminal("iju-angle", "100", &out);
    // The three modes run side by side: the time reached is one run's, and every column of
    // the log (all three modes) has a number up to it.
    let reached = s["time_reached_s"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 100.0, "{reached}");
    let rows = assert_log_is_numbers(&out);
    let dt = 250e-6;
    assert_eq!(rows.len(), (reached / dt).round() as usize);
    // Every tick is logged: the last row is one tick before the time reached, to the
    // round-off of k · dt on ~10 s.
    assert!((rows.last().unwrap()[0] - (reached - dt)).abs() < 1e-9);
    for c in s["checks"].as_array().unwrap() {
        assert!(
            c["value"].as_f64().is_some_and(f64::is_finite)
                || (c["pass"] == false && c["note"].is_string()),
            "{c}"
        );
    }
    for p in ["angle.png", "velocity.png", "torque.png"] {
        assert!(out.join(p).exists(), "{p}");
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn progress_is_drawn_on_a_terminal_and_not_on_a_pipe() {
    // The same run (about a second of wall time, twenty of the bar's redraw periods) on both.
    let (pipe_out, term_out) = (tmp("pipe"), tmp("pipe-pty"));
    let args = |out: &Path| {
        ["run", "interaction", "--duration", "2", "--out"]
            .map(String::from)
            .into_iter()
            .chain([out.to_str().unwrap().to_string()])
            .collect::<Vec<_>>()
    };
    let a = args(&pipe_out);
    let (code, stdout, err) = gid(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 1, "{err}");
    assert!(stdout.contains("PASS"));
    // The bar's text is `[=>  ]  5%  0.10 s simulated, 2x real time`, redrawn after a `\r`.
    assert!(
        !err.contains("s simulated, ") && !err.contains('\r'),
        "{err}"
    );
    assert!(
        !stdout.contains("s simulated, ") && !stdout.contains('\r'),
        "{stdout}"
    );
    let a = args(&term_out);
    let (code, text) = Terminal::start(&a.iter().map(String::as_str).collect::<Vec<_>>()).finish();
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("s simulated, ") && text.contains("x real time"),
        "{text}"
    );
    std::fs::remove_dir_all(&pipe_out).ok();
    std::fs::remove_dir_all(&term_out).ok();
}
