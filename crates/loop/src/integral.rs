//! Integral action on a pose task (or a position-only one: points, CoM): a controller-side
//! supervisor.

use gid_control::{log3, Controller, CycleError, TaskId};
use gid_rbd::Se3;
use nalgebra::Vector3;

use crate::LoopError;

/// A slow integrator of a pose task's error, as the controller estimates it from its own model
/// and the estimated state (never the plant's truth), that moves the impedance target,
/// `x̄' = x̄ + Kᵢ ∫ e dt` per row, so that a steady error under a sustained unknown load (a push
/// the controller cannot see, a plant mass its model does not have, hidden joint friction) is
/// driven to zero while the impedance (eq. 4) still sets the response on faster time scales.
/// Each row's shift is clamped (anti-windup). A task with a position only (a weighted sum of
/// points, the CoM) takes the translation rows; its rotation rates must be zero.
#[derive(Clone, Debug)]
pub struct PoseIntegral {
    task: TaskId,
    /// The task has a position only (points, CoM): its target is a translation.
    positional: bool,
    /// The task's own target (controller world).
    target: Se3,
    /// Per row `[rx, ry, rz, x, y, z]` [1/s].
    rate: [f64; 6],
    /// Clamp `[orientation rad, position m]`.
    limit: [f64; 2],
    /// Target shift `[rotation vector; translation]`.
    shift: [f64; 6],
}

impl PoseIntegral {
    /// An integral on `task`, whose target is where the task is at `q0`.
    pub fn new(
        ctrl: &mut Controller,
        task: TaskId,
        q0: &[f64],
        rate: [f64; 6],
        limit: [f64; 2],
    ) -> Result<Self, LoopError> {
        if rate
            .iter()
            .chain(&limit)
            .any(|x| !(x.is_finite() && *x >= 0.0))
        {
            return Err(LoopError::invalid(
                "integral",
                format!("rates {rate:?} and limits {limit:?} must be finite and >= 0"),
            ));
        }
        let target = ctrl
            .task_pose(task, q0)
            .map_err(|e| LoopError::invalid("integral", e))?;
        // A pose task takes the pose it has at q0 (its initial target); one without a rotation
        // refuses it and is positional.
        let positional = match ctrl.set_pose_target(task, &target) {
            Ok(()) => false,
            Err(CycleError::WrongKind { .. }) => true,
            Err(e) => return Err(LoopError::invalid("integral", e)),
        };
        if positional {
            if rate[..3].iter().any(|r| *r != 0.0) {
                return Err(LoopError::invalid(
                    "integral",
                    format!(
                        "the task has a position only: its rotation rates {:?} must be 0",
                        &rate[..3]
                    ),
                ));
            }
            ctrl.set_position_target(task, &target.trans)
                .map_err(|e| LoopError::invalid("integral", e))?;
        }
        Ok(PoseIntegral {
            task,
            positional,
            target,
            rate,
            limit,
            shift: [0.0; 6],
        })
    }

    /// The shift of the target so far `[rotation vector; translation]`.
    pub fn shift(&self) -> [f64; 6] {
        self.shift
    }

    /// Advances the integral by `dt` from the estimated configuration `q` and moves the target.
    pub fn update(&mut self, ctrl: &mut Controller, q: &[f64], dt: f64) {
        if self.rate.iter().all(|r| *r == 0.0) {
            return;
        }
        // An estimate the controller refuses (non-finite) leaves the integral where it is: the
        // controller's own cycle reports it.
        let Ok(pose) = ctrl.task_pose(self.task, q) else {
            return;
        };
        // World-axes errors as the controller's pose rows take them.
        let e_rot = log3(&(self.target.rot * pose.rot.transpose()));
        let e_pos = self.target.trans - pose.trans;
        for i in 0..6 {
            let e = if i < 3 { e_rot[i] } else { e_pos[i - 3] };
            let lim = self.limit[i / 3];
            self.shift[i] = (self.shift[i] + self.rate[i] * e * dt).clamp(-lim, lim);
        }
        let s = &self.shift;
        let rot = *nalgebra::Rotation3::new(Vector3::new(s[0], s[1], s[2])).matrix();
        let moved = Se3::new(
            rot * self.target.rot,
            self.target.trans + Vector3::new(s[3], s[4], s[5]),
        );
        // The task's kind was checked in new.
        let _ = if self.positional {
            ctrl.set_position_target(self.task, &moved.trans)
        } else {
            ctrl.set_pose_target(self.task, &moved)
        };
    }
}
