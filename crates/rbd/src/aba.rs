//! The articulated-body algorithm (RBDA Table 7.1): forward dynamics in O(n).

use nalgebra::{DVector, Matrix2, Matrix6, Vector6};

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// The joint accelerations `q̈ = H⁻¹ (τ − b + Σ Jᵢᵀ fᵢ)` (`data.ddq`), armature and viscosity
/// included. `fext[i]` acts on body `i`, in body `i`'s frame; `None` for no external force.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force]>,
) -> &'d DVector<f64> {
    let nb = model.nbodies();
    data.v[0] = Motion::zero();
    // Pass 1: kinematics, the velocity-product accelerations c_i (kept in data.a), and the
    // rigid-body inertias and bias forces to start the articulated ones from.
    for i in 1..nb {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let li = j.placement.compose(&j.kind.transform(&q[iq..iq + j.nq()]));
        let p = model.parents[i];
        data.li_m_i[i] = li;
        data.o_m_i[i] = data.o_m_i[p].compose(&li);
        let vj = j.kind.motion(&v[iv..iv + nv]);
        let vi = li.inv_act_motion(&data.v[p]) + vj;
        data.v[i] = vi;
        data.a[i] = vi.cross_motion(&vj);
        let inertia = &model.inertias[i];
        data.ia[i] = inertia.to_matrix();
        let mut pa = vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(f) = fext {
            pa -= f[i];
        }
        data.pa[i] = pa;
    }
    // Pass 2: articulated inertias, leaves to root.
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let ia = data.ia[i];
        let pa = data.pa[i].to_vector();
        let mut d = Matrix6::<f64>::zeros();
        for k in 0..nv {
            let s = j.kind.subspace_column(k).to_vector();
            let u = ia * s;
            data.u.set_column(iv + k, &u);
            data.uu[iv + k] = tau[iv + k] - model.damping[iv + k] * v[iv + k] - s.dot(&pa);
        }
        for r in 0..nv {
            for c in 0..nv {
                d[(r, c)] = j
                    .kind
                    .subspace_column(r)
                    .to_vector()
                    .dot(&data.u.column(iv + c));
            }
            d[(r, r)] += model.armature[iv + r];
        }
        let dinv = invert_small(&d, nv);
        data.dinv[i] = dinv;
        let p = model.parents[i];
        if p == 0 {
            continue;
        }
        // Ia = IA − U D⁻¹ Uᵀ and pa = pA + Ia c + U D⁻¹ u, with W = U D⁻¹ column by column.
        let mut ia_art = ia;
        let mut uw = Vector6::zeros();
        for c in 0..nv {
            let mut w = Vector6::zeros();
            for r in 0..nv {
                w += data.u.column(iv + r) * dinv[(r, c)];
            }
            ia_art -= w * data.u.column(iv + c).transpose();
            uw += w * data.uu[iv + c];
        }
        let pa_art = pa + ia_art * data.a[i].to_vector() + uw;
        let li = data.li_m_i[i];
        let moved = li.act_matrix6(&ia_art);
        data.ia[p] += moved;
        data.pa[p] += li.act_force(&Force::from_vector(&pa_art));
    }
    // Pass 3: accelerations, root to leaves.
    data.a[0] = Motion::new(Default::default(), -model.gravity);
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let p = model.parents[i];
        let a_prime = (data.li_m_i[i].inv_act_motion(&data.a[p]) + data.a[i]).to_vector();
        let dinv = data.dinv[i];
        let mut rhs = [0.0; 6];
        for (k, r) in rhs.iter_mut().enumerate().take(nv) {
            *r = data.uu[iv + k] - data.u.column(iv + k).dot(&a_prime);
        }
        let mut ai = Motion::from_vector(&a_prime);
        for r in 0..nv {
            let mut x = 0.0;
            for (c, rc) in rhs.iter().enumerate().take(nv) {
                x += dinv[(r, c)] * rc;
            }
            data.ddq[iv + r] = x;
        }
        ai += j.kind.motion(&data.ddq.as_slice()[iv..iv + nv]);
        data.a[i] = ai;
    }
    &data.ddq
}

/// Inverse of the top-left `n × n` block of `d` (n ∈ {1, 2, 6}, or any n ≤ 6), the rest zero.
fn invert_small(d: &Matrix6<f64>, n: usize) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    match n {
        1 => out[(0, 0)] = 1.0 / d[(0, 0)],
        2 => {
            let m = Matrix2::new(d[(0, 0)], d[(0, 1)], d[(1, 0)], d[(1, 1)]);
            let inv = m
                .try_inverse()
                .unwrap_or_else(|| Matrix2::from_element(f64::NAN));
            out.fixed_view_mut::<2, 2>(0, 0).copy_from(&inv);
        }
        6 => {
            out = d
                .try_inverse()
                .unwrap_or_else(|| Matrix6::from_element(f64::NAN))
        }
        _ => {
            let block = d.view((0, 0), (n, n)).clone_owned();
            let inv = block
                .try_inverse()
                .unwrap_or_else(|| nalgebra::DMatrix::from_element(n, n, f64::NAN));
            out.view_mut((0, 0), (n, n)).copy_from(&inv);
        }
    }
    out
}
