//! `Λ⁻¹ = J H⁻¹ Jᵀ` and `c = J H⁻¹ f + J̇q̇` (eq. 1) for one level, exploiting that each task
//! row moves only the DOFs of its body's ancestors.
//!
//! With `H = Lᵀ D L` (gid-rbd's sparse factorization), `Λ⁻¹ = Yᵀᵀ Yᵀ` where
//! `Yᵀ = D^{-1/2} L⁻ᵀ Jᵀ`. Column `r` of `Yᵀ` is non-zero only on the support of row `r` of `J`
//! (an ancestor-closed set of DOFs, fixed when the controller is built: one body's chain to the
//! root, or the union of several for a points task), so both the sweep and
//! the products run over supports only: for the robot's levels about a sixth of the dense
//! product's work.

use gid_rbd::{solve_mass_matrix, Data, Model, NO_DOF};
use nalgebra::{DMatrix, DVector};

/// How the entry `Λ⁻¹_rs` is summed: over a common prefix of both rows' packed columns (two
/// ancestor chains share exactly the chain of their deepest common DOF, which is a prefix of
/// each in ascending order), or over an explicit list of position pairs (a points task's union
/// of chains).
#[derive(Clone, Copy, Debug)]
enum PairDot {
    Prefix(usize),
    List(usize, usize),
}

#[derive(Clone, Debug)]
pub(crate) struct OpSpace {
    /// Each row's support, DOFs ascending.
    support: Vec<Vec<usize>>,
    /// Start of row `r`'s packed column of `Yᵀ` (its support's entries, in support order) in
    /// `packed`; `start[rows]` is the total length.
    start: Vec<usize>,
    /// The packed columns of `Yᵀ`.
    packed: Vec<f64>,
    /// Per row and support position `i`: the range of `sweep` that pushes entry `i` to its
    /// ancestors (`sweep_start[start[r] + i]..sweep_start[start[r] + i + 1]`).
    sweep_start: Vec<usize>,
    /// `(position of the ancestor in the row's support, index of L[i, ancestor] in the
    /// column-major nv × nv storage)`, nearest ancestor first.
    sweep: Vec<(usize, usize)>,
    /// For `r ≥ s`, entry `r (r + 1) / 2 + s`: how `Λ⁻¹_rs` is summed, with the row whose
    /// support is shorter (`r` on ties) first in `pair_pos`.
    pairs: Vec<PairDot>,
    /// Position pairs `(in the shorter row, in the other)` of [`PairDot::List`].
    pair_pos: Vec<(usize, usize)>,
    /// Runs of consecutive rows with the same support (a task's rows), as `(first, end)`: their
    /// packed columns are swept together.
    groups: Vec<(usize, usize)>,
    x: DVector<f64>,
    /// `Λ⁻¹`, rows × rows.
    pub(crate) lambda_inv: DMatrix<f64>,
    /// `c`.
    pub(crate) bias: DVector<f64>,
}

impl OpSpace {
    /// The level's operational space for rows with the given supports (ancestor-closed DOF
    /// sets, ascending).
    pub(crate) fn new(model: &Model, support: Vec<Vec<usize>>) -> OpSpace {
        let nv = model.nv;
        let rows = support.len();
        let mut start = Vec::with_capacity(rows + 1);
        let mut sweep_start = Vec::new();
        let mut sweep = Vec::new();
        let mut total = 0;
        for sup in &support {
            start.push(total);
            total += sup.len();
            for &i in sup {
                sweep_start.push(sweep.len());
                let mut j = model.dof_parent[i];
                while j != NO_DOF {
                    let pos = sup.binary_search(&j).expect("supports are ancestor-closed");
                    sweep.push((pos, i + j * nv));
                    j = model.dof_parent[j];
                }
            }
        }
        start.push(total);
        sweep_start.push(sweep.len());
        let mut pairs = Vec::with_capacity(rows * (rows + 1) / 2);
        let mut pair_pos = Vec::new();
        for r in 0..rows {
            for s in 0..=r {
                let (a, b) = if support[r].len() <= support[s].len() {
                    (r, s)
                } else {
                    (s, r)
                };
                let (sa, sb) = (&support[a], &support[b]);
                let common: Vec<(usize, usize)> = sa
                    .iter()
                    .enumerate()
                    .filter_map(|(pa, k)| sb.binary_search(k).ok().map(|pb| (pa, pb)))
                    .collect();
                if common
                    .iter()
                    .enumerate()
                    .all(|(m, &(pa, pb))| pa == m && pb == m)
                {
                    pairs.push(PairDot::Prefix(common.len()));
                } else {
                    let first = pair_pos.len();
                    pair_pos.extend(common);
                    pairs.push(PairDot::List(first, pair_pos.len()));
                }
            }
        }
        let mut groups: Vec<(usize, usize)> = Vec::new();
        for r in 0..rows {
            match groups.last_mut() {
                Some((first, end)) if support[*first] == support[r] => *end = r + 1,
                _ => groups.push((r, r + 1)),
            }
        }
        OpSpace {
            groups,
            support,
            start,
            packed: vec![0.0; total],
            sweep_start,
            sweep,
            pairs,
            pair_pos,
            x: DVector::zeros(nv),
            lambda_inv: DMatrix::zeros(rows, rows),
            bias: DVector::zeros(rows),
        }
    }

