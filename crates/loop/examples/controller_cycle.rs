//! The Rust side of the Python bindings' controller test (`crates/py`): one GID cycle of a scenario's controller
//! for a seeded state, printed as JSON (numbers round-trip exactly), so that
//! `crates/py/tests/test_controller.py` can check that `gid.Controller.compute` gives the same
//! torques to the last bit.
//!
//! ```sh
//! cargo run -p gid-loop --example controller_cycle -- scenarios/interaction.toml 7
//! ```
//!
//! The state: the scenario's initial posture (which the targets hold) with every 1-DOF joint
//! moved by up to ±0.05 rad or m, and joint velocities up to ±0.2, from `gid_rbd::Rng(seed)`.

use gid_loop::scenario::Scenario;
use gid_robot::RobotFile;
use serde_json::json;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: controller_cycle SCENARIO.toml SEED";
    let path = args.next().ok_or(usage)?;
    let seed: u64 = args.next().ok_or(usage)?.parse()?;
    let sc = Scenario::from_file(&path)?;
    let robot = RobotFile::load(sc.robot_path())?;
    let mut ctrl = sc.controller.build_for_robot(&robot.controller_model()?)?;
    let model = ctrl.model().clone();
    let q0 = sc.initial_configuration(&model, &robot.urdf)?;
    ctrl.set_targets_from_state(&q0)?;

    let mut rng = gid_rbd::Rng::new(seed);
    let mut q = q0.clone();
    for j in model.joints.iter().skip(1).filter(|j| j.nq() == 1) {
        q[j.q_index] += rng.uniform(-0.05, 0.05);
    }
    let v = rng.vector(model.nv, -0.2, 0.2);
    let out = ctrl.compute(&q, &v)?;
    let wrenches: Vec<Vec<f64>> = out
        .contact_wrenches_world
        .iter()
        .map(|f| f.to_vector().as_slice().to_vec())
        .collect();
    let result = json!({
        "q": q,
        "v": v,
        "tau": out.tau.as_slice(),
        "virtual_tau": out.virtual_tau.as_slice(),
        "wheel_torques": out.wheel_torques,
        "contact_wrenches_world": wrenches,
        "status": format!("{:?}", out.report.status),
    });
    println!("{result}");
    Ok(())
}
