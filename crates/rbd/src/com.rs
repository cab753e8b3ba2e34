//! Centre of mass, its Jacobian, the centroidal momentum matrix and its bias, and energies.

use nalgebra::{Matrix3xX, Matrix6xX, Vector3};

use crate::data::Data;
use crate::jacobian::compute_joint_jacobians;
use crate::kinematics::{forward_kinematics, forward_kinematics_velocity};
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// The centre of mass of the moving bodies in the world (`data.com`; links fixed to the world
/// are left out, as in Pinocchio), with every subtree's mass and centre of mass (`data.subtree_mass`, `subtree_com`).
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Vector3<f64> {
    forward_kinematics(model, data, q);
    subtree_coms(model, data);
    data.com
}

fn subtree_coms(model: &Model, data: &mut Data) {
    let nb = model.nbodies();
    // Links fixed to the world (body 0) do not move and are left out, as in Pinocchio.
    data.subtree_mass[0] = 0.0;
    data.subtree_com[0] = Vector3::zeros();
    for i in 1..nb {
        let inertia = &model.inertias[i];
        data.subtree_mass[i] = inertia.mass;
        data.subtree_com[i] = data.o_m_i[i].act_point(&inertia.com) * inertia.mass;
    }
    for i in (1..nb).rev() {
        let p = model.parents[i];
        data.subtree_mass[p] += data.subtree_mass[i];
        let c = data.subtree_com[i];
        data.subtree_com[p] += c;
    }
    for i in 0..nb {
        let m = data.subtree_mass[i];
        data.subtree_com[i] = if m > 0.0 {
            data.subtree_com[i] / m
        } else {
            data.o_m_i[i].trans
        };
    }
    data.mass = data.subtree_mass[0];
    data.com = data.subtree_com[0];
}

/// The Jacobian of the centre of mass, 3×nv, world coordinates (`data.com_jacobian`), with
/// `data.com` and the joint Jacobians updated for `q`.
pub fn jacobian_center_of_mass<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> &'d Matrix3xX<f64> {
    compute_joint_jacobians(model, data, q);
    jacobian_center_of_mass_from_kinematics(model, data)
}

/// [`jacobian_center_of_mass`] from the placements `data.o_m_i` and joint Jacobians
/// `data.joint_jacobian` a kinematics pass has already left (after
/// [`compute_joint_jacobians`] or an equivalent pass for the same `q`), without computing them
/// again; updates `data.com` and the subtree centres of mass too.
pub fn jacobian_center_of_mass_from_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
) -> &'d Matrix3xX<f64> {
    subtree_coms(model, data);
    let total = data.mass;
    for i in 1..model.nbodies() {
        let j = &model.joints[i];
        let w = if total > 0.0 {
            data.subtree_mass[i] / total
        } else {
            0.0
        };
        let c = data.subtree_com[i];
        for k in j.v_index..j.v_index + j.nv() {
            let col = data.joint_jacobian.column(k);
            let ang = Vector3::new(col[0], col[1], col[2]);
            let lin = Vector3::new(col[3], col[4], col[5]);
            data.com_jacobian
                .set_column(k, &((lin + ang.cross(&c)) * w));
        }
    }
    &data.com_jacobian
}

/// The rate of change of the total linear momentum when `q̈ = 0`, gravity excluded, world axes:
/// the linear part of [`centroidal_momentum_bias`], `Σ_i R_i (I_i a_i + v_i ×* I_i v_i)`, from
/// the body velocities `data.v`, velocity-product accelerations `data.a` (body coordinates)
/// and placements `data.o_m_i` that `forward_kinematics_with(q, q̇, 0)` (or an equivalent pass)
/// left: one sum over the bodies instead of a Newton-Euler sweep.
pub fn linear_momentum_bias_from_kinematics(model: &Model, data: &Data) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    for i in 1..model.nbodies() {
        let inertia = &model.inertias[i];
        let (v, a) = (&data.v[i], &data.a[i]);
        let f = inertia.mul_motion(a) + v.cross_force(&inertia.mul_motion(v));
        sum += data.o_m_i[i].rot * f.lin;
    }
    sum
}

/// The centroidal momentum matrix `A_G` (6×nv, `[angular; linear]`, about the centre of mass,
/// world axes) so that `h_G = A_G q̇` (`data.centroidal_matrix`).
pub fn centroidal_momentum_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> &'d Matrix6xX<f64> {
    compute_joint_jacobians(model, data, q);
    subtree_coms(model, data);
    let nb = model.nbodies();
    for i in 0..nb {
        data.composite[i] = model.inertias[i].transformed(&data.o_m_i[i]);
    }
    for i in (1..nb).rev() {
        let p = model.parents[i];
        let c = data.composite[i];
        data.composite[p] = data.composite[p].add(&c);
    }
    let g = data.com;
    for i in 1..nb {
        let j = &model.joints[i];
        for k in j.v_index..j.v_index + j.nv() {
            let m = Motion::from_vector(&data.joint_jacobian.column(k).into_owned());
            let h = data.composite[i].mul_motion(&m);
            let hg = Force::new(h.ang - g.cross(&h.lin), h.lin);
            data.centroidal_matrix.set_column(k, &hg.to_vector());
        }
    }
    &data.centroidal_matrix
}

/// The centroidal momentum `h_G = A_G q̇`, about the centre of mass, world axes.
pub fn centroidal_momentum(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Force {
    forward_kinematics_velocity(model, data, q, v);
    subtree_coms(model, data);
    let mut h = Force::zero();
    for i in 1..model.nbodies() {
        let hi = model.inertias[i].mul_motion(&data.v[i]);
        h += data.o_m_i[i].act_force(&hi);
    }
    Force::new(h.ang - data.com.cross(&h.lin), h.lin)
}

/// The centroidal momentum bias `Ȧ_G q̇`: the rate of change of `h_G` when `q̈ = 0`, gravity
/// excluded, about the centre of mass, world axes. Uses `data.com`, so call
/// [`center_of_mass`] or [`centroidal_momentum_matrix`] for the same `q` first.
pub fn centroidal_momentum_bias(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Force {
    crate::rnea::velocity_forces(model, data, q, v);
    // ṅ_G = ṅ_O − G × L̇ since Ġ × L = 0 (L = M Ġ).
    let f = data.f[0];
    Force::new(f.ang - data.com.cross(&f.lin), f.lin)
}

/// Kinetic energy `½ q̇ᵀ H q̇` of the rigid bodies (armature excluded), from `data.v` (run
/// `forward_kinematics_with` first).
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    (1..model.nbodies())
        .map(|i| model.inertias[i].kinetic_energy(&data.v[i]))
        .sum()
}

/// Potential energy in gravity, from `data.o_m_i` (run a kinematics pass first).
pub fn potential_energy(model: &Model, data: &Data) -> f64 {
    (1..model.nbodies())
        .map(|i| {
            let inertia = &model.inertias[i];
            -inertia.mass * model.gravity.dot(&data.o_m_i[i].act_point(&inertia.com))
        })
        .sum()
}
