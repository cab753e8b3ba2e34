//! The composite-rigid-body algorithm (RBDA Table 6.2) for the joint-space inertia matrix `H`,
//! and its sparse `Lᵀ D L` factorization (RBDA section 6.5), which solves `H x = y` in
//! O(n·depth) without fill-in and without forming `H⁻¹`.

use nalgebra::DMatrix;

use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::model::{Model, NO_DOF};
use crate::spatial::Force;

/// The joint-space inertia matrix `H(q)`, symmetric, with each DOF's armature on its diagonal
/// (`data.mass_matrix`). Also updates the body placements.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    let nb = model.nbodies();
    for i in 0..nb {
        data.composite[i] = model.inertias[i];
    }
    for i in (1..nb).rev() {
        let p = model.parents[i];
        let moved = data.composite[i].transformed(&data.li_m_i[i]);
        data.composite[p] = data.composite[p].add(&moved);
    }
    let h = &mut data.mass_matrix;
    for i in 1..nb {
        let ji = &model.joints[i];
        let (iv, nvi) = (ji.v_index, ji.nv());
        for k in 0..nvi {
            let mut f: Force = data.composite[i].mul_motion(&ji.kind.subspace_column(k));
            // Diagonal block.
            let mut col = [0.0; 6];
            ji.kind.project_force(&f, &mut col[..nvi]);
            for (r, c) in col.iter().enumerate().take(nvi) {
                h[(iv + r, iv + k)] = *c;
            }
            // Off-diagonal blocks against every ancestor joint.
            let mut b = i;
            while model.parents[b] > 0 {
                f = data.li_m_i[b].act_force(&f);
                b = model.parents[b];
                let jb = &model.joints[b];
                let (bv, nvb) = (jb.v_index, jb.nv());
                jb.kind.project_force(&f, &mut col[..nvb]);
                for (r, c) in col.iter().enumerate().take(nvb) {
                    h[(bv + r, iv + k)] = *c;
                    h[(iv + k, bv + r)] = *c;
                }
            }
        }
    }
    for k in 0..model.nv {
        h[(k, k)] += model.armature[k];
    }
    &data.mass_matrix
}

/// Factorizes `data.mass_matrix` as `H = Lᵀ D L` in `data.ltdl` (L unit lower triangular with
/// the sparsity of `H`, stored below the diagonal; D on the diagonal). Returns `false` when a
/// pivot is not positive (H not positive definite: a massless subtree without armature).
pub fn factorize_mass_matrix(model: &Model, data: &mut Data) -> bool {
    let l = &mut data.ltdl;
    l.copy_from(&data.mass_matrix);
    let lambda = &model.dof_parent;
    let mut ok = true;
    for k in (0..model.nv).rev() {
        let dk = l[(k, k)];
        if dk.is_nan() || dk <= 0.0 {
            ok = false;
        }
        let mut i = lambda[k];
        while i != NO_DOF {
            let a = l[(k, i)] / dk;
            let mut j = i;
            while j != NO_DOF {
                l[(i, j)] -= a * l[(k, j)];
                j = lambda[j];
            }
            l[(k, i)] = a;
            i = lambda[i];
        }
    }
    ok
}

/// Solves `H x = y` in place with the factorization of [`factorize_mass_matrix`].
pub fn solve_mass_matrix(model: &Model, data: &Data, x: &mut [f64]) {
    apply_l_inv_transpose(model, &data.ltdl, x);
    for (k, xk) in x.iter_mut().enumerate().take(model.nv) {
        *xk /= data.ltdl[(k, k)];
    }
    apply_l_inv(model, &data.ltdl, x);
}

/// `x ← L⁻ᵀ x`.
pub(crate) fn apply_l_inv_transpose(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    let lambda = &model.dof_parent;
    for i in (0..model.nv).rev() {
        let xi = x[i];
        if xi == 0.0 {
            continue;
        }
        let mut j = lambda[i];
        while j != NO_DOF {
            x[j] -= l[(i, j)] * xi;
            j = lambda[j];
        }
    }
}

/// `x ← L⁻¹ x`.
pub(crate) fn apply_l_inv(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    let lambda = &model.dof_parent;
    for i in 0..model.nv {
        let mut j = lambda[i];
        let mut s = x[i];
        while j != NO_DOF {
            s -= l[(i, j)] * x[j];
            j = lambda[j];
        }
        x[i] = s;
    }
}
