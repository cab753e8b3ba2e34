//! What the command-line tests share: the repository root and running the `gid` binary there.
// Each test file uses a part of this module.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The repository root (relative paths of the commands are read from it).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `gid args...` in the repository root: exit status, stdout, stderr.
pub fn gid(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("gid runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Runs `gid run SCENARIO --out DIR args...` into a directory of its own (`tag` names it):
/// the exit status, summary.json (the run must have written one) and the directory.
pub fn run_scenario(scenario: &str, tag: &str, args: &[&str]) -> (i32, Value, PathBuf) {
    let out = std::env::temp_dir().join(format!("gid-{scenario}-{}-{tag}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_gid"))
        .args(["run", scenario, "--out", out.to_str().unwrap()])
        .args(args)
        .current_dir(root())
        .output()
        .expect("gid runs");
    let code = o.status.code().unwrap_or(-1);
    let text = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|_| panic!("{tag}: {}", String::from_utf8_lossy(&o.stderr)));
    (code, serde_json::from_str(&text).unwrap(), out)
}

/// Every number of `v` is finite and no value is null (serde_json cannot hold NaN; this
/// walks for completeness); `path` names `v` in the message.
pub fn assert_no_null_or_nan(v: &Value, path: &str) {
    match v {
        Value::Null => panic!("null at {path}"),
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{path}"),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| assert_no_null_or_nan(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| assert_no_null_or_nan(x, &format!("{path}.{k}"))),
        _ => {}
    }
}

/// `gid args...` run in the repository root with stdout and stderr on a pseudo-terminal, as in
/// a user's shell (progress bars are drawn only there), read as it goes.
// Not every test file that includes this module runs on a terminal.
#[allow(dead_code)]
pub struct Terminal {
    /// The running `gid`.
    pub child: std::process::Child,
    /// What it wrote so far.
    pub text: String,
    chunks: std::sync::mpsc::Receiver<Vec<u8>>,
}

#[allow(dead_code)]
impl Terminal {
    /// Starts `gid args...` on a new pseudo-terminal.
    pub fn start(args: &[&str]) -> Terminal {
        use std::fs::File;
        use std::io::Read;
        use std::os::fd::{FromRawFd, OwnedFd};
        // SAFETY: plain POSIX calls on descriptors this function owns; each result is checked.
        let (master, slave) = unsafe {
            let m = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
            assert!(m >= 0, "posix_openpt");
            assert_eq!(libc::grantpt(m), 0, "grantpt");
            assert_eq!(libc::unlockpt(m), 0, "unlockpt");
            let mut name = [0 as libc::c_char; 128];
            assert_eq!(libc::ptsname_r(m, name.as_mut_ptr(), name.len()), 0);
            let s = libc::open(name.as_ptr(), libc::O_RDWR | libc::O_NOCTTY);
            assert!(s >= 0, "open the terminal's slave side");
            (OwnedFd::from_raw_fd(m), OwnedFd::from_raw_fd(s))
        };
        let err = slave.try_clone().expect("dup");
        let child = Command::new(env!("CARGO_BIN_EXE_gid"))
            .args(args)
            .current_dir(root())
            .stdin(std::process::Stdio::null())
            .stdout(File::from(slave))
            .stderr(File::from(err))
            .spawn()
            .expect("gid runs");
        // The slave side is now only the child's: the master reads end (EIO) when it exits.
        let (tx, chunks) = std::sync::mpsc::channel();
        let mut master = File::from(master);
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n @ 1..) = master.read(&mut buf) {
                if tx.send(buf[..n].to_vec()).is_err() {
                    break;
                }
            }
        });
        Terminal {
            child,
            text: String::new(),
            chunks,
        }
    }

    /// Reads until the output holds `needle` (true) or `timeout` passes or the output ends
    /// (false).
    pub fn wait_for(&mut self, needle: &str, timeout: std::time::Duration) -> bool {
        let end = std::time::Instant::now() + timeout;
        while !self.text.contains(needle) {
            let left = end.saturating_duration_since(std::time::Instant::now());
            match self.chunks.recv_timeout(left) {
                Ok(c) => self.text.push_str(&String::from_utf8_lossy(&c)),
                Err(_) => return false,
            }
        }
        true
    }

    /// Sends `signal` (e.g. `libc::SIGINT`) to the running `gid`.
    pub fn signal(&self, signal: libc::c_int) {
        // SAFETY: kill(2) of our own child, which has not been waited for.
        assert_eq!(
            unsafe { libc::kill(self.child.id() as libc::pid_t, signal) },
            0
        );
    }

    /// Waits for the end: exit status and everything written.
    pub fn finish(mut self) -> (i32, String) {
        let status = self.child.wait().expect("gid ends");
        while let Ok(c) = self.chunks.recv_timeout(std::time::Duration::from_secs(5)) {
            self.text.push_str(&String::from_utf8_lossy(&c));
        }
        (status.code().unwrap_or(-1), self.text)
    }
}
