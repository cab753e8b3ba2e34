//! `gid run humanoid-stand` end to end (issue 16): humanoid38 on a free base stands on its
//! soles in the plant, its controller seeing only the encoders, the torque sensors and the
//! pelvis IMU; pushed at the pelvis forward (30 N) and sideways (20 N) it passes every check.
//! Pushed with ten times the force it falls, and the same checks say so.

use serde_json::Value;

mod common;

fn run(name: &str, args: &[&str]) -> (i32, Value) {
    let (code, s, _) = common::run_scenario("humanoid-stand", name, args);
    (code, s)
}

fn check<'a>(s: &'a Value, name: &str) -> &'a Value {
    s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

#[test]
fn the_humanoid_stands_through_both_pushes() {
    let (code, s) = run("nominal", &[]);
    let failing: Vec<String> = s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pass"] != Value::Bool(true))
        .map(|c| format!("{} = {} ({})", c["name"], c["value"], c["note"]))
        .collect();
    assert_eq!(failing, Vec::<String>::new());
    assert_eq!(code, 0);
    for name in [
        "sole_corner_lifted_s",
        "com_support_margin_min_m",
        "push_forward_com_error_after_3s_m",
        "push_side_com_error_after_3s_m",
        "left_sole_position_error_max_m",
        "push_side_right_hand_error_after_3s_m",
    ] {
        assert!(check(&s, name)["value"].is_number(), "{name} has no value");
    }
    // The pushes are felt: the centre of mass moves along each. Its impedance (k = 39.5 /s²)
    // yields F / (M k) to a push of F on the 90.7 kg robot: 8.4 mm for the 30 N, 5.6 mm for
    // the 20 N; 1 mm, a sixth of the smaller, says only that the push reached the CoM.
    for m in ["push_forward_com_travel_m", "push_side_com_travel_m"] {
        let x = s["metrics"][m].as_f64().unwrap();
        assert!(x > 1e-3, "{m} = {x}");
    }
}

#[test]
fn pushed_ten_times_harder_it_falls_and_the_checks_see_it() {
    let (code, s) = run(
        "300N",
        &[
            "--duration",
            "6",
            "--set",
            "events.push_forward.force=[300.0,0.0,0.0]",
        ],
    );
    assert_ne!(code, 0);
    for name in ["sole_corner_lifted_s", "push_forward_com_error_after_3s_m"] {
        let c = check(&s, name);
        assert!(c["value"].is_number() && c["pass"] == false, "{name}: {c}");
    }
    // Fallen, the robot lies on its body with no sole corner loaded: no support polygon, so
    // no margin (no -1.8e308 standing for one), and the check says so.
    let c = check(&s, "com_support_margin_min_m");
    assert!(c["value"].is_null() && c["pass"] == false, "{c}");
    let note = c["note"].as_str().unwrap_or_default();
    assert!(note.starts_with("no support"), "{c}");
    common::assert_no_null_or_nan(&s["metrics"], "metrics");
}
