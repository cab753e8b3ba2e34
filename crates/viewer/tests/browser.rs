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

use std::io::{BufRead, BufReader, Write};
use std::os::fd::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

extern "C" {
    fn dup2(old: i32, new: i32) -> i32;
    fn close(fd: i32) -> i32;
}

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GID_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for name in ["chromium", "chromium-browser"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// The browser, or `None` (after saying so) when the test may skip.
fn browser_or_skip(test: &str) -> Option<PathBuf> {
    match chromium() {
        Some(p) => Some(p),
        None if std::env::var_os("GID_REQUIRE_BROWSER").is_some() => {
            panic!("{test}: chromium not found and GID_REQUIRE_BROWSER is set")
        }
        None => {
            eprintln!(
                "SKIPPED {test}: chromium not found (install Debian's chromium; set GID_REQUIRE_BROWSER=1 to make this a failure)"
            );
            None
        }
    }
}

/// A headless chromium and one attached page session.
struct Browser {
    child: Child,
    tx: std::io::PipeWriter,
    rx: Receiver<Value>,
    next: u64,
    session: String,
    events: Vec<Value>,
    profile: PathBuf,
}

impl Browser {
    fn launch(exe: &Path) -> Browser {
        let profile = std::env::temp_dir().join(format!(
            "gid-viewer-chromium-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let _ = std::fs::remove_dir_all(&profile);
        std::fs::create_dir_all(&profile).expect("profile dir");
        let (cmd_r, cmd_w) = std::io::pipe().expect("pipe");
        let (ev_r, ev_w) = std::io::pipe().expect("pipe");
        let (a, b) = (cmd_r.as_raw_fd(), ev_w.as_raw_fd());
        let mut cmd = Command::new(exe);
        cmd.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--mute-audio",
            "--hide-scrollbars",
            // WebGL on the CPU: chromium no longer falls back to SwiftShader by itself.
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--window-size=1280,800",
            "--remote-debugging-pipe",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("about:blank")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        // SAFETY: between fork and exec only async-signal-safe calls (dup2, close) on fds we
        // own: the command pipe's read end becomes fd 3 and the event pipe's write end fd 4,
        // through fds 100/101 in case either already is 3 or 4.
        unsafe {
            cmd.pre_exec(move || {
                if dup2(a, 100) < 0 || dup2(b, 101) < 0 || dup2(100, 3) < 0 || dup2(101, 4) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                close(100);
                close(101);
                Ok(())
            });
        }
        let child = cmd.spawn().expect("chromium starts");
        drop(cmd_r);
        drop(ev_w);
        let (send, rx) = channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(ev_r);
            let mut buf = Vec::new();
            loop {
                buf.clear();
                match r.read_until(0, &mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(_) => {
                        if buf.last() == Some(&0) {
                            buf.pop();
                        }
                        if let Ok(v) = serde_json::from_slice::<Value>(&buf) {
                            if send.send(v).is_err() {
                                break;
                            }
                        }
                    }
                }
            }
        });
        let mut b = Browser {
            child,
            tx: cmd_w,
            rx,
            next: 0,
            session: String::new(),
            events: Vec::new(),
            profile,
        };
        let target = b.call(None, "Target.createTarget", json!({"url": "about:blank"}));
        let id = target["targetId"].as_str().expect("targetId").to_string();
        let att = b.call(
            None,
            "Target.attachToTarget",
            json!({"targetId": id, "flatten": true}),
        );
        b.session = att["sessionId"].as_str().expect("sessionId").to_string();
        for m in [
            "Runtime.enable",
            "Log.enable",
            "Network.enable",
            "Page.enable",
        ] {
            b.page(m, json!({}));
        }
        b.page(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": false}),
        );
        b
    }

    fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).expect("json");
        bytes.push(0);
        self.tx.write_all(&bytes).expect("write to chromium");
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let v = self
                .rx
                .recv_timeout(left)
                .unwrap_or_else(|_| panic!("no answer from chromium to {method}"));
            if v["id"].as_u64() == Some(id) {
                if let Some(e) = v.get("error") {
                    panic!("{method} failed: {e}");
                }
                return v["result"].clone();
            }
            self.events.push(v);
        }
    }

    fn page(&mut self, method: &str, params: Value) -> Value {
        let s = self.session.clone();
        self.call(Some(&s), method, params)
    }

    fn eval(&mut self, expr: &str) -> Value {
        let r = self.page(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!("{expr} threw: {e}");
        }
        r["result"]["value"].clone()
    }

    fn drain(&mut self, for_: Duration) {
        let end = Instant::now() + for_;
        while let Ok(v) = self
            .rx
            .recv_timeout(end.saturating_duration_since(Instant::now()))
        {
            self.events.push(v);
        }
    }

    fn wait_event(&mut self, method: &str, timeout: Duration) {
        if self.events.iter().any(|e| e["method"] == method) {
            return;
        }
        let end = Instant::now() + timeout;
        loop {
            let v = self
                .rx
                .recv_timeout(end.saturating_duration_since(Instant::now()))
                .unwrap_or_else(|_| panic!("no {method} from chromium"));
            let hit = v["method"] == method;
            self.events.push(v);
            if hit {
                return;
            }
        }
    }

    /// Requests the page made other than to `allowed`.
    fn requests_except(&self, allowed: &str) -> Vec<String> {
        self.events
            .iter()
            .filter(|e| e["method"] == "Network.requestWillBeSent")
            .map(|e| {
                e["params"]["request"]["url"]
                    .as_str()
                    .unwrap_or("?")
                    .to_string()
            })
            .filter(|u| u != allowed)
            .collect()
    }

    /// Console errors, uncaught exceptions and error log entries.
    fn errors(&self) -> Vec<String> {
        let mut out = Vec::new();
        for e in &self.events {
            let p = &e["params"];
            match e["method"].as_str() {
                Some("Runtime.exceptionThrown") => {
                    out.push(format!("exception: {}", p["exceptionDetails"]))
                }
                Some("Runtime.consoleAPICalled")
                    if matches!(p["type"].as_str(), Some("error" | "assert")) =>
                {
                    out.push(format!("console.{}: {}", p["type"], p["args"]))
                }
                Some("Log.entryAdded") if p["entry"]["level"] == "error" => {
                    out.push(format!("log: {}", p["entry"]["text"]))
                }
                _ => {}
            }
        }
        out
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        self.next += 1;
        let mut bytes = serde_json::to_vec(&json!({"id": self.next, "method": "Browser.close"}))
            .unwrap_or_default();
        bytes.push(0);
        let _ = self.tx.write_all(&bytes);
        let end = Instant::now() + Duration::from_secs(10);
        while Instant::now() < end {
            if let Ok(Some(_)) = self.child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => 0,
    };
    let s: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    for c in s.chunks(4) {
        let n = c.iter().fold(0u32, |n, &b| (n << 6) | u32::from(val(b))) << (6 * (4 - c.len()));
        let pad = c.iter().filter(|&&b| b == b'=').count();
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad.min(2)]);
    }
    out
}

