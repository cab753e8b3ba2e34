//! Loads a URDF and prints its size: `cargo run -p gid-rbd --example load -- FILE [fixed|free|planar]`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let base = args
        .get(2)
        .map(|s| s.parse().expect("base"))
        .unwrap_or_default();
    let opts = gid_rbd::UrdfOptions {
        base,
        locked_joints: args.iter().skip(3).cloned().collect(),
    };
    match gid_rbd::read_urdf_file(&args[1], &opts) {
        Ok(m) => println!(
            "{}: nq {} nv {} mass {:.3} moving {:.3} frames {}",
            m.model.name,
            m.model.nq,
            m.model.nv,
            m.model.total_mass(),
            m.model.moving_mass(),
            m.model.frames.len()
        ),
        Err(e) => println!("error: {e}"),
    }
}
