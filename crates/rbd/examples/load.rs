//! Loads a URDF and prints its size:
//! `cargo run -p gid-rbd --example load -- FILE [fixed|free|planar] [LOCKED_JOINT ...]`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let Some(file) = args.get(1) else {
        eprintln!("usage: load FILE [fixed|free|planar] [LOCKED_JOINT ...]");
        return ExitCode::from(2);
    };
    let base = match args.get(2).map(|s| s.parse()) {
        None => Default::default(),
        Some(Ok(b)) => b,
        Some(Err(e)) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let opts = gid_rbd::UrdfOptions {
        base,
        locked_joints: args.iter().skip(3).cloned().collect(),
    };
    match gid_rbd::read_urdf_file(file, &opts) {
        Ok(m) => {
            let m = m.model;
            println!(
                "{}: nq {} nv {} mass {:.3} kg (moving {:.3} kg), {} frames",
                m.name,
                m.nq,
                m.nv,
                m.total_mass(),
                m.moving_mass(),
                m.frames.len()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
