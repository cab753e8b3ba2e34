//! `gid-sim`: the plant. Everything the controllers act on and never see inside: actuator
//! physics (motor, current loop, friction, gear, torque sensor, encoder), and later the whole
//! robot's dynamics with its wheels on the ground, contacts and scripted human forces
//! (DESIGN.md section 4). Only sensor readings leave it; only actuator commands enter it.
#![warn(missing_docs)]

pub mod actuator;
pub mod plant;
pub mod robot;
pub mod scene;
