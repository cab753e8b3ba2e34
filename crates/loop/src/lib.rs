//! `gid-loop`: the closed loop as a library, and scenarios as data.
//!
//! [`ClosedLoop`] wires what a real robot runs around a simulated one: the plant of `gid-sim`
//! (truth, for evaluation only), one board per drive at the board rate (an Idealized Joint Unit
//! or a plain current drive, as the robot file says), the state estimate from the encoders and
//! the wheel odometry, and GID (`gid-control`) at its own rate. Scripted interactions (wrenches
//! and springs at any point of any link) are added and removed by name.
//!
//! A [`scenario::Scenario`] is one TOML file: the robot file, the task set in the
//! `gid_control::spec` form, the initial posture, named events, integral supervisors, extra log
//! signals, plots and declared checks. [`scenario::run`] runs it and returns the summary's
//! metrics and checks and the log; `gid run FILE.toml` writes them out.
//!
//! It is its own crate, not a module of `gid-sim`, because it is the one place where the plant
//! and the controller meet: `gid-sim` stays the plant alone, `gid-control` never sees it.
//!
//! ```no_run
//! use gid_control::spec::ControllerSpec;
//! use gid_loop::{ClosedLoop, LoopSettings};
//! use gid_robot::RobotFile;
//! use gid_sim::plant::{Interaction, Profile, Push};
//! use nalgebra::Vector3;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let robot = RobotFile::load("robots/panda.toml")?;
//! let spec = ControllerSpec::from_file("scenarios/panda-impedance.toml")?; // or any spec file
//! let mut ctrl = spec.build_for_robot(&robot.controller_model()?)?;
//! let q0 = gid_rbd::neutral(ctrl.model());
//! ctrl.set_targets_from_state(&q0)?;                  // hold the pose it starts in
//! let mut lp = ClosedLoop::new(&robot, ctrl, &q0, LoopSettings::default())?;
//! let push = Push::Wrench { force: Vector3::new(0.0, 20.0, 0.0), torque: Vector3::zeros() };
//! let profile = Profile { start: 0.5, duration: 2.0, ramp: 0.1 };
//! lp.add_interaction("push", &Interaction { link: "panda_hand".into(),
//!     point: Vector3::zeros(), push, profile })?;
//! for _ in 0..4 * 4000 {
//!     lp.tick();                                         // one 250 µs board period
//! }
//! let hand = lp.plant().model().require_frame("panda_hand")?;
//! println!("hand at {:?}, GID {:?}", lp.plant().frame_pose(hand).trans, lp.report().report.status);
//! # Ok(()) }
//! ```
#![warn(missing_docs)]

mod base_estimate;
mod boards;
mod closed_loop;
mod friction_observer;
pub mod grasp;
mod integral;
pub mod scenario;
pub mod trajectory;

pub use base_estimate::stand_on_floor;
pub use closed_loop::{ClosedLoop, FrictionObserverSettings, LoopSettings, LoopStats};
pub use grasp::{GraspHand, GraspLimits, GraspSettings, GraspState, GraspSupervisor};
pub use integral::PoseIntegral;

/// An error building a closed loop or running a scenario: names the key, file, link or joint.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    /// A value, file or name is wrong.
    #[error("{what}: {why}")]
    Invalid {
        /// The key, table or part at fault.
        what: String,
        /// Why.
        why: String,
    },
}

impl LoopError {
    /// An [`LoopError::Invalid`].
    pub fn invalid(what: impl Into<String>, why: impl std::fmt::Display) -> Self {
        LoopError::Invalid {
            what: what.into(),
            why: why.to_string(),
        }
    }
}
