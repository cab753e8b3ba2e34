//! Armature `I_a`, viscosity `ν_a` (eq. 11) and external forces in the dynamics, against
//! references that do not come from the algorithms agreeing with each other:
//!
//! * a two-link arm in a vertical plane, whose `M(q)` (with `I_a` on the diagonal), Coriolis and
//!   centrifugal terms, gravity, viscosity and the torque of a force at its tip are written out
//!   by hand (the textbook closed form), against RNEA, CRBA, ABA, `gravity` and
//!   `nonlinear_effects`;
//! * the power balance on random trees of every root kind: the rate of the total energy
//!   (rigid bodies, the armature's `½ I_a q̇²` and gravity), by central differences along the
//!   motion ABA computes, equals `q̇ᵀτ − q̇ᵀ(ν_a q̇)` plus the power of the external forces
//!   (each `F · ṗ` with `ṗ` from finite differences of the point's position);
//! * the momentum balance of a free-floating tree under external forces: the rate of its
//!   centroidal momentum (central differences) equals the sum of the external forces plus
//!   `M g`, and their moments about the centre of mass, whatever the joint torques, armature and
//!   viscosity (all internal).
//!
//! A sign error in any of these terms, shared by every algorithm, fails here.

mod common;

use common::*;
use gid_rbd::*;
use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2, Vector3};

/// Two links in the world's x-z plane, both joints about world y. Writing `u = x`, `w = −z`,
/// a positive angle turns +u toward +w, and gravity (−z) points along +w.
struct TwoLink {
    l1: f64,
    r1: f64,
    r2: f64,
    l2: f64,
    m1: f64,
    m2: f64,
    /// Moments of inertia about each link's centre of mass, about y.
    i1: f64,
    i2: f64,
    ia: [f64; 2],
    nu: [f64; 2],
    g: f64,
}

const ARM: TwoLink = TwoLink {
    l1: 0.6,
    r1: 0.25,
    r2: 0.3,
    l2: 0.5,
    m1: 2.5,
    m2: 1.5,
    i1: 0.08,
    i2: 0.04,
    ia: [0.3, 0.12],
    nu: [0.7, 0.4],
    g: 9.81,
};

impl TwoLink {
    fn model(&self) -> Model {
        let mut b = ModelBuilder::new("two_link", "world");
        // The y inertia is the one that matters; x and z are arbitrary positive values (the
        // motion is about y only, so they enter nothing).
        let inertia = |m: f64, r: f64, iy: f64| {
            Inertia::new(
                m,
                Vector3::new(r, 0.0, 0.0),
                Matrix3::from_diagonal(&Vector3::new(0.5 * iy, iy, 1.2 * iy)),
            )
        };
        let y = JointKind::Revolute { axis: Vector3::y() };
        let b1 = b
            .add_body(
                0,
                "j1",
                y,
                Se3::identity(),
                "link1",
                inertia(self.m1, self.r1, self.i1),
            )
            .unwrap();
        let b2 = b
            .add_body(
                b1,
                "j2",
                y,
                Se3::from_translation(Vector3::new(self.l1, 0.0, 0.0)),
                "link2",
                inertia(self.m2, self.r2, self.i2),
            )
            .unwrap();
        b.add_frame(
            "tip",
            b2,
            Se3::from_translation(Vector3::new(self.l2, 0.0, 0.0)),
            0.0,
        )
        .unwrap();
        b.build()
            .unwrap()
            .with_gravity(Vector3::new(0.0, 0.0, -self.g))
            .with_joint_dynamics("j1", self.ia[0], self.nu[0])
            .unwrap()
            .with_joint_dynamics("j2", self.ia[1], self.nu[1])
            .unwrap()
    }

    /// The joint-space inertia, armature on the diagonal.
    fn mass(&self, q: [f64; 2]) -> Matrix2<f64> {
        let c2 = q[1].cos();
        let m22 = self.i2 + self.m2 * self.r2 * self.r2;
        let m12 = m22 + self.m2 * self.l1 * self.r2 * c2;
        let m11 = self.i1
            + self.m1 * self.r1 * self.r1
            + self.i2
            + self.m2 * (self.l1 * self.l1 + self.r2 * self.r2 + 2.0 * self.l1 * self.r2 * c2);
        Matrix2::new(m11 + self.ia[0], m12, m12, m22 + self.ia[1])
    }

