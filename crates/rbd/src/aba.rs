//! The articulated-body algorithm (RBDA Table 7.1): forward dynamics in O(n).

use nalgebra::{DVector, Matrix2, Matrix6, Vector3, Vector6};

use crate::data::Data;
use crate::error::SingularInertia;
use crate::jacobian::world_subspace_column;
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// Relative tolerance of the singularity test of `D = Sᵀ Iᴬ S` (plus armature): `D` is singular
/// when a pivot of it is at most this fraction of its scale (for a 1-DOF joint, the trace of the
/// articulated inertia's rotational block for a revolute joint, of its mass block for a prismatic
/// one; for a multi-DOF joint, the pivot's own diagonal entry), plus [`ABA_ABS_TOL`].
pub const ABA_REL_TOL: f64 = 1e-12;

/// Absolute tolerance of the singularity test of `D` [kg·m² or kg]: as the inertia round-off
/// of [`crate::INERTIA_ABS_TOL`].
pub const ABA_ABS_TOL: f64 = crate::model::INERTIA_ABS_TOL;

/// [`aba`], and an error naming the joint when an articulated inertia `D` is singular (a massless
/// leaf, a link without `<inertial>` on a joint without armature), where `q̈` is undefined.
pub fn aba_checked<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, SingularInertia> {
    aba(model, data, q, v, tau, fext);
    match data.aba_singular {
        Some(body) => Err(SingularInertia {
            joint: model.joints[body].name.clone(),
            body,
        }),
        None => Ok(&data.ddq),
    }
}

/// The joint accelerations `q̈ = H⁻¹ (τ − b + Σ Jᵢᵀ fᵢ)` (`data.ddq`), armature and viscosity
/// included. `fext[i]` acts on body `i`, in body `i`'s frame; `None` for no external force.
///
/// Where a joint's articulated inertia `D` is singular (see [`ABA_REL_TOL`]), `q̈` is undefined:
/// `data.aba_singular` names the joint and `ddq` is not finite there (and on the joints it hangs
/// from). [`aba_checked`] turns that into an error.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[Force]>,
) -> &'d DVector<f64> {
    let nb = model.nbodies();
    data.aba_singular = None;
    // World convention (as Pinocchio's `aba(..., WORLD)`): every spatial quantity in world axes
    // about the world origin, so that an articulated inertia is added to its parent's as it is,
    // with no 6×6 change of frame. `ov`: body velocities; `oa`: velocity-product accelerations,
    // then (pass 3) accelerations offset by gravity; `pa`: bias forces; `ia`: articulated
    // inertias; `aba_s`: the motion subspace columns.
    data.ov[0] = Motion::zero();
    // Pass 1: kinematics, the rigid-body inertias and bias forces to start the articulated ones
    // from.
    for i in 1..nb {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let li = j.local_transform(&q[iq..iq + j.nq()]);
        let p = model.parents[i];
        data.li_m_i[i] = li;
        let x = data.o_m_i[p].compose(&li);
        data.o_m_i[i] = x;
        let mut vj = Motion::zero();
        for k in 0..nv {
            let col = world_subspace_column(&j.kind, k, &x);
            data.aba_s.set_column(iv + k, &col.to_vector());
            vj += col * v[iv + k];
        }
        let vp = data.ov[p];
        let vi = vp + vj;
        data.ov[i] = vi;
        // d/dt (S q̇) of a subspace fixed in the body: vᵢ × S q̇ = v_parent × vᵢ.
        data.oa[i] = vp.cross_motion(&vi);
        let inertia = model.inertias[i].transformed(&x);
        data.ia[i] = inertia.to_matrix();
        let mut pa = vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(f) = fext {
            pa -= x.act_force(&f[i]);
        }
        data.pa[i] = pa;
    }
    // Pass 2: articulated inertias, leaves to root.
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let pa_f = data.pa[i];
        for k in 0..nv {
            let s = data.aba_s.fixed_columns::<1>(iv + k).into_owned();
            let u = data.ia[i] * s;
            data.u.set_column(iv + k, &u);
            data.uu[iv + k] = tau[iv + k]
                - model.damping[iv + k] * v[iv + k]
                - Motion::from_vector(&s).dot(&pa_f);
        }
        let ia = &data.ia[i];
        let singular = if nv == 1 {
            // The common case, kept cheap: one dot product and a trace. The scale is that of
            // the joint's own frame: the traces of I^A's blocks about the joint's origin.
            let s = j.kind.subspace_column(0);
            let dd = data.aba_s.column(iv).dot(&data.u.column(iv)) + model.armature[iv];
            let (tr_ang, tr_lin) = block_traces_about(ia, &data.o_m_i[i].trans);
            let scale =
                s.ang.norm_squared() * tr_ang + s.lin.norm_squared() * tr_lin + model.armature[iv];
            data.dinv[i][(0, 0)] = 1.0 / dd;
            // NaN (from non-finite inputs or an upstream singularity) counts as singular.
            dd.is_nan() || dd <= ABA_REL_TOL * scale + ABA_ABS_TOL
        } else {
            let mut d = Matrix6::<f64>::zeros();
            for r in 0..nv {
                for c in 0..nv {
                    d[(r, c)] = data.aba_s.column(iv + r).dot(&data.u.column(iv + c));
                }
                d[(r, r)] += model.armature[iv + r];
            }
            let (dinv, ok) = invert_spd(&d, nv);
            data.dinv[i] = dinv;
            !ok
        };
        if singular && data.aba_singular.is_none() {
            data.aba_singular = Some(i);
        }
        let p = model.parents[i];
        if p == 0 {
            continue;
        }
        // Ia = IA − U D⁻¹ Uᵀ and pa = pA + Ia c + U D⁻¹ u, with W = U D⁻¹ column by column.
        let dinv = &data.dinv[i];
        let mut ia_art = data.ia[i];
        let mut uw = Vector6::zeros();
        for c in 0..nv {
            let mut w = Vector6::zeros();
            for r in 0..nv {
                w += data.u.column(iv + r) * dinv[(r, c)];
            }
            ia_art -= w * data.u.column(iv + c).transpose();
            uw += w * data.uu[iv + c];
        }
        let pa_art = pa_f.to_vector() + ia_art * data.oa[i].to_vector() + uw;
        data.ia[p] += ia_art;
        data.pa[p] += Force::from_vector(&pa_art);
    }
    // Pass 3: accelerations, root to leaves.
    data.oa[0] = Motion::new(Default::default(), -model.gravity);
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let p = model.parents[i];
        let a_prime = (data.oa[p] + data.oa[i]).to_vector();
        let dinv = &data.dinv[i];
        let mut rhs = [0.0; 6];
        for (k, r) in rhs.iter_mut().enumerate().take(nv) {
            *r = data.uu[iv + k] - data.u.column(iv + k).dot(&a_prime);
        }
        let mut ai = a_prime;
        for r in 0..nv {
            let mut x = 0.0;
            for (c, rc) in rhs.iter().enumerate().take(nv) {
                x += dinv[(r, c)] * rc;
            }
            data.ddq[iv + r] = x;
            ai += data.aba_s.column(iv + r) * x;
        }
        data.oa[i] = Motion::from_vector(&ai);
    }
    &data.ddq
}

