//! `gid scenarios` and `gid run`: the scenario runner (owned by the IJU / simulation work).

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `gid run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A built-in scenario name (see `gid scenarios`) or a path to a scenario TOML file.
    pub scenario: String,
    /// Output directory for summary.json, log.csv and plots.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override the scenario's duration, in seconds.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Override any scenario value, as key=value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `gid scenarios`.
pub fn list_scenarios() -> ExitCode {
    ExitCode::SUCCESS
}

/// `gid run`.
pub fn main(args: RunArgs) -> ExitCode {
    let _ = args;
    eprintln!("gid run: no scenarios yet");
    ExitCode::from(2)
}
