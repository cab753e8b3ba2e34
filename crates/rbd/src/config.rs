//! Configuration-space operations over the whole model: `integrate`, `difference`, `neutral`,
//! `random_configuration`, and a small seeded generator for reproducible random states.

use crate::joint::JointKind;
use crate::model::Model;

/// `q ⊕ v`: the configuration reached from `q` with constant velocity `v` for unit time
/// (scale `v` by `dt` for a step), written into `out`.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], out: &mut [f64]) {
    for j in model.joints.iter().skip(1) {
        let (iq, iv) = (j.q_index, j.v_index);
        j.kind.integrate(
            &q[iq..iq + j.nq()],
            &v[iv..iv + j.nv()],
            &mut out[iq..iq + j.nq()],
        );
    }
}

/// `q1 ⊖ q0`: the velocity taking `q0` to `q1` in unit time, written into `out` (see
/// [`JointKind::difference`] for the wheel-equivalent joint).
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) {
    for j in model.joints.iter().skip(1) {
        let (iq, iv) = (j.q_index, j.v_index);
        j.kind.difference(
            &q0[iq..iq + j.nq()],
            &q1[iq..iq + j.nq()],
            &mut out[iv..iv + j.nv()],
        );
    }
}

/// The neutral configuration: zeros, identity quaternions.
pub fn neutral(model: &Model) -> Vec<f64> {
    let mut q = vec![0.0; model.nq];
    for j in model.joints.iter().skip(1) {
        j.kind.neutral(&mut q[j.q_index..j.q_index + j.nq()]);
    }
    q
}

/// Renormalizes every quaternion of `q` in place.
pub fn normalize(model: &Model, q: &mut [f64]) {
    for j in model.joints.iter().skip(1) {
        j.kind.normalize(&mut q[j.q_index..j.q_index + j.nq()]);
    }
}

/// A random configuration: uniform within the limits of bounded joints, in `[-π, π]` for
/// unbounded revolute joints, in `[-1, 1]` m for unbounded prismatic joints and base positions,
/// a uniformly random unit quaternion for free joints. Limits whose span overflows (`±1e308`)
/// count as no limits.
pub fn random_configuration(model: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut q = vec![0.0; model.nq];
    for j in model.joints.iter().skip(1) {
        let s = &mut q[j.q_index..j.q_index + j.nq()];
        match j.kind {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                let default = if matches!(j.kind, JointKind::Revolute { .. }) {
                    std::f64::consts::PI
                } else {
                    1.0
                };
                let mut lo = j.lower.unwrap_or(-default);
                let mut hi = j.upper.unwrap_or(default);
                if !(hi - lo).is_finite() {
                    // Limits such as ±1e308 stand for "unbounded".
                    (lo, hi) = (-default, default);
                }
                s[0] = rng.uniform(lo, hi);
            }
            JointKind::Free => {
                for x in s.iter_mut().take(3) {
                    *x = rng.uniform(-1.0, 1.0);
                }
                // Uniform on S³ (Shoemake).
                let (u1, u2, u3) = (rng.next_f64(), rng.next_f64(), rng.next_f64());
                let tau = 2.0 * std::f64::consts::PI;
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                s[3] = a * (tau * u2).sin();
                s[4] = a * (tau * u2).cos();
                s[5] = b * (tau * u3).sin();
                s[6] = b * (tau * u3).cos();
            }
            JointKind::Planar => {
                s[0] = rng.uniform(-1.0, 1.0);
                s[1] = rng.uniform(-1.0, 1.0);
                s[2] = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            }
        }
    }
    q
}

/// A small seeded pseudo-random generator (SplitMix64): reproducible states for tests and
/// benches, no dependency.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    /// A vector of `n` entries uniform in `[lo, hi)`.
    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}
