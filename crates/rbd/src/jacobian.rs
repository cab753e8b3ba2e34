//! Jacobians of bodies, frames and points in a named reference frame, and their bias
//! accelerations `J̇ q̇`.
//!
//! All joint columns are computed once (`compute_joint_jacobians`, "WORLD": spatial motion in
//! world coordinates at the world origin); a frame's Jacobian is then read off in the reference
//! frame asked for.

use nalgebra::{Dim, Matrix, StorageMut, Vector3, U6};

use crate::data::Data;
use crate::joint::JointKind;
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// In which coordinates, and about which point, a Jacobian's 6-vectors are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ReferenceFrame {
    /// The frame's own axes and origin: body velocity `[ω; v]` in the frame.
    Local,
    /// World axes, about the world origin (spatial velocity in world coordinates).
    World,
    /// World axes, about the frame's origin: `[ω; ṗ]` with `ṗ` the velocity of the frame origin.
    /// The default that users mean.
    #[default]
    LocalWorldAligned,
}

/// Computes every joint's Jacobian columns in world coordinates (`data.joint_jacobian`) and the
/// body placements for `q`.
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    fill_joint_jacobians(model, data);
}

/// Fills `data.joint_jacobian` from the current body placements.
pub fn fill_joint_jacobians(model: &Model, data: &mut Data) {
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let x = &data.o_m_i[i];
        for k in 0..j.nv() {
            let col = world_subspace_column(&j.kind, k, x);
            data.joint_jacobian
                .set_column(j.v_index + k, &col.to_vector());
        }
    }
}

/// Column `k` of a joint's motion subspace in world axes about the world origin, for the body
/// at `x`: `x S`, without the products by the zero half of a revolute or prismatic column (the
/// same values, bit for bit, as `x.act_motion(&S)`). A column of `data.joint_jacobian`.
#[inline]
pub fn world_subspace_column(kind: &JointKind, k: usize, x: &Se3) -> Motion {
    match kind {
        JointKind::Revolute { axis } => {
            let ang = x.rot * axis;
            Motion::new(ang, x.trans.cross(&ang))
        }
        JointKind::Prismatic { axis } => Motion::new(Vector3::zeros(), x.rot * axis),
        _ => x.act_motion(&kind.subspace_column(k)),
    }
}

/// One column of `data.joint_jacobian` (a spatial motion in world coordinates at the world
/// origin) as the column of the Jacobian of the frame at `o_m_f` in `rf`.
pub fn express_column(m: Motion, o_m_f: &Se3, rf: ReferenceFrame) -> Motion {
    match rf {
        ReferenceFrame::World => m,
        ReferenceFrame::LocalWorldAligned => Motion::new(m.ang, m.lin + m.ang.cross(&o_m_f.trans)),
        ReferenceFrame::Local => o_m_f.inv_act_motion(&m),
    }
}

/// Writes the 6×nv Jacobian of the frame at `placement` on `body` into `out`, in `rf`, from
/// `data.joint_jacobian` and `data.o_m_i` (call `compute_joint_jacobians` first). Columns of
/// joints that do not move the body are zero.
pub fn body_point_jacobian<C: Dim, S: StorageMut<f64, U6, C>>(
    model: &Model,
    data: &Data,
    body: usize,
    placement: &Se3,
    rf: ReferenceFrame,
    out: &mut Matrix<f64, U6, C, S>,
) {
    out.fill(0.0);
    let o_m_f = data.o_m_i[body].compose(placement);
    let mut b = body;
    while b > 0 {
        let j = &model.joints[b];
        for k in j.v_index..j.v_index + j.nv() {
            let c = data.joint_jacobian.column(k);
            let col = express_column(Motion::from_vector(&c.into_owned()), &o_m_f, rf);
            for r in 0..6 {
                out[(r, k)] = col.get(r);
            }
        }
        b = model.parents[b];
    }
}

/// The Jacobian of frame `frame` (see [`body_point_jacobian`]).
pub fn frame_jacobian<C: Dim, S: StorageMut<f64, U6, C>>(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut Matrix<f64, U6, C, S>,
) {
    let f = &model.frames[frame];
    body_point_jacobian(model, data, f.body, &f.placement, rf, out);
}

/// The bias acceleration `J̇ q̇` of the frame at `placement` on `body`, in `rf`: its acceleration
/// when `q̈ = 0`. Needs `data.v` and `data.a` from `forward_kinematics_with(q, v, 0)` (gravity
/// excluded). For `Local` and `LocalWorldAligned` the linear part is the classical acceleration
/// of the frame origin; for `World` it is the spatial acceleration.
pub fn body_point_bias_acceleration(
    data: &Data,
    body: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Motion {
    let v = placement.inv_act_motion(&data.v[body]);
    let a = placement.inv_act_motion(&data.a[body]);
    match rf {
        ReferenceFrame::Local => Motion::new(a.ang, a.lin + v.ang.cross(&v.lin)),
        ReferenceFrame::LocalWorldAligned => {
            let r = data.o_m_i[body].rot * placement.rot;
            Motion::new(r * a.ang, r * (a.lin + v.ang.cross(&v.lin)))
        }
        ReferenceFrame::World => data.o_m_i[body].compose(placement).act_motion(&a),
    }
}

/// The velocity of the frame at `placement` on `body`, in `rf`, from `data.v`.
pub fn body_point_velocity(
    data: &Data,
    body: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Motion {
    let v = placement.inv_act_motion(&data.v[body]);
    match rf {
        ReferenceFrame::Local => v,
        ReferenceFrame::LocalWorldAligned => {
            let r = data.o_m_i[body].rot * placement.rot;
            Motion::new(r * v.ang, r * v.lin)
        }
        ReferenceFrame::World => data.o_m_i[body].compose(placement).act_motion(&v),
    }
}