/// Luminance variance of a PNG, and its size.
fn png_variance(bytes: &[u8]) -> (f64, u32, u32) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    let ch = match info.color_type {
        png::ColorType::Rgba => 4,
        png::ColorType::Rgb => 3,
        other => panic!("unexpected png colour type {other:?}"),
    };
    let px = &buf[..info.buffer_size()];
    let lum: Vec<f64> = px
        .chunks_exact(ch)
        .map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    (var, info.width, info.height)
}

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
    b.page("Page.navigate", json!({"url": url}));
    b.wait_event("Page.loadEventFired", Duration::from_secs(90));
    let end = Instant::now() + Duration::from_secs(60);
    while b.eval("!!(window.gidReplay && window.gidReplay.ready)") != json!(true) {
        assert!(
            Instant::now() < end,
            "the page never became ready; errors: {:?}",
            b.errors()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(
        b.eval("gidReplay.webgl"),
        json!(true),
        "no WebGL: {:?}",
        b.errors()
    );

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
    assert!(
        tb > ta + 0.05,
        "animation time did not advance: {ta} then {tb}"
    );
    let frames = b
        .eval("gidReplay.framesRendered()")
        .as_u64()
        .expect("frames");
    assert!(frames >= 2, "only {frames} WebGL frames drawn");

    // Jumping to a check seeks to its window's start.
    b.eval("gidReplay.pause(), gidReplay.jumpToCheck(0)");
    let t = b.eval("gidReplay.time()").as_f64().expect("time");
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
