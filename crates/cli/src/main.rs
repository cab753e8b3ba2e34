//! `gid`: the command line of the whole-body force-control stack.
//!
//! A thin layer over the library crates: `model` inspects and cross-checks any URDF with the
//! dynamics library, `scenarios` and `run` drive closed-loop experiments in the simulator, and
//! `replay` rebuilds a run's 3D replay page, `serve` runs one live in the browser.
//! The command-line contract (names, JSON shapes, exit statuses) is DESIGN.md section 5.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[cfg(test)]
mod alloc_meter;
mod control_cmd;
mod model_cmd;
mod replay_cmd;
mod run;
mod serve;

/// Whole-body force control by Generalized Inverse Dynamics and Idealized Joint Units.
#[derive(Parser)]
#[command(name = "gid", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect, evaluate and time the rigid-body model of a URDF.
    Model {
        #[command(subcommand)]
        command: model_cmd::ModelCommand,
    },
    /// Time the GID controller of a controller file or scenario.
    Control {
        #[command(subcommand)]
        command: control_cmd::ControlCommand,
    },
    /// List the built-in scenarios, one a line.
    Scenarios,
    /// Run a scenario (a built-in name or a TOML file) in closed loop.
    Run(run::RunArgs),
    /// Rebuild a run's 3D replay page (OUT_DIR/replay.html) from its OUT_DIR/replay.json.
    Replay(replay_cmd::ReplayArgs),
    /// Run a closed-loop scenario live on a page at http://127.0.0.1:PORT/: drag any link with
    /// the mouse (a spring pulls it), pause, reset, slow motion.
    Serve(serve::ServeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Model { command } => model_cmd::main(command),
        Command::Control { command } => control_cmd::main(command),
        Command::Scenarios => run::list_scenarios(),
        Command::Run(args) => run::main(args),
        Command::Replay(args) => replay_cmd::main(args),
        Command::Serve(args) => serve::main(args),
    }
}
