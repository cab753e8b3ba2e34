//! Identities between the algorithms, on random branched trees with fixed, free and
//! wheel-equivalent roots: each can fail only if one of the algorithms is wrong.

mod common;

use common::*;
use gid_rbd::*;
use nalgebra::{DMatrix, Matrix6xX, Vector3};

#[test]
fn aba_inverts_rnea_and_back() {
    for (s, root) in roots().into_iter().enumerate() {
        for dynamics in [false, true] {
            let model = random_tree(10 + s as u64, 12, root, dynamics);
            let mut data = Data::new(&model);
            let mut rng = Rng::new(7);
            for _ in 0..5 {
                let (q, v, a, tau) = random_state(&model, &mut rng);
                let fext = random_forces(&model, &mut rng);
                let t = rnea_with_forces(&model, &mut data, &q, &v, &a, &fext).clone();
                let back = aba(&model, &mut data, &q, &v, t.as_slice(), Some(&fext)).clone();
                // Two O(n) recursions on ~10 bodies with O(1..10) inputs agree to round-off
                // (~1e-13): 1e-10.
                assert!(
                    max_abs(back.as_slice(), &a) < 1e-10,
                    "ABA(RNEA(a)) != a: {}",
                    max_abs(back.as_slice(), &a)
                );
                let qdd = aba(&model, &mut data, &q, &v, &tau, None).clone();
                let t2 = rnea(&model, &mut data, &q, &v, qdd.as_slice()).clone();
                // As above.
                assert!(
                    max_abs(t2.as_slice(), &tau) < 1e-10,
                    "RNEA(ABA(tau)) != tau"
                );
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(20 + s as u64, 10, root, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        let (q, v, _, _) = random_state(&model, &mut rng);
        let h = crba(&model, &mut data, &q).clone();
        // Symmetric by construction up to summation order: a few ulps of O(1) entries.
        assert!((&h - h.transpose()).abs().max() < 1e-14);
        assert!(h.clone().cholesky().is_some(), "H not positive definite");
        // Column k of H is RNEA(q, v, e_k) − RNEA(q, v, 0): linear in a.
        let zero = vec![0.0; model.nv];
        let b = rnea(&model, &mut data, &q, &v, &zero).clone();
        for k in 0..model.nv {
            let mut e = zero.clone();
            e[k] = 1.0;
            let t = rnea(&model, &mut data, &q, &v, &e).clone();
            let col = t - &b;
            // A difference of two RNEA passes (torques O(10)): round-off ~1e-14 per entry, 1e-11
            // bounds it.
            assert!((col - h.column(k)).abs().max() < 1e-11, "column {k}");
        }
        // b = nonlinear effects, g = gravity. The same recursion at zero acceleration through
        // another entry point: round-off on torques O(10) (measured 0: the same operations);
        // 1e-12.
        let nle = nonlinear_effects(&model, &mut data, &q, &v).clone();
        assert!((nle - &b).abs().max() < 1e-12);
        let g = gravity(&model, &mut data, &q).clone();
        let g2 = rnea(&model, &mut data, &q, &zero, &zero).clone();
        // The same pass, another entry point: round-off only (entries O(10)).
        assert!((g - g2).abs().max() < 1e-12);
    }
}

/// World position and rotation of a frame at configuration `q`.
fn frame_pose(model: &Model, data: &mut Data, q: &[f64], frame: usize) -> Se3 {
    forward_kinematics(model, data, q);
    update_frame_placements(model, data);
    data.o_m_f[frame]
}

#[test]
fn frame_jacobians_match_finite_differences_through_integrate() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(30 + s as u64, 10, root, false);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(5);
        let (q, _, _, _) = random_state(&model, &mut rng);
        // Central differences: truncation ~eps² ≈ 1e-12, round-off ~1e-16 / eps ≈ 1e-10.
        let eps = 1e-6;
        for frame in 0..model.frames.len() {
            compute_joint_jacobians(&model, &mut data, &q);
            let mut j = Matrix6xX::zeros(model.nv);
            frame_jacobian(
                &model,
                &data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            );
            let mut jl = Matrix6xX::zeros(model.nv);
            frame_jacobian(&model, &data, frame, ReferenceFrame::Local, &mut jl);
            let mut jw = Matrix6xX::zeros(model.nv);
            frame_jacobian(&model, &data, frame, ReferenceFrame::World, &mut jw);
            let m0 = frame_pose(&model, &mut data, &q, frame);
            for k in 0..model.nv {
                let mut e = vec![0.0; model.nv];
                e[k] = 1.0;
                let mp = frame_pose(&model, &mut data, &step(&model, &q, &e, eps), frame);
                let mm = frame_pose(&model, &mut data, &step(&model, &q, &e, -eps), frame);
                let dp = (mp.trans - mm.trans) / (2.0 * eps);
                // World angular velocity: R(+)R(−)ᵀ ≈ I + 2ε[ω]×.
                let dr = mp.rot * mm.rot.transpose();
                let w = Vector3::new(
                    dr[(2, 1)] - dr[(1, 2)],
                    dr[(0, 2)] - dr[(2, 0)],
                    dr[(1, 0)] - dr[(0, 1)],
                ) / (4.0 * eps);
                let col = j.column(k);
                // Central differences (eps = 1e-6, positions O(1)): error ~1e-10; 1e-7 is far below
                // a wrong column (O(0.1)).
                assert!(
                    (Vector3::new(col[3], col[4], col[5]) - dp).norm() < 1e-7,
                    "frame {frame} dof {k} linear"
                );
                assert!(
                    (Vector3::new(col[0], col[1], col[2]) - w).norm() < 1e-7,
                    "frame {frame} dof {k} angular"
                );
                // Local = rotate the world-aligned one into the frame.
                let wl = m0.rot.transpose() * Vector3::new(col[0], col[1], col[2]);
                let vl = m0.rot.transpose() * Vector3::new(col[3], col[4], col[5]);
                let cl = jl.column(k);
                // A rotation of the same numbers: round-off only.
                assert!((Vector3::new(cl[0], cl[1], cl[2]) - wl).norm() < 1e-12);
                assert!((Vector3::new(cl[3], cl[4], cl[5]) - vl).norm() < 1e-12);
                // World = velocity of the point at the world origin.
                let cw = jw.column(k);
                let vo = Vector3::new(col[3], col[4], col[5])
                    - Vector3::new(col[0], col[1], col[2]).cross(&m0.trans);
                assert!((Vector3::new(cw[3], cw[4], cw[5]) - vo).norm() < 1e-12);
            }
        }
    }
}

#[test]
fn bias_acceleration_matches_finite_differences() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(40 + s as u64, 10, root, false);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        let (q, v, _, _) = random_state(&model, &mut rng);
        let zero = vec![0.0; model.nv];
        // Central differences: truncation ~eps² ≈ 1e-12, round-off ~1e-16 / eps ≈ 1e-10.
        let eps = 1e-6;
        let jv = |data: &mut Data, q: &[f64], frame: usize| {
            compute_joint_jacobians(&model, data, q);
            let mut j = Matrix6xX::zeros(model.nv);
            frame_jacobian(
                &model,
                data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            );
            j * nalgebra::DVector::from_column_slice(&v)
        };
        for frame in 0..model.frames.len() {
            forward_kinematics_with(&model, &mut data, &q, &v, &zero);
            let f = &model.frames[frame];
            let bias = body_point_bias_acceleration(
                &data,
                f.body,
                &f.placement,
                ReferenceFrame::LocalWorldAligned,
            );
            let plus = jv(&mut data, &step(&model, &q, &v, eps), frame);
            let minus = jv(&mut data, &step(&model, &q, &v, -eps), frame);
            let fd = (plus - minus) / (2.0 * eps);
            // Central differences of J q̇ (O(1..10)): round-off ~1e-16 · 10 / eps ≈ 1e-9; 1e-6
            // bounds it.
            assert!(
                (fd - bias.to_vector()).norm() < 1e-6,
                "frame {frame}: {} vs {:?}",
                fd,
                bias
            );
        }
    }
}

