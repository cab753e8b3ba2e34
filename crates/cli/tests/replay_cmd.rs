//! `gid replay OUT_DIR` as a user runs it: the page rebuilt from `replay.json`, its path on
//! stdout, and exit status 2 with a message naming the file when there is no replay.

use std::path::PathBuf;

use gid_rbd::{BaseKind, Model, UrdfOptions};
use gid_viewer::{ArrowKind, Replay};

mod common;
use common::{gid, root};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gid-cli-replay-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

#[test]
fn replay_rebuilds_the_page_from_replay_json() {
    let dir = tmp("ok");
    // A relative URDF path is resolved against the run directory first, then the working one.
    let urdf = "robots/mobile21.urdf";
    let locked = ["l_wheel_joint", "r_wheel_joint"];
    let options = UrdfOptions {
        base: BaseKind::Planar,
        locked_joints: locked.iter().map(|s| s.to_string()).collect(),
    };
    let model = Model::from_urdf_file(root().join(urdf), &options).expect("model");
    let mut replay = Replay::new("cli", urdf, BaseKind::Planar, &locked, &model);
    let q = gid_rbd::neutral(&model);
    for k in 0..20 {
        replay.frame(k as f64 * 0.05, &q).arrow(
            "push",
            "r_palm",
            ArrowKind::Force,
            [0.2, -0.2, 0.5],
            [0.0, 5.0, 0.0],
        );
    }
    let json = serde_json::to_string(&replay).expect("json");
    std::fs::write(dir.join("replay.json"), json).expect("write");

    let d = dir.to_str().expect("utf-8 tmp path");
    let (code, out, err) = gid(&["replay", d]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), dir.join("replay.html").display().to_string());
    let html = std::fs::read_to_string(dir.join("replay.html")).expect("page");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("<title>cli — gid replay</title>"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_without_replay_json_exits_2_naming_the_file() {
    let dir = tmp("missing");
    let d = dir.to_str().expect("utf-8 tmp path");
    let (code, out, err) = gid(&["replay", d]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    let file = dir.join("replay.json");
    assert!(
        err.starts_with(&format!("gid replay: {}: ", file.display())),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
