//! The nonlinear effects `b(q, q̇)` and the generalized gravity `g(q)` of a cycle from what its
//! kinematics already holds.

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
    backward_pass(model, &mut data.f, &data.li_m_i, data.nle.as_mut_slice());
    let nle = data.nle.as_mut_slice();
    for k in 0..model.nv {
        nle[k] += model.damping[k] * v[k];
    }
}

/// The generalized gravity `g(q)` into `data.g`, from the placements the cycle's kinematics
/// left: each body's weight, seen from the body as the world accelerating upward at `−g`, is
/// `Iᵢ (0, Rᵢᵀ (−g))`, and the backward pass projects and accumulates it. What
/// [`gid_rbd::gravity`] computes to round-off, without its forward pass (no joint transforms,
/// no velocities); `data.f` is left holding the weights' accumulated forces.
pub(super) fn gravity_from_placements(model: &Model, data: &mut Data) {
    let up = -model.gravity;
    for i in 1..model.nbodies() {
        let ai = Motion::new(Vector3::zeros(), data.o_m_i[i].rot.tr_mul(&up));
        data.f[i] = model.inertias[i].mul_motion(&ai);
    }
    backward_pass(model, &mut data.f, &data.li_m_i, data.g.as_mut_slice());
}

/// RNEA's backward pass: each body's force `f[i]` (body frame) projected on its joint's DOFs
/// into `out`, then added to its parent's through the joint placement `li_m_i[i]`, leaves to
/// root (`f[0]`, the world's, is cleared first and left holding what reaches the world).
fn backward_pass(model: &Model, f: &mut [Force], li_m_i: &[gid_rbd::Se3], out: &mut [f64]) {
    f[0] = Force::zero();
    for i in (1..model.nbodies()).rev() {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let fi = f[i];
        j.kind.project_force(&fi, &mut out[iv..iv + nv]);
        let p = model.parents[i];
        f[p] += li_m_i[i].act_force(&fi);
    }
}

#[cfg(test)]
mod tests {
    use super::gravity_from_placements;
    use gid_rbd::{
        forward_kinematics, gravity, random_configuration, BaseKind, Data, Model, Rng, UrdfOptions,
    };

    #[test]
    fn gravity_from_placements_is_rneas_gravity_on_a_free_base() {
        // A free base puts the weight of every body on the base's six DOFs, and rotations of
        // all three axes into the placements: g(q) by RNEA's forward pass (gravity as an
        // upward world acceleration) against the weights seen from each body directly.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/humanoid38.urdf");
        let opts = UrdfOptions {
            base: BaseKind::Free,
            locked_joints: vec![],
        };
        let model = Model::from_urdf_file(path, &opts).unwrap();
        let (mut a, mut b) = (Data::new(&model), Data::new(&model));
        let mut rng = Rng::new(5);
        for _ in 0..10 {
            let q = random_configuration(&model, &mut rng);
            let g = gravity(&model, &mut a, &q).clone();
            forward_kinematics(&model, &mut b, &q);
            gravity_from_placements(&model, &mut b);
            // The base's force is the whole weight (about 1e3 N, moments 1e2 N m): the two
            // recursions round differently at 1e-13 of that.
            let (scale, err) = (g.amax(), (&b.g - &g).amax());
            assert!(scale > 100.0, "{scale}");
            assert!(err < 1e-12 * scale, "{err}");
        }
    }
}
