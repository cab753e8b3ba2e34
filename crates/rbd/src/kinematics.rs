//! Forward kinematics: placements, velocities and accelerations of every body and frame.

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Motion;

/// Placements of every body (`data.li_m_i`, `data.o_m_i`) for the configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let qi = &q[j.q_index..j.q_index + j.nq()];
        let li = j.local_transform(qi);
        data.li_m_i[i] = li;
        data.o_m_i[i] = data.o_m_i[model.parents[i]].compose(&li);
    }
}

/// Placements, body velocities `data.v` and body accelerations `data.a` (gravity excluded) for
/// `q, v, a` (RBDA eq. 5.7-5.8, body coordinates).
pub fn forward_kinematics_with(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let li = j.local_transform(&q[iq..iq + j.nq()]);
        let p = model.parents[i];
        data.li_m_i[i] = li;
        data.o_m_i[i] = data.o_m_i[p].compose(&li);
        let vj = j.kind.motion(&v[iv..iv + nv]);
        let vi = li.inv_act_motion(&data.v[p]) + vj;
        data.a[i] =
            li.inv_act_motion(&data.a[p]) + j.kind.motion(&a[iv..iv + nv]) + vi.cross_motion(&vj);
        data.v[i] = vi;
    }
}

/// Placements and body velocities `data.v` for `q, v`.
pub fn forward_kinematics_velocity(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    data.v[0] = Motion::zero();
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let li = j.local_transform(&q[iq..iq + j.nq()]);
        let p = model.parents[i];
        data.li_m_i[i] = li;
        data.o_m_i[i] = data.o_m_i[p].compose(&li);
        data.v[i] = li.inv_act_motion(&data.v[p]) + j.kind.motion(&v[iv..iv + nv]);
    }
}

/// World placements of every frame (`data.o_m_f`), from the body placements.
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_m_f[k] = data.o_m_i[f.body].compose(&f.placement);
    }
}
