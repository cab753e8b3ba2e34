//! The robot's own ground contacts: rolling wheels (rows of the contact QP), sprung ball
//! casters (known forces of the smooth step), and the soles of `[[sole]]` on the floor.
//!
//! # Soles
//! Each sole is a rectangle on a link sampled at its four corners, and the floor is the plane
//! z = 0. A corner below it by `δ` gets the scene's point-contact model (`crate::scene`): the
//! normal force `f_n = max(0, k δ + c δ̇)` of a spring-damper (the compliance of a rubber sole
//! and the floor; `k`, `c` per corner from the robot file) as a known force of the smooth step,
//! and Coulomb friction with that `f_n` solved implicitly in the contact QP with the other
//! points (sticking where the octagonal cone of radius `μ f_n` holds the corner, sliding on its
//! edge otherwise).

use gid_rbd::{body_point_jacobian, body_point_velocity, Force, ReferenceFrame, Se3};
use nalgebra::Vector3;

use super::scene_contacts::{ActivePoint, Owner};
use super::{ContactForce, ContactKind, RobotPlant};
use crate::scene::{normal_force, tangents};

/// A sole resolved on its body.
pub(super) struct SoleGeom {
    /// The body it belongs to.
    pub(super) body: usize,
    /// Its four corners in the body frame.
    pub(super) corners: [Vector3<f64>; 4],
    /// Coulomb friction against the floor.
    pub(super) mu: f64,
    /// Normal stiffness and damping per corner.
    pub(super) stiffness: f64,
    pub(super) damping: f64,
}

/// A ground contact of the plant.
#[derive(Clone, Copy)]
pub(super) enum Contact {
    /// A wheel (body, radius): a rolling contact with friction.
    Wheel { body: usize, radius: f64 },
}

/// Rows of the contact problem per contact.
pub(super) fn rows_of(c: &Contact) -> usize {
    match c {
        Contact::Wheel { .. } => 3,
    }
}

impl RobotPlant {
    /// The inequality rows `C λ ≥ 0`: normal impulses non-negative, wheel friction pyramids.
    pub(super) fn build_friction_rows(&mut self) {
        let mu = self.settings.wheel_friction;
        let (mut row, mut col) = (0, 0);
        for c in &self.contacts {
            self.cin[(row, col)] = 1.0;
            row += 1;
            for k in 1..3 {
                for s in [1.0, -1.0] {
                    self.cin[(row, col)] = mu;
                    self.cin[(row, col + k)] = -s;
                    row += 1;
                }
            }
            col += rows_of(c);
        }
    }

    /// The casters' suspension forces of this step into `fext` (kinematics with velocities up
    /// to date).
    pub(super) fn caster_forces(&mut self) {
        let m = &self.model;
        // Casters: a sprung ball pressed on the floor pushes the base up at its contact point.
        for (n, &(frame, radius)) in self.casters.iter().enumerate() {
            let f = &m.frames[frame];
            let x = self.data.o_m_i[f.body];
            let p = x.act_point(&f.placement.trans) - Vector3::z() * radius;
            let depth = -p.z;
            let at = Se3::from_translation(x.inv_act_point(&p));
            let vz =
                body_point_velocity(&self.data, f.body, &at, ReferenceFrame::LocalWorldAligned)
                    .lin
                    .z;
            let fz = if depth > 0.0 {
                (self.settings.caster_stiffness * depth - self.settings.caster_damping * vz)
                    .max(0.0)
            } else {
                0.0
            };
            let force = Vector3::new(0.0, 0.0, fz);
            self.fext[f.body] += x.inv_act_force(&Force::new(p.cross(&force), force));
            if let Some(slot) = self.contact_forces.get_mut(self.contacts.len() + n) {
                *slot = Vector3::new(fz, 0.0, 0.0);
            }
            self.caster_points[n] = (f.body, p, force);
        }
    }

