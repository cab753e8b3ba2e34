//! `gid run SCENARIO --only EVENT`: the other events and their checks go; a name the scenario
//! does not have, or a scenario kind without events, exits 2 naming why.

use serde_json::Value;

mod common;
use common::gid;

#[test]
fn only_the_push_and_its_checks_run() {
    let out = std::env::temp_dir().join(format!("gid-only-{}", std::process::id()));
    let (code, _, err) = gid(&[
        "run",
        "interaction",
        "--only",
        "push",
        "--duration",
        "1.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(matches!(code, 0 | 1), "exit {code}: {err}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let names: Vec<&str> = s["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(names.iter().any(|n| n.starts_with("push_")), "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.starts_with("twist_") || n.starts_with("pull_")),
        "{names:?}"
    );
    let header = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.contains("push force_x [N]") && !header.contains("twist"),
        "{header}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_unknown_event_or_a_kind_without_events_exits_2() {
    let (code, _, e) = gid(&[
        "run",
        "interaction",
        "--only",
        "shove",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(code, 2);
    assert!(e.contains("shove") && e.contains("push"), "{e}");
    let (code, _, e) = gid(&[
        "run",
        "iju-angle",
        "--only",
        "push",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(code, 2);
    assert!(e.contains("--only") && e.contains("iju-angle"), "{e}");
}