#[test]
fn power_balance_kinetic_energy_rate_is_v_dot_tau_minus_g() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(50 + s as u64, 10, root, false);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(13);
        let (q, v, _, tau) = random_state(&model, &mut rng);
        let qdd = aba(&model, &mut data, &q, &v, &tau, None).clone();
        let g = gravity(&model, &mut data, &q).clone();
        let power: f64 = (0..model.nv).map(|k| v[k] * (tau[k] - g[k])).sum();
        // d/dt ½ vᵀHv along the motion, by central differences of the state.
        let eps = 1e-6;
        let ke = |data: &mut Data, s: f64| {
            let qs = step(&model, &q, &v, s);
            let vs: Vec<f64> = (0..model.nv).map(|k| v[k] + s * qdd[k]).collect();
            // Velocities stay in the same (body) coordinates for free and planar joints.
            forward_kinematics_velocity(&model, data, &qs, &vs);
            kinetic_energy(&model, data)
        };
        let rate = (ke(&mut data, eps) - ke(&mut data, -eps)) / (2.0 * eps);
        // Central differences of ½ vᵀHv (O(10) J): round-off ~1e-16 · 10 / eps ≈ 1e-9, plus eps²
        // truncation.
        assert!(
            (rate - power).abs() < 1e-6 * (1.0 + power.abs()),
            "dKE/dt {rate} vs power {power}"
        );
        // Kinetic energy also equals ½ vᵀHv.
        let h = crba(&model, &mut data, &q).clone();
        forward_kinematics_velocity(&model, &mut data, &q, &v);
        let vv = nalgebra::DVector::from_column_slice(&v);
        // The same quadratic form summed two ways: round-off only.
        assert!((kinetic_energy(&model, &data) - 0.5 * vv.dot(&(&h * &vv))).abs() < 1e-12);
    }
}