    /// Coriolis and centrifugal torques.
    fn coriolis(&self, q: [f64; 2], v: [f64; 2]) -> Vector2<f64> {
        let h = self.m2 * self.l1 * self.r2 * q[1].sin();
        Vector2::new(-h * (2.0 * v[0] * v[1] + v[1] * v[1]), h * v[0] * v[0])
    }

    /// Gravity torques `∂V/∂q` with `V = −g Σ m w_com`.
    fn gravity(&self, q: [f64; 2]) -> Vector2<f64> {
        let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
        Vector2::new(
            -self.g * (self.m1 * self.r1 * c1 + self.m2 * (self.l1 * c1 + self.r2 * c12)),
            -self.g * self.m2 * self.r2 * c12,
        )
    }

    /// The tip in the world `(x, z)` and the Jacobian of `(u, w) = (x, −z)`.
    fn tip(&self, q: [f64; 2]) -> (Vector3<f64>, Matrix2<f64>) {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let u = self.l1 * c1 + self.l2 * c12;
        let w = self.l1 * s1 + self.l2 * s12;
        let j = Matrix2::new(
            -self.l1 * s1 - self.l2 * s12,
            -self.l2 * s12,
            self.l1 * c1 + self.l2 * c12,
            self.l2 * c12,
        );
        (Vector3::new(u, 0.0, -w), j)
    }
}

/// The world force `f` (x, z components) applied at the tip, as `fext` per body (body frame).
fn tip_force(model: &Model, q: &[f64], f: Vector3<f64>) -> Vec<Force> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    let tip = &model.frames[model.frame_id("tip").unwrap()];
    let p = data.o_m_i[tip.body].act_point(&tip.placement.trans);
    let world = Force::new(p.cross(&f), f);
    let mut fext = vec![Force::zero(); model.nbodies()];
    fext[tip.body] = data.o_m_i[tip.body].inv_act_force(&world);
    fext
}

#[test]
fn two_link_arm_matches_its_closed_form_with_armature_viscosity_and_a_tip_force() {
    let arm = ARM;
    let model = arm.model();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(31);
    for _ in 0..20 {
        let q = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
        let v = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let a = [rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)];
        // A force in the plane (world x, z) at the tip: (F_u, F_w) = (F_x, −F_z).
        let f = Vector3::new(rng.uniform(-20.0, 20.0), 0.0, rng.uniform(-20.0, 20.0));
        let m = arm.mass(q);
        let c = arm.coriolis(q, v);
        let g = arm.gravity(q);
        let visc = Vector2::new(arm.nu[0] * v[0], arm.nu[1] * v[1]);
        let (tip, j) = arm.tip(q);
        let f_uw = Vector2::new(f.x, -f.z);
        let aa = Vector2::from(a);
        let tau_free = m * aa + c + g + visc;
        let tau_ext = tau_free - j.transpose() * f_uw;

        // Round-off only: every term is O(10) N m and the algorithms add O(10) products, so
        // 1e-12 of the torque scale is the bound (1e-11 absolute).
        let tol = 1e-11;
        let fext = tip_force(&model, &q, f);
        // The frame's position agrees with the closed form (so the force acts where meant).
        forward_kinematics(&model, &mut data, &q);
        update_frame_placements(&model, &mut data);
        let p = data.o_m_f[model.frame_id("tip").unwrap()].trans;
        // Two compositions of the same placements: round-off only.
        assert!((p - tip).amax() < 1e-14, "tip {p} vs {tip}");

        let h = crba(&model, &mut data, &q).clone();
        let hm = DMatrix::from_fn(2, 2, |r, k| m[(r, k)]);
        assert!((&h - &hm).amax() < tol, "H {h} vs closed form {hm}");
        let grav = gravity(&model, &mut data, &q).clone();
        assert!(
            (grav[0] - g[0]).abs() < tol && (grav[1] - g[1]).abs() < tol,
            "g"
        );
        let nle = nonlinear_effects(&model, &mut data, &q, &v).clone();
        let want = c + g + visc;
        assert!(
            (nle[0] - want[0]).abs() < tol && (nle[1] - want[1]).abs() < tol,
            "b {nle}"
        );
        let t = rnea(&model, &mut data, &q, &v, &a).clone();
        assert!(
            (t[0] - tau_free[0]).abs() < tol && (t[1] - tau_free[1]).abs() < tol,
            "rnea"
        );
        let t = rnea_with_forces(&model, &mut data, &q, &v, &a, &fext).clone();
        assert!(
            (t[0] - tau_ext[0]).abs() < tol && (t[1] - tau_ext[1]).abs() < tol,
            "rnea with the tip force: {t} vs {tau_ext}"
        );
        // Forward dynamics: q̈ = M⁻¹ (τ − c − g − ν q̇ + Jᵀ F) for an arbitrary τ.
        let tau = [rng.uniform(-30.0, 30.0), rng.uniform(-30.0, 30.0)];
        let want =
            m.try_inverse().unwrap() * (Vector2::from(tau) - c - g - visc + j.transpose() * f_uw);
        let qdd = aba(&model, &mut data, &q, &v, &tau, Some(&fext)).clone();
        // q̈ is the torque scale over the smallest apparent inertia (~0.1 kg m²): 1e-10.
        assert!(
            (qdd[0] - want[0]).abs() < 1e-10 && (qdd[1] - want[1]).abs() < 1e-10,
            "aba {qdd} vs closed form {want}"
        );
        let qdd0 = aba(&model, &mut data, &q, &v, &tau, None).clone();
        let want0 = m.try_inverse().unwrap() * (Vector2::from(tau) - c - g - visc);
        // As above: closed form vs ABA, round-off only.
        assert!((qdd0[0] - want0[0]).abs() < 1e-10 && (qdd0[1] - want0[1]).abs() < 1e-10);
    }
}

