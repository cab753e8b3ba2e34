//! The replay page in a real headless browser (Debian's `chromium`), driven through the
//! DevTools protocol over `--remote-debugging-pipe` (NUL-separated JSON on file descriptors 3
//! and 4), so no WebSocket client is needed.
//!
//! Why these assertions are right: the page is meant to open offline, so any request the page's
//! own DevTools session sees besides the page's `file://` URL is a failure (the page also
//! carries a Content-Security-Policy forbidding every origin, whose violations are console
//! errors); a console error or uncaught exception is a failure; the scene must hold exactly one
//! object per `<visual>` element of the URDF, counted here from the file with roxmltree and not
//! with the viewer's own parser; the animation clock must advance while it plays; and a
//! screenshot of a blank or failed canvas has (near) zero pixel variance.
//!
//! Without chromium the test skips loudly, unless `GID_REQUIRE_BROWSER` is set (as `.ci/run`
//! does), when it fails.

mod common;

use std::path::Path;
use std::time::Duration;

use common::cdp::{base64_decode, browser_or_skip, png_variance, Browser};
use serde_json::json;

fn urdf_visual_elements(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).expect("urdf");
    let doc = roxmltree::Document::parse(&text).expect("xml");
    doc.descendants()
        .filter(|n| n.has_tag_name("visual") && n.parent().is_some_and(|p| p.has_tag_name("link")))
        .count()
}

#[test]
fn replay_of_mobile21_loads_offline_shows_every_visual_and_plays() {
    let Some(exe) =
        browser_or_skip("replay_of_mobile21_loads_offline_shows_every_visual_and_plays")
    else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("gid-viewer-browser-{}", std::process::id()));
    let (replay, _) = common::synthetic_replay(6.0, 100.0);
    gid_viewer::write_replay(&dir, &replay).expect("write replay");
    let page = dir.join("replay.html").canonicalize().expect("page");
    let url = format!("file://{}", page.display());

    let mut b = Browser::launch(&exe);
    b.open(&url, "window.gidReplay && window.gidReplay.ready");

    let visuals = urdf_visual_elements(&common::mobile21());
    assert_eq!(
        visuals, 28,
        "mobile21.urdf's <visual> count changed: update this test"
    );
    assert_eq!(b.eval("gidReplay.visualCount"), json!(visuals));
    assert_eq!(b.eval("gidReplay.sceneObjectCount()"), json!(visuals));
    assert_eq!(b.eval("gidReplay.fallbackCount"), json!(0));
    assert_eq!(
        b.eval("gidReplay.overlayCounts()"),
        json!({"arrows": 2, "targets": 1, "contacts": 2, "boxes": 2, "com": 1})
    );

    // The clock advances while playing, and something is drawn.
    let ta = b.eval("gidReplay.time()").as_f64().expect("time");
    std::thread::sleep(Duration::from_millis(1500));
    let tb = b.eval("gidReplay.time()").as_f64().expect("time");
    // 1.5 s of wall time at 1x: the page's clock steps with the frames a headless browser on
    // a loaded machine draws (measured 0.6 s of replay time in 15 frames); 0.05 s, five of
    // the replay's 10 ms frames, says only that it moves.
    assert!(
        tb > ta + 0.05,
        "animation time did not advance: {ta} then {tb}"
    );
    let frames = b
        .eval("gidReplay.framesRendered()")
        .as_u64()
        .expect("frames");
    // Two frames: one drawn after another (15 measured in the 1.5 s).
    assert!(frames >= 2, "only {frames} WebGL frames drawn");

    // Jumping to a check seeks to its window's start.
    b.eval("gidReplay.pause(), gidReplay.jumpToCheck(0)");
    let t = b.eval("gidReplay.time()").as_f64().expect("time");
    // The window's start as written (4.0 in the synthetic replay), exact in the page's f64
    // (measured 0); 1e-6 s is far below the 10 ms between frames a wrong seek would show.
    assert!(
        (t - 4.0).abs() < 1e-6,
        "jumpToCheck(0) went to {t}, not 4.0"
    );
    b.eval("gidReplay.seek(2.5), gidReplay.setSpeed(10)");
    assert_eq!(
        b.eval("gidReplay.speed()"),
        json!(4),
        "speed is clamped to 4x"
    );
    if let Ok(js) = std::env::var("GID_REPLAY_EVAL") {
        b.eval(&js);
    }
    b.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))");

    let shot = b.page("Page.captureScreenshot", json!({"format": "png"}));
    let png = base64_decode(shot["data"].as_str().expect("png data"));
    if let Ok(path) = std::env::var("GID_REPLAY_SCREENSHOT") {
        std::fs::write(&path, &png).expect("write screenshot");
        eprintln!("screenshot written to {path}");
    }
    let (var, w, h) = png_variance(&png);
    assert_eq!((w, h), (1280, 800));
    // A blank or one-colour canvas has a luminance variance of ~0; the drawn robot, floor and
    // overlays 3400 (measured): 100 tells the two apart with a factor 30 to spare.
    assert!(
        var > 100.0,
        "screenshot looks blank: luminance variance {var:.1}"
    );

    b.drain(Duration::from_millis(300));
    let errors = b.errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    let requests = b.requests_except(&url);
    assert!(
        requests.is_empty(),
        "the page made network requests: {requests:#?}"
    );
    assert!(
        b.events
            .iter()
            .any(|e| e["method"] == "Network.requestWillBeSent"),
        "no Network event at all: the request check would see nothing"
    );
    drop(b);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The detectors themselves: a page that logs an error and loads an image from a (refused)
/// local port must be caught by both, or the test above could pass by seeing nothing.
#[test]
fn the_browser_checks_catch_a_console_error_and_a_request() {
    let Some(exe) = browser_or_skip("the_browser_checks_catch_a_console_error_and_a_request")
    else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("gid-viewer-control-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let page = dir.join("bad.html");
    std::fs::write(
        &page,
        "<!DOCTYPE html><html><body><img src=\"http://127.0.0.1:9/x.png\"><script>console.error('boom')</script></body></html>",
    )
    .expect("write");
    let url = format!("file://{}", page.canonicalize().expect("page").display());
    let mut b = Browser::launch(&exe);
    b.page("Page.navigate", json!({"url": url}));
    b.wait_event("Page.loadEventFired", Duration::from_secs(60));
    b.drain(Duration::from_millis(500));
    let errors = b.errors();
    assert!(
        errors.iter().any(|e| e.contains("boom")),
        "console.error not seen: {errors:#?}"
    );
    let requests = b.requests_except(&url);
    assert_eq!(requests, vec!["http://127.0.0.1:9/x.png".to_string()]);
    drop(b);
    let _ = std::fs::remove_dir_all(&dir);
}
