//! `gid run grasp` end to end (section VI-C): the nominal run and the variations (box
//! mass 0.2–0.5 kg, pad friction ±20 %) pass every check; a box heavier than the friction can
//! hold is reported infeasible by the grasp QP before the lift and is never lifted nor dropped.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the scenario with `--set` overrides; returns the exit code and the summary.
fn run(name: &str, sets: &[&str]) -> (i32, Value, PathBuf) {
    let out = std::env::temp_dir().join(format!("gid-grasp-{}-{name}", std::process::id()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_gid"));
    cmd.args(["run", "grasp", "--out", out.to_str().unwrap()])
        .current_dir(root());
    for s in sets {
        cmd.args(["--set", s]);
    }
    let code = cmd.output().unwrap().status.code().unwrap_or(-1);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (code, s, out)
}

fn failing(s: &Value) -> Vec<String> {
    s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pass"] != Value::Bool(true))
        .map(|c| {
            format!(
                "{} = {} (threshold {})",
                c["name"], c["value"], c["threshold"]
            )
        })
        .collect()
}

fn metric(s: &Value, name: &str) -> f64 {
    s["metrics"][name].as_f64().unwrap_or(f64::NAN)
}

#[test]
fn nominal_grasp_passes_every_check_and_writes_its_plots() {
    let (code, s, out) = run("nominal", &[]);
    assert_eq!(failing(&s), Vec::<String>::new());
    assert_eq!(code, 0);
    for key in ["scenario", "duration_s", "wall_time_s", "real_time_factor"] {
        assert!(s.get(key).is_some(), "summary.json has {key}");
    }
    for png in [
        "object_position.png",
        "slip.png",
        "grasp_wrenches.png",
        "commanded_grasp.png",
        "base_path.png",
        "side_view.png",
    ] {
        assert!(out.join(png).exists(), "{png} written");
    }
    // The hands really carry the box: lifted 10 cm, the table no longer pushes it.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| h.starts_with(n)).unwrap();
    let (t, z, table) = (col("t "), col("box_z"), col("table_normal"));
    let row = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .find(|r| r[t] >= 13.0)
        .unwrap();
    assert!(row[z] > 0.333 + 0.09, "box at z = {}", row[z]);
    assert_eq!(row[table], 0.0);
}

#[test]
fn grasp_holds_for_box_mass_and_friction_variations() {
    for set in [
        "box.mass=0.2",
        "box.mass=0.5",
        "box.friction=0.48",
        "box.friction=0.72",
    ] {
        let (code, s, _) = run(set, &[set]);
        assert_eq!(failing(&s), Vec::<String>::new(), "with {set}");
        assert_eq!(code, 0, "with {set}");
    }
}

#[test]
fn a_box_too_heavy_for_the_friction_is_reported_before_the_lift_and_never_dropped() {
    // 2 hands × μ 0.4 (0.5 assumed × 0.8 margin) × 18 N hold 14.4 N: 1.47 kg at most.
    let (code, s, out) = run("heavy", &["box.mass=1.6"]);
    assert_eq!(code, 1);
    let feasible = s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "grasp_feasible")
        .unwrap();
    assert_eq!(feasible["pass"], Value::Bool(false));
    let at = metric(&s, "grasp_infeasible_at_s");
    let scenario = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    let t: toml::Table = toml::from_str(&scenario).unwrap();
    let ph = &t["phases"];
    let f = |k: &str| ph[k].as_float().unwrap();
    let lift = f("approach_start") + f("approach") + f("close") + f("squeeze");
    assert!(
        at < lift,
        "infeasible reported at {at} s, the lift starts at {lift} s"
    );
    // Never lifted, never dropped: the box stays on the table.
    let low = metric(&s, "box_min_height_after_lift_m");
    assert!((low - 0.333).abs() < 2e-3, "box height {low}");
    assert_eq!(metric(&s, "simulation_diverged_at_s").max(0.0), 0.0);
    let failing = failing(&s);
    assert!(
        !failing
            .iter()
            .any(|f| f.contains("diverged") || f.contains("iju_faults")),
        "{failing:?}"
    );
}

#[test]
fn bad_grasp_input_exits_2_and_names_the_key() {
    let out = std::env::temp_dir().join(format!("gid-grasp-{}-bad", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(["run", "grasp", "--out", out.to_str().unwrap()])
        .args(["--set", "box.mass=-1"])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("box.mass"), "{err}");
}
