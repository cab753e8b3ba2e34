//! Criterion benches of the dynamics algorithms on the robot of the paper (wheel-equivalent
//! base, nv = 21), the TALOS-sized humanoid38 (free base, nv = 38) and the Panda arm (nv = 9), over
//! seeded random states. `cargo bench -p gid-rbd --bench dynamics`.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use gid_rbd::*;
use nalgebra::DMatrix;

struct Case {
    name: &'static str,
    model: Model,
    /// Frames for the operational-space bench.
    osim_frames: Vec<usize>,
}

fn load(file: &str, base: BaseKind, locked: &[&str]) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(file);
    let opts = UrdfOptions {
        base,
        locked_joints: locked.iter().map(|s| s.to_string()).collect(),
    };
    Model::from_urdf_file(path, &opts).expect("robot model")
}

fn cases() -> Vec<Case> {
    let robot = load(
        "mobile21.urdf",
        BaseKind::Planar,
        &["l_wheel_joint", "r_wheel_joint"],
    );
    let rf: Vec<usize> = ["head", "l_hand", "r_hand"]
        .iter()
        .map(|n| robot.frame_id(n).unwrap())
        .collect();
    let humanoid = load("humanoid38.urdf", BaseKind::Free, &[]);
    let hf: Vec<usize> = ["torso_2_link", "arm_left_7_link", "arm_right_7_link"]
        .iter()
        .map(|n| humanoid.frame_id(n).unwrap())
        .collect();
    let panda = load("panda.urdf", BaseKind::Fixed, &[]);
    let pf = vec![panda.frame_id("panda_hand").unwrap()];
    vec![
        Case {
            name: "mobile21",
            model: robot,
            osim_frames: rf,
        },
        Case {
            name: "humanoid38",
            model: humanoid,
            osim_frames: hf,
        },
        Case {
            name: "panda",
            model: panda,
            osim_frames: pf,
        },
    ]
}

fn bench(c: &mut Criterion) {
    for case in cases() {
        let m = &case.model;
        let mut d = Data::new(m);
        let mut rng = Rng::new(42);
        let n = 32;
        let states: Vec<_> = (0..n)
            .map(|_| {
                (
                    random_configuration(m, &mut rng),
                    rng.vector(m.nv, -1.0, 1.0),
                    rng.vector(m.nv, -1.0, 1.0),
                )
            })
            .collect();
        let mut k = 0;
        let mut next = || {
            k = (k + 1) % n;
            k
        };
        let mut g = c.benchmark_group(case.name);
        g.bench_function("rnea", |b| {
            b.iter(|| {
                let s = &states[next()];
                black_box(rnea(m, &mut d, &s.0, &s.1, &s.2)[0])
            })
        });
        g.bench_function("crba", |b| {
            b.iter(|| {
                let s = &states[next()];
                black_box(crba(m, &mut d, &s.0)[(0, 0)])
            })
        });
        g.bench_function("aba", |b| {
            b.iter(|| {
                let s = &states[next()];
                black_box(aba(m, &mut d, &s.0, &s.1, &s.2, None)[0])
            })
        });
        g.bench_function("jacobians", |b| {
            b.iter(|| {
                let s = &states[next()];
                compute_joint_jacobians(m, &mut d, &s.0);
                black_box(d.joint_jacobian[(0, 0)])
            })
        });
        g.bench_function("com", |b| {
            b.iter(|| {
                let s = &states[next()];
                black_box(center_of_mass(m, &mut d, &s.0))
            })
        });
        // Λ⁻¹ and c for the stacked 6D frames, H factorized, J and J̇q̇ from scratch.
        let rows = 6 * case.osim_frames.len();
        let mut os = OperationalSpace::new(m, rows);
        let mut jac = DMatrix::zeros(rows, m.nv);
        let mut jdqd = vec![0.0; rows];
        let zero = vec![0.0; m.nv];
        let mut f = vec![0.0; m.nv];
        g.bench_function("osim", |b| {
            b.iter(|| {
                let s = &states[next()];
                crba(m, &mut d, &s.0);
                factorize_mass_matrix(m, &mut d);
                let nle = nonlinear_effects(m, &mut d, &s.0, &s.1);
                for (fk, (t, b)) in f.iter_mut().zip(s.2.iter().zip(nle.iter())) {
                    *fk = t - b;
                }
                forward_kinematics_with(m, &mut d, &s.0, &s.1, &zero);
                fill_joint_jacobians(m, &mut d);
                for (n, &fr) in case.osim_frames.iter().enumerate() {
                    let frame = &m.frames[fr];
                    body_point_jacobian(
                        m,
                        &d,
                        frame.body,
                        &frame.placement,
                        ReferenceFrame::LocalWorldAligned,
                        &mut jac.fixed_rows_mut::<6>(6 * n),
                    );
                    let a = body_point_bias_acceleration(
                        &d,
                        frame.body,
                        &frame.placement,
                        ReferenceFrame::LocalWorldAligned,
                    );
                    jdqd[6 * n..6 * n + 6].copy_from_slice(a.to_vector().as_slice());
                }
                os.compute_inverse_inertia(m, &d, &jac);
                os.compute_bias(m, &d, &jac, &f, &jdqd);
                black_box(os.lambda_inv[(0, 0)] + os.bias[0])
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