/// Random external forces: a world force at a random point of each of a few random bodies.
fn point_forces(model: &Model, rng: &mut Rng) -> Vec<(usize, Vector3<f64>, Vector3<f64>)> {
    (0..3)
        .map(|_| {
            let body = 1 + (rng.next_u64() % (model.nbodies() as u64 - 1)) as usize;
            let p = Vector3::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
            );
            let f = Vector3::new(
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
            );
            (body, p, f)
        })
        .collect()
}

/// `fext` per body (body frames) for world forces `f` at body points `p` (body coordinates).
fn to_fext(
    model: &Model,
    data: &Data,
    forces: &[(usize, Vector3<f64>, Vector3<f64>)],
) -> Vec<Force> {
    let mut fext = vec![Force::zero(); model.nbodies()];
    for &(body, p, f) in forces {
        let f_body = data.o_m_i[body].rot.transpose() * f;
        fext[body] += Force::new(p.cross(&f_body), f_body);
    }
    fext
}

/// World positions of the force points at configuration `q`.
fn points_at(
    model: &Model,
    q: &[f64],
    forces: &[(usize, Vector3<f64>, Vector3<f64>)],
) -> Vec<Vector3<f64>> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    forces
        .iter()
        .map(|&(b, p, _)| data.o_m_i[b].act_point(&p))
        .collect()
}

