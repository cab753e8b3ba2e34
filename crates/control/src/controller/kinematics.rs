//! The task kinematics of a cycle: each task's Jacobian rows stacked into its level's `J`,
//! with `J̇q̇`, the error to its target and its velocity, for frames, points, joints, the centre
//! of mass and the centroidal momentum (and the contact Jacobians of the real-force stage).

use gid_rbd::{
    body_point_bias_acceleration, body_point_velocity, centroidal_momentum_bias,
    centroidal_momentum_matrix, express_column, jacobian_center_of_mass_from_kinematics,
    linear_momentum_bias_from_kinematics, world_subspace_column, Data, Force, Model, Motion,
    ReferenceFrame, Se3,
};
use nalgebra::{Matrix3, Matrix6xX, UnitQuaternion, Vector3};

use super::objective::target_acceleration;
use super::Controller;
use crate::state::{LevelState, Resolved, TaskState};
use crate::task::{Axes, FramePart};

/// `log(R)` of SO(3) as a rotation vector (axis × angle), robust at 0 and π.
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*r));
    q.scaled_axis()
}

impl Controller {
    pub(super) fn kinematics(&mut self, q: &[f64], v: &[f64]) {
        let model = &self.model;
        let data = &mut self.data;
        kinematics_pass(model, data, q, v);
        let points = &mut self.cache.points;
        points.update(data);
        for (ti, t) in self.tasks.iter_mut().enumerate() {
            let lvl = &mut self.levels[t.level];
            match t.space {
                Resolved::Frame { .. } => frame_task(data, t, points.of(ti), lvl),
                Resolved::Joints { .. } => joint_task(model, t, q, v, &points.row_dofs[ti], lvl),
                Resolved::Points(_) => points_task(data, t, points.of(ti), lvl),
                _ => {}
            }
        }
        for (c, contact) in self.contacts.iter().enumerate() {
            if let Some(rf) = self.realforce.as_mut() {
                rf.contact_jacobian(data, c, contact);
            }
        }
        if self.need_com || self.need_momentum {
            // The CoM's Jacobian from the joint Jacobians and placements the pass above left
            // (no second kinematics pass).
            if self.need_com {
                jacobian_center_of_mass_from_kinematics(model, data);
            }
            let hb = if self.need_momentum {
                // Reads the subtree centres of mass and overwrites data.v / data.a: after the
                // frame tasks.
                centroidal_momentum_matrix(model, data, q);
                centroidal_momentum_bias(model, data, q, v)
            } else {
                // The CoM alone: its bias from the body velocities and accelerations, one sum
                // instead of a Newton-Euler sweep.
                Force::new(
                    Vector3::zeros(),
                    linear_momentum_bias_from_kinematics(model, data),
                )
            };
            for t in self.tasks.iter_mut() {
                let lvl = &mut self.levels[t.level];
                match t.space {
                    Resolved::Com => com_task(model, data, t, v, &hb, lvl),
                    Resolved::Momentum => momentum_task(model, data, t, v, &hb, lvl),
                    _ => {}
                }
            }
        }
        for t in self.tasks.iter_mut() {
            let lvl = &mut self.levels[t.level];
            target_acceleration(t, lvl);
        }
    }
}

/// `forward_kinematics_with(q, q̇, 0)` and `fill_joint_jacobians` of gid-rbd in one pass over
/// the bodies, without the zero joint accelerations: placements, body velocities, the
/// velocity-product accelerations (`J̇q̇` terms, gravity excluded) and each joint's world
/// Jacobian columns, by the same operations in the same order (bit for bit, up to the sign of
/// an exact zero).
fn kinematics_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let li = j.local_transform(&q[iq..iq + j.nq()]);
        let p = model.parents[i];
        data.li_m_i[i] = li;
        let x = data.o_m_i[p].compose(&li);
        data.o_m_i[i] = x;
        let vj = j.kind.motion(&v[iv..iv + nv]);
        let vi = li.inv_act_motion(&data.v[p]) + vj;
        data.a[i] = li.inv_act_motion(&data.a[p]) + vi.cross_motion(&vj);
        data.v[i] = vi;
        for k in 0..nv {
            let col = world_subspace_column(&j.kind, k, &x);
            data.joint_jacobian.set_column(iv + k, &col.to_vector());
        }
    }
}

