//! A controller builder for a robot file's controller model (`gid_robot`).

use crate::controller::ControllerBuilder;
use crate::wheels::{WheelConfig, WheelGeometry};

impl ControllerBuilder {
    /// A builder for the controller model of a robot file: its model (with each joint's
    /// dynamics of eq. 11), its unactuated joints (a free base) and, for a wheeled base, the
    /// wheel map of eq. 9.
    pub fn for_robot(robot: &gid_robot::ControllerModel) -> ControllerBuilder {
        let mut b = ControllerBuilder::new(robot.model.clone());
        for p in &robot.passive_joints {
            b.passive_joint(p);
        }
        if let Some(w) = robot.wheels {
            b.wheels(WheelConfig {
                geometry: WheelGeometry {
                    radius: w.radius,
                    half_track: w.half_track,
                },
                max_torque: w.max_torque,
            });
        }
        b
    }
}
