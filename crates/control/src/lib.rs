//! `gid-control`: Generalized Inverse Dynamics (paper section III), the whole-body force
//! controller.
//!
//! A [`Controller`] is built once from a [`gid_rbd::Model`] (whose armature and damping are the
//! assigned inertia and viscosity of eq. 11) and a list of [`Task`]s: an operational [`Space`]
//! (a frame's position, orientation or pose at any point of any link, in world or local axes,
//! any subset of axes; a set of joints; the centre of mass; the centroidal momentum), a motion
//! [`Objective`] (position, velocity, acceleration, impedance of eq. 4), force bounds (eq. 3)
//! and a priority level. Each cycle, [`Controller::compute`] takes the sensed `q, q̇` and returns
//! joint torques (the wheel-equivalent base joint's `(m_z, f_x)` included), wheel torques by
//! eq. 9, contact wrenches and a [`Report`], without allocating.
//!
//! ```no_run
//! use gid_control::{robot::Robot, Controller};
//!
//! let robot = Robot::load("robots/mobile21.urdf", "robots/mobile21.toml")?;
//! let q0 = robot.reaching_posture();
//! let (mut ctrl, tasks) = robot.interaction_controller(&q0)?; // section VI-B task set
//! let v0 = vec![0.0; ctrl.model().nv];
//! let out = ctrl.compute(&q0, &v0)?; // every cycle, with the sensed state
//! let [tau_l, tau_r] = out.wheel_torques.unwrap();
//! # let _ = (tau_l, tau_r, tasks);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Modules: [`task`] (spaces, objectives), [`contact`] (eq. 10 and the other inequality
//! builders), [`wheels`] (eq. 9), [`robot`] (the mobile21 loader and its task sets),
//! [`spec`] (controllers from TOML), [`grasp`] (section III-C).
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod contact;
mod controller;
mod error;
mod from_robot;
pub mod grasp;
mod opspace;
mod realforce;
mod report;
pub mod robot;
mod settings;
pub mod spec;
mod state;
pub mod task;
pub mod wheels;

pub use contact::{Contact, ContactModel};
pub use controller::{log3, Compensation, Controller, ControllerBuilder, Settings};
pub use error::{ConfigError, CycleError};
pub use report::{
    LevelReport, Output, RealForceMethod, RealForceReport, Report, SafeReason, Saturation, Status,
    Timings,
};
pub use task::{Axes, FramePart, JointSet, Objective, PerAxis, Space, Task, TaskId, WeightedPoint};
pub use wheels::{WheelConfig, WheelGeometry};