fn copy_rows<F: Fn(usize, usize) -> f64>(t: &TaskState, lvl: &mut LevelState, nv: usize, get: F) {
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        for k in 0..nv {
            lvl.jac[(r, k)] = get(s, k);
        }
        lvl.jdot[r] = t.bias[s];
    }
}

/// The reference frame of a frame task's rows.
fn frame_rf(axes: Axes) -> ReferenceFrame {
    match axes {
        Axes::World => ReferenceFrame::LocalWorldAligned,
        Axes::Local => ReferenceFrame::Local,
    }
}

/// One point's Jacobian, `J̇q̇` and velocity in one reference frame, for this cycle.
#[derive(Clone, Debug)]
struct PointKinematics {
    body: usize,
    /// The DOFs that move the point (its body's and its ancestors'), ascending: the Jacobian's
    /// other columns are zero.
    dofs: Vec<usize>,
    placement: Se3,
    rf: ReferenceFrame,
    jac: Matrix6xX<f64>,
    bias: Motion,
    vel: Motion,
}

/// The kinematics of every distinct point that the frame and points tasks use, each computed
/// once per cycle: two tasks on the same point (a hand's pose and a pair of hands, say) share
/// it.
#[derive(Clone, Debug)]
pub(crate) struct PointCache {
    points: Vec<PointKinematics>,
    /// Per task (handle order), its points' indices in `points`, in the task's order.
    of_task: Vec<Vec<usize>>,
    /// Per joint-space task, the DOF of each selected row (empty for other tasks).
    row_dofs: Vec<Vec<usize>>,
}

impl PointCache {
    /// The distinct points of `tasks` (same body, placement and reference frame, bit for bit).
    pub(crate) fn new(model: &Model, tasks: &[TaskState]) -> PointCache {
        let mut points: Vec<PointKinematics> = Vec::new();
        let mut index = |body: usize, placement: &Se3, rf: ReferenceFrame| {
            let same = |p: &PointKinematics| {
                p.body == body
                    && p.rf == rf
                    && p.placement.rot == placement.rot
                    && p.placement.trans == placement.trans
            };
            match points.iter().position(same) {
                Some(i) => i,
                None => {
                    points.push(PointKinematics {
                        body,
                        dofs: crate::opspace::body_support(model, body),
                        placement: *placement,
                        rf,
                        jac: Matrix6xX::zeros(model.nv),
                        bias: Motion::zero(),
                        vel: Motion::zero(),
                    });
                    points.len() - 1
                }
            }
        };
        let of_task = tasks
            .iter()
            .map(|t| match &t.space {
                Resolved::Frame {
                    body,
                    placement,
                    axes,
                    ..
                } => vec![index(*body, placement, frame_rf(*axes))],
                Resolved::Points(list) => list
                    .iter()
                    .map(|(body, placement, _)| {
                        index(*body, placement, ReferenceFrame::LocalWorldAligned)
                    })
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        let row_dofs = tasks
            .iter()
            .map(|t| match &t.space {
                Resolved::Joints { .. } => t.select.iter().map(|&s| row_dof(model, t, s)).collect(),
                _ => Vec::new(),
            })
            .collect();
        PointCache {
            points,
            of_task,
            row_dofs,
        }
    }

    /// Every point's Jacobian, bias and velocity from the cycle's kinematics.
    fn update(&mut self, data: &Data) {
        for p in &mut self.points {
            point_jacobian_on_support(data, p);
            p.bias = body_point_bias_acceleration(data, p.body, &p.placement, p.rf);
            p.vel = body_point_velocity(data, p.body, &p.placement, p.rf);
        }
    }

    /// Task `ti`'s points.
    fn of(&self, ti: usize) -> TaskPoints<'_> {
        TaskPoints { cache: self, ti }
    }
}

/// gid-rbd's `body_point_jacobian` of `p` on its support only, by the same operations: the
/// other columns are zero from the build and nothing writes them, so they are not cleared.
fn point_jacobian_on_support(data: &Data, p: &mut PointKinematics) {
    let o_m_f = data.o_m_i[p.body].compose(&p.placement);
    let out = p.jac.as_mut_slice();
    for &k in &p.dofs {
        let col = joint_column_in(data, k, &o_m_f, p.rf);
        let dst = &mut out[6 * k..6 * k + 6];
        dst[..3].copy_from_slice(col.ang.as_slice());
        dst[3..].copy_from_slice(col.lin.as_slice());
    }
}

/// DOF `k`'s column of the Jacobian of the frame at `o_m_f` (world placement), in `rf`: the
/// cycle's world joint Jacobian column expressed there (`express_column`), as gid-rbd's
/// `body_point_jacobian` computes each column.
pub(crate) fn joint_column_in(data: &Data, k: usize, o_m_f: &Se3, rf: ReferenceFrame) -> Motion {
    let c = &data.joint_jacobian.as_slice()[6 * k..6 * k + 6];
    let m = Motion::new(
        Vector3::new(c[0], c[1], c[2]),
        Vector3::new(c[3], c[4], c[5]),
    );
    express_column(m, o_m_f, rf)
}

/// One task's view of the cache.
#[derive(Clone, Copy)]
struct TaskPoints<'a> {
    cache: &'a PointCache,
    ti: usize,
}

