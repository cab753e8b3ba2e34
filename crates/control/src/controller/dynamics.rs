//! The nonlinear effects `b(q, q̇)` of a cycle from what its kinematics already holds.

use gid_rbd::{Data, Force, Model, Motion};
use nalgebra::Vector3;

/// `b(q, q̇)` (Coriolis, centrifugal, gravity and the model's viscosity) into `data.nle`, from
/// the body velocities `data.v` and the velocity-product accelerations `data.a` that the
/// cycle's kinematics left (`forward_kinematics_with(q, q̇, 0)`: gravity excluded), so that
/// only the Newton-Euler forces and the backward pass remain.
///
/// The RNEA forward pass with `q̈ = 0` computes the same velocities and, with the world
/// accelerating upward at `−g`, accelerations that differ from `data.a` by `−g` seen from each
/// body: `(0, Rᵢᵀ (−g))` for the body's orientation `Rᵢ` (a pure linear acceleration has no
/// moment arm). Adding that instead of propagating gravity down the tree gives the same `b` to
/// round-off (not bit for bit).
pub(super) fn nonlinear_effects_from_motion(model: &Model, data: &mut Data, v: &[f64]) {
    let up = -model.gravity;
    for i in 1..model.nbodies() {
        let vi = data.v[i];
        let ai = data.a[i] + Motion::new(Vector3::zeros(), data.o_m_i[i].rot.tr_mul(&up));
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
    }
    data.f[0] = Force::zero();
    let nle = data.nle.as_mut_slice();
    for i in (1..model.nbodies()).rev() {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let fi = data.f[i];
        j.kind.project_force(&fi, &mut nle[iv..iv + nv]);
        let p = model.parents[i];
        let fp = data.li_m_i[i].act_force(&fi);
        data.f[p] += fp;
    }
    for k in 0..model.nv {
        nle[k] += model.damping[k] * v[k];
    }
}
