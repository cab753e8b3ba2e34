//! `gid run grasp` end to end (section VI-C), a closed-loop scenario file: the nominal run and
//! the variations (box mass 0.2–0.5 kg, pad friction ±20 %) pass every check; a box
//! heavier than the friction can hold is found infeasible by the object's GID before the lift,
//! let go, and never lifted nor dropped.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

mod common;
use common::{assert_no_null_or_nan, root};

/// Runs the scenario with extra arguments; returns the exit code, the summary and the output.
fn run(name: &str, args: &[&str]) -> (i32, Value, PathBuf) {
    common::run_scenario("grasp", name, args)
}

fn checks(s: &Value) -> &Vec<Value> {
    s["checks"].as_array().unwrap()
}

fn failing(s: &Value) -> Vec<String> {
    checks(s)
        .iter()
        .filter(|c| c["pass"] != Value::Bool(true))
        .map(|c| format!("{} = {} ({})", c["name"], c["value"], c["note"]))
        .collect()
}

fn metric(s: &Value, name: &str) -> f64 {
    s["metrics"][name].as_f64().unwrap_or(f64::NAN)
}

#[test]
fn nominal_grasp_passes_every_check_and_writes_its_log_plots_and_scene() {
    let (code, s, out) = run("nominal", &[]);
    assert_eq!(failing(&s), Vec::<String>::new());
    assert_eq!(code, 0);
    for name in [
        "approach_base_travel_m",
        "lifted_object_error_max_m",
        "push_1_object_error_max_m",
        "twist_2_object_error_max_m",
        "push_down_box_yield_m",
        "push_down_object_error_after_return_m",
        "pad_slip_max_m",
        "pad_contact_lost_s",
        "pad_friction_use_of_assumed_cone",
        "plant_contact_failures",
        "grasp_aborted",
    ] {
        assert!(checks(&s).iter().any(|c| c["name"] == name), "{name}");
    }
    for f in [
        "object_position.png",
        "slip.png",
        "pad_forces.png",
        "commanded_grasp.png",
        "replay.html",
    ] {
        assert!(out.join(f).exists(), "{f} written");
    }
    // The hands really carry the box: lifted 10 cm, the table no longer pushes it. Every cell
    // of the log is a number (the box's error is from where it is told to rest before the
    // grasp closes, from the grasp's target after).
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, z, table) = (col("t [s]"), col("box z [m]"), col("support_normal [N]"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    // Issue 14: the box's error used to be NaN for the 800 rows before the lift. It is now the
    // distance from the box to the logged target at every row, the rest pose included.
    let (bx, tx, e) = (
        col("box x [m]"),
        col("box target_x [m]"),
        col("box error_from_target [m]"),
    );
    for r in &rows {
        let d = ((r[bx] - r[tx]).powi(2)
            + (r[bx + 1] - r[tx + 1]).powi(2)
            + (r[bx + 2] - r[tx + 2]).powi(2))
        .sqrt();
        // log.csv writes shortest round-trip floats, so this is the same distance computed
        // twice from the same numbers: round-off on O(1) m (measured 0); 1e-12.
        assert!((r[e] - d).abs() < 1e-12, "t = {}: {} vs {d}", r[t], r[e]);
    }
    assert_no_null_or_nan(&s, "summary");
    let row = rows.iter().find(|r| r[t] >= 13.0).unwrap();
    // Held between the lift's end (11 s) and the first push (14 s): at the lift's target,
    // 0.333 m + 0.1 m, to the file's 1 cm (lifted_object_error_max_m; measured 0.4 mm low).
    assert!(
        (row[z] - (0.333 + 0.1)).abs() < 0.01,
        "box at z = {}",
        row[z]
    );
    assert_eq!(row[table], 0.0);
    // The replay shows the table (static) and the box (moving, lifted).
    let replay: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("replay.json")).unwrap()).unwrap();
    let scene = replay["scene"].as_array().unwrap();
    let table = scene.iter().find(|b| b["name"] == "table").unwrap();
    assert_eq!(table["centre"].as_array().unwrap().len(), 1);
    let boxes = scene.iter().find(|b| b["name"] == "box").unwrap();
    let zs: Vec<f64> = boxes["centre"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c[2].as_f64().unwrap())
        .collect();
    assert_eq!(zs.len(), rows.len());
    // Its highest: lifted to within the hold's 1 cm of 0.433 m, and never more than the
    // pushes' 2 cm object error above it (measured 0.434 m).
    let top = zs.iter().cloned().fold(0.0, f64::max);
    assert!(top > 0.423 && top < 0.453, "box at most at z = {top}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn grasp_holds_through_the_base_pushes_for_box_mass_and_friction_variations() {
    // Shortened to the end of the base's pushes and twists (22 s): the push on the box is the
    // nominal run's.
    for set in [
        "scene.object.mass=0.2",
        "scene.object.mass=0.5",
        "scene.contact.pad_friction=0.48",
        "scene.contact.pad_friction=0.72",
    ] {
        let (code, s, out) = run(set, &["--set", set, "--duration", "22"]);
        let fails = failing(&s);
        // Only the push-down's checks, after the end, are left not exercised.
        assert!(
            fails
                .iter()
                .all(|f| f.contains("push_down") && f.contains("not exercised")),
            "with {set}: {fails:?}"
        );
        assert_eq!(fails.len(), 2, "with {set}: {fails:?}");
        assert_eq!(code, 1, "with {set}");
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn a_box_too_heavy_for_the_friction_is_let_go_before_the_lift_and_never_dropped() {
    // 2 pads × μ 0.4 (0.5 assumed × 0.8 margin) × 18 N hold 14.4 N: 1.47 kg at most.
    let (code, s, out) = run(
        "heavy",
        &["--set", "scene.object.mass=1.6", "--duration", "12"],
    );
    assert_eq!(code, 1);
    let aborted = checks(&s)
        .iter()
        .find(|c| c["name"] == "grasp_aborted")
        .unwrap();
    assert_eq!(aborted["pass"], Value::Bool(false));
    let at = metric(&s, "grasp_aborted_at_s");
    let scenario = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    let t: toml::Table = toml::from_str(&scenario).unwrap();
    let ph = &t["phases"];
    let f = |p: &str, k: &str| ph[p][k].as_float().unwrap();
    let lift = f("approach", "start")
        + f("approach", "duration")
        + f("close", "duration")
        + f("squeeze", "duration");
    assert!(at < lift, "aborted at {at} s, the lift starts at {lift} s");
    // Never lifted, never dropped: the box stays on the table.
    let rise = metric(&s, "box_rise_after_lift_m");
    let drop = metric(&s, "box_drop_after_lift_m");
    // Let go before any pad pressed: the box rests on the table's springs, their ringing long
    // gone, and moves by round-off (measured 6e-15 m). A pad's touch of 1 N would move it by
    // 25 µm on the 4e4 N/m of its corners: 1 µm.
    assert!(rise.abs() < 1e-6 && drop.abs() < 1e-6, "{rise} {drop}");
    let failing = failing(&s);
    assert!(
        !failing
            .iter()
            .any(|f| f.contains("diverged") || f.contains("iju_faults")),
        "{failing:?}"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_grasp_input_exits_2_and_names_the_key() {
    for (set, key) in [
        ("scene.object.mass=-1.0", "scene.object.mass"),
        ("grasp.friction_margin=1.5", "grasp.friction_margin"),
        ("phases.lift.after=\"lfit\"", "lfit"),
    ] {
        let out = std::env::temp_dir().join(format!("gid-grasp-{}-bad", std::process::id()));
        let o = Command::new(env!("CARGO_BIN_EXE_gid"))
            .args(["run", "grasp", "--out", out.to_str().unwrap()])
            .args(["--set", set])
            .current_dir(root())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{set}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(key), "{set}: {err}");
    }
}