impl<'a> TaskPoints<'a> {
    /// The task's `i`-th point.
    fn get(&self, i: usize) -> &'a PointKinematics {
        &self.cache.points[self.cache.of_task[self.ti][i]]
    }
}

fn frame_task(data: &Data, t: &mut TaskState, points: TaskPoints<'_>, lvl: &mut LevelState) {
    let Resolved::Frame {
        body,
        placement,
        part,
        axes,
    } = &t.space
    else {
        return;
    };
    let pk = points.get(0);
    let (jac, bias, vel) = (&pk.jac, pk.bias, pk.vel);
    let m = data.o_m_i[*body].compose(placement);
    // The rotation error (a log of SO(3)) only when the part has orientation rows.
    let rot = !matches!(part, FramePart::Position);
    let (e_pos, e_rot) = match axes {
        Axes::World => (
            t.target_pos - m.trans,
            if rot {
                log3(&(t.target_rot * m.rot.transpose()))
            } else {
                Vector3::zeros()
            },
        ),
        Axes::Local => (
            m.rot.tr_mul(&(t.target_pos - m.trans)),
            if rot {
                log3(&(m.rot.transpose() * t.target_rot))
            } else {
                Vector3::zeros()
            },
        ),
    };
    // Rows of the 6D quantities used by this part: [angular; linear].
    let first = match part {
        FramePart::Position => 3,
        FramePart::Orientation | FramePart::Pose => 0,
    };
    for i in 0..t.dim {
        let r6 = first + i;
        t.bias[i] = bias.get(r6);
        t.xd[i] = vel.get(r6);
        t.err[i] = if r6 < 3 { e_rot[r6] } else { e_pos[r6 - 3] };
    }
    // Only the columns of the DOFs that move the point: the others are zero from the build,
    // and nothing else writes them.
    for (i, &s) in t.select.iter().enumerate() {
        let r = t.row0 + i;
        for &k in &pk.dofs {
            lvl.jac[(r, k)] = jac[(first + s, k)];
        }
        lvl.jdot[r] = t.bias[s];
    }
}

/// `Σ wᵢ pᵢ` (world) from `data.o_m_i`.
pub(super) fn points_position(data: &Data, points: &[(usize, Se3, f64)]) -> Vector3<f64> {
    points
        .iter()
        .map(|(body, placement, w)| *w * data.o_m_i[*body].compose(placement).trans)
        .sum()
}

