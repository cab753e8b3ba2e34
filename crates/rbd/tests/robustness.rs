//! What the algorithms do with models and states that have no answer: a singular articulated
//! inertia in ABA is flagged and named (never a silent NaN), a free joint's zero or scaled
//! quaternion is refused, and the reference robots raise neither on random states.

mod common;

use gid_rbd::*;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::path::Path;

fn robot(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
}

/// A two-link arm: `upper` (massive) on `shoulder` about z, then `hand` on `wrist` (a revolute
/// joint about `wrist_axis`) with inertia `hand`.
fn arm(hand: Inertia, wrist_axis: Vector3<f64>) -> Model {
    let mut b = ModelBuilder::new("arm", "world");
    let upper = b
        .add_body(
            0,
            "shoulder",
            JointKind::Revolute { axis: Vector3::z() },
            Se3::identity(),
            "upper",
            Inertia::new(
                1.0,
                Vector3::new(0.2, 0.0, 0.0),
                Matrix3::from_diagonal_element(0.01),
            ),
        )
        .unwrap();
    b.add_body(
        upper,
        "wrist",
        JointKind::Revolute { axis: wrist_axis },
        Se3::from_translation(Vector3::new(0.4, 0.0, 0.0)),
        "hand",
        hand,
    )
    .unwrap();
    b.build().unwrap()
}

/// `H⁻¹ (τ − b)` by the mass matrix: the forward dynamics ABA must agree with.
fn forward_by_crba(m: &Model, q: &[f64], v: &[f64], tau: &[f64]) -> DVector<f64> {
    let mut d = Data::new(m);
    let b = nonlinear_effects(m, &mut d, q, v).clone();
    let h: DMatrix<f64> = crba(m, &mut d, q).clone();
    h.lu()
        .solve(&(DVector::from_column_slice(tau) - b))
        .unwrap()
}

#[test]
fn a_massless_leaf_is_named_not_nan() {
    for hand in [
        Inertia::zero(),
        // A point mass on the wrist axis: no inertia about it either.
        Inertia::new(0.5, Vector3::new(0.0, 0.0, 0.1), Matrix3::zeros()),
    ] {
        let m = arm(hand, Vector3::z());
        let mut d = Data::new(&m);
        let (q, v, tau) = ([0.3, -0.2], [0.5, 1.0], [0.1, 0.0]);
        aba(&m, &mut d, &q, &v, &tau, None);
        assert_eq!(
            d.aba_singular,
            Some(2),
            "the wrist drives nothing about its axis"
        );
        let e = aba_checked(&m, &mut d, &q, &v, &tau, None).unwrap_err();
        assert_eq!(e.joint, "wrist");
        assert!(e.to_string().contains("joint 'wrist'"), "{e}");
        // The mass matrix agrees that the wrist's row is empty: H is singular.
        let h = crba(&m, &mut d, &q).clone();
        // A massless wrist: the entry is a sum of exact zeros.
        assert!(h[(1, 1)].abs() < 1e-15, "{h}");
    }
}

#[test]
fn armature_or_an_off_axis_mass_makes_the_same_leaf_regular() {
    let (q, v, tau) = ([0.3, -0.2], [0.5, 1.0], [0.1, -0.05]);
    // Armature on the wrist: D = armature.
    let m = arm(Inertia::zero(), Vector3::z())
        .with_joint_dynamics("wrist", 0.02, 0.0)
        .unwrap();
    let mut d = Data::new(&m);
    let qdd = aba_checked(&m, &mut d, &q, &v, &tau, None).unwrap().clone();
    let want = forward_by_crba(&m, &q, &v, &tau);
    // Two exact methods on a 2-DOF arm: round-off only (~1e-14).
    assert!((qdd - &want).norm() < 1e-10, "{want}");
    // A point mass off the wrist axis: a real moment of inertia about it.
    let m = arm(
        Inertia::new(0.5, Vector3::new(0.1, 0.0, 0.0), Matrix3::zeros()),
        Vector3::z(),
    );
    let mut d = Data::new(&m);
    let qdd = aba_checked(&m, &mut d, &q, &v, &tau, None).unwrap().clone();
    let want = forward_by_crba(&m, &q, &v, &tau);
    // A point mass, no rotational inertia: D = m r² = 5e-3 is small, so ABA's round-off grows
    // by 1/D; 1e-9 relative still bounds it with margin.
    assert!(
        (&qdd - &want).norm() < 1e-9 * (1.0 + want.norm()),
        "{qdd} vs {want}"
    );
    // A tiny but real link (1 g, 1 mm off the axis: 1e-9 kg·m²) is not singular.
    let m = arm(
        Inertia::new(1e-3, Vector3::new(1e-3, 0.0, 0.0), Matrix3::zeros()),
        Vector3::z(),
    );
    let mut d = Data::new(&m);
    assert!(aba_checked(&m, &mut d, &q, &v, &tau, None).is_ok());
}