    /// `Λ⁻¹` from the level's Jacobian `jac` (rows × nv) and `data.ltdl` (factorized);
    /// `dinv_sqrt[k] = 1/√D_k`.
    ///
    /// Each column of `Yᵀ` lives packed on its support: the sweep `x ← L⁻ᵀ x` pushes each
    /// entry to its ancestors (leaves to root), and each `Λ⁻¹_rs` is a dot product over the
    /// supports' common part. The operations, and their order, are those of the dense sweep
    /// and of the sum over the shorter support (the terms left out are exact zeros).
    pub(crate) fn inverse_inertia(
        &mut self,
        model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        dinv_sqrt: &[f64],
    ) {
        self.sweep(model, data, jac, dinv_sqrt);
        self.products();
    }

    /// The packed columns of `Yᵀ` (the first half of [`inverse_inertia`](Self::inverse_inertia)):
    /// after it, [`diagonal`](Self::diagonal) gives `Λ⁻¹_rr` and
    /// [`products`](Self::products) the whole `Λ⁻¹`.
    pub(crate) fn sweep(
        &mut self,
        _model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        dinv_sqrt: &[f64],
    ) {
        let l = data.ltdl.as_slice();
        let nr = jac.nrows();
        let jac = jac.as_slice();
        for &(r0, r1) in &self.groups {
            let sup = &self.support[r0];
            let len = sup.len();
            if len == 0 {
                continue; // rows that move nothing: no column
            }
            let base = self.start[r0];
            // The group's packed columns, one after the other (`start[r + 1] = start[r] + len`).
            let blk = &mut self.packed[base..base + (r1 - r0) * len];
            for (j, col) in blk.chunks_exact_mut(len).enumerate() {
                for (p, &k) in sup.iter().enumerate() {
                    col[p] = jac[r0 + j + k * nr];
                }
            }
            if r1 - r0 == 1 {
                for p in (0..len).rev() {
                    let xi = blk[p];
                    if xi == 0.0 {
                        continue;
                    }
                    let range = self.sweep_start[base + p]..self.sweep_start[base + p + 1];
                    for &(pos, li) in &self.sweep[range] {
                        blk[pos] -= l[li] * xi;
                    }
                }
            } else {
                // Every row of the group pushes entry p to the same ancestors with the same
                // factors: each row sees the operations, in the order, of the one-row sweep
                // (which skips an exact zero entry; here it subtracts an exact zero).
                for p in (0..len).rev() {
                    let range = self.sweep_start[base + p]..self.sweep_start[base + p + 1];
                    for &(pos, li) in &self.sweep[range] {
                        let lv = l[li];
                        for col in blk.chunks_exact_mut(len) {
                            col[pos] -= lv * col[p];
                        }
                    }
                }
            }
            for col in blk.chunks_exact_mut(len) {
                for (x, &k) in col.iter_mut().zip(sup) {
                    *x *= dinv_sqrt[k];
                }
            }
        }
    }