/// A points task: `J = Σ wᵢ Jᵢ`, `J̇q̇ = Σ wᵢ J̇ᵢq̇`, `ẋ = Σ wᵢ ṗᵢ` from each point's
/// world-aligned linear rows.
fn points_task(data: &Data, t: &mut TaskState, cached: TaskPoints<'_>, lvl: &mut LevelState) {
    let Resolved::Points(points) = &t.space else {
        return;
    };
    t.bias.fill(0.0);
    t.xd.fill(0.0);
    for i in 0..t.select.len() {
        lvl.jac.row_mut(t.row0 + i).fill(0.0);
    }
    for (n, (_, _, w)) in points.iter().enumerate() {
        let pk = cached.get(n);
        let (scratch, bias, vel) = (&pk.jac, pk.bias, pk.vel);
        for i in 0..3 {
            t.bias[i] += w * bias.lin[i];
            t.xd[i] += w * vel.lin[i];
        }
        for (i, &s) in t.select.iter().enumerate() {
            let r = t.row0 + i;
            for &k in &pk.dofs {
                lvl.jac[(r, k)] += w * scratch[(3 + s, k)];
            }
        }
    }
    let x = points_position(data, points);
    for i in 0..3 {
        t.err[i] = t.target_pos[i] - x[i];
    }
    for (i, &s) in t.select.iter().enumerate() {
        lvl.jdot[t.row0 + i] = t.bias[s];
    }
}

/// A joint-space task, its selected rows on the DOFs `row_dofs`.
fn joint_task(
    model: &Model,
    t: &mut TaskState,
    q: &[f64],
    v: &[f64],
    row_dofs: &[usize],
    lvl: &mut LevelState,
) {
    let Resolved::Joints { joints } = &t.space else {
        return;
    };
    let (mut iq, mut iv) = (0, 0);
    for &j in joints {
        let jt = &model.joints[j];
        let (nq, nv) = (jt.nq(), jt.nv());
        // e = q̄ ⊖ q, in the joint's velocity space.
        jt.kind.difference(
            &q[jt.q_index..jt.q_index + nq],
            &t.target_q[iq..iq + nq],
            &mut t.err[iv..iv + nv],
        );
        for d in 0..nv {
            t.xd[iv + d] = v[jt.v_index + d];
            t.bias[iv + d] = 0.0;
        }
        iq += nq;
        iv += nv;
    }
    for (i, &dof) in row_dofs.iter().enumerate() {
        let r = t.row0 + i;
        // The rest of the row is zero from the build, and nothing else writes it.
        lvl.jac[(r, dof)] = 1.0;
        lvl.jdot[r] = 0.0;
    }
}

fn com_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    v: &[f64],
    hb: &Force,
    lvl: &mut LevelState,
) {
    let j = &data.com_jacobian;
    let m = if data.mass > 0.0 { data.mass } else { 1.0 };
    for i in 0..3 {
        t.err[i] = t.target_pos[i] - data.com[i];
        t.xd[i] = (0..model.nv).map(|k| j[(i, k)] * v[k]).sum();
        // c̈ at q̈ = 0: the rate of change of linear momentum over the mass.
        t.bias[i] = hb.lin[i] / m;
    }
    copy_rows(t, lvl, model.nv, |s, k| j[(s, k)]);
}

fn momentum_task(
    model: &Model,
    data: &Data,
    t: &mut TaskState,
    v: &[f64],
    hb: &Force,
    lvl: &mut LevelState,
) {
    let a = &data.centroidal_matrix;
    for i in 0..6 {
        t.err[i] = 0.0;
        t.xd[i] = (0..model.nv).map(|k| a[(i, k)] * v[k]).sum();
        t.bias[i] = hb.to_vector()[i];
    }
    copy_rows(t, lvl, model.nv, |s, k| a[(s, k)]);
}

/// The DOF of row `s` (full dimension) of a joint-space task.
pub(super) fn row_dof(model: &Model, t: &TaskState, s: usize) -> usize {
    let Resolved::Joints { joints } = &t.space else {
        return 0;
    };
    let mut off = 0;
    for &j in joints {
        let jt = &model.joints[j];
        if s < off + jt.nv() {
            return jt.v_index + (s - off);
        }
        off += jt.nv();
    }
    0
}
