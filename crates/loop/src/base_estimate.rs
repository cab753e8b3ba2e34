//! The base estimate of a free-floating robot from its sensors: the orientation and angular
//! velocity from the `[imu]` on the base link, the position and linear velocity from the leg
//! kinematics (encoders) under the robot file's `[base] stance` frames, which stay where they
//! stood at the start. Nothing here reads the plant's state.

use gid_rbd::{
    body_point_velocity, forward_kinematics_velocity, quaternion_from_rotation, Data, JointKind,
    Model, ReferenceFrame, Se3,
};
use gid_robot::{Base, RobotFile};
use gid_sim::plant::ImuReading;
use nalgebra::{Matrix3, Vector3};

use crate::LoopError;

/// The free base's estimator (see the module's documentation).
pub(crate) struct BaseEstimate {
    model: Model,
    data: Data,
    /// The IMU frame's axes in the base body's frame.
    imu_rot: Matrix3<f64>,
    /// Each stance frame: its body and placement on it.
    stance: Vec<(usize, Se3)>,
    /// Where each stance frame stands (controller world) [m].
    anchors: Vec<Vector3<f64>>,
    /// The last IMU reading used (held when a period has none).
    last: Option<ImuReading>,
}

/// Whether `model` is on a free base (its first joint).
pub(crate) fn is_free(model: &Model) -> bool {
    model
        .joints
        .get(1)
        .is_some_and(|j| matches!(j.kind, JointKind::Free))
}

/// The stance frames of `robot`'s `[base]`, resolved on `model`, or why not.
fn stance_frames(robot: &RobotFile, model: &Model) -> Result<Vec<(usize, Se3)>, LoopError> {
    let file = robot.path.display();
    let Base::Free(free) = &robot.base else {
        return Err(LoopError::invalid(
            "robot",
            format!("{file}: the controller's model has a free base, the robot file's [base] is not kind = \"free\""),
        ));
    };
    if free.stance.is_empty() {
        return Err(LoopError::invalid(
            "robot",
            format!("{file}: [base] stance names no frame: a free base's position is estimated from the frames it stands on"),
        ));
    }
    free.stance
        .iter()
        .map(|s| {
            let f = model.frame_id(s).ok_or_else(|| {
                LoopError::invalid(
                    "robot",
                    format!("{file}: [base] stance frame '{s}' is not in the controller's model"),
                )
            })?;
            Ok((model.frames[f].body, model.frames[f].placement))
        })
        .collect()
}

/// Puts `q`'s free base at the height that sets the lowest of `robot`'s stance frames on the
/// floor (z = 0), as the plant stands a free base on its soles: the robot starts standing on
/// the floor at the origin. `q`'s orientation and joints are kept.
pub fn stand_on_floor(robot: &RobotFile, model: &Model, q: &mut [f64]) -> Result<(), LoopError> {
    if !is_free(model) {
        return Ok(());
    }
    let stance = stance_frames(robot, model)?;
    let mut data = Data::new(model);
    gid_rbd::forward_kinematics(model, &mut data, q);
    let lowest = stance
        .iter()
        .map(|(b, p)| data.o_m_i[*b].act_point(&p.trans).z)
        .fold(f64::INFINITY, f64::min);
    q[2] -= lowest;
    Ok(())
}

impl BaseEstimate {
    /// The estimator for `robot` on the controller's `model`, its stance frames standing where
    /// the configuration `q0` puts them.
    pub(crate) fn new(
        robot: &RobotFile,
        model: &Model,
        q0: &[f64],
    ) -> Result<BaseEstimate, LoopError> {
        let file = robot.path.display();
        let stance = stance_frames(robot, model)?;
        let Some(imu) = &robot.imu else {
            return Err(LoopError::invalid(
                "robot",
                format!(
                    "{file}: a free base's orientation is read from an [imu]: the file has none"
                ),
            ));
        };
        let f = model.frame_id(&imu.link).ok_or_else(|| {
            LoopError::invalid(
                "robot",
                format!(
                    "{file}: [imu] link '{}' is not in the controller's model",
                    imu.link
                ),
            )
        })?;
        if model.frames[f].body != 1 {
            return Err(LoopError::invalid(
                "robot",
                format!(
                    "{file}: [imu] link '{}' is not on the base link '{}'",
                    imu.link, model.body_names[1]
                ),
            ));
        }
        let mut data = Data::new(model);
        gid_rbd::forward_kinematics(model, &mut data, q0);
        let anchors = stance
            .iter()
            .map(|(b, p)| data.o_m_i[*b].act_point(&p.trans))
            .collect();
        Ok(BaseEstimate {
            model: model.clone(),
            data,
            imu_rot: model.frames[f].placement.rot,
            stance,
            anchors,
            last: None,
        })
    }

    /// Completes `q` and `v` (their joint entries already estimated from the encoders) with the
    /// base: orientation and angular velocity from `imu`, position and velocity from the
    /// stance frames standing still at their anchors (the mean over them).
    pub(crate) fn update(&mut self, imu: Option<&ImuReading>, q: &mut [f64], v: &mut [f64]) {
        if let Some(r) = imu {
            self.last = Some(*r);
        }
        let Some(r) = &self.last else {
            return;
        };
        let rot = r.orientation * self.imu_rot.transpose();
        let quat = quaternion_from_rotation(&rot);
        q[..3].iter_mut().for_each(|x| *x = 0.0);
        q[3..7].copy_from_slice(quat.as_slice());
        let w = self.imu_rot * r.angular_velocity;
        v[..3].copy_from_slice(w.as_slice());
        v[3..6].iter_mut().for_each(|x| *x = 0.0);
        // With the base's origin at the world's and at rest in translation: where each stance
        // frame is, and how fast it moves. Standing still, it is at its anchor and at rest.
        forward_kinematics_velocity(&self.model, &mut self.data, q, v);
        let n = self.stance.len() as f64;
        let mut pos = Vector3::zeros();
        let mut vel = Vector3::zeros();
        for ((b, p), a) in self.stance.iter().zip(&self.anchors) {
            pos += (a - self.data.o_m_i[*b].act_point(&p.trans)) / n;
            vel -=
                body_point_velocity(&self.data, *b, p, ReferenceFrame::LocalWorldAligned).lin / n;
        }
        q[..3].copy_from_slice(pos.as_slice());
        // The free joint's linear velocity is in the base's own axes.
        let local = rot.transpose() * vel;
        v[3..6].copy_from_slice(local.as_slice());
    }
}
