//! `gid run SCENARIO --only EVENT`: the other events and their checks go; a name the scenario
//! does not have, or a scenario kind without events, exits 2 naming why.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

#[test]
fn only_the_push_and_its_checks_run() {
    let out = std::env::temp_dir().join(format!("gid-only-{}", std::process::id()));
    let o = gid(&[
        "run",
        "interaction",
        "--only",
        "push",
        "--duration",
        "1.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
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
    let o = gid(&[
        "run",
        "interaction",
        "--only",
        "shove",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("shove") && e.contains("push"), "{e}");
    let o = gid(&[
        "run",
        "iju-angle",
        "--only",
        "push",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--only") && e.contains("iju-angle"), "{e}");
}
