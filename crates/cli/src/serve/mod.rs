//! `gid serve SCENARIO`: a closed-loop scenario run live, at real time or in slow motion, on a
//! page served at `http://127.0.0.1:PORT/`.
//!
//! # Structure
//! * this module: the arguments, the HTTP listener (plain `std::net`, one thread per
//!   connection; no async runtime: a handful of tabs is the load) and the WebSocket sessions;
//! * [`sim`]: the loop (built by gid-loop's `scenario::build`, as `gid run` builds it), its
//!   pacing, the drag spring and the state message;
//! * [`ws`]: the WebSocket framing (RFC 6455), written here: the page needs text frames only.
//!
//! Routes: `/` the page (gid-viewer's replay page in live mode, three.js inlined: it fetches
//! nothing else), `/ws` the WebSocket (state messages out at about 30 Hz, the page's commands
//! in), `/state` the last state message as JSON (for scripts and tests). Several tabs may watch;
//! one drags at a time (another tab's grab is refused with a message). SIGINT/SIGTERM close
//! every session and stop the server (exit 0).

pub mod sim;
pub mod ws;

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::run::{self, RunArgs};
use sim::{Command, Live};

/// Arguments of `gid serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// A built-in closed-loop scenario (see `gid scenarios`) or a scenario TOML file.
    pub scenario: String,
    /// The port to listen on (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8470)]
    pub port: u16,
    /// The interface to listen on. Only this machine by default; another address (e.g.
    /// 0.0.0.0) exposes the server to the network.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Override any scenario value by dotted path, as for `gid run` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Every `Sender` of the open WebSocket sessions, by id.
#[derive(Default)]
struct Hub {
    clients: Mutex<Vec<(u64, Sender<Out>)>>,
}

/// What a session's writer sends.
enum Out {
    Text(Arc<String>),
    Pong(Vec<u8>),
    Close,
}

impl Hub {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<(u64, Sender<Out>)>> {
        // A panicked session thread cannot leave the list half-changed: use it as it is.
        self.clients.lock().unwrap_or_else(|e| e.into_inner())
    }
    fn count(&self) -> usize {
        self.lock().len()
    }
    fn broadcast(&self, text: &Arc<String>) {
        self.lock()
            .retain(|(_, tx)| tx.send(Out::Text(text.clone())).is_ok());
    }
    fn send_to(&self, id: u64, out: Out) {
        if let Some((_, tx)) = self.lock().iter().find(|(i, _)| *i == id) {
            let _ = tx.send(out);
        }
    }
    fn close_all(&self) {
        for (_, tx) in self.lock().drain(..) {
            let _ = tx.send(Out::Close);
        }
    }
}

/// What the connection threads share.
struct Shared {
    html: Arc<String>,
    latest: Mutex<Arc<String>>,
    hub: Hub,
    commands: Mutex<Sender<(u64, Command)>>,
    next_id: AtomicU64,
}