#[test]
fn free_floating_tree_conserves_momentum_without_gravity() {
    let model = random_tree(60, 8, Some(JointKind::Free), false).with_gravity(Vector3::zeros());
    let mut data = Data::new(&model);
    let mut rng = Rng::new(17);
    let (mut q, mut v, _, _) = random_state(&model, &mut rng);
    let zero = vec![0.0; model.nv];
    let h0 = centroidal_momentum(&model, &mut data, &q, &v);
    // RK4 on (q, v) with τ = 0 through integrate, 1 s in 1 ms steps.
    let dt = 1e-3;
    let acc = |data: &mut Data, q: &[f64], v: &[f64]| {
        aba(&model, data, q, v, &zero, None).as_slice().to_vec()
    };
    for _ in 0..1000 {
        let k1a = acc(&mut data, &q, &v);
        let v2: Vec<f64> = (0..model.nv).map(|k| v[k] + 0.5 * dt * k1a[k]).collect();
        let q2 = step(&model, &q, &v, 0.5 * dt);
        let k2a = acc(&mut data, &q2, &v2);
        let v3: Vec<f64> = (0..model.nv).map(|k| v[k] + 0.5 * dt * k2a[k]).collect();
        let q3 = step(&model, &q, &v2, 0.5 * dt);
        let k3a = acc(&mut data, &q3, &v3);
        let v4: Vec<f64> = (0..model.nv).map(|k| v[k] + dt * k3a[k]).collect();
        let q4 = step(&model, &q, &v3, dt);
        let k4a = acc(&mut data, &q4, &v4);
        let vel: Vec<f64> = (0..model.nv)
            .map(|k| (v[k] + 2.0 * v2[k] + 2.0 * v3[k] + v4[k]) / 6.0)
            .collect();
        q = step(&model, &q, &vel, dt);
        normalize(&model, &mut q);
        for k in 0..model.nv {
            v[k] += dt / 6.0 * (k1a[k] + 2.0 * k2a[k] + 2.0 * k3a[k] + k4a[k]);
        }
    }
    let h1 = centroidal_momentum(&model, &mut data, &q, &v);
    // The free joint's velocity lives in the moving body frame, so this RK4 through integrate
    // is not exact; the momentum drift is its integration error over 1000 steps of 1 ms
    // (measured 2.6e-7 of |h| = 29); 1e-6 of the momentum, where a wrong term in the dynamics
    // drifts it by O(1).
    let drift = (h1.to_vector() - h0.to_vector()).norm();
    assert!(
        drift < 1e-6 * (1.0 + h0.to_vector().norm()),
        "momentum drifted by {drift}: {h0:?} -> {h1:?}"
    );
    assert!(h0.to_vector().norm() > 0.1, "the test needs a moving body");
}