#[test]
fn power_balance_with_armature_viscosity_and_external_forces() {
    for (s, root) in roots().into_iter().enumerate() {
        for seed in 0..3u64 {
            let model = random_tree(200 + 10 * s as u64 + seed, 9, root, true);
            let mut data = Data::new(&model);
            let mut rng = Rng::new(41 + seed);
            let (q, v, _, tau) = random_state(&model, &mut rng);
            let forces = point_forces(&model, &mut rng);
            forward_kinematics(&model, &mut data, &q);
            let fext = to_fext(&model, &data, &forces);
            let qdd = aba(&model, &mut data, &q, &v, &tau, Some(&fext)).clone();
            // Total energy: rigid bodies, the armature's ½ I_a q̇², gravity.
            let energy = |data: &mut Data, s: f64| {
                let qs = step(&model, &q, &v, s);
                let vs: Vec<f64> = (0..model.nv).map(|k| v[k] + s * qdd[k]).collect();
                forward_kinematics_velocity(&model, data, &qs, &vs);
                let arm: f64 = (0..model.nv)
                    .map(|k| 0.5 * model.armature[k] * vs[k] * vs[k])
                    .sum();
                kinetic_energy(&model, data) + potential_energy(&model, data) + arm
            };
            // Step 1e-5: truncation eps² · E''' ≈ 1e-9, round-off 1e-16 · E / eps ≈ 1e-10.
            let eps = 1e-5;
            let rate = (energy(&mut data, eps) - energy(&mut data, -eps)) / (2.0 * eps);
            let p_plus = points_at(&model, &step(&model, &q, &v, eps), &forces);
            let p_minus = points_at(&model, &step(&model, &q, &v, -eps), &forces);
            let ext: f64 = forces
                .iter()
                .enumerate()
                .map(|(k, &(_, _, f))| f.dot(&((p_plus[k] - p_minus[k]) / (2.0 * eps))))
                .sum();
            let joints: f64 = (0..model.nv)
                .map(|k| v[k] * tau[k] - model.damping[k] * v[k] * v[k])
                .sum();
            let power = joints + ext;
            // Central differences: truncation ~ eps² · d³E/dt³ (~1e-10 · 10) and round-off
            // ~1e-16 · E / eps (~1e-10): 1e-7 of the power scale bounds both.
            let scale = 1.0 + joints.abs() + ext.abs();
            assert!(
                (rate - power).abs() < 1e-7 * scale,
                "root {root:?} seed {seed}: dE/dt {rate} vs power {power} (joints {joints}, external {ext})"
            );
            // The terms are not negligible (else the balance would test nothing): each is far
            // above the balance's 1e-7 tolerance (powers in W).
            let visc: f64 = (0..model.nv).map(|k| model.damping[k] * v[k] * v[k]).sum();
            let arm_rate: f64 = (0..model.nv)
                .map(|k| model.armature[k] * v[k] * qdd[k])
                .sum();
            assert!(
                visc > 1e-2 && ext.abs() > 1e-2 && arm_rate.abs() > 1e-3,
                "{visc} {ext} {arm_rate}"
            );
        }
    }
}

#[test]
fn free_tree_momentum_rate_is_the_external_wrench() {
    for seed in 0..4u64 {
        let model = random_tree(300 + seed, 8, Some(JointKind::Free), true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(51 + seed);
        let (q, v, _, mut tau) = random_state(&model, &mut rng);
        // The free joint is unactuated; every other torque is internal.
        tau[..6].fill(0.0);
        let forces = point_forces(&model, &mut rng);
        forward_kinematics(&model, &mut data, &q);
        let fext = to_fext(&model, &data, &forces);
        let qdd = aba(&model, &mut data, &q, &v, &tau, Some(&fext)).clone();
        let h_at = |data: &mut Data, s: f64| {
            let qs = step(&model, &q, &v, s);
            let vs: Vec<f64> = (0..model.nv).map(|k| v[k] + s * qdd[k]).collect();
            centroidal_momentum(&model, data, &qs, &vs).to_vector()
        };
        // Step as in the power balance.
        let eps = 1e-5;
        let rate = (h_at(&mut data, eps) - h_at(&mut data, -eps)) / (2.0 * eps);
        let mass = model.moving_mass();
        let c = center_of_mass(&model, &mut data, &q);
        let points = points_at(&model, &q, &forces);
        let mut want_lin = mass * model.gravity;
        let mut want_ang = Vector3::zeros();
        for (k, &(_, _, f)) in forces.iter().enumerate() {
            want_lin += f;
            want_ang += (points[k] - c).cross(&f);
        }
        // Central differences as above: 1e-7 of the wrench scale (~10 N).
        let scale = 1.0 + want_lin.norm() + want_ang.norm();
        let lin = Vector3::new(rate[3], rate[4], rate[5]);
        let ang = Vector3::new(rate[0], rate[1], rate[2]);
        assert!(
            (lin - want_lin).amax() < 1e-7 * scale,
            "seed {seed}: ṗ {lin} vs {want_lin}"
        );
        assert!(
            (ang - want_ang).amax() < 1e-7 * scale,
            "seed {seed}: L̇_G {ang} vs {want_ang}"
        );
        // The joint torques, armature and viscosity really act (q̈ differs without them).
        let qdd0 = aba(&model, &mut data, &q, &v, &vec![0.0; model.nv], Some(&fext)).clone();
        // Torques O(10) N·m on inertias O(1) change q̈ by O(1..10): 1e-2 is far above round-off.
        assert!((&qdd - &qdd0).amax() > 1e-2);
    }
}