/// `gid serve`.
pub fn main(args: ServeArgs) -> ExitCode {
    match serve(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gid serve: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn serve(args: &ServeArgs) -> Result<(), String> {
    let resolved = run::resolve(&RunArgs {
        scenario: args.scenario.clone(),
        out: ".".into(),
        duration: None,
        set: args.set.clone(),
        min_rtf: None,
        only: None,
    })
    .map_err(|e| e.to_string())?;
    if resolved.kind.name != run::closed_loop::KIND {
        return Err(format!(
            "scenario '{}' is of kind '{}': gid serve runs closed-loop scenarios (e.g. interaction)",
            resolved.name, resolved.kind.name
        ));
    }
    let sc = gid_loop::scenario::Scenario::from_table(
        resolved.table.clone(),
        &resolved.name,
        &resolved.dir,
    )
    .map_err(|e| format!("scenario: {e}"))?;
    let live = Live::new(&resolved.name, sc)?;
    let addr = SocketAddr::new(args.host, args.port);
    let listener = TcpListener::bind(addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    listener
        .set_nonblocking(true)
        .map_err(|e| format!("{addr}: {e}"))?;
    run::catch_stop_signals();

    let (tx, rx) = channel();
    let shared = Arc::new(Shared {
        html: Arc::new(live.html().to_string()),
        latest: Mutex::new(Arc::new("{}".into())),
        hub: Hub::default(),
        commands: Mutex::new(tx),
        next_id: AtomicU64::new(1),
    });
    let sim = {
        let shared = shared.clone();
        std::thread::spawn(move || simulate(live, rx, &shared))
    };
    println!(
        "gid serve: {} at http://{addr}/ (Ctrl-C stops)",
        resolved.name
    );
    let _ = std::io::stdout().flush();
    while !run::stop_requested() {
        match listener.accept() {
            Ok((stream, _)) => {
                let shared = shared.clone();
                std::thread::spawn(move || connection(stream, &shared));
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => eprintln!("gid serve: accept: {e}"),
        }
    }
    shared.hub.close_all();
    let _ = sim.join();
    // Let the session writers send their close frames.
    std::thread::sleep(Duration::from_millis(200));
    println!("gid serve: stopped");
    Ok(())
}

/// The simulation thread: commands in, the loop advanced, a state out every 33 ms (30 Hz).
fn simulate(mut live: Live, rx: Receiver<(u64, Command)>, shared: &Shared) {
    let period = Duration::from_millis(33);
    let mut last = Instant::now() - period;
    while !run::stop_requested() {
        while let Ok((client, c)) = rx.try_recv() {
            if let Err(message) = live.command(c) {
                let text = json!({"type": "refused", "message": message}).to_string();
                shared.hub.send_to(client, Out::Text(Arc::new(text)));
            }
        }
        live.advance(Duration::from_millis(15));
        if last.elapsed() >= period {
            last = Instant::now();
            let text = Arc::new(live.state(shared.hub.count()).to_string());
            *shared.latest.lock().unwrap_or_else(|e| e.into_inner()) = text.clone();
            shared.hub.broadcast(&text);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// One HTTP connection: a page, the state, or a WebSocket session.
fn connection(stream: TcpStream, shared: &Shared) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
    let Ok(read_half) = stream.try_clone() else {
        return;
    };
    let mut reader = BufReader::new(read_half);
    let Some((method, path, headers)) = read_head(&mut reader) else {
        return;
    };
    let mut out = stream;
    let path = path.split('?').next().unwrap_or("");
    let upgrade = headers
        .get("upgrade")
        .is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
    match (method.as_str(), path) {
        ("GET", "/ws") if upgrade => {
            let Some(key) = headers.get("sec-websocket-key") else {
                let _ = respond(&mut out, "400 Bad Request", "text/plain", b"no key");
                return;
            };
            if out
                .write_all(ws::handshake_response(key).as_bytes())
                .is_ok()
            {
                session(reader, out, shared);
            }
        }
        ("GET", "/" | "/index.html") => {
            let _ = respond(
                &mut out,
                "200 OK",
                "text/html; charset=utf-8",
                shared.html.as_bytes(),
            );
        }
        ("GET", "/state") => {
            let s = shared
                .latest
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone();
            let _ = respond(&mut out, "200 OK", "application/json", s.as_bytes());
        }
        ("GET", _) => {
            let _ = respond(
                &mut out,
                "404 Not Found",
                "text/plain",
                b"not found: / /ws /state",
            );
        }
        _ => {
            let _ = respond(
                &mut out,
                "405 Method Not Allowed",
                "text/plain",
                b"GET only",
            );
        }
    }
}

/// The request line and headers (names lowercased); `None` on a malformed or huge head.
fn read_head(r: &mut impl BufRead) -> Option<(String, String, HashMap<String, String>)> {
    let mut line = String::new();
    r.read_line(&mut line).ok()?;
    let mut parts = line.split_whitespace();
    let (method, path) = (parts.next()?.to_string(), parts.next()?.to_string());
    let mut headers = HashMap::new();
    for _ in 0..100 {
        let mut h = String::new();
        if r.read_line(&mut h).ok()? == 0 || h.len() > 8192 {
            return None;
        }
        let h = h.trim_end();
        if h.is_empty() {
            return Some((method, path, headers));
        }
        let (k, v) = h.split_once(':')?;
        headers.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
    }
    None
}

fn respond(w: &mut TcpStream, status: &str, kind: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        w,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    w.write_all(body)?;
    w.flush()
}

/// A WebSocket session: a writer thread sends the states, this thread reads the commands.
fn session(mut reader: BufReader<TcpStream>, mut writer: TcpStream, shared: &Shared) {
    let id = shared.next_id.fetch_add(1, Ordering::Relaxed);
    let (tx, rx) = channel::<Out>();
    let _ = tx.send(Out::Text(Arc::new(
        json!({"type": "hello", "id": id}).to_string(),
    )));
    shared.hub.lock().push((id, tx.clone()));
    let _ = reader.get_ref().set_read_timeout(None);
    let write = std::thread::spawn(move || {
        for out in rx {
            let r = match out {
                Out::Text(t) => ws::write_text(&mut writer, &t),
                Out::Pong(p) => ws::write_pong(&mut writer, &p),
                Out::Close => {
                    let _ = ws::write_close(&mut writer);
                    let _ = writer.shutdown(std::net::Shutdown::Both);
                    break;
                }
            };
            if r.is_err() {
                break;
            }
        }
    });
    let commands = shared
        .commands
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone();
    loop {
        match ws::read_message(&mut reader) {
            Ok(ws::Incoming::Text(t)) => match parse_command(id, &t) {
                Ok(c) => {
                    if commands.send((id, c)).is_err() {
                        break;
                    }
                }
                Err(message) => {
                    let text = json!({"type": "refused", "message": message}).to_string();
                    let _ = tx.send(Out::Text(Arc::new(text)));
                }
            },
            Ok(ws::Incoming::Ping(p)) => {
                let _ = tx.send(Out::Pong(p));
            }
            Ok(ws::Incoming::Close) | Err(_) => break,
        }
    }
    shared.hub.lock().retain(|(i, _)| *i != id);
    let _ = commands.send((id, Command::Release { client: id }));
    let _ = tx.send(Out::Close);
    let _ = write.join();
}

/// A page's message (JSON, `type` and its fields) as a [`Command`].
fn parse_command(client: u64, text: &str) -> Result<Command, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let kind = v["type"].as_str().unwrap_or("");
    let vec = |key: &str| -> Result<[f64; 3], String> {
        let a = v[key]
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| format!("{kind}: '{key}' must be [x, y, z]"))?;
        let mut out = [0.0; 3];
        for (o, x) in out.iter_mut().zip(a) {
            *o = x
                .as_f64()
                .ok_or_else(|| format!("{kind}: '{key}' must hold numbers"))?;
        }
        Ok(out)
    };
    let num = || {
        v["value"]
            .as_f64()
            .ok_or_else(|| format!("{kind}: 'value' must be a number"))
    };
    Ok(match kind {
        "grab" => Command::Grab {
            client,
            link: v["link"]
                .as_str()
                .ok_or("grab: 'link' must be a link name")?
                .to_string(),
            point: vec("point")?,
            origin: vec("origin")?,
            direction: vec("direction")?,
        },
        "drag" => Command::Drag {
            client,
            origin: vec("origin")?,
            direction: vec("direction")?,
        },
        "release" => Command::Release { client },
        "pause" => Command::Pause(true),
        "resume" => Command::Pause(false),
        "reset" => Command::Reset,
        "speed" => Command::Speed(num()?),
        "stiffness" => Command::Stiffness(num()?),
        other => {
            return Err(format!(
                "unknown message type '{other}' (grab, drag, release, pause, resume, reset, speed, stiffness)"
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_parsed_and_bad_ones_name_the_key() {
        let c = parse_command(
            7,
            r#"{"type":"grab","link":"r_palm","point":[1,2,3],"origin":[0,0,1],"direction":[1,0,0]}"#,
        );
        assert!(
            matches!(c, Ok(Command::Grab { client: 7, ref link, point: [1.0, 2.0, 3.0], .. }) if link == "r_palm")
        );
        assert!(matches!(
            parse_command(1, r#"{"type":"speed","value":0.5}"#),
            Ok(Command::Speed(s)) if s == 0.5
        ));
        let e = parse_command(1, r#"{"type":"drag","origin":[0,0],"direction":[1,0,0]}"#);
        assert!(e.is_err_and(|m| m.contains("'origin'")));
        let e = parse_command(1, r#"{"type":"jump"}"#);
        assert!(e.is_err_and(|m| m.contains("unknown message type 'jump'")));
        assert!(parse_command(1, "not json").is_err());
    }

    #[test]
    fn request_heads_are_read_and_bounded() {
        let head = "GET /ws HTTP/1.1\r\nUpgrade: websocket\r\nSec-WebSocket-Key: abc\r\n\r\n";
        let (m, p, h) = read_head(&mut head.as_bytes()).expect("head");
        assert_eq!((m.as_str(), p.as_str()), ("GET", "/ws"));
        assert_eq!(h["sec-websocket-key"], "abc");
        assert!(read_head(&mut "GET / HTTP/1.1\r\nNoColon\r\n\r\n".as_bytes()).is_none());
        assert!(read_head(&mut "GET / HTTP/1.1\r\nA: b\r\n".as_bytes()).is_none());
    }
}
