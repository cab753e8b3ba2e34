//! A synthetic run of `robots/mobile21.urdf` for the viewer's tests: the planar base (wheels
//! locked, as the controller's model has them) drives forward and turns while both arms swing
//! through their ranges, with every kind of overlay filled.

#![allow(dead_code)]

pub mod cdp;

use std::path::PathBuf;

use gid_rbd::{
    center_of_mass, forward_kinematics, update_frame_placements, BaseKind, Data, Model, UrdfOptions,
};
use gid_viewer::{ArrowKind, Replay};

/// The repository's `robots/mobile21.urdf`.
pub fn mobile21() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.urdf")
}

/// The wheels, locked under the planar base.
pub const LOCKED: [&str; 2] = ["l_wheel_joint", "r_wheel_joint"];

/// mobile21's controller model: planar base, wheels locked.
pub fn model() -> Model {
    let options = UrdfOptions {
        base: BaseKind::Planar,
        locked_joints: LOCKED.iter().map(|s| s.to_string()).collect(),
    };
    Model::from_urdf_file(mobile21(), &options).expect("mobile21.urdf loads")
}

/// `duration` seconds at `rate` Hz of the synthetic motion.
pub fn synthetic_replay(duration: f64, rate: f64) -> (Replay, Model) {
    let model = model();
    let urdf = mobile21().canonicalize().expect("mobile21.urdf exists");
    let mut replay = Replay::new(
        "synthetic mobile21",
        urdf,
        BaseKind::Planar,
        &LOCKED,
        &model,
    );
    replay.add_box(
        "table",
        [0.5, 0.8, 0.72],
        [0.55, 0.42, 0.3, 1.0],
        [1.05, 0.35, 0.36],
        [0.0, 0.0, 0.0, 1.0],
    );
    let mut data = Data::new(&model);
    let palm = model.frame_id("r_palm").expect("r_palm");
    let n = (duration * rate).round() as usize + 1;
    let mut palm0 = None;
    for k in 0..n {
        let t = k as f64 / rate;
        let mut q = gid_rbd::neutral(&model);
        q[0] = 0.05 * t;
        q[1] = 0.1 * (0.3 * t).sin();
        q[2] = 0.4 * (0.25 * t).sin();
        for j in model.joints.iter().skip(2) {
            if let (Some(lo), Some(hi)) = (j.lower, j.upper) {
                let mid = 0.5 * (lo + hi);
                q[j.q_index] = mid + 0.35 * (hi - lo) * (1.3 * t + j.q_index as f64).sin();
            }
        }
        forward_kinematics(&model, &mut data, &q);
        update_frame_placements(&model, &mut data);
        let p = data.o_m_f[palm].trans;
        let p = [p.x, p.y, p.z];
        let p0 = *palm0.get_or_insert(p);
        let com = center_of_mass(&model, &mut data, &q);
        let push = if (2.0..4.0).contains(&t) { 15.0 } else { 0.0 };
        let err = ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt();
        let bx = [0.9 + 0.02 * t.min(3.0), 0.3, 0.78];
        replay
            .frame(t, &q)
            .arrow(
                "push",
                "r_palm",
                ArrowKind::Force,
                p,
                [0.0, push, -0.3 * push],
            )
            .arrow(
                "twist",
                "torso",
                ArrowKind::Torque,
                [q[0], q[1], 0.45],
                [0.0, 0.0, if t > 5.0 { 3.0 } else { 0.0 }],
            )
            .target("r_palm target", p0, [0.0, 0.0, 0.0, 1.0])
            .com([com.x, com.y, com.z])
            .contact("l_wheel", [q[0], q[1] + 0.12, 0.0], [0.0, 0.0, 95.0])
            .contact("r_wheel", [q[0], q[1] - 0.12, 0.0], [0.0, 0.0, 93.0])
            .scene_box(
                "box",
                [0.12, 0.12, 0.12],
                [0.85, 0.55, 0.15, 1.0],
                bx,
                [0.0, 0.0, (0.1 * t).sin(), (0.1 * t).cos()],
            )
            .series("r_palm error", "m", err)
            .series("base yaw", "rad", q[2])
            .series("push", "N", push);
    }
    replay.add_check("r_palm returns", 0.004, 0.01, true, Some([4.0, 5.0]));
    replay.add_check("yaw held", 0.3, 0.1, false, Some([1.0, 3.0]));
    (replay, model)
}
