//! The scene's contacts (`crate::scene`): the robot's pads on the object, the object's corners
//! on the supports. Spring-damper normal forces are known forces of the smooth step; their
//! friction rows join the contact QP.

use gid_rbd::{body_point_jacobian, body_point_velocity, Data, Force, Motion, ReferenceFrame, Se3};
use nalgebra::Vector3;

use super::{ContactForce, ContactKind, RobotPlant};
use crate::scene::{box_corners, normal_force, penetration, tangents, OCTAGON_APOTHEM};

/// The object on its free joint.
pub(super) struct ObjectGeom {
    pub(super) body: usize,
    pub(super) q_index: usize,
    pub(super) v_index: usize,
    pub(super) half: Vector3<f64>,
}

/// A pad's contact points.
pub(super) struct PadGeom {
    pub(super) body: usize,
    /// The four corners in the body frame.
    pub(super) points: [Vector3<f64>; 4],
    /// The pad's centre in the body frame.
    pub(super) centre: Vector3<f64>,
}

/// A point contact touching this step, with its normal force already applied.
#[derive(Clone, Copy)]
pub(super) struct ActivePoint {
    /// The body the normal force `+n f_n` acts on.
    pub(super) a: usize,
    /// The other body (`None`: the static world), which receives `−n f_n`.
    pub(super) b: Option<usize>,
    /// The contact point (world).
    pub(super) p: Vector3<f64>,
    /// The normal (world), pointing into `a`'s side.
    pub(super) n: Vector3<f64>,
    /// Tangents (world).
    pub(super) t1: Vector3<f64>,
    pub(super) t2: Vector3<f64>,
    pub(super) f_n: f64,
    pub(super) mu: f64,
    /// What it belongs to.
    pub(super) owner: Owner,
}

/// What a point contact of [`ActivePoint`] belongs to (its index in its kind's list).
#[derive(Clone, Copy)]
pub(super) enum Owner {
    /// A scene pad (its corners on the object).
    Pad(usize),
    /// A scene support (the object's corners on it).
    Support(usize),
    /// A robot file's sole (its corners on the floor).
    Sole(usize),
}

impl Owner {
    fn kind(self) -> ContactKind {
        match self {
            Owner::Pad(_) => ContactKind::Pad,
            Owner::Support(_) => ContactKind::Support,
            Owner::Sole(_) => ContactKind::Sole,
        }
    }
    fn index(self) -> usize {
        match self {
            Owner::Pad(k) | Owner::Support(k) | Owner::Sole(k) => k,
        }
    }
}

/// The force a pad exerts on the object, summed over its points [N], world axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PadForce {
    /// Normal part (along the pad's normals, pushing the object).
    pub normal: f64,
    /// The whole force on the object (normal + friction) [N], world axes.
    pub force: Vector3<f64>,
    /// The tangential (friction) part of `force` [N], world axes.
    pub tangential: Vector3<f64>,
    /// Moment of the pad's forces on the object about the pad's centre [N·m], world axes.
    pub moment: Vector3<f64>,
    /// Points of the pad touching the object.
    pub points: usize,
    /// Points whose friction is on the cone's edge (sliding).
    pub sliding_points: usize,
}

impl RobotPlant {
    /// The scene's touching points at the step's start (kinematics with velocities up to date):
    /// their spring-damper normal forces go into `fext`, the points into `active` for the
    /// friction rows of the contact QP.
    pub(super) fn scene_contacts(&mut self) {
        self.active.clear();
        let Some(obj) = &self.object else {
            return;
        };
        let cp = self.contact_params;
        let xo = self.data.o_m_i[obj.body];
        let velocity = |data: &Data, body: usize, p: &Vector3<f64>| -> Vector3<f64> {
            let at = Se3::from_translation(data.o_m_i[body].inv_act_point(p));
            body_point_velocity(data, body, &at, ReferenceFrame::LocalWorldAligned).lin
        };
        // Pads on the object: the object's face normal pushes the pad out.
        for (k, pad) in self.pads.iter().enumerate() {
            let xp = self.data.o_m_i[pad.body];
            for local in &pad.points {
                let p = xp.act_point(local);
                let Some((depth, n_obj)) = penetration(&xo.inv_act_point(&p), &obj.half) else {
                    continue;
                };
                let n = xo.rot * n_obj;
                let rel = velocity(&self.data, pad.body, &p) - velocity(&self.data, obj.body, &p);
                let f_n = normal_force(depth, -rel.dot(&n), cp.pad_stiffness, cp.pad_damping);
                if f_n > 0.0 {
                    let (t1, t2) = tangents(&n);
                    self.active.push(ActivePoint {
                        a: pad.body,
                        b: Some(obj.body),
                        p,
                        n,
                        t1,
                        t2,
                        f_n,
                        mu: cp.pad_friction,
                        owner: Owner::Pad(k),
                    });
                }
            }
        }
        // The object's corners on the supports: the support's face normal pushes the object.
        for corner in box_corners(&obj.half) {
            let p = xo.act_point(&corner);
            for (s, (centre, half)) in self.supports.iter().enumerate() {
                let Some((depth, n)) = penetration(&(p - centre), half) else {
                    continue;
                };
                let rel = velocity(&self.data, obj.body, &p);
                let f_n = normal_force(
                    depth,
                    -rel.dot(&n),
                    cp.support_stiffness,
                    cp.support_damping,
                );
                if f_n > 0.0 {
                    let (t1, t2) = tangents(&n);
                    self.active.push(ActivePoint {
                        a: obj.body,
                        b: None,
                        p,
                        n,
                        t1,
                        t2,
                        f_n,
                        mu: cp.support_friction,
                        owner: Owner::Support(s),
                    });
                }
            }
        }
        for c in &self.active {
            let force = c.n * c.f_n;
            let w = Force::new(c.p.cross(&force), force);
            self.fext[c.a] += self.data.o_m_i[c.a].inv_act_force(&w);
            if let Some(b) = c.b {
                self.fext[b] -= self.data.o_m_i[b].inv_act_force(&w);
            }
        }
    }

