//! The recursive Newton-Euler algorithm (RBDA Table 5.1), with external forces, and the
//! generalized gravity and nonlinear effects derived from it.

use nalgebra::DVector;

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// What the RNEA pass writes its joint forces into.
#[derive(Clone, Copy)]
enum Out {
    Tau,
    Gravity,
    Nle,
}

/// The joint forces `τ = H(q) a + b(q, v) − Σ Jᵢᵀ fᵢ` that produce `a` (`data.tau`). Armature and
/// viscosity of the model (eq. 11) are included: `τ += I_a a + ν_a v`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> &'d DVector<f64> {
    pass(model, data, Some(q), Some(v), Some(a), None, true, Out::Tau);
    &data.tau
}

/// [`rnea`] with the external force `fext[i]` acting on body `i`, given in body `i`'s frame
/// (`fext[0]`, on the world, is ignored). `fext.len()` must be `model.nbodies()`.
pub fn rnea_with_forces<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: &[Force],
) -> &'d DVector<f64> {
    pass(
        model,
        data,
        Some(q),
        Some(v),
        Some(a),
        Some(fext),
        true,
        Out::Tau,
    );
    &data.tau
}

/// The generalized gravity `g(q)` (`data.g`).
pub fn gravity<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DVector<f64> {
    pass(model, data, Some(q), None, None, None, true, Out::Gravity);
    &data.g
}

/// The nonlinear effects `b(q, v)`: Coriolis, centrifugal, gravity and viscosity (`data.nle`).
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
) -> &'d DVector<f64> {
    pass(model, data, Some(q), Some(v), None, None, true, Out::Nle);
    &data.nle
}

/// [`nonlinear_effects`] without its kinematics: the joint placements `data.li_m_i` (and
/// `data.o_m_i`) must already be those of the configuration (e.g. from `forward_kinematics_with`
/// earlier in the same cycle). Same result, bit for bit, as [`nonlinear_effects`] there.
pub fn nonlinear_effects_from_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
    v: &[f64],
) -> &'d DVector<f64> {
    pass(model, data, None, Some(v), None, None, true, Out::Nle);
    &data.nle
}

/// RNEA without gravity and with `a = 0`: leaves in `data.f[0]` the total rate of change of
/// momentum about the world origin, world coordinates (used by the centroidal bias).
pub(crate) fn velocity_forces(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    pass(model, data, Some(q), Some(v), None, None, false, Out::Nle);
}

#[allow(clippy::too_many_arguments)]
fn pass(
    model: &Model,
    data: &mut Data,
    q: Option<&[f64]>,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    fext: Option<&[Force]>,
    with_gravity: bool,
    out: Out,
) {
    let nb = model.nbodies();
    data.v[0] = Motion::zero();
    // Gravity enters as an upward acceleration of the world (RBDA section 5.3).
    data.a[0] = if with_gravity {
        Motion::new(Default::default(), -model.gravity)
    } else {
        Motion::zero()
    };
    for i in 1..nb {
        let j = &model.joints[i];
        let (iq, iv, nv) = (j.q_index, j.v_index, j.nv());
        let p = model.parents[i];
        let li = match q {
            Some(q) => {
                let li = j.local_transform(&q[iq..iq + j.nq()]);
                data.li_m_i[i] = li;
                data.o_m_i[i] = data.o_m_i[p].compose(&li);
                li
            }
            // The placements are current (computed from the same q earlier).
            None => data.li_m_i[i],
        };
        let mut ai = li.inv_act_motion(&data.a[p]);
        let vi = match v {
            Some(v) => {
                let vj = j.kind.motion(&v[iv..iv + nv]);
                let vi = li.inv_act_motion(&data.v[p]) + vj;
                ai += vi.cross_motion(&vj);
                vi
            }
            None => Motion::zero(),
        };
        if let Some(a) = a {
            ai += j.kind.motion(&a[iv..iv + nv]);
        }
        let inertia = &model.inertias[i];
        let mut fi = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(fext) = fext {
            fi -= fext[i];
        }
        data.v[i] = vi;
        data.a[i] = ai;
        data.f[i] = fi;
    }
    data.f[0] = Force::zero();
    let tau = match out {
        Out::Tau => &mut data.tau,
        Out::Gravity => &mut data.g,
        Out::Nle => &mut data.nle,
    };
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nv) = (j.v_index, j.nv());
        let fi = data.f[i];
        j.kind
            .project_force(&fi, &mut tau.as_mut_slice()[iv..iv + nv]);
        let p = model.parents[i];
        let fp = data.li_m_i[i].act_force(&fi);
        data.f[p] += fp;
    }
    if let Some(a) = a {
        for k in 0..model.nv {
            tau[k] += model.armature[k] * a[k];
        }
    }
    if let Some(v) = v {
        for k in 0..model.nv {
            tau[k] += model.damping[k] * v[k];
        }
    }
}
