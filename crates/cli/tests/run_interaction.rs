//! `gid run interaction` end to end: the closed loop (plant, IJUs, GID) runs, writes the
//! contract's files, is deterministic, and the controller crate never sees the simulator.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(out: &Path, extra: &[&str]) -> i32 {
    let status = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args([
            "run",
            "interaction",
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "1.5",
        ])
        .args(extra)
        .current_dir(root())
        .output()
        .unwrap()
        .status;
    status.code().unwrap_or(-1)
}

#[test]
fn interaction_runs_writes_its_files_and_is_deterministic() {
    let dir = std::env::temp_dir().join(format!("gid-interaction-{}", std::process::id()));
    let (a, b) = (dir.join("a"), dir.join("b"));
    let code = run(
        &a,
        &["--set", "push.start=0.3", "--set", "push.duration=0.6"],
    );
    assert!(code == 0 || code == 1, "exit {code}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "duration_s",
        "wall_time_s",
        "real_time_factor",
        "metrics",
        "checks",
    ] {
        assert!(s.get(key).is_some(), "summary.json has {key}");
    }
    assert_eq!(s["scenario"], "interaction");
    let checks = s["checks"].as_array().unwrap();
    assert!(checks.iter().any(|c| c["name"] == "push_base_travel_m"));
    for c in checks {
        assert!(c.get("threshold").is_some() && c.get("pass").is_some());
    }
    // The push moved the base: the plant and the controller are connected.
    assert!(s["metrics"]["push_base_travel_m"].as_f64().unwrap() > 0.005);
    for png in [
        "task_errors.png",
        "base_motion.png",
        "joint_torques.png",
        "interaction_forces.png",
    ] {
        assert!(a.join(png).exists(), "{png}");
    }
    let header = std::fs::read_to_string(a.join("log.csv")).unwrap();
    assert!(header.starts_with("t [s],base_x [m]"));
    // Bit-identical logs from the same scenario.
    run(
        &b,
        &["--set", "push.start=0.3", "--set", "push.duration=0.6"],
    );
    assert_eq!(
        std::fs::read(a.join("log.csv")).unwrap(),
        std::fs::read(b.join("log.csv")).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_controller_crate_does_not_depend_on_the_simulator() {
    // The only types crossing between plant and controller are sensor readings and commands:
    // gid-control must not even be able to name a gid-sim type.
    let manifest = std::fs::read_to_string(root().join("crates/control/Cargo.toml")).unwrap();
    assert!(
        !manifest.contains("gid-sim"),
        "crates/control/Cargo.toml names gid-sim"
    );
    let manifest = std::fs::read_to_string(root().join("crates/iju/Cargo.toml")).unwrap();
    assert!(
        !manifest.contains("gid-sim"),
        "crates/iju/Cargo.toml names gid-sim"
    );
}

#[test]
fn a_bad_override_exits_2() {
    let dir = std::env::temp_dir().join(format!("gid-interaction-bad-{}", std::process::id()));
    assert_eq!(run(&dir, &["--set", "gains.k_hand=fast"]), 2);
    assert_eq!(run(&dir, &["--set", "push.link=\"no_such_link\""]), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_nominal_interaction_experiment_passes_every_check() {
    // Section VI-B as the scenario file states it: push, twist and pull, every physical check of
    // summary.json with its threshold. The real-time factor is a measurement of this machine,
    // not of the physics: it is reported by the run and left out of this test.
    let dir = std::env::temp_dir().join(format!("gid-interaction-nominal-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(["run", "interaction", "--out", dir.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let failed: Vec<&Value> = s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pass"] != true)
        .collect();
    assert!(failed.is_empty(), "failed checks: {failed:?}");
    assert_eq!(out.status.code(), Some(0));
    std::fs::remove_dir_all(&dir).ok();
}
