//! What a user sets between cycles: targets, force objectives, gains, enabling, contact
//! placements, and the targets taken from a state.

use gid_rbd::{check_state, forward_kinematics, Se3};
use nalgebra::{UnitQuaternion, Vector3};

use super::kinematics::points_position;
use super::objective::{set_row_bounds, update_finite_bounds};
use super::Controller;
use crate::error::{check_task_vector, CycleError};
use crate::state::Resolved;
use crate::task::TaskId;

impl Controller {
    /// Sets the pose target (world) of a frame task: position part, orientation part, or both.
    pub fn set_pose_target(&mut self, id: TaskId, pose: &Se3) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(t.space, Resolved::Frame { .. }) {
            return Err(CycleError::WrongKind {
                task: t.name.clone(),
                what: "pose",
            });
        }
        check_task_vector(&t.name, "pose translation", pose.trans.as_slice(), 3)?;
        check_task_vector(&t.name, "pose rotation", pose.rot.as_slice(), 9)?;
        t.target_pos = pose.trans;
        // Re-orthonormalize so that the log map sees a rotation.
        let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            pose.rot,
        ));
        t.target_rot = *q.to_rotation_matrix().matrix();
        Ok(())
    }
    /// Sets the position target (world) of a frame-position, pose, points or centre-of-mass
    /// task (for points, the target of `Σ wᵢ pᵢ`).
    pub fn set_position_target(&mut self, id: TaskId, p: &Vector3<f64>) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(
            t.space,
            Resolved::Frame { .. } | Resolved::Points(_) | Resolved::Com
        ) {
            return Err(CycleError::WrongKind {
                task: t.name.clone(),
                what: "position",
            });
        }
        check_task_vector(&t.name, "position", p.as_slice(), 3)?;
        t.target_pos = *p;
        Ok(())
    }
    /// Sets the joint-position target of a joint-space task: the joints' configurations
    /// concatenated (`nq` entries each).
    pub fn set_joint_target(&mut self, id: TaskId, q: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        if !matches!(t.space, Resolved::Joints { .. }) {
            return Err(CycleError::WrongKind {
                task: t.name.clone(),
                what: "joint",
            });
        }
        check_task_vector(&t.name, "joint target", q, t.target_q.len())?;
        t.target_q.copy_from_slice(q);
        Ok(())
    }
    /// Sets the velocity target `v̄` (full dimension of the space).
    pub fn set_velocity_target(&mut self, id: TaskId, v: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(&t.name, "velocity target", v, t.dim)?;
        t.target_vel.copy_from_slice(v);
        Ok(())
    }
    /// Sets the acceleration target `ā` (full dimension of the space).
    pub fn set_acceleration_target(&mut self, id: TaskId, a: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(&t.name, "acceleration target", a, t.dim)?;
        t.target_acc.copy_from_slice(a);
        Ok(())
    }
    /// Sets the force objective added to the task's virtual force after its LCP (full
    /// dimension; `[moment; force]` for a pose, in the task's axes, about the task point).
    pub fn set_force(&mut self, id: TaskId, f: &[f64]) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(&t.name, "force", f, t.dim)?;
        t.force.copy_from_slice(f);
        Ok(())
    }
    /// Sets the stiffness `K_p` and damping `K_v` of a task's position or impedance objective
    /// (the velocity objective's gain is `damping`), full dimension.
    pub fn set_gains(
        &mut self,
        id: TaskId,
        stiffness: &[f64],
        damping: &[f64],
    ) -> Result<(), CycleError> {
        let t = self.task_mut(id)?;
        check_task_vector(&t.name, "stiffness", stiffness, t.dim)?;
        check_task_vector(&t.name, "damping", damping, t.dim)?;
        for (what, x) in [("stiffness", stiffness), ("damping", damping)] {
            if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| **v < 0.0) {
                return Err(CycleError::Negative {
                    task: t.name.clone(),
                    what,
                    index,
                    value,
                });
            }
        }
        t.kp.copy_from_slice(stiffness);
        t.kd.copy_from_slice(damping);
        Ok(())
    }
    /// Switches a task on or off while running (e.g. no base objective during an approach, one
    /// afterwards). A disabled task stays in its level, but its rows' forces are fixed at zero
    /// (as rows that no force may act on) and its force objective is ignored: the rest of the
    /// level and the levels above behave as if it were not there.
    pub fn set_enabled(&mut self, id: TaskId, enabled: bool) -> Result<(), CycleError> {
        let t = self
            .tasks
            .get_mut(id.0)
            .ok_or(CycleError::UnknownTask(id))?;
        t.enabled = enabled;
        let lvl = &mut self.levels[t.level];
        set_row_bounds(t, lvl);
        update_finite_bounds(lvl);
        Ok(())
    }

    /// Whether a task is enabled (see [`set_enabled`](Self::set_enabled)).
    pub fn enabled(&self, id: TaskId) -> Result<bool, CycleError> {
        Ok(self.task_ref(id)?.enabled)
    }

    /// Moves a contact frame: its pose in the frame it is attached to.
    pub fn set_contact_placement(
        &mut self,
        contact: usize,
        placement: &Se3,
    ) -> Result<(), CycleError> {
        let c = self
            .contacts
            .get_mut(contact)
            .ok_or(CycleError::UnknownContact(contact))?;
        if !(placement
            .rot
            .iter()
            .chain(placement.trans.iter())
            .all(|x| x.is_finite()))
        {
            return Err(CycleError::ContactNotFinite(contact));
        }
        c.placement = c.frame_placement.compose(placement);
        Ok(())
    }

    /// The current value of a task's space for configuration `q`, as its position targets take
    /// it: `(position, rotation)` for frames (world), `Σ wᵢ pᵢ` for points, the CoM for a CoM
    /// task (the last two as translations).
    pub fn task_pose(&mut self, id: TaskId, q: &[f64]) -> Result<Se3, CycleError> {
        check_state(&self.model, q, &self.zeros.as_slice()[..self.model.nv])?;
        forward_kinematics(&self.model, &mut self.data, q);
        let t = self.task_ref(id)?;
        match &t.space {
            Resolved::Frame {
                body, placement, ..
            } => Ok(self.data.o_m_i[*body].compose(placement)),
            Resolved::Points(points) => {
                Ok(Se3::from_translation(points_position(&self.data, points)))
            }
            Resolved::Com => {
                let c = gid_rbd::center_of_mass(&self.model, &mut self.data, q);
                Ok(Se3::from_translation(c))
            }
            _ => Err(CycleError::WrongKind {
                task: t.name.clone(),
                what: "pose",
            }),
        }
    }

    /// Sets every position target to the value its task has at configuration `q` (frames: their
    /// pose, joints: `q`, CoM: its position), and the velocity and acceleration targets and
    /// force objectives to zero. Call once with the initial state so that nothing jumps.
    pub fn set_targets_from_state(&mut self, q: &[f64]) -> Result<(), CycleError> {
        check_state(&self.model, q, &self.zeros.as_slice()[..self.model.nv])?;
        forward_kinematics(&self.model, &mut self.data, q);
        let com = if self.need_com {
            gid_rbd::center_of_mass(&self.model, &mut self.data, q)
        } else {
            Vector3::zeros()
        };
        for t in &mut self.tasks {
            match &t.space {
                Resolved::Frame {
                    body, placement, ..
                } => {
                    let m = self.data.o_m_i[*body].compose(placement);
                    t.target_pos = m.trans;
                    t.target_rot = m.rot;
                }
                Resolved::Joints { joints } => {
                    let mut k = 0;
                    for &j in joints {
                        let jt = &self.model.joints[j];
                        t.target_q[k..k + jt.nq()]
                            .copy_from_slice(&q[jt.q_index..jt.q_index + jt.nq()]);
                        k += jt.nq();
                    }
                }
                Resolved::Points(points) => t.target_pos = points_position(&self.data, points),
                Resolved::Com => t.target_pos = com,
                Resolved::Momentum => {}
            }
            t.target_vel.fill(0.0);
            t.target_acc.fill(0.0);
            t.force.fill(0.0);
        }
        Ok(())
    }
}