    /// `Λ⁻¹_rr` from the packed columns of [`sweep`](Self::sweep): the same sum, in the same
    /// order, as the diagonal that [`products`](Self::products) writes.
    pub(crate) fn diagonal(&self, r: usize) -> f64 {
        let c = &self.packed[self.start[r]..self.start[r + 1]];
        dot(c, c)
    }

    /// `Λ⁻¹` from the packed columns of [`sweep`](Self::sweep).
    pub(crate) fn products(&mut self) {
        let rows = self.support.len();
        let lam = self.lambda_inv.as_mut_slice();
        let mut idx = 0;
        for r in 0..rows {
            for s in 0..=r {
                let (a, b) = if self.support[r].len() <= self.support[s].len() {
                    (r, s)
                } else {
                    (s, r)
                };
                let ca = &self.packed[self.start[a]..self.start[a + 1]];
                let cb = &self.packed[self.start[b]..self.start[b + 1]];
                let mut acc = 0.0;
                match self.pairs[idx] {
                    PairDot::Prefix(m) => acc = dot(&ca[..m], &cb[..m]),
                    PairDot::List(from, to) => {
                        for &(pa, pb) in &self.pair_pos[from..to] {
                            acc += ca[pa] * cb[pb];
                        }
                    }
                }
                idx += 1;
                lam[r + s * rows] = acc;
                lam[s + r * rows] = acc;
            }
        }
    }

    /// `c = J H⁻¹ f + J̇q̇`.
    pub(crate) fn bias(
        &mut self,
        model: &Model,
        data: &Data,
        jac: &DMatrix<f64>,
        f: &[f64],
        jdot: &DVector<f64>,
    ) {
        self.x.as_mut_slice().copy_from_slice(f);
        solve_mass_matrix(model, data, self.x.as_mut_slice());
        bias_rows(&self.support, jac, self.x.as_slice(), jdot, &mut self.bias);
    }

    /// `c = J x + J̇q̇` with `x = H⁻¹ f` already known (left by an earlier stage).
    pub(crate) fn bias_from_acceleration(
        &mut self,
        jac: &DMatrix<f64>,
        x: &[f64],
        jdot: &DVector<f64>,
    ) {
        bias_rows(&self.support, jac, x, jdot, &mut self.bias);
    }
}

/// `Σ aᵢ bᵢ` over the common length, in two interleaved partial sums (even and odd `i`,
/// added at the end) that the compiler keeps in one SIMD register: half the instructions of
/// the sequential sum, which it may not reorder; the result differs from it by round-off.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (mut s0, mut s1) = (0.0, 0.0);
    let (pa, pb) = (a.chunks_exact(2), b.chunks_exact(2));
    let (ra, rb) = (pa.remainder(), pb.remainder());
    for (x, y) in pa.zip(pb) {
        s0 += x[0] * y[0];
        s1 += x[1] * y[1];
    }
    if let (Some(x), Some(y)) = (ra.first(), rb.first()) {
        s0 += x * y;
    }
    s0 + s1
}

/// `c_r = J̇q̇_r + Σ_{k ∈ support r} J_rk x_k`.
fn bias_rows(
    support: &[Vec<usize>],
    jac: &DMatrix<f64>,
    x: &[f64],
    jdot: &DVector<f64>,
    bias: &mut DVector<f64>,
) {
    let nr = jac.nrows();
    let jac = jac.as_slice();
    for (r, sup) in support.iter().enumerate() {
        let mut acc = jdot[r];
        for &k in sup {
            acc += jac[r + k * nr] * x[k];
        }
        bias[r] = acc;
    }
}

/// DOFs of body `body` and its ancestors, ascending.
pub(crate) fn body_support(model: &Model, mut body: usize) -> Vec<usize> {
    let mut s = Vec::new();
    while body > 0 {
        let j = &model.joints[body];
        s.extend(j.v_index..j.v_index + j.nv());
        body = model.parents[body];
    }
    s.sort_unstable();
    s
}

/// DOF `k` and its ancestors, ascending.
pub(crate) fn dof_support(model: &Model, k: usize) -> Vec<usize> {
    let mut s = vec![k];
    let mut j = model.dof_parent[k];
    while j != NO_DOF {
        s.push(j);
        j = model.dof_parent[j];
    }
    s.sort_unstable();
    s
}
