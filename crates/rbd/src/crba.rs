//! The composite-rigid-body algorithm (RBDA Table 6.2) for the joint-space inertia matrix `H`,
//! and its sparse `Lᵀ D L` factorization (RBDA section 6.5), which solves `H x = y` in
//! O(n·depth) without fill-in and without forming `H⁻¹`.

use nalgebra::DMatrix;

use crate::data::Data;
use crate::jacobian::fill_joint_jacobians;
use crate::kinematics::forward_kinematics;
use crate::model::{Model, NO_DOF};
use crate::spatial::{Inertia, Se3};

/// A rigid-body inertia about the world origin in world axes, as its ten parameters: mass `m`,
/// first moment `h = m c` and the six entries of the (symmetric) rotational inertia about the
/// origin, `[m, hx, hy, hz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`. Composites of these add entry by
/// entry (ten additions, against 36 for a 6×6 matrix or 13 with a full 3×3 block).
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorldInertia([f64; 10]);

impl WorldInertia {
    pub(crate) fn zero() -> Self {
        WorldInertia([0.0; 10])
    }
    /// `inertia` (body frame, about the centre of mass) placed at `x`.
    fn of(inertia: &Inertia, x: &Se3) -> Self {
        let c = x.act_point(&inertia.com);
        let r = &x.rot;
        // R I Rᵀ, upper triangle only: (R I) row i dotted with R row j.
        let ri = r * inertia.rot;
        let rot = |i: usize, j: usize| {
            ri[(i, 0)] * r[(j, 0)] + ri[(i, 1)] * r[(j, 1)] + ri[(i, 2)] * r[(j, 2)]
        };
        let m = inertia.mass;
        let h = c * m;
        // Plus m ([c]×)ᵀ [c]× = m (|c|² 1 − c cᵀ), the parallel-axis term.
        WorldInertia([
            m,
            h.x,
            h.y,
            h.z,
            rot(0, 0) + h.y * c.y + h.z * c.z,
            rot(1, 1) + h.x * c.x + h.z * c.z,
            rot(2, 2) + h.x * c.x + h.y * c.y,
            rot(0, 1) - h.x * c.y,
            rot(0, 2) - h.x * c.z,
            rot(1, 2) - h.y * c.z,
        ])
    }
    fn add(&mut self, o: &WorldInertia) {
        for (a, b) in self.0.iter_mut().zip(o.0.iter()) {
            *a += b;
        }
    }
    /// The momentum `I s` of a motion `s = [ω; v]` (world axes, about the origin):
    /// `[I_o ω + h × v; m v − h × ω]`.
    fn mul(&self, s: &[f64]) -> [f64; 6] {
        let [m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz] = self.0;
        let (w0, w1, w2, v0, v1, v2) = (s[0], s[1], s[2], s[3], s[4], s[5]);
        [
            ixx * w0 + ixy * w1 + ixz * w2 + (hy * v2 - hz * v1),
            ixy * w0 + iyy * w1 + iyz * w2 + (hz * v0 - hx * v2),
            ixz * w0 + iyz * w1 + izz * w2 + (hx * v1 - hy * v0),
            m * v0 - (hy * w2 - hz * w1),
            m * v1 - (hz * w0 - hx * w2),
            m * v2 - (hx * w1 - hy * w0),
        ]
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
    for i in 1..nb {
        data.world_composite[i] = WorldInertia::of(&model.inertias[i], &data.o_m_i[i]);
    }
    if data.subtree_dof_end.is_empty() {
        fill_by_dof_chains(model, data);
    } else {
        fill_by_subtree_ranges(model, data);
    }
    &data.mass_matrix
}

/// The fill of `H` when every subtree's DOFs are one contiguous range (`data.subtree_dof_end`;
/// true of every model built depth-first, as the URDF loader does). Pinocchio's layout: one
/// spatial force per DOF, and for each DOF one product over its subtree's forces.
///
/// Leaves to root, body `i` adds its composite inertia `Iᶜᵢ` (complete: its children come
/// after it) to its parent's and stores the spatial forces `F_c = Iᶜᵢ S_c` of its own DOFs `c` in
/// `data.crba_force`, six values per DOF. The forces of its whole subtree are then known and
/// contiguous, DOFs `c..subtree_dof_end[i]`, and column `c` of `H` from the diagonal down is one
/// sweep over them, `H[r, c] = S_cᵀ F_r`: contiguous reads, contiguous writes (`H` is column
/// major), `S_c` held in registers, mirrored into row `c`. The ancestor chains of
/// [`fill_by_dof_chains`] load an index and a scattered Jacobian column per entry instead (that
/// whole `crba` took about 7 % longer on humanoid38, 1 % on Panda, timed in one process). Forces
/// stored by rows instead, so that the sweep is six scaled row sums, timed 15-20 % slower.
fn fill_by_subtree_ranges(model: &Model, data: &mut Data) {
    let n = model.nv;
    let nb = model.nbodies();
    let h = data.mass_matrix.as_mut_slice();
    let jac = data.joint_jacobian.as_slice();
    let force = &mut data.crba_force;
    for i in (1..nb).rev() {
        let yc = data.world_composite[i];
        let p = model.parents[i];
        if p > 0 {
            data.world_composite[p].add(&yc);
        }
        let ji = &model.joints[i];
        let (first, end) = (ji.v_index, data.subtree_dof_end[i]);
        for c in first..first + ji.nv() {
            force[6 * c..6 * c + 6].copy_from_slice(&yc.mul(&jac[6 * c..6 * c + 6]));
        }
        for c in first..first + ji.nv() {
            let s: [f64; 6] = std::array::from_fn(|k| jac[6 * c + k]);
            for (r, f) in (c..).zip(force[6 * c..6 * end].chunks_exact(6)) {
                let x = (s[0] * f[0] + s[2] * f[2] + s[4] * f[4])
                    + (s[1] * f[1] + s[3] * f[3] + s[5] * f[5]);
                h[r + c * n] = x;
                h[c + r * n] = x;
            }
            h[c + c * n] += model.armature[c];
        }
    }
}

/// The fill of `H` for any tree: composites leaves to root, then for each DOF `c` the force
/// `Iᶜ Sc` and its dot product with the column of every DOF on the chain `c`, `λ(c)`, `λ(λ(c))`,
/// ... (`model.dof_parent`).
fn fill_by_dof_chains(model: &Model, data: &mut Data) {
    let nb = model.nbodies();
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
    let dot = |row: usize, f: &[f64; 6]| -> f64 {
        let c = &jac[6 * row..6 * row + 6];
        c[0] * f[0] + c[1] * f[1] + c[2] * f[2] + c[3] * f[3] + c[4] * f[4] + c[5] * f[5]
    };
    for i in 1..nb {
        let yc = data.world_composite[i];
        let ji = &model.joints[i];
        for col in ji.v_index..ji.v_index + ji.nv() {
            let f = yc.mul(&jac[6 * col..6 * col + 6]);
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
            h[col + col * n] += model.armature[col];
        }
    }
}

/// For each body, the end of the range of DOFs of its subtree, `v_index..end`, when every
/// subtree's DOFs are such a range starting at the body's own DOFs and parents come before
/// their children; empty otherwise (and for a model without bodies). Used by [`crba`]'s layout.
pub(crate) fn subtree_dof_ranges(model: &Model) -> Vec<usize> {
    let nb = model.nbodies();
    // lo/hi: the smallest DOF and one past the largest of the subtree; count: how many DOFs.
    let mut lo: Vec<usize> = (0..nb).map(|i| model.joints[i].v_index).collect();
    let mut hi: Vec<usize> = (0..nb)
        .map(|i| model.joints[i].v_index + model.joints[i].nv())
        .collect();
    let mut count: Vec<usize> = (0..nb).map(|i| model.joints[i].nv()).collect();
    for i in (1..nb).rev() {
        let p = model.parents[i];
        if p >= i {
            return Vec::new();
        }
        if p > 0 && count[i] > 0 {
            if count[p] == 0 {
                (lo[p], hi[p]) = (lo[i], hi[i]);
            } else {
                lo[p] = lo[p].min(lo[i]);
                hi[p] = hi[p].max(hi[i]);
            }
            count[p] += count[i];
        }
    }
    let ok = (1..nb)
        .all(|i| count[i] == 0 || (lo[i] == model.joints[i].v_index && hi[i] - lo[i] == count[i]));
    if ok && nb > 1 {
        hi
    } else {
        Vec::new()
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{random_configuration, Rng};
    use crate::joint::JointKind;
    use crate::model::ModelBuilder;
    use nalgebra::{Matrix3, Vector3};

    /// A free base with two 2-link legs (one revolute then prismatic, one revolute-revolute),
    /// its bodies added in `order` (names of the limb bodies; each after its parent).
    fn legs(order: &[&str]) -> Model {
        let mut b = ModelBuilder::new("legs", "world");
        let inertia = |m: f64, x: f64| {
            Inertia::new(
                m,
                Vector3::new(x, 0.1 * x, -0.3),
                Matrix3::new(0.04, 0.002, -0.001, 0.002, 0.05, 0.003, -0.001, 0.003, 0.02),
            )
        };
        let base = b
            .add_body(
                0,
                "root",
                JointKind::Free,
                Se3::identity(),
                "base",
                inertia(8.0, 0.02),
            )
            .unwrap();
        let place = |x: f64, z: f64| Se3::new(Matrix3::identity(), Vector3::new(x, 0.05, z));
        let mut ids = std::collections::HashMap::new();
        for &name in order {
            let (parent, kind, at, m) = match name {
                "a1" => (
                    base,
                    JointKind::Revolute { axis: Vector3::y() },
                    place(0.1, -0.1),
                    2.0,
                ),
                "a2" => (
                    ids["a1"],
                    JointKind::Prismatic { axis: Vector3::z() },
                    place(0.0, -0.4),
                    1.5,
                ),
                "b1" => (
                    base,
                    JointKind::Revolute { axis: Vector3::x() },
                    place(-0.1, -0.1),
                    2.2,
                ),
                "b2" => (
                    ids["b1"],
                    JointKind::Revolute {
                        axis: Vector3::new(0.0, 0.6, 0.8),
                    },
                    place(0.0, -0.4),
                    1.1,
                ),
                _ => unreachable!(),
            };
            let id = b
                .add_body(
                    parent,
                    &format!("{name}_joint"),
                    kind,
                    at,
                    name,
                    inertia(m, 0.05),
                )
                .unwrap();
            ids.insert(name, id);
        }
        b.build().unwrap()
    }

    /// The contiguous-subtree fill (depth-first order) and the DOF-chain fallback (the same tree
    /// added breadth-first, whose leg subtrees are not contiguous) give the same `H`, entry by
    /// entry under the DOF renumbering, and zero where no DOF is an ancestor of the other.
    #[test]
    fn both_fills_of_h_agree_on_one_tree_in_two_orders() {
        let dfs = legs(&["a1", "a2", "b1", "b2"]);
        let bfs = legs(&["a1", "b1", "a2", "b2"]);
        let (mut dd, mut db) = (Data::new(&dfs), Data::new(&bfs));
        assert_eq!(dd.subtree_dof_end[1..], [10, 8, 8, 10, 10]);
        assert!(db.subtree_dof_end.is_empty(), "{:?}", db.subtree_dof_end);
        let dfs = dfs.with_joint_dynamics("a2_joint", 0.3, 0.0).unwrap();
        let bfs = bfs.with_joint_dynamics("a2_joint", 0.3, 0.0).unwrap();
        let mut rng = Rng::new(7);
        for _ in 0..5 {
            let qd = random_configuration(&dfs, &mut rng);
            let mut qb = vec![0.0; bfs.nq];
            // (body in dfs, body in bfs) of each joint, by name.
            let pairs: Vec<(usize, usize)> = (1..dfs.nbodies())
                .map(|i| (i, bfs.joint_id(&dfs.joints[i].name).unwrap()))
                .collect();
            for &(i, k) in &pairs {
                let (jd, jb) = (&dfs.joints[i], &bfs.joints[k]);
                qb[jb.q_index..jb.q_index + jb.nq()]
                    .copy_from_slice(&qd[jd.q_index..jd.q_index + jd.nq()]);
            }
            let hd = crba(&dfs, &mut dd, &qd).clone();
            let hb = crba(&bfs, &mut db, &qb).clone();
            let mut checked = 0;
            for &(i, k) in &pairs {
                for &(j, l) in &pairs {
                    for a in 0..dfs.joints[i].nv() {
                        for b in 0..dfs.joints[j].nv() {
                            let (rd, cd) = (dfs.joints[i].v_index + a, dfs.joints[j].v_index + b);
                            let (rb, cb) = (bfs.joints[k].v_index + a, bfs.joints[l].v_index + b);
                            let related = dfs.is_ancestor(i, j) || dfs.is_ancestor(j, i);
                            if !related {
                                assert_eq!(hd[(rd, cd)], 0.0, "H[{rd}, {cd}]");
                            }
                            let (x, y) = (hd[(rd, cd)], hb[(rb, cb)]);
                            // The same composite inertias summed in another order: round-off
                            // on entries up to 15 kg m² (measured 3.6e-15); 1e-12.
                            assert!((x - y).abs() < 1e-12, "H[{rd}, {cd}] {x} vs {y}");
                            checked += 1;
                        }
                    }
                }
            }
            assert_eq!(checked, 100);
        }
    }
}