/// The traces of the angular and linear diagonal blocks of the symmetric 6×6 operator `m`
/// (world axes, about the world origin) once moved to the point `p`: with `m = [A B; Bᵀ C]`,
/// `tr A_p = tr A − 2 tr([p]× Bᵀ) − pᵀ C p + |p|² tr C` and `tr C_p = tr C`. Both are
/// invariant under rotation, so they are those of the joint's own frame at origin `p`.
#[inline]
fn block_traces_about(m: &Matrix6<f64>, p: &Vector3<f64>) -> (f64, f64) {
    let tr_a = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
    let tr_c = m[(3, 3)] + m[(4, 4)] + m[(5, 5)];
    // B = m[0..3, 3..6]: B[r][c] = m[(r, 3 + c)].
    let b = |r: usize, c: usize| m[(r, 3 + c)];
    let tb = p.x * (b(2, 1) - b(1, 2)) + p.y * (b(0, 2) - b(2, 0)) + p.z * (b(1, 0) - b(0, 1));
    let c = m.fixed_view::<3, 3>(3, 3);
    let pcp = p.dot(&(c * p));
    (tr_a - 2.0 * tb - pcp + p.norm_squared() * tr_c, tr_c)
}

/// Inverse of the top-left `n × n` block of the symmetric positive semidefinite `d` (n ∈ {2, 6},
/// or any n ≤ 6), the rest zero, and whether it is regular: every Cholesky pivot above
/// [`ABA_REL_TOL`] of its own diagonal entry plus [`ABA_ABS_TOL`] (a scale-free test, so the
/// angular and linear rows of a free joint need no common unit). A singular block's inverse is
/// whatever the factorization gives, NaN where it fails.
fn invert_spd(d: &Matrix6<f64>, n: usize) -> (Matrix6<f64>, bool) {
    let mut out = Matrix6::zeros();
    let pivots_ok = |l_diag: &mut dyn Iterator<Item = f64>| {
        l_diag
            .zip(0..n)
            .all(|(l, k)| l * l > ABA_REL_TOL * d[(k, k)] + ABA_ABS_TOL)
    };
    match n {
        2 => {
            let m = Matrix2::new(d[(0, 0)], d[(0, 1)], d[(1, 0)], d[(1, 1)]);
            match m.cholesky() {
                Some(ch) => {
                    let ok = pivots_ok(&mut ch.l_dirty().diagonal().iter().copied());
                    out.fixed_view_mut::<2, 2>(0, 0).copy_from(&ch.inverse());
                    (out, ok)
                }
                None => {
                    out.fixed_view_mut::<2, 2>(0, 0)
                        .copy_from(&Matrix2::from_element(f64::NAN));
                    (out, false)
                }
            }
        }
        6 => match d.cholesky() {
            Some(ch) => {
                let ok = pivots_ok(&mut ch.l_dirty().diagonal().iter().copied());
                (ch.inverse(), ok)
            }
            None => (Matrix6::from_element(f64::NAN), false),
        },
        _ => {
            // No joint kind has 3 to 5 DOF today; kept general (this path allocates).
            let block = d.view((0, 0), (n, n)).clone_owned();
            match block.cholesky() {
                Some(ch) => {
                    let ok = pivots_ok(&mut ch.l_dirty().diagonal().iter().copied());
                    out.view_mut((0, 0), (n, n)).copy_from(&ch.inverse());
                    (out, ok)
                }
                None => {
                    out.view_mut((0, 0), (n, n))
                        .copy_from(&nalgebra::DMatrix::from_element(n, n, f64::NAN));
                    (out, false)
                }
            }
        }
    }
}
