//! `gid replay OUT_DIR`: rebuilds `OUT_DIR/replay.html` from `OUT_DIR/replay.json` (the run's
//! recorded [`gid_viewer::Replay`]), e.g. after the viewer changed or the URDF's visuals did.

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `gid replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// A run's output directory (holding replay.json, as every `gid run` writes).
    pub out_dir: PathBuf,
}

/// Runs `gid replay`: exit 0 with the page's path on stdout, 2 on bad input.
pub fn main(args: ReplayArgs) -> ExitCode {
    match gid_viewer::rebuild_replay(&args.out_dir) {
        Ok(page) => {
            println!("{}", page.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("gid replay: {e}");
            ExitCode::from(2)
        }
    }
}