#[test]
fn centroidal_quantities_are_consistent() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(70 + s as u64, 9, root, false);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(19);
        let (q, v, _, _) = random_state(&model, &mut rng);
        let ag = centroidal_momentum_matrix(&model, &mut data, &q).clone();
        let vv = nalgebra::DVector::from_column_slice(&v);
        let h = centroidal_momentum(&model, &mut data, &q, &v);
        // A_G v and h_G are the same sums in another order: round-off only.
        assert!((&ag * &vv - h.to_vector()).norm() < 1e-12);
        // Linear momentum = M · J_com v.
        let jc = jacobian_center_of_mass(&model, &mut data, &q).clone();
        let lin = (&jc * &vv) * data.mass;
        // As above: the same sums in another order.
        assert!((lin - h.lin).norm() < 1e-12);
        // Centre-of-mass Jacobian against finite differences.
        let eps = 1e-6;
        for k in 0..model.nv {
            let mut e = vec![0.0; model.nv];
            e[k] = 1.0;
            let cp = center_of_mass(&model, &mut data, &step(&model, &q, &e, eps));
            let cm = center_of_mass(&model, &mut data, &step(&model, &q, &e, -eps));
            // Central differences of positions O(1): round-off ~1e-16 / eps ≈ 1e-10.
            assert!(((cp - cm) / (2.0 * eps) - jc.column(k)).norm() < 1e-8);
        }
        // Bias: d/dt h_G along q ⊕ t v with q̈ = 0.
        center_of_mass(&model, &mut data, &q);
        let bias = centroidal_momentum_bias(&model, &mut data, &q, &v);
        let hp = centroidal_momentum(&model, &mut data, &step(&model, &q, &v, eps), &v);
        let hm = centroidal_momentum(&model, &mut data, &step(&model, &q, &v, -eps), &v);
        let fd = (hp.to_vector() - hm.to_vector()) / (2.0 * eps);
        // Central differences of momenta O(10): round-off ~1e-9 (see the bias test above).
        assert!((fd - bias.to_vector()).norm() < 1e-6, "{fd} vs {bias:?}");
        // From a kinematics pass already done: the CoM Jacobian without recomputing the joint
        // Jacobians, and the linear part of the bias as one sum over the bodies instead of
        // the Newton-Euler sweep, equal the above to round-off (the same terms summed in
        // another order; momenta O(10)).
        forward_kinematics_with(&model, &mut data, &q, &v, &vec![0.0; model.nv]);
        let lin_bias = linear_momentum_bias_from_kinematics(&model, &data);
        assert!(
            (lin_bias - bias.lin).norm() < 1e-12,
            "{lin_bias} vs {}",
            bias.lin
        );
        compute_joint_jacobians(&model, &mut data, &q);
        let jk = jacobian_center_of_mass_from_kinematics(&model, &mut data).clone();
        assert_eq!(jk, jc);
    }
}

