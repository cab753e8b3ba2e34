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
//! use gid_control::{ControllerBuilder, Objective, Space, Task};
//! use gid_robot::RobotFile;
//!
//! // Any robot: a URDF and its robot file (here the paper's two-wheeled robot).
//! let robot = RobotFile::load("robots/mobile21.toml")?.controller_model()?;
//! let mut b = ControllerBuilder::for_robot(&robot); // its model and the wheel map of eq. 9
//! b.add_task(Task::new("head", Space::pose("head")).level(2)
//!     .objective(Objective::impedance(50.0, 14.0)));
//! b.add_task(Task::new("posture", Space::joints(&["waist_pitch"])).level(1)
//!     .objective(Objective::impedance(4.0, 4.0)));
//! let mut ctrl = b.build()?;
//! let q0 = gid_rbd::neutral(ctrl.model());
//! ctrl.set_targets_from_state(&q0)?;               // hold where it starts
//! let v0 = vec![0.0; ctrl.model().nv];
//! let out = ctrl.compute(&q0, &v0)?; // every cycle, with the sensed state
//! let [tau_l, tau_r] = out.wheel_torques.unwrap();
//! # let _ = (tau_l, tau_r);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Modules: [`task`] (spaces, objectives), [`contact`] (eq. 10 and the other inequality
//! builders), [`wheels`] (eq. 9), [`spec`] (controllers from TOML), [`grasp`] (section III-C).
//! The robot itself comes from its robot file (`gid_robot`); the scenarios that drive a
//! closed loop are data (`gid_loop`).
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