    /// The scene points' friction rows (relative sliding velocity along each tangent) into
    /// `jc` and `b` from `row`; returns the next row.
    pub(super) fn scene_rows(&mut self, mut row: usize) -> usize {
        let m = &self.model;
        // Friction rows of the scene's points: relative sliding velocity along each tangent.
        for c in &self.active {
            let local = Se3::from_translation(self.data.o_m_i[c.a].inv_act_point(&c.p));
            body_point_jacobian(
                m,
                &self.data,
                c.a,
                &local,
                ReferenceFrame::LocalWorldAligned,
                &mut self.j6,
            );
            match c.b {
                Some(b) => {
                    let local = Se3::from_translation(self.data.o_m_i[b].inv_act_point(&c.p));
                    body_point_jacobian(
                        m,
                        &self.data,
                        b,
                        &local,
                        ReferenceFrame::LocalWorldAligned,
                        &mut self.j6b,
                    );
                }
                None => self.j6b.fill(0.0),
            }
            for (k, dir) in [c.t1, c.t2].iter().enumerate() {
                for col in 0..m.nv {
                    let mut acc = 0.0;
                    for i in 0..3 {
                        acc += dir[i] * (self.j6[(3 + i, col)] - self.j6b[(3 + i, col)]);
                    }
                    self.jc[(row + k, col)] = acc;
                }
                self.b[row + k] = 0.0;
            }
            row += 2;
        }
        row
    }

    /// The pads' and supports' forces of the last step from the solved impulses, the scene's
    /// rows starting at `r`.
    pub(super) fn record_scene_forces(&mut self, mut r: usize) {
        let h = self.settings.dt;
        self.pad_forces
            .iter_mut()
            .for_each(|f| *f = PadForce::default());
        self.support_force = Vector3::zeros();
        for c in &self.active {
            let (l1, l2) = (self.lambda[r] / h, self.lambda[r + 1] / h);
            r += 2;
            // On `a`: normal + friction; the object receives the opposite from a pad.
            let on_a = c.n * c.f_n + c.t1 * l1 + c.t2 * l2;
            let sliding = (l1 * l1 + l2 * l2).sqrt() >= 0.999 * c.mu * c.f_n * OCTAGON_APOTHEM;
            self.contact_list.push(ContactForce {
                kind: c.owner.kind(),
                index: c.owner.index(),
                body: c.a,
                point: c.p,
                force: on_a,
            });
            match c.owner {
                Owner::Pad(k) => {
                    let pf = &mut self.pad_forces[k];
                    let centre = self.data.o_m_i[self.pads[k].body].act_point(&self.pads[k].centre);
                    pf.normal += c.f_n;
                    pf.force -= on_a;
                    pf.tangential -= c.t1 * l1 + c.t2 * l2;
                    pf.moment -= (c.p - centre).cross(&on_a);
                    pf.points += 1;
                    pf.sliding_points += usize::from(sliding);
                }
                Owner::Support(_) => self.support_force += on_a,
                Owner::Sole(_) => {}
            }
        }
    }

    /// The force each pad of the scene exerted on the object in the last step (pads in the
    /// scene's order; empty without a scene).
    pub fn pad_forces(&self) -> &[PadForce] {
        &self.pad_forces
    }

    /// The total force the supports exerted on the object in the last step [N], world axes.
    pub fn support_force(&self) -> Vector3<f64> {
        self.support_force
    }

    /// The object's true pose (world), if the scene has one.
    pub fn object_pose(&self) -> Option<Se3> {
        let o = self.object.as_ref()?;
        let q = &self.q[o.q_index..o.q_index + 7];
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        Some(Se3::new(
            *quat.to_rotation_matrix().matrix(),
            Vector3::new(q[0], q[1], q[2]),
        ))
    }

    /// The object's true velocity: `[ω; v]` of its centre, world axes.
    pub fn object_velocity(&self) -> Option<Motion> {
        let o = self.object.as_ref()?;
        let pose = self.object_pose()?;
        let v = &self.v[o.v_index..o.v_index + 6];
        Some(Motion::new(
            pose.rot * Vector3::new(v[0], v[1], v[2]),
            pose.rot * Vector3::new(v[3], v[4], v[5]),
        ))
    }

    /// The pads' centres (world), in the scene's order, into `out` (one kinematics pass for
    /// all). Returns how many were written: the fewer of the pads and `out`'s length.
    pub fn pad_centres(&mut self, out: &mut [Vector3<f64>]) -> usize {
        gid_rbd::forward_kinematics(&self.model, &mut self.data, &self.q);
        let n = self.pads.len().min(out.len());
        for (o, p) in out.iter_mut().zip(&self.pads) {
            *o = self.data.o_m_i[p.body].act_point(&p.centre);
        }
        n
    }
}
