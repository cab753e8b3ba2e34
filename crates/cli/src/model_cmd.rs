//! `gid model info|eval|bench`.

use std::process::ExitCode;

/// Subcommands of `gid model`.
#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Joints, links, masses, nq and nv of a URDF.
    Info,
}

/// Entry point of `gid model`.
pub fn main(command: ModelCommand) -> ExitCode {
    match command {
        ModelCommand::Info => ExitCode::SUCCESS,
    }
}
