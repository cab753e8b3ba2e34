//! A headless chromium driven through the DevTools protocol over `--remote-debugging-pipe`
//! (NUL-separated JSON on file descriptors 3 and 4), so no WebSocket client is needed. Shared
//! by gid-viewer's replay-page tests and gid-cli's `gid serve` test (included there by path).

#![allow(dead_code)]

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

pub fn chromium() -> Option<PathBuf> {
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
pub fn browser_or_skip(test: &str) -> Option<PathBuf> {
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
pub struct Browser {
    child: Child,
    tx: std::io::PipeWriter,
    rx: Receiver<Value>,
    next: u64,
    session: String,
    pub events: Vec<Value>,
    profile: PathBuf,
}

impl Browser {
    pub fn launch(exe: &Path) -> Browser {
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

    pub fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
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

    pub fn page(&mut self, method: &str, params: Value) -> Value {
        let s = self.session.clone();
        self.call(Some(&s), method, params)
    }

    /// Navigates to `url`, waits for its load and then for `ready` (a JavaScript expression)
    /// to be true, and asserts that the page has WebGL.
    pub fn open(&mut self, url: &str, ready: &str) {
        self.page("Page.navigate", json!({"url": url}));
        self.wait_event("Page.loadEventFired", Duration::from_secs(90));
        let end = Instant::now() + Duration::from_secs(90);
        while self.eval(&format!("!!({ready})")) != json!(true) {
            assert!(
                Instant::now() < end,
                "the page never got to {ready}; errors: {:?}",
                self.errors()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        assert_eq!(
            self.eval("gidReplay.webgl"),
            json!(true),
            "no WebGL: {:?}",
            self.errors()
        );
    }

    pub fn eval(&mut self, expr: &str) -> Value {
        let r = self.page(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!("{expr} threw: {e}");
        }
        r["result"]["value"].clone()
    }

    pub fn drain(&mut self, for_: Duration) {
        let end = Instant::now() + for_;
        while let Ok(v) = self
            .rx
            .recv_timeout(end.saturating_duration_since(Instant::now()))
        {
            self.events.push(v);
        }
    }

    pub fn wait_event(&mut self, method: &str, timeout: Duration) {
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
    pub fn requests_except(&self, allowed: &str) -> Vec<String> {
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
    pub fn errors(&self) -> Vec<String> {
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

pub fn base64_decode(s: &str) -> Vec<u8> {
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
pub fn png_variance(bytes: &[u8]) -> (f64, u32, u32) {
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
