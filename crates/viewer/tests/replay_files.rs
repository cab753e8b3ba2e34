//! `replay.json` and `replay.html` on disk: what a run writes and `gid replay` rebuilds.

mod common;

use gid_viewer::{read_replay, rebuild_replay, render_html, write_replay, Replay, UrdfVisuals};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("gid-viewer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The size budget of issue 15: the 16.5 s interaction run, logged at 100 Hz, in at most 5 MB.
#[test]
fn a_16_5_s_100_hz_mobile21_replay_is_under_5_mb() {
    let (replay, model) = common::synthetic_replay(16.5, 100.0);
    assert_eq!(replay.len(), 1651);
    let visuals = UrdfVisuals::read(common::mobile21()).expect("visuals");
    let html = render_html(&replay, &model, &visuals).expect("render");
    eprintln!(
        "16.5 s x 100 Hz mobile21 replay: {} bytes ({} frames, {} visuals)",
        html.len(),
        replay.len(),
        visuals.visuals.len()
    );
    // Issue 15's budget itself, not a physical size.
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    // Every frame is kept at this rate (no thinning note).
    assert!(!html.contains("frames is shown"));
}

/// A replay logged at 1 kHz is thinned to stay in budget, and the page says so.
#[test]
fn a_1_khz_replay_is_thinned_to_the_budget() {
    let (replay, model) = common::synthetic_replay(16.5, 1000.0);
    let visuals = UrdfVisuals::read(common::mobile21()).expect("visuals");
    let html = render_html(&replay, &model, &visuals).expect("render");
    eprintln!("16.5 s x 1 kHz mobile21 replay: {} bytes", html.len());
    // The same budget, met by thinning.
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    assert!(html.contains("frames is shown"));
}

#[test]
fn write_then_rebuild_gives_the_same_page() {
    let dir = tmp("rebuild");
    let (replay, _) = common::synthetic_replay(1.0, 50.0);
    write_replay(&dir, &replay).expect("write");
    let back: Replay = read_replay(&dir.join("replay.json")).expect("read");
    // Exact: gid-viewer turns on serde_json's float_roundtrip.
    assert!(
        back == replay,
        "replay.json does not read back as the replay written"
    );
    let first = std::fs::read(dir.join("replay.html")).expect("html");
    std::fs::remove_file(dir.join("replay.html")).expect("rm");
    rebuild_replay(&dir).expect("rebuild");
    assert_eq!(std::fs::read(dir.join("replay.html")).expect("html"), first);
    // No element that loads anything (three.js mentions URLs in comments and strings; the
    // browser test checks that nothing is requested).
    let html = String::from_utf8(first).expect("utf8");
    for needle in ["<link", "<img", "<iframe", "<script src", "@import"] {
        assert!(!html.contains(needle), "the page contains '{needle}'");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_replay_that_does_not_fit_the_model_is_refused_by_name() {
    let (mut replay, model) = common::synthetic_replay(0.1, 100.0);
    let visuals = UrdfVisuals::read(common::mobile21()).expect("visuals");
    replay.q[3].pop();
    let e = render_html(&replay, &model, &visuals).expect_err("short q");
    assert_eq!(
        e.to_string(),
        format!(
            "replay: frame 3: q has {} values, the model's nq is {}",
            model.nq - 1,
            model.nq
        )
    );
    let (mut replay, _) = common::synthetic_replay(0.1, 100.0);
    replay.joint_names[4] = "elbow".into();
    let e = render_html(&replay, &model, &visuals).expect_err("names");
    assert!(
        e.to_string()
            .contains("first difference at joint 4 ('elbow'"),
        "{e}"
    );
    let (mut replay, _) = common::synthetic_replay(0.1, 100.0);
    replay.arrows[0].vector.pop();
    let e = render_html(&replay, &model, &visuals).expect_err("arrow");
    assert_eq!(
        e.to_string(),
        "replay: arrow 'push' has 10 entries for 11 frames"
    );
}

#[test]
fn a_missing_urdf_names_every_place_tried() {
    let dir = tmp("missing");
    let (mut replay, _) = common::synthetic_replay(0.1, 100.0);
    replay.urdf = "robots/nowhere.urdf".into();
    let e = write_replay(&dir, &replay).expect_err("missing urdf");
    let msg = e.to_string();
    assert!(
        msg.starts_with("replay's URDF 'robots/nowhere.urdf' not found (tried "),
        "{msg}"
    );
    assert!(
        dir.join("replay.json").is_file(),
        "replay.json is written before rendering"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
