//! The robot file's actuator classes (`gid_robot::ActuatorClass`, joint-side data-sheet values)
//! turned into the hidden plant parameters of each drive.

use gid_robot::ActuatorClass;

use crate::actuator::ActuatorParams;

/// The hidden plant parameters of a drive of class `c`: the data-sheet values moved to the motor
/// shaft, the rest (sensor noise, current loop, stiction) from
/// [`ActuatorParams::harmonic_drive_joint`]. `friction_scale` scales all friction.
pub fn actuator_params(c: &ActuatorClass, friction_scale: f64) -> ActuatorParams {
    let n = c.gear_ratio;
    let base = ActuatorParams::harmonic_drive_joint();
    let peak = c.max_effort / n;
    ActuatorParams {
        gear_ratio: n,
        rotor_inertia: c.rotor_inertia,
        coulomb_friction: friction_scale * c.coulomb_friction / n,
        static_friction: friction_scale * 1.5 * c.coulomb_friction / n,
        stribeck_velocity: base.stribeck_velocity,
        viscous_friction: friction_scale * c.viscous_friction / (n * n),
        sensor_stiffness: c.stiffness,
        // 10 % of critical damping of the rotor on the spring (harmonic drives and planetary
        // gears show damping ratios of a few to ten percent).
        sensor_damping: 0.2 * (c.stiffness * c.rotor_inertia * n * n).sqrt(),
        sensor_noise: base.sensor_noise * c.max_effort / 5.0,
        sensor_bias: base.sensor_bias * c.max_effort / 5.0,
        sensor_range: 1.5 * c.max_effort,
        sensor_resolution: 1.5 * c.max_effort / 32768.0,
        encoder_counts_per_rev: c.encoder_counts,
        current_bandwidth: base.current_bandwidth,
        motor_peak_torque: peak,
        // A motor sized to reach its peak torque up to about half its no-load speed.
        motor_stall_torque: 2.0 * peak,
        motor_no_load_speed: 1.2 * c.max_velocity * n,
        substep: base.substep,
    }
}