    /// The wheels' rows of the contact problem (normal, longitudinal, lateral per wheel) into
    /// `jc` and `b`, from row 0; returns the rows written.
    pub(super) fn wheel_rows(&mut self) -> usize {
        let h = self.settings.dt;
        let m = &self.model;
        let mut row = 0;
        let mut wheel = 0;
        for c in &self.contacts {
            match *c {
                Contact::Wheel { body, radius } => {
                    let x = self.data.o_m_i[body];
                    // The wheel's axis is its joint axis in the body frame.
                    let axis = match m.joints[body].kind {
                        gid_rbd::JointKind::Revolute { axis } => x.rot * axis,
                        _ => x.rot * Vector3::y(),
                    };
                    let z = Vector3::z();
                    let down = -(z - axis * z.dot(&axis));
                    let down = if down.norm() > 1e-9 {
                        down.normalize()
                    } else {
                        -z
                    };
                    let p = x.trans + down * radius;
                    let t1 = axis.cross(&z);
                    let t1 = if t1.norm() > 1e-9 {
                        t1.normalize()
                    } else {
                        Vector3::x()
                    };
                    let t2 = z.cross(&t1);
                    let local = Se3::from_translation(x.inv_act_point(&p));
                    body_point_jacobian(
                        m,
                        &self.data,
                        body,
                        &local,
                        ReferenceFrame::LocalWorldAligned,
                        &mut self.j6,
                    );
                    for (k, dir) in [z, t1, t2].iter().enumerate() {
                        for col in 0..m.nv {
                            self.jc[(row + k, col)] = dir.x * self.j6[(3, col)]
                                + dir.y * self.j6[(4, col)]
                                + dir.z * self.j6[(5, col)];
                        }
                    }
                    self.wheel_geom[wheel] = (body, p, [z, t1, t2]);
                    wheel += 1;
                    let gap = p.z;
                    self.b[row] = gap_term(gap, h, self.settings.baumgarte);
                    self.b[row + 1] = 0.0;
                    self.b[row + 2] = 0.0;
                    row += 3;
                }
            }
        }
        row
    }

    /// The wheels' forces of the last step, from the solved impulses `lambda` (its first
    /// rows); returns the rows read.
    pub(super) fn record_wheel_forces(&mut self) -> usize {
        let h = self.settings.dt;
        let mut r = 0;
        for (i, c) in self.contacts.iter().enumerate() {
            let nr = rows_of(c);
            let mut f = Vector3::zeros();
            for k in 0..nr {
                f[k] = self.lambda[r + k] / h;
            }
            if i < self.contact_forces.len() {
                self.contact_forces[i] = f;
            }
            let (body, point, dirs) = self.wheel_geom[i];
            self.contact_list.push(ContactForce {
                kind: ContactKind::Wheel,
                index: i,
                body,
                point,
                force: dirs[0] * f[0] + dirs[1] * f[1] + dirs[2] * f[2],
            });
            r += nr;
        }
        for (k, &(body, point, force)) in self.caster_points.iter().enumerate() {
            self.contact_list.push(ContactForce {
                kind: ContactKind::Caster,
                index: k,
                body,
                point,
                force,
            });
        }
        r
    }

    /// The soles' corners below the floor at the step's start (kinematics with velocities up to
    /// date, after [`scene_contacts`](Self::scene_contacts) started `active`): their normal
    /// forces into `fext`, the corners into `active` for their friction rows.
    pub(super) fn sole_contacts(&mut self) {
        let z = Vector3::z();
        let (t1, t2) = tangents(&z);
        for (k, s) in self.soles.iter().enumerate() {
            let x = self.data.o_m_i[s.body];
            for local in &s.corners {
                let p = x.act_point(local);
                let depth = -p.z;
                if depth <= 0.0 {
                    continue;
                }
                let at = Se3::from_translation(*local);
                let vz =
                    body_point_velocity(&self.data, s.body, &at, ReferenceFrame::LocalWorldAligned)
                        .lin
                        .z;
                let f_n = normal_force(depth, -vz, s.stiffness, s.damping);
                if f_n <= 0.0 {
                    continue;
                }
                let force = z * f_n;
                self.fext[s.body] += x.inv_act_force(&Force::new(p.cross(&force), force));
                self.active.push(ActivePoint {
                    a: s.body,
                    b: None,
                    p,
                    n: z,
                    t1,
                    t2,
                    f_n,
                    mu: s.mu,
                    owner: Owner::Sole(k),
                });
            }
        }
    }

    /// Ground contact forces of the last step [N], in contact axes (normal, longitudinal,
    /// lateral for wheels; normal for casters): left wheel, right wheel, then the casters.
    pub fn contact_forces(&self) -> &[Vector3<f64>] {
        &self.contact_forces
    }
}

/// The normal velocity bias of a contact with signed gap `gap`: a gap may close within one step,
/// a penetration is removed at the Baumgarte rate.
fn gap_term(gap: f64, h: f64, beta: f64) -> f64 {
    if gap >= 0.0 {
        gap / h
    } else {
        beta * gap / h
    }
}
