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
        &[
            "--set",
            "events.push.start=0.3",
            "--set",
            "events.push.duration=0.6",
        ],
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
    let travel = checks
        .iter()
        .find(|c| c["name"] == "push_base_travel_m")
        .unwrap()["value"]
        .as_f64()
        .unwrap();
    // The push cut to 0.6 s (40 N): a tenth of the file's 5 cm check for the 2 s push says only
    // that the plant and the controller are connected.
    assert!(travel > 0.005, "{travel}");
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
        &[
            "--set",
            "events.push.start=0.3",
            "--set",
            "events.push.duration=0.6",
        ],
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
    assert_eq!(
        run(&dir, &["--set", "controller.task.r_hand.stiffness=fast"]),
        2
    );
    assert_eq!(
        run(&dir, &["--set", "events.push.link=\"no_such_link\""]),
        2
    );
    // A spring and a force on one push, or spring values without a stiffness.
    assert_eq!(run(&dir, &["--set", "events.pull.stiffness=300.0"]), 2);
    assert_eq!(
        run(&dir, &["--set", "events.pull.velocity=[0.1,0.0,0.0]"]),
        2
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs the full `interaction` scenario with `args` into a directory of its own, asserts that it
/// ran (exit 0: every check passed; 1: some check failed; anything else is not a run), and
/// returns the directory and its summary.json.
fn full_run(tag: &str, args: &[&str]) -> (PathBuf, Value) {
    let dir = std::env::temp_dir().join(format!("gid-interaction-{tag}-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(["run", "interaction", "--out", dir.to_str().unwrap()])
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0) | Some(1)),
        "{tag}: exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let s = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap());
    (dir, s.unwrap())
}

/// The value of the check `name` in a run's summary.json.
fn check_value(s: &Value, name: &str) -> f64 {
    s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .and_then(|c| c["value"].as_f64())
        .unwrap_or_else(|| panic!("no value for check {name}"))
}

/// Runs the full `interaction` scenario with `overrides` and returns the checks of its
/// summary.json that fail, the real-time factor left out: it measures this machine (and whatever
/// else runs on it), not the physics, and is reported by the run instead.
fn failed_physical_checks(tag: &str, overrides: &[&str]) -> Vec<Value> {
    let args: Vec<&str> = overrides.iter().flat_map(|o| ["--set", o]).collect();
    let (dir, s) = full_run(tag, &args);
    std::fs::remove_dir_all(&dir).ok();
    let checks = s["checks"].as_array().unwrap();
    assert!(checks.len() > 20, "{tag}: only {} checks", checks.len());
    checks
        .iter()
        .filter(|c| c["name"] != "real_time_factor" && c["pass"] != true)
        .cloned()
        .collect()
}

#[test]
fn the_nominal_interaction_experiment_passes_every_check() {
    // Section VI-B as the scenario file states it: push, twist and pull, every physical check of
    // summary.json with its threshold.
    let failed = failed_physical_checks("nominal", &[]);
    assert!(failed.is_empty(), "failed checks: {failed:?}");
}

// Issue 5's robustness: the same checks hold when each interaction (push, twist, pull) is 25 %
// stronger or weaker, one at a time, and when every link of the plant is 10 % heavier or
// lighter while the controller keeps its nominal model.

fn assert_variation_passes(tag: &str, overrides: &[&str]) {
    let failed = failed_physical_checks(tag, overrides);
    assert!(failed.is_empty(), "{tag}: failed checks: {failed:?}");
}

#[test]
fn the_checks_hold_with_plant_masses_10_percent_heavier() {
    assert_variation_passes("mass-1.1", &["plant.mass_scale=1.1"]);
}

#[test]
fn the_checks_hold_with_plant_masses_10_percent_lighter() {
    assert_variation_passes("mass-0.9", &["plant.mass_scale=0.9"]);
}

#[test]
fn the_checks_hold_with_the_push_25_percent_stronger() {
    assert_variation_passes("push-1.25", &["events.push.force=[50.0,0.0,0.0]"]);
}

#[test]
fn the_checks_hold_with_the_push_25_percent_weaker() {
    assert_variation_passes("push-0.75", &["events.push.force=[30.0,0.0,0.0]"]);
}

#[test]
fn the_checks_hold_with_the_twist_25_percent_stronger() {
    assert_variation_passes("twist-1.25", &["events.twist.torque=[0.0,0.0,7.5]"]);
}

#[test]
fn the_checks_hold_with_the_twist_25_percent_weaker() {
    assert_variation_passes("twist-0.75", &["events.twist.torque=[0.0,0.0,4.5]"]);
}

#[test]
fn the_checks_hold_with_the_pull_25_percent_stronger() {
    assert_variation_passes("pull-1.25", &["events.pull.force=[18.75,0.0,0.0]"]);
}

#[test]
fn the_checks_hold_with_the_pull_25_percent_weaker() {
    assert_variation_passes("pull-0.75", &["events.pull.force=[11.25,0.0,0.0]"]);
}

// Issue 13: twice the catalogue friction on every drive of the plant (the controller still
// compensates 70 % of the catalogue value): the wheels' breakaway doubles to 8.6 N, and every
// check, the base's travel along the push and the pull included, still holds.
#[test]
fn the_checks_hold_with_twice_the_plant_friction() {
    assert_variation_passes("friction-2", &["plant.friction_scale=2.0"]);
}

// Issue 13: VI-B's pull on the other hand, run alone. The pull checks name the pulled hand by
// the event's link and the other one by `link`, which follows the event to the right hand.
#[test]
fn a_pull_on_the_left_hand_alone_moves_it_and_the_base_and_the_right_hand_holds() {
    let args = [
        "--only",
        "pull",
        "--set",
        "events.pull.link=\"l_palm\"",
        "--set",
        "checks.pull_other_hand_position_error_max_m.link=\"r_palm\"",
        "--set",
        "checks.pull_other_hand_error_after_return_m.link=\"r_palm\"",
    ];
    let (dir, s) = full_run("left-pull", &args);
    std::fs::remove_dir_all(&dir).ok();
    let checks = s["checks"].as_array().unwrap();
    let value = |name: &str| {
        checks
            .iter()
            .find(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("no check {name}: {checks:?}"))
    };
    // The checks read the links the event and the overrides name, and all hold.
    assert_eq!(value("pull_hand_travel_m")["link"], "l_palm");
    assert_eq!(
        value("pull_other_hand_position_error_max_m")["link"],
        "r_palm"
    );
    assert_eq!(value("pull_base_travel_m")["link"], "base_link");
    let failed: Vec<_> = checks.iter().filter(|c| c["pass"] != true).collect();
    assert!(failed.is_empty(), "failed checks: {failed:?}");
    assert!(checks
        .iter()
        .all(|c| !c["name"].as_str().unwrap().starts_with("push_")));
}

// Beyond the variations: half the plant's joint friction and 10 % lighter links make the
// twist turn the base 19°, which stretches the left arm until its shoulder and elbow yaw axes
// nearly align. The mode between them (the upper arm turning about its length) is light on two
// stiff gear springs; integrated explicitly it blew up within 10 ms (53 J from nothing), and
// every later check was lost. The plant takes the gear springs implicitly on the link side.
#[test]
fn a_twist_that_stretches_an_arm_nearly_singular_stays_bounded() {
    assert_variation_passes(
        "stretched-arm",
        &["plant.friction_scale=0.5", "plant.mass_scale=0.9"],
    );
}

// The pull as a person would do it: holding the hand by a spring (300 N/m) and walking the
// target off at 6 cm/s for 2 s; the spring's force grows to 21 N. The hand follows and yields at
// least 3 cm, the base comes along, the head stays and everything returns: the same checks as the
// force pull. (At 5 cm/s the force peaks lower and the base moves only 0.8 cm: its wheels'
// friction holds it.)
#[test]
fn a_pull_by_a_spring_toward_a_moving_target_passes_the_same_checks() {
    assert_variation_passes(
        "spring-pull",
        &[
            "events.pull.force=[0.0,0.0,0.0]",
            "events.pull.stiffness=300.0",
            "events.pull.damping=20.0",
            "events.pull.velocity=[0.06,0.0,0.0]",
        ],
    );
}

// Minutes of simulated time: the nominal scenario run for 3 minutes (the events are over after
// 13 s). The loop neither diverges nor drifts: after the events, kinetic energy stays in the
// micro-joules and both hands within 5 mm of their targets.
#[test]
fn three_minutes_of_the_closed_loop_stay_still_and_bounded() {
    let (dir, s) = full_run("long", &["--duration", "180"]);
    let check = |name: &str| check_value(&s, name);
    assert_eq!(check("simulation_diverged_at_s"), 0.0);
    assert_eq!(check("iju_faults"), 0.0);
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (ke, lh, rh) = (
        col("kinetic_energy [J]"),
        col("l_palm position_error [m]"),
        col("r_palm position_error [m]"),
    );
    let mut rows = 0;
    let mut t_last = 0.0;
    for line in lines {
        let r: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        t_last = r[0];
        if r[0] < 20.0 {
            continue;
        }
        rows += 1;
        // 7 s after the last event, standing still on 19.2 kg: 1e-4 J is 3 mm/s for the whole
        // robot; a drift or a limit cycle growing over the minutes would exceed it.
        assert!(r[ke] < 1e-4, "t = {} s: kinetic energy {} J", r[0], r[ke]);
        // The file's own return checks allow the hands 5 mm after an event: the same bound,
        // held for the 160 s after.
        assert!(
            r[lh] < 0.005 && r[rh] < 0.005,
            "t = {} s: hands {} m and {} m from their targets",
            r[0],
            r[lh],
            r[rh]
        );
    }
    // The run reached its 180 s (rows every 10 ms: 16 000 after 20 s).
    assert!(t_last > 179.0 && rows > 10_000, "log ends at {t_last} s");
}

// Issue 13, "a pull on either hand, in any horizontal direction": 15 N at 45° outward on the
// right palm, alone. Every check holds, the base's travel measured along the pull itself (it
// can only roll along its heading, so it must roll 1.4 cm for 1 cm along the pull).
#[test]
fn a_pull_45_degrees_outward_moves_the_hand_and_the_base_along_it() {
    assert_variation_passes(
        "pull-45-out",
        &["events.pull.force=[10.606602,-10.606602,0.0]"],
    );
}

// Finding 9 of tools/vib/README.md: a sideways force on a palm, through the level's coupled
// rows, turned the palm 39° (its orientation rows held 0.9 N m/rad) and the wrist's turn drove
// the hand and the base back 2 cm. At 10 N m/rad it turns about 4°; the bounds leave room for
// the plant's variations and none for the old behaviour: 10° (a quarter of it) and 5 mm of
// backward roll (a quarter of it, and under the 7 mm the wheels' stiction band allows).
#[test]
fn a_sideways_pull_on_a_palm_neither_turns_it_nor_rolls_the_base_back() {
    let (dir, summary) = full_run(
        "pull-sideways",
        &[
            "--only",
            "pull",
            "--set",
            "events.pull.force=[0.0,-15.0,0.0]",
        ],
    );
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (turn, bx) = (col("r_palm orientation_error [deg]"), col("base_x [m]"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    assert!(rows.len() > 100, "{} log rows", rows.len());
    let max_turn = rows.iter().map(|r| r[turn]).fold(0.0, f64::max);
    let start_x = rows[0][bx];
    let min_x = rows.iter().map(|r| r[bx] - start_x).fold(0.0, f64::min);
    assert!(max_turn < 10.0, "the palm turned {max_turn:.1}°");
    assert!(
        min_x > -0.005,
        "the base rolled back {:.1} mm",
        -min_x * 1e3
    );
    // And the pull did act: the palm is held at 300 N/m sideways, so 15 N moves it ~5 cm.
    let travel = summary["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "pull_hand_travel_m")
        .and_then(|c| c["value"].as_f64())
        .unwrap();
    assert!(travel > 0.04, "the palm moved {travel} m along the pull");
}

/// The waist's friction observer in closed loop: with the plant's friction doubled, a ×0.75
/// pull on the right palm leaves the hands off their targets 3 s after its release, held by
/// the waist's stiction; the observer (`[loop.friction_observer]`, on in the scenario) takes
/// at least half of that away. Measured in session 13: 4.5 mm without it (its limit set to
/// 0), 1.8 mm with it.
#[test]
fn the_waist_friction_observer_lets_the_hands_return_after_a_pull() {
    let after = |limit: &str| {
        let set = format!("loop.friction_observer.limit={limit}");
        let args = [
            "--only",
            "pull",
            "--duration",
            "6.5",
            "--set",
            "plant.friction_scale=2.0",
            "--set",
            "events.pull.force=[11.25,0.0,0.0]",
            "--set",
            "events.pull.start=1.0",
            "--set",
            &set,
        ];
        let (dir, s) = full_run(&format!("waist-observer-{limit}"), &args);
        std::fs::remove_dir_all(&dir).ok();
        check_value(&s, "pull_hand_error_after_return_m")
            .max(check_value(&s, "pull_other_hand_error_after_return_m"))
    };
    let (without, with) = (after("0.0"), after("2.0"));
    assert!(
        without > 0.003,
        "the stiction left only {without} m without the observer"
    );
    assert!(
        with < 0.5 * without,
        "with the observer {with} m, without {without} m"
    );
}
