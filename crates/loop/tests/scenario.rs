//! Scenarios as data: bad files are refused with the file, key and reason named; a check whose
//! window holds no sample fails as not exercised; a short panda run gives the checks it declares.

use std::path::{Path, PathBuf};

use gid_loop::scenario::{self, Scenario};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn panda_table() -> toml::Table {
    std::fs::read_to_string(scenarios().join("panda-impedance.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

fn load(t: toml::Table) -> Result<Scenario, String> {
    Scenario::from_table(t, "test.toml", &scenarios()).map_err(|e| e.to_string())
}

#[test]
fn an_unknown_key_is_refused_with_the_file_and_the_key() {
    let mut t = panda_table();
    t.insert("durration".into(), toml::Value::Float(1.0));
    let e = load(t).unwrap_err();
    assert!(e.contains("test.toml") && e.contains("durration"), "{e}");
    let mut t = panda_table();
    let ev = t["events"]["hand_push"].as_table().unwrap().clone();
    let mut ev2 = ev.clone();
    ev2.insert("forse".into(), toml::Value::Float(1.0));
    t["events"]
        .as_table_mut()
        .unwrap()
        .insert("hand_push".into(), ev2.into());
    let e = load(t).unwrap_err();
    assert!(e.contains("forse"), "{e}");
}

#[test]
fn a_check_naming_a_missing_event_is_refused_by_name() {
    let mut t = panda_table();
    t["checks"]["hand_push_hand_travel_m"]
        .as_table_mut()
        .unwrap()
        .insert("event".into(), "no_such_event".into());
    let e = load(t).unwrap_err();
    assert!(
        e.contains("checks.hand_push_hand_travel_m") && e.contains("no_such_event"),
        "{e}"
    );
}

#[test]
fn a_check_naming_a_missing_link_is_refused_by_name_when_run() {
    let mut t = panda_table();
    t["checks"]["elbow_push_hand_position_error_max_m"]
        .as_table_mut()
        .unwrap()
        .insert("link".into(), "no_such_link".into());
    t.insert("duration".into(), toml::Value::Float(0.01));
    let sc = load(t).unwrap();
    let e = scenario::run(&sc).unwrap_err().to_string();
    assert!(
        e.contains("no_such_link") && e.contains("panda.urdf"),
        "{e}"
    );
}

#[test]
fn a_check_without_a_threshold_or_with_two_is_refused() {
    let mut t = panda_table();
    t["checks"]["hand_push_hand_travel_m"]
        .as_table_mut()
        .unwrap()
        .insert("at_most".into(), toml::Value::Float(1.0));
    let e = load(t).unwrap_err();
    assert!(e.contains("one finite threshold"), "{e}");
}

#[test]
fn a_check_whose_window_holds_no_sample_fails_as_not_exercised() {
    // Cut the run before the elbow push: its checks have no sample and must fail, never pass
    // on a default value; the hand push's checks, whose windows ran, have values.
    let mut t = panda_table();
    t.insert("duration".into(), toml::Value::Float(3.5));
    let sc = load(t).unwrap();
    let r = scenario::run(&sc).unwrap();
    let get = |n: &str| r.checks.iter().find(|c| c.name == n).unwrap().clone();
    for n in [
        "elbow_push_elbow_travel_m",
        "elbow_push_hand_position_error_max_m",
        "elbow_push_hand_error_after_return_m",
        "hand_push_hand_error_after_return_m",
    ] {
        let c = get(n);
        assert!(!c.pass && c.value.is_none(), "{n}: {c:?}");
        assert!(
            c.note.as_deref().unwrap_or("").contains("not exercised"),
            "{c:?}"
        );
    }
    let c = get("hand_push_hand_travel_m");
    // The file's own threshold (`at_least = 0.02`): the check passes by its rule.
    assert!(c.value.is_some_and(|v| v > 0.02) && c.pass, "{c:?}");
    // The log holds the declared signals, one row per 10 ms.
    assert!(r
        .log
        .headers
        .iter()
        .any(|h| h == "panda_hand position_error [m]"));
    let rows = r.log.rows().count();
    // 3.5 s at 10 ms is 350 intervals, 351 rows with t = 0; one row either way for where the
    // last tick of a 0.25 ms board rounds.
    assert!((350..=352).contains(&rows), "{rows}");
}

fn grasp_table() -> toml::Table {
    std::fs::read_to_string(scenarios().join("grasp.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn the_grasp_file_chains_its_phases_and_refuses_a_phase_on_a_missing_task() {
    let sc = load(grasp_table()).unwrap();
    let t = sc.timeline("grasp.toml").unwrap();
    assert_eq!(t["approach"], [0.5, 6.5]);
    assert_eq!(t["close"], [6.5, 8.0]);
    assert_eq!(t["squeeze"], [8.0, 9.0]);
    assert_eq!(t["lift"], [9.0, 11.0]);
    // A move of a task the controller does not have is refused when the run is built.
    let mut t = grasp_table();
    let mv = t["phases"]["approach"]["move"].as_table_mut().unwrap();
    let l = mv.remove("l_hand").unwrap();
    mv.insert("l_hnad".into(), l);
    t.insert("duration".into(), toml::Value::Float(0.01));
    let e = scenario::run(&load(t).unwrap()).unwrap_err().to_string();
    assert!(e.contains("phases.approach.move.l_hnad"), "{e}");
    // A grasp metric's window after a missing phase, or a grasp with no scene, is refused.
    let mut t = grasp_table();
    t["checks"]["pad_slip_max_m"]
        .as_table_mut()
        .unwrap()
        .insert("phase".into(), "lfit".into());
    let e = load(t).unwrap_err();
    assert!(
        e.contains("checks.pad_slip_max_m") && e.contains("lfit"),
        "{e}"
    );
    let mut t = grasp_table();
    t.remove("scene");
    let e = load(t).unwrap_err();
    assert!(e.contains("grasp") && e.contains("[scene]"), "{e}");
}

#[test]
fn the_grasp_table_refuses_an_unknown_key_and_names_a_wrong_type() {
    // `[grasp]` takes its squeeze and release keys from a flattened table: both halves still
    // refuse what neither knows, and a value of the wrong type names its key.
    let mut t = grasp_table();
    t["grasp"]
        .as_table_mut()
        .unwrap()
        .insert("squeez".into(), toml::Value::Float(1.0));
    let e = load(t).unwrap_err();
    assert!(e.contains("grasp.toml") || e.contains("test.toml"), "{e}");
    assert!(e.contains("squeez"), "{e}");
    let mut t = grasp_table();
    t["grasp"]
        .as_table_mut()
        .unwrap()
        .insert("friction".into(), "high".into());
    let e = load(t).unwrap_err();
    assert!(e.contains("friction"), "{e}");
    // The file as given loads, its limits read through the flattened table.
    let sc = load(grasp_table()).unwrap();
    let g = sc.grasp.as_ref().unwrap();
    assert!(g.limits.friction > 0.0 && g.limits.max_normal_force > g.limits.min_normal_force);
}
