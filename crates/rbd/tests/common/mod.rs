//! Random tree models for the identity tests.
#![allow(dead_code)]

use gid_rbd::*;
use nalgebra::{Matrix3, Vector3};

/// A random rigid-body inertia (positive definite, physical).
pub fn random_inertia(rng: &mut Rng) -> Inertia {
    let mass = rng.uniform(0.2, 3.0);
    let com = Vector3::new(
        rng.uniform(-0.1, 0.1),
        rng.uniform(-0.1, 0.1),
        rng.uniform(-0.1, 0.1),
    );
    // Principal moments from a random box, rotated randomly.
    let (a, b, c) = (
        rng.uniform(0.05, 0.4),
        rng.uniform(0.05, 0.4),
        rng.uniform(0.05, 0.4),
    );
    let d = Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b))
        * (mass / 12.0);
    let r = Se3::from_xyz_rpy(
        [0.0; 3],
        [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        ],
    )
    .rot;
    Inertia::new(mass, com, r * d * r.transpose())
}

/// A random placement within ±0.3 m.
pub fn random_placement(rng: &mut Rng) -> Se3 {
    Se3::from_xyz_rpy(
        [
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        ],
        [
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        ],
    )
}

/// A random branched tree of `n` 1-DOF joints (revolute and prismatic, random axes) on a root
/// of kind `root` (`None` for a fixed base). Armature and damping when `dynamics` is set.
pub fn random_tree(seed: u64, n: usize, root: Option<JointKind>, dynamics: bool) -> Model {
    let mut rng = Rng::new(seed);
    let mut b = ModelBuilder::new("random", "world");
    let mut bodies = vec![0usize];
    if let Some(k) = root {
        let id = b
            .add_body(
                0,
                "root_joint",
                k,
                Se3::identity(),
                "root",
                random_inertia(&mut rng),
            )
            .unwrap();
        bodies = vec![id];
    }
    for i in 0..n {
        let parent = bodies[(rng.next_u64() % bodies.len() as u64) as usize];
        let axis = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let kind = if rng.next_f64() < 0.75 {
            JointKind::Revolute { axis }
        } else {
            JointKind::Prismatic { axis }
        };
        let id = b
            .add_body(
                parent,
                &format!("j{i}"),
                kind,
                random_placement(&mut rng),
                &format!("b{i}"),
                random_inertia(&mut rng),
            )
            .unwrap();
        bodies.push(id);
        if rng.next_f64() < 0.3 {
            b.add_frame(&format!("tool{i}"), id, random_placement(&mut rng), 0.0)
                .unwrap();
        }
    }
    let mut m = b.build().unwrap();
    if dynamics {
        let names: Vec<String> = m.joints.iter().skip(1).map(|j| j.name.clone()).collect();
        for (k, name) in names.iter().enumerate() {
            if name != "root_joint" {
                m = m
                    .with_joint_dynamics(name, 0.01 * (k as f64 + 1.0), 0.05)
                    .unwrap();
            }
        }
    }
    m
}

/// A random state (q, v, a, tau).
pub fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = random_configuration(model, rng);
    let v = rng.vector(model.nv, -1.0, 1.0);
    let a = rng.vector(model.nv, -1.0, 1.0);
    let tau = rng.vector(model.nv, -1.0, 1.0);
    (q, v, a, tau)
}

/// Random external forces, one per body.
pub fn random_forces(model: &Model, rng: &mut Rng) -> Vec<Force> {
    (0..model.nbodies())
        .map(|_| {
            Force::new(
                Vector3::from(
                    rng.vector(3, -1.0, 1.0)
                        .as_slice()
                        .try_into()
                        .map(|a: [f64; 3]| a)
                        .unwrap(),
                ),
                Vector3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ),
            )
        })
        .collect()
}

/// `q ⊕ (s · dv)`.
pub fn step(model: &Model, q: &[f64], dv: &[f64], s: f64) -> Vec<f64> {
    let scaled: Vec<f64> = dv.iter().map(|x| x * s).collect();
    let mut out = vec![0.0; model.nq];
    integrate(model, q, &scaled, &mut out);
    out
}

/// The three root kinds to test every identity on.
pub fn roots() -> [Option<JointKind>; 3] {
    [None, Some(JointKind::Free), Some(JointKind::Planar)]
}

pub fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
