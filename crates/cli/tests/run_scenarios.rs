//! Every file in `scenarios/` parses and runs (shortened) through `gid run FILE`, from another
//! working directory, as a user's own file would; a user's file with a mistake exits 2 naming
//! the file, the key and the reason; the real-time factor is a check only when asked for.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap()
}

fn tmp(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("gid-scenarios-{tag}-{}", std::process::id()))
}

#[test]
fn every_file_in_scenarios_parses_and_runs() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    for f in &files {
        let out = tmp(f.file_stem().unwrap().to_str().unwrap());
        let o = gid(&[
            "run",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.3",
        ]);
        let code = o.status.code().unwrap_or(-1);
        // 0 or 1: it ran (a shortened run may leave checks not exercised); 2 would be bad input.
        assert!(
            code == 0 || code == 1,
            "{}: exit {code}: {}",
            f.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert!(
            !s["checks"].as_array().unwrap().is_empty(),
            "{}",
            f.display()
        );
        assert!(out.join("log.csv").exists());
        std::fs::remove_dir_all(&out).ok();
    }
}

fn write_variant(tag: &str, edit: impl Fn(&mut toml::Table)) -> PathBuf {
    let dir = tmp(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let mut t: toml::Table = std::fs::read_to_string(root().join("scenarios/panda-impedance.toml"))
        .unwrap()
        .parse()
        .unwrap();
    // The user's copy lives elsewhere: its robot path is made absolute.
    t.insert(
        "robot".into(),
        root().join("robots/panda.toml").to_str().unwrap().into(),
    );
    edit(&mut t);
    let f = dir.join("mine.toml");
    std::fs::write(&f, t.to_string()).unwrap();
    f
}

fn refused(tag: &str, edit: impl Fn(&mut toml::Table)) -> String {
    let f = write_variant(tag, edit);
    let out = f.parent().unwrap().join("out");
    let o = gid(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{tag}");
    std::fs::remove_dir_all(f.parent().unwrap()).ok();
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_users_file_with_a_mistake_exits_2_naming_file_key_and_reason() {
    let e = refused("unknown-key", |t| {
        t["events"]["hand_push"]
            .as_table_mut()
            .unwrap()
            .insert("strat".into(), toml::Value::Float(1.0));
    });
    assert!(e.contains("mine") && e.contains("strat"), "{e}");
    let e = refused("missing-event", |t| {
        t["checks"]["hand_push_hand_travel_m"]
            .as_table_mut()
            .unwrap()
            .insert("event".into(), "shove".into());
    });
    assert!(
        e.contains("checks.hand_push_hand_travel_m") && e.contains("shove"),
        "{e}"
    );
    let e = refused("missing-link", |t| {
        t["events"]["hand_push"]
            .as_table_mut()
            .unwrap()
            .insert("link".into(), "panda_hnad".into());
    });
    assert!(e.contains("panda_hnad"), "{e}");
}

#[test]
fn the_real_time_factor_is_a_check_only_when_asked_for() {
    let f = write_variant("rtf", |t| {
        t.insert("duration".into(), toml::Value::Float(0.2));
    });
    let out = f.parent().unwrap().join("out");
    let summary = |extra: &[&str]| {
        let mut args = vec!["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = gid(&args);
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (o.status.code(), s)
    };
    let (_, s) = summary(&[]);
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
    let names = |s: &Value| -> Vec<String> {
        s["checks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(!names(&s).contains(&"real_time_factor".to_string()));
    // An impossible demand fails the run, and only then.
    let (code, s) = summary(&["--min-rtf", "1e12"]);
    assert_eq!(code, Some(1));
    assert!(names(&s).contains(&"real_time_factor".to_string()));
    std::fs::remove_dir_all(f.parent().unwrap()).ok();
}

#[test]
fn sigint_stops_a_long_run_which_writes_what_it_ran_and_exits_130() {
    let out = tmp("sigint");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args([
            "run",
            "panda-impedance",
            "--duration",
            "3600",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run is under way (it writes scenario.toml before the loop starts).
    let t0 = std::time::Instant::now();
    while !out.join("scenario.toml").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // SAFETY: a plain kill(2) of our own child.
    let pid = child.id() as libc::pid_t;
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["interrupted"], true);
    let reached = s["time_reached_s"].as_f64().unwrap();
    // Not a tolerance: the run was stopped after it had started (some simulated time passed)
    // and before its 3600 s end, whatever the machine's speed.
    assert!(reached > 0.0 && reached < 3600.0, "{reached}");
    // The log holds the rows up to where it stopped, and its last row is at that time.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let last: f64 = log
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // Rows every 10 ms: the last within one of them, and a board tick, of the time reached.
    assert!((last - reached).abs() < 0.011, "{last} vs {reached}");
    std::fs::remove_dir_all(&out).ok();
}
