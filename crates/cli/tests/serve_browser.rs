//! `gid serve` in a real headless browser (Debian's `chromium`): the page loads from the
//! server with no console error and no request but the page and its WebSocket, and a drag of
//! the right palm through the page's own input path (synthetic mouse events, picked by the
//! page's raycaster, sent over its WebSocket) moves the plant's palm toward the drag; released,
//! it returns. The palm is read from the server's `/state` (the plant's truth), not from the
//! page.
//!
//! Why the thresholds: the issue asks for at least 2 cm toward the drag; the interaction
//! scenario's own check has the hands back within 5 mm 3 s after a release, so 1 cm after 3 s
//! of simulated time is a loose "returns". Every wait is on simulated time (polled with a
//! generous wall-clock limit), so a slow machine only makes the test slower. The scripted
//! events are moved past the test's end (`--set`) so that only the drag acts.
//!
//! Without chromium the test skips loudly, unless `GID_REQUIRE_BROWSER` is set.

#[path = "../../viewer/tests/common/cdp.rs"]
mod cdp;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// The server, stopped by SIGINT when dropped (if the test did not stop it).
struct Server {
    child: Child,
    addr: String,
}

impl Server {
    fn start() -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gid"))
            .args(["serve", "interaction", "--port", "0"])
            .args(["--set", "events.push.start=1000.0"])
            .args(["--set", "events.twist.start=1000.0"])
            .args(["--set", "events.pull.start=1000.0"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("gid serve starts");
        let mut line = String::new();
        let stdout = child.stdout.as_mut().expect("stdout");
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("first line");
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|s| s.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        assert!(
            addr.starts_with("127.0.0.1:"),
            "listens on {addr}, not loopback"
        );
        Server { child, addr }
    }

    fn get(&self, path: &str) -> String {
        let mut s = TcpStream::connect(&self.addr).expect("connect");
        write!(s, "GET {path} HTTP/1.1\r\nHost: {}\r\n\r\n", self.addr).expect("request");
        let mut text = String::new();
        s.read_to_string(&mut text).expect("response");
        text.split_once("\r\n\r\n")
            .map(|x| x.1.to_string())
            .unwrap_or_default()
    }

    fn state(&self) -> Value {
        serde_json::from_str(&self.get("/state")).expect("state is JSON")
    }

    /// Waits until the simulated time reaches `t` [s]; returns the state then.
    fn wait_until(&self, t: f64) -> Value {
        let end = Instant::now() + Duration::from_secs(120);
        loop {
            let s = self.state();
            if s["t"].as_f64().is_some_and(|x| x >= t) {
                return s;
            }
            assert!(
                Instant::now() < end,
                "simulated time never reached {t}: {s}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn stop(&mut self) -> std::process::ExitStatus {
        // SAFETY: kill(2) on our own child's pid.
        unsafe {
            libc::kill(self.child.id() as i32, libc::SIGINT);
        }
        let end = Instant::now() + Duration::from_secs(20);
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return s;
            }
            assert!(Instant::now() < end, "gid serve did not stop on SIGINT");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn palm(s: &Value) -> [f64; 3] {
    let p = &s["links"]["r_palm"];
    [0, 1, 2].map(|i| p[i].as_f64().unwrap_or_else(|| panic!("no r_palm in {s}")))
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn mouse(b: &mut cdp::Browser, kind: &str, x: f64, y: f64) {
    b.page(
        "Input.dispatchMouseEvent",
        json!({"type": kind, "x": x, "y": y, "button": "left",
               "buttons": if kind == "mouseReleased" { 0 } else { 1 }, "clickCount": 1}),
    );
}

#[test]
fn dragging_the_right_palm_in_the_page_moves_the_plant_and_it_returns() {
    let Some(exe) =
        cdp::browser_or_skip("dragging_the_right_palm_in_the_page_moves_the_plant_and_it_returns")
    else {
        return;
    };
    let mut server = Server::start();
    assert!(
        server.get("/").contains("id=\"gid-data\""),
        "/ is not the page"
    );
    let url = format!("http://{}/", server.addr);
    let mut b = cdp::Browser::launch(&exe);
    b.open(
        &url,
        "window.gidLive && gidLive.connected() && gidLive.state()",
    );
    assert_eq!(b.eval("gidReplay.overlayCounts().com"), json!(1));

    // A closer view than the default (the robot fills more of the screenshot).
    b.eval("gidReplay.view(-1.2, 0.35, 1.7)");
    // Settled in its initial posture, the palm is where the drag starts from.
    let s0 = server.wait_until(1.0);
    let p0 = palm(&s0);
    // r_palm is a frame on the hand (no visual of its own): the user grabs the hand's box.
    let at = b.eval("gidLive.screenPoint('r_hand')");
    let (x, y) = (
        at["x"].as_f64().expect("a pixel on r_hand"),
        at["y"].as_f64().expect("y"),
    );
    assert_eq!(b.eval(&format!("gidLive.pick({x}, {y})")), json!("r_hand"));
    mouse(&mut b, "mousePressed", x, y);
    for k in 1..=10 {
        mouse(
            &mut b,
            "mouseMoved",
            x - 6.0 * f64::from(k),
            y + 2.0 * f64::from(k),
        );
        std::thread::sleep(Duration::from_millis(30));
    }
    let t_grab = server.state()["t"].as_f64().expect("t");
    let s1 = server.wait_until(t_grab + 2.0);
    let grab = &s1["grab"];
    assert_eq!(
        grab["link"],
        json!("r_hand"),
        "the server has no drag of r_hand: {s1}"
    );
    let target: [f64; 3] = [0, 1, 2].map(|i| grab["target"][i].as_f64().expect("target"));
    let toward = sub(target, p0);
    let n = dot(toward, toward).sqrt();
    // 60 px by 20 px at this view put the target 13 cm out (measured); 3 cm keeps the drag
    // spring's pull (300 N/m) at 9 N or more, the size of the scenario's pushes.
    assert!(n > 0.03, "the drag's target is only {n} m from the palm");
    let dir = toward.map(|c| c / n);
    let travel = dot(sub(palm(&s1), p0), dir);
    let force: [f64; 3] = [0, 1, 2].map(|i| grab["force"][i].as_f64().expect("force"));
    eprintln!(
        "drag: target {n:.3} m away, palm moved {travel:.4} m toward it, spring force {:.1} N",
        dot(force, force).sqrt()
    );
    // The palm follows the spring against the hands' impedance, the base coming along (as in
    // the interaction scenario's pull, which yields at least 3 cm to 21 N): measured 5.7 cm of
    // the 13.4 cm (session 13). 2 cm is far above a palm that did not follow (millimetres of sway).
    assert!(
        travel >= 0.02,
        "the palm moved {travel} m toward the drag (want >= 0.02)"
    );
    assert!(
        dot(force, dir) > 0.0,
        "the spring does not pull toward the drag: {force:?}"
    );
    b.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))");
    if let Ok(path) = std::env::var("GID_SERVE_SCREENSHOT") {
        let shot = b.page("Page.captureScreenshot", json!({"format": "png"}));
        let png = cdp::base64_decode(shot["data"].as_str().expect("png data"));
        std::fs::write(&path, &png).expect("write screenshot");
        eprintln!("screenshot written to {path}");
    }

    mouse(&mut b, "mouseReleased", x - 60.0, y + 20.0);
    let t_release = server.state()["t"].as_f64().expect("t");
    let s2 = server.wait_until(t_release + 3.0);
    assert!(
        s2["grab"].is_null(),
        "still dragging after the release: {s2}"
    );
    let back = sub(palm(&s2), p0);
    let off = dot(back, back).sqrt();
    eprintln!("released: palm {off:.4} m from where it started after 3 s");
    // Released, it returns as after the scenario's events: their checks allow the hands 5 mm
    // 3 s after (interaction.toml, *_error_after_return_m; measured 0.5 mm here in session 13).
    assert!(
        off < 0.005 && off < 0.5 * travel,
        "the palm did not return: {off} m off"
    );

    b.drain(Duration::from_millis(300));
    let errors = b.errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    let ws = format!("ws://{}/ws", server.addr);
    let requests: Vec<String> = b
        .requests_except(&url)
        .into_iter()
        .filter(|u| *u != ws)
        .collect();
    assert!(
        requests.is_empty(),
        "the page made other requests: {requests:#?}"
    );
    drop(b);
    let status = server.stop();
    assert!(status.success(), "gid serve exited {status} on SIGINT");
}
