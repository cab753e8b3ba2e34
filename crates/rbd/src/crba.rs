//! The composite-rigid-body algorithm (RBDA Table 6.2) for the joint-space inertia matrix `H`,
//! and its sparse `Lᵀ D L` factorization (RBDA section 6.5), which solves `H x = y` in
//! O(n·depth) without fill-in and without forming `H⁻¹`.

use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};

use crate::data::Data;
use crate::jacobian::fill_joint_jacobians;
use crate::kinematics::forward_kinematics;
use crate::model::{Model, NO_DOF};
use crate::spatial::{mul_transpose_symmetric, Inertia, Se3};

/// A rigid-body inertia about the world origin in world axes: mass, first moment `h = m c` and
/// rotational inertia about the origin. Composites of these add entry by entry.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorldInertia {
    m: f64,
    h: Vector3<f64>,
    i_o: Matrix3<f64>,
}

impl WorldInertia {
    pub(crate) fn zero() -> Self {
        WorldInertia {
            m: 0.0,
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }
    fn of(inertia: &Inertia, x: &Se3) -> Self {
        let c = x.act_point(&inertia.com);
        let rot = mul_transpose_symmetric(&(x.rot * inertia.rot), &x.rot);
        let m = inertia.mass;
        let i_o = rot + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        WorldInertia { m, h: c * m, i_o }
    }
    fn add(&mut self, o: &WorldInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i_o += o.i_o;
    }
    /// The momentum `I s` of a motion `s` (world axes, about the origin).
    fn mul(&self, s: &Vector6<f64>) -> Vector6<f64> {
        let w = Vector3::new(s[0], s[1], s[2]);
        let v = Vector3::new(s[3], s[4], s[5]);
        let n = self.i_o * w + self.h.cross(&v);
        let f = v * self.m - self.h.cross(&w);
        Vector6::new(n.x, n.y, n.z, f.x, f.y, f.z)
    }
}

/// The joint-space inertia matrix `H(q)`, symmetric, with each DOF's armature on its diagonal
/// (`data.mass_matrix`). Also updates the body placements and the joint Jacobian columns
/// (`data.joint_jacobian`).
///
/// Works in world axes: with the composite inertia `Iᶜᵢ` of each subtree and the world motion
/// subspace columns `Sⱼ` (the joint Jacobian), `H[j, i] = Sⱼᵀ Iᶜᵢ Sᵢ` for every ancestor `j` of
/// `i`, so each entry costs one 6-vector dot product instead of a chain of transforms.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    fill_joint_jacobians(model, data);
    crba_from_kinematics(model, data)
}

/// [`crba`] without its kinematics: the body placements `data.o_m_i` and the joint Jacobian
/// columns `data.joint_jacobian` must already be those of the configuration (e.g. from
/// `forward_kinematics_with` and `fill_joint_jacobians` earlier in the same cycle). Same
/// result, bit for bit, as [`crba`] at that configuration.
pub fn crba_from_kinematics<'d>(model: &Model, data: &'d mut Data) -> &'d DMatrix<f64> {
    let nb = model.nbodies();
    // Composite inertias in world axes, leaves to root.
    for i in 1..nb {
        data.world_composite[i] = WorldInertia::of(&model.inertias[i], &data.o_m_i[i]);
    }
    for i in (2..nb).rev() {
        let p = model.parents[i];
        if p > 0 {
            let c = data.world_composite[i];
            data.world_composite[p].add(&c);
        }
    }
    let n = model.nv;
    let h = data.mass_matrix.as_mut_slice();
    let jac = data.joint_jacobian.as_slice();
    let lambda = &model.dof_parent;
    let dot = |row: usize, f: &Vector6<f64>| -> f64 {
        let c = &jac[6 * row..6 * row + 6];
        c[0] * f[0] + c[1] * f[1] + c[2] * f[2] + c[3] * f[3] + c[4] * f[4] + c[5] * f[5]
    };
    for i in 1..nb {
        let yc = data.world_composite[i];
        let ji = &model.joints[i];
        for col in ji.v_index..ji.v_index + ji.nv() {
            let s = Vector6::from_column_slice(&jac[6 * col..6 * col + 6]);
            let f = yc.mul(&s);
            // This joint's own DOFs up to `col`, then every ancestor's: the DOF parent chain.
            let mut row = col;
            loop {
                let x = dot(row, &f);
                h[row + col * n] = x;
                h[col + row * n] = x;
                row = lambda[row];
                if row == NO_DOF {
                    break;
                }
            }
        }
    }
    let h = &mut data.mass_matrix;
    for k in 0..model.nv {
        h[(k, k)] += model.armature[k];
    }
    &data.mass_matrix
}

/// Factorizes `data.mass_matrix` as `H = Lᵀ D L` in `data.ltdl` (L unit lower triangular with
/// the sparsity of `H`, stored below the diagonal; D on the diagonal). Returns `false` when a
/// pivot is not positive (H not positive definite: a massless subtree without armature).
pub fn factorize_mass_matrix(model: &Model, data: &mut Data) -> bool {
    data.ltdl.copy_from(&data.mass_matrix);
    let n = model.nv;
    let lambda = &model.dof_parent;
    // Column-major storage: entry (r, c) at r + c n.
    let l = data.ltdl.as_mut_slice();
    let mut ok = true;
    for k in (0..n).rev() {
        let dk = l[k + k * n];
        if dk.is_nan() || dk <= 0.0 {
            ok = false;
        }
        let mut i = lambda[k];
        while i != NO_DOF {
            let a = l[k + i * n] / dk;
            let mut j = i;
            while j != NO_DOF {
                l[i + j * n] -= a * l[k + j * n];
                j = lambda[j];
            }
            l[k + i * n] = a;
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
    let n = model.nv;
    let l = l.as_slice();
    for i in (0..n).rev() {
        let xi = x[i];
        if xi == 0.0 {
            continue;
        }
        let mut j = lambda[i];
        while j != NO_DOF {
            x[j] -= l[i + j * n] * xi;
            j = lambda[j];
        }
    }
}

/// `x ← L⁻¹ x`.
pub(crate) fn apply_l_inv(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    let lambda = &model.dof_parent;
    let n = model.nv;
    let l = l.as_slice();
    for i in 0..n {
        let mut j = lambda[i];
        let mut s = x[i];
        while j != NO_DOF {
            s -= l[i + j * n] * x[j];
            j = lambda[j];
        }
        x[i] = s;
    }
}
