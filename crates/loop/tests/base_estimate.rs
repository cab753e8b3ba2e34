//! A free base estimated from the sensors only (the pelvis IMU for the orientation and angular
//! velocity, the leg kinematics under the soles for the position and linear velocity) follows
//! the plant's true base while humanoid38 stands and is pushed (scenarios/humanoid-stand.toml).

use std::path::Path;

use gid_loop::scenario::{build, Scenario};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn rotation(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]))
}

#[test]
fn the_humanoid_base_estimate_follows_the_plant() {
    let sc = Scenario::from_file(root().join("scenarios/humanoid-stand.toml")).unwrap();
    let (_, mut b) = build(&sc).unwrap();
    // The controller's world is the plant's: the same start on the floor at the origin.
    let q0 = b.lp.estimated_q().to_vec();
    let qt0 = b.lp.plant().q().to_vec();
    let start = (Vector3::new(q0[0], q0[1], q0[2]) - Vector3::new(qt0[0], qt0[1], qt0[2])).norm();
    // The same placement computed by the plant and by the estimator from the same numbers:
    // round-off on positions O(1) m.
    assert!(start < 1e-9, "start {start} m apart");
    let (mut pos, mut angle, mut vel_sq, mut n) = (0.0f64, 0.0f64, 0.0, 0.0);
    // Through the forward push (2 s to 3 s) and 0.5 s after it.
    for k in 0..(3.5 * 4000.0) as usize {
        b.tick();
        if k < 400 {
            continue; // the first 0.1 s: the soles take the weight
        }
        let (q, v) = (b.lp.estimated_q().to_vec(), b.lp.estimated_v().to_vec());
        let p = b.lp.plant();
        let (qt, vt) = (p.q().to_vec(), p.v().to_vec());
        pos = pos.max((Vector3::new(q[0] - qt[0], q[1] - qt[1], q[2] - qt[2])).norm());
        angle = angle.max(rotation(&q).angle_to(&rotation(&qt)));
        // The base's linear velocity in world axes.
        let w = |q: &[f64], v: &[f64]| rotation(q) * Vector3::new(v[3], v[4], v[5]);
        vel_sq += (w(&q, &v) - w(&qt, &vt)).norm_squared();
        n += 1.0;
    }
    let vel = (vel_sq / n).sqrt();
    eprintln!("base estimate: position {pos:.2e} m, orientation {angle:.2e} rad, velocity rms {vel:.2e} m/s");
    // Position: the IMU's orientation noise (1 mrad per axis, up to ~5 σ over the 12 400
    // samples) turns the 0.9 m of leg under the pelvis, 4.5 mm at most, and the soles sink
    // 1.1 mm under the weight, which the leg kinematics do not see: 6 mm.
    assert!(pos < 0.006, "base position off by {pos} m");
    // Orientation: that same noise, 6 σ.
    assert!(angle < 0.006, "base orientation off by {angle} rad");
    // Linear velocity: the gyro's noise and bias (0.004 and 0.002 rad/s) over the 0.9 m lever
    // and the encoder rates filtered at 300 rad/s: well under half the ~0.05 m/s at which
    // the push moves the pelvis, so the controller's damping sees the push's motion.
    assert!(vel < 0.02, "base velocity off by {vel} m/s rms");
}
