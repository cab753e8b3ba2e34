//! Scripted human forces: a wrench or a spring at a point of a link, with a time profile.

use gid_rbd::{body_point_velocity, forward_kinematics_velocity, Force, ReferenceFrame, Se3};
use nalgebra::Vector3;

use super::{PlantError, RobotPlant};

/// A time profile: zero before `start`, ramping linearly to one over `ramp`, held, and ramping
/// back to zero so that it ends at `start + duration`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// Start time [s].
    pub start: f64,
    /// Total duration [s].
    pub duration: f64,
    /// Ramp time at each end [s].
    pub ramp: f64,
}

impl Profile {
    /// The profile's value at time `t`, in `[0, 1]`.
    pub fn at(&self, t: f64) -> f64 {
        let end = self.start + self.duration;
        if t <= self.start || t >= end {
            return 0.0;
        }
        let r = self.ramp.max(1e-9).min(0.5 * self.duration);
        ((t - self.start) / r).min((end - t) / r).min(1.0)
    }
}

/// What a human does to the robot.
#[derive(Clone, Debug, PartialEq)]
pub enum Push {
    /// A force and a moment (world axes) applied at the point.
    Wrench {
        /// Force [N], world axes.
        force: Vector3<f64>,
        /// Moment [N·m], world axes.
        torque: Vector3<f64>,
    },
    /// A spring-damper pulling the point toward a target that starts where the point was at the
    /// start plus `offset` and moves at `velocity` (a person holding the hand and walking off):
    /// `f = s(t) (k (p̄(t) − p) + c (v̄ − ṗ))`, `p̄(t) = p₀ + offset + v̄ (t − t₀)`.
    Spring {
        /// Target offset from the point's position at the start [m], world axes.
        offset: Vector3<f64>,
        /// Target velocity `v̄` [m/s], world axes.
        velocity: Vector3<f64>,
        /// Stiffness [N/m].
        stiffness: f64,
        /// Damping [N·s/m].
        damping: f64,
    },
}

/// A scripted human interaction on a link.
#[derive(Clone, Debug)]
pub struct Interaction {
    /// The link pushed.
    pub link: String,
    /// The point of application, in the link's frame.
    pub point: Vector3<f64>,
    /// What is applied.
    pub push: Push,
    /// When.
    pub profile: Profile,
}

pub(super) struct ResolvedInteraction {
    body: usize,
    point_in_body: Vector3<f64>,
    push: Push,
    profile: Profile,
    /// Where the point was, and when, as the interaction began.
    anchor: Option<(Vector3<f64>, f64)>,
    /// Force and moment (world axes, moment about the point) of the last step.
    applied: (Vector3<f64>, Vector3<f64>),
}

impl RobotPlant {
    /// Adds a scripted interaction. The link must exist, every value be finite, stiffness,
    /// damping, duration and ramp non-negative.
    pub fn add_interaction(&mut self, i: &Interaction) -> Result<(), PlantError> {
        let f = self.model.require_frame(&i.link)?;
        let bad = |what: &str| {
            Err(PlantError::Setup(format!(
                "the interaction on '{}': {what}",
                i.link
            )))
        };
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(&i.point) {
            return bad("its point is not finite");
        }
        match &i.push {
            Push::Wrench { force, torque } => {
                if !(finite(force) && finite(torque)) {
                    return bad("its force or torque is not finite");
                }
            }
            Push::Spring {
                offset,
                velocity,
                stiffness,
                damping,
            } => {
                if !(finite(offset) && finite(velocity)) {
                    return bad("its spring's offset or velocity is not finite");
                }
                if !(stiffness.is_finite() && *stiffness >= 0.0) {
                    return bad("its spring's stiffness must be finite and non-negative");
                }
                if !(damping.is_finite() && *damping >= 0.0) {
                    return bad("its spring's damping must be finite and non-negative");
                }
            }
        }
        let pr = &i.profile;
        if ![pr.start, pr.duration, pr.ramp]
            .iter()
            .all(|x| x.is_finite())
            || pr.duration < 0.0
            || pr.ramp < 0.0
        {
            return bad(
                "its start, duration and ramp must be finite, duration and ramp non-negative",
            );
        }
        let frame = &self.model.frames[f];
        let point_in_body = frame.placement.act_point(&i.point);
        self.interactions.push(ResolvedInteraction {
            body: frame.body,
            point_in_body,
            push: i.push.clone(),
            profile: i.profile,
            anchor: None,
            applied: (Vector3::zeros(), Vector3::zeros()),
        });
        Ok(())
    }

    /// The force and moment [N, N·m] (world axes, the moment about the point of application)
    /// that interaction `k` (in the order added) applied in the last step: the truth, for
    /// evaluation and logs.
    pub fn interaction_wrench(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.interactions.get(k).map(|i| i.applied)
    }

    /// Removes interaction `k` (in the order added; later ones move up by one). `false` if there
    /// is no such interaction.
    pub fn remove_interaction(&mut self, k: usize) -> bool {
        if k < self.interactions.len() {
            self.interactions.remove(k);
            true
        } else {
            false
        }
    }

    /// The human forces of this step into `fext` (body frames), with the kinematics and
    /// velocities of the step's start brought up to date.
    pub(super) fn apply_interactions(&mut self) {
        let m = &self.model;
        // Human forces, body frames.
        forward_kinematics_velocity(m, &mut self.data, &self.q, &self.v);
        self.fext.iter_mut().for_each(|f| *f = Force::zero());
        for i in &mut self.interactions {
            let s = i.profile.at(self.t);
            let x = self.data.o_m_i[i.body];
            let p = x.act_point(&i.point_in_body);
            if i.anchor.is_none() && s > 0.0 {
                // The target starts moving at the profile's start.
                i.anchor = Some((p, i.profile.start));
            }
            if s == 0.0 {
                i.applied = (Vector3::zeros(), Vector3::zeros());
                continue;
            }
            let (force, torque) = match &i.push {
                Push::Wrench { force, torque } => (force * s, torque * s),
                Push::Spring {
                    offset,
                    velocity,
                    stiffness,
                    damping,
                } => {
                    let (p0, t0) = i.anchor.unwrap_or((p, self.t));
                    let target = p0 + offset + velocity * (self.t - t0);
                    let at = Se3::from_translation(i.point_in_body);
                    let vel = body_point_velocity(
                        &self.data,
                        i.body,
                        &at,
                        ReferenceFrame::LocalWorldAligned,
                    )
                    .lin;
                    (
                        (target - p) * (stiffness * s) + (velocity - vel) * (damping * s),
                        Vector3::zeros(),
                    )
                }
            };
            i.applied = (force, torque);
            let w = Force::new(p.cross(&force) + torque, force);
            let wb = x.inv_act_force(&w);
            self.fext[i.body] += wb;
        }
    }
}