#[test]
fn a_massless_free_body_is_named() {
    let mut b = ModelBuilder::new("ghost", "world");
    b.add_body(
        0,
        "root_joint",
        JointKind::Free,
        Se3::identity(),
        "ghost",
        Inertia::zero(),
    )
    .unwrap();
    let m = b.build().unwrap();
    let mut d = Data::new(&m);
    let q = neutral(&m);
    let e = aba_checked(&m, &mut d, &q, &[0.0; 6], &[0.0; 6], None).unwrap_err();
    assert_eq!(e.joint, "root_joint");
    // A point mass on a free joint can translate but not rotate: still singular.
    let mut b = ModelBuilder::new("point", "world");
    b.add_body(
        0,
        "root_joint",
        JointKind::Free,
        Se3::identity(),
        "point",
        Inertia::new(1.0, Vector3::zeros(), Matrix3::zeros()),
    )
    .unwrap();
    let m = b.build().unwrap();
    let mut d = Data::new(&m);
    assert!(aba_checked(&m, &mut d, &q, &[0.0; 6], &[0.0; 6], None).is_err());
}

#[test]
fn the_reference_robots_are_never_flagged() {
    let cases = [
        ("panda.urdf", BaseKind::Fixed, vec![]),
        ("humanoid38.urdf", BaseKind::Free, vec![]),
        (
            "mobile21.urdf",
            BaseKind::Planar,
            vec!["l_wheel_joint".to_string(), "r_wheel_joint".to_string()],
        ),
        ("mobile21.urdf", BaseKind::Free, vec![]),
    ];
    for (file, base, locked_joints) in cases {
        let m = Model::from_urdf_file(
            robot(file),
            &UrdfOptions {
                base,
                locked_joints,
            },
        )
        .unwrap();
        let mut d = Data::new(&m);
        let mut rng = Rng::new(11);
        for _ in 0..50 {
            let q = random_configuration(&m, &mut rng);
            let v = rng.vector(m.nv, -2.0, 2.0);
            let tau = rng.vector(m.nv, -5.0, 5.0);
            let qdd = aba_checked(&m, &mut d, &q, &v, &tau, None)
                .unwrap_or_else(|e| panic!("{file}: {e}"));
            assert!(qdd.iter().all(|x| x.is_finite()));
        }
    }
    // And random trees of every root kind.
    for (seed, root) in [
        (1, None),
        (2, Some(JointKind::Free)),
        (3, Some(JointKind::Planar)),
    ] {
        let m = common::random_tree(seed, 12, root, false);
        let mut d = Data::new(&m);
        let mut rng = Rng::new(seed);
        let q = random_configuration(&m, &mut rng);
        let v = rng.vector(m.nv, -1.0, 1.0);
        assert!(aba_checked(&m, &mut d, &q, &v, &v, None).is_ok());
    }
}

#[test]
fn a_free_joint_quaternion_must_be_unit() {
    let m = Model::from_urdf_file(
        robot("humanoid38.urdf"),
        &UrdfOptions {
            base: BaseKind::Free,
            ..Default::default()
        },
    )
    .unwrap();
    let mut q = neutral(&m);
    check_configuration(&m, &q).unwrap();
    // A hand-written 4-digit quaternion passes.
    q[3..7].copy_from_slice(&[0.0, 0.0, 0.6, 0.8001]);
    check_configuration(&m, &q).unwrap();
    for (quat, norm_is) in [
        ([0.0; 4], Some(0.0)),
        ([0.0, 0.0, 0.0, 2.0], Some(2.0)),
        ([1e200, 0.0, 0.0, 1e200], Some(1e200 * 2f64.sqrt())),
        ([f64::NAN, 0.0, 0.0, 1.0], None),
    ] {
        q[3..7].copy_from_slice(&quat);
        let e = check_configuration(&m, &q).unwrap_err();
        match &e {
            StateError::Quaternion { joint, index, norm } => {
                assert_eq!((joint.as_str(), *index), ("root_joint", 3));
                if let Some(n) = norm_is {
                    // The reported norm is the one computed from the same four numbers: a few ulps.
                    assert!((norm - n).abs() <= 1e-12 * n.max(1.0), "{norm} vs {n}");
                }
            }
            StateError::NotFinite { index, .. } => assert_eq!(*index, 3),
            other => panic!("{other}"),
        }
        let text = e.to_string();
        assert!(text.contains("q[3"), "{text}");
    }
    q[3..7].copy_from_slice(&[0.0, 0.0, 0.0, 0.0]);
    let text = check_configuration(&m, &q).unwrap_err().to_string();
    assert!(
        text.contains("root_joint") && text.contains("unit quaternion"),
        "{text}"
    );
}