#[test]
fn operational_space_matches_dense_inverse() {
    for (s, root) in roots().into_iter().enumerate() {
        let model = random_tree(80 + s as u64, 12, root, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(23);
        let (q, v, _, tau) = random_state(&model, &mut rng);
        let frames: Vec<usize> = (1..model.frames.len()).step_by(4).take(3).collect();
        let rows = 6 * frames.len();
        let mut jac = DMatrix::zeros(rows, model.nv);
        compute_joint_jacobians(&model, &mut data, &q);
        for (n, &f) in frames.iter().enumerate() {
            let mut block = jac.fixed_rows_mut::<6>(6 * n);
            frame_jacobian(
                &model,
                &data,
                f,
                ReferenceFrame::LocalWorldAligned,
                &mut block,
            );
        }
        let zero = vec![0.0; model.nv];
        forward_kinematics_with(&model, &mut data, &q, &v, &zero);
        let mut jdqd = vec![0.0; rows];
        for (n, &f) in frames.iter().enumerate() {
            let fr = &model.frames[f];
            let b = body_point_bias_acceleration(
                &data,
                fr.body,
                &fr.placement,
                ReferenceFrame::LocalWorldAligned,
            );
            jdqd[6 * n..6 * n + 6].copy_from_slice(b.to_vector().as_slice());
        }
        let nle = nonlinear_effects(&model, &mut data, &q, &v).clone();
        let h = crba(&model, &mut data, &q).clone();
        assert!(factorize_mass_matrix(&model, &mut data));
        let mut os = OperationalSpace::new(&model, rows);
        os.compute_inverse_inertia(&model, &data, &jac);
        let f: Vec<f64> = (0..model.nv).map(|k| tau[k] - nle[k]).collect();
        os.compute_bias(&model, &data, &jac, &f, &jdqd);
        let hinv = h.clone().try_inverse().unwrap();
        let dense = &jac * &hinv * jac.transpose();
        // Recursion vs dense J H⁻¹ Jᵀ: round-off times H's condition number (~1e3 on random trees).
        assert!((&os.lambda_inv - &dense).abs().max() < 1e-9 * (1.0 + dense.abs().max()));
        // c = J q̈_free + J̇q̇ with q̈_free from ABA.
        let qdd = aba(&model, &mut data, &q, &v, &tau, None).clone();
        let c = &jac * qdd + nalgebra::DVector::from_column_slice(&jdqd);
        // As Λ⁻¹ above: round-off of H's factorization times its condition number.
        assert!((&os.bias - c).abs().max() < 1e-9);
        // Solving H through the factorization.
        let mut x = tau.clone();
        solve_mass_matrix(&model, &data, &mut x);
        let hx = &h * nalgebra::DVector::from_column_slice(&x);
        // H's sparse factorization and its product: round-off (~1e-13) on O(10) torques.
        assert!(max_abs(hx.as_slice(), &tau) < 1e-10);
    }
}

#[test]
fn wheel_equivalent_joint_has_the_motion_subspace_of_eq_8() {
    let model = random_tree(90, 4, Some(JointKind::Planar), false);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(29);
    let q = random_configuration(&model, &mut rng);
    compute_joint_jacobians(&model, &mut data, &q);
    let base = model.frame_id("root").unwrap();
    let mut jl = Matrix6xX::zeros(model.nv);
    frame_jacobian(&model, &data, base, ReferenceFrame::Local, &mut jl);
    // Ŝ₀ = [e_rz, e_tx] in the base frame (eq. 8), and nothing else moves the base.
    let mut s0 = Matrix6xX::zeros(model.nv);
    s0[(2, 0)] = 1.0;
    s0[(3, 1)] = 1.0;
    // Exact zeros and ones, up to the base's rotation by its own angle: a rounding.
    assert!((jl - s0).abs().max() < 1e-14);
    // World-aligned: forward velocity along the heading θ.
    let mut jw = Matrix6xX::zeros(model.nv);
    frame_jacobian(
        &model,
        &data,
        base,
        ReferenceFrame::LocalWorldAligned,
        &mut jw,
    );
    let th = q[2];
    // cos and sin of the joint angle, copied into J: one rounding at most.
    assert!((jw[(3, 1)] - th.cos()).abs() < 1e-14 && (jw[(4, 1)] - th.sin()).abs() < 1e-14);
    assert!(jw[(2, 0)] == 1.0);
}

#[test]
fn a_model_extended_with_a_free_object_keeps_both_dynamics() {
    // The robot of the paper on its free base, plus a free box added after loading (the object of
    // section III-C in a plant): the box's DOFs come last, the robot's armature is kept, and the
    // two trees do not couple (no joint connects them).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.urdf");
    let robot = Model::from_urdf_file(
        path,
        &UrdfOptions {
            base: BaseKind::Free,
            ..Default::default()
        },
    )
    .unwrap()
    .with_joint_dynamics("l_elbow_pitch", 0.015, 0.1)
    .unwrap();
    let nv0 = robot.nv;
    let mut b = ModelBuilder::from_model(robot.clone());
    let box_inertia = Inertia::new(
        0.3,
        Vector3::zeros(),
        nalgebra::Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 1.5e-3)),
    );
    let id = b
        .add_body(
            0,
            "object_joint",
            JointKind::Free,
            Se3::identity(),
            "object",
            box_inertia,
        )
        .unwrap();
    let m = b.build().unwrap();
    assert_eq!(m.nv, nv0 + 6);
    assert_eq!(m.joints[id].v_index, nv0);
    let e = robot.joint_id("l_elbow_pitch").unwrap();
    assert_eq!(m.armature[robot.joints[e].v_index], 0.015);
    let mut data = Data::new(&m);
    let mut rng = Rng::new(31);
    let (q, v, a, _) = random_state(&m, &mut rng);
    let tau = rnea(&m, &mut data, &q, &v, &a).clone();
    let back = aba(&m, &mut data, &q, &v, tau.as_slice(), None).clone();
    // ABA(RNEA(a)) on 21 DOF: round-off ~1e-13, as on the random trees.
    assert!(max_abs(back.as_slice(), &a) < 1e-10);
    let h = crba(&m, &mut data, &q).clone();
    for r in 0..nv0 {
        for c in nv0..m.nv {
            assert_eq!(h[(r, c)], 0.0, "robot and object are not coupled");
        }
    }
}
