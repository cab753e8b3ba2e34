//! What the command-line tests share: the repository root and running the `gid` binary there.

use std::path::{Path, PathBuf};
use std::process::Command;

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
