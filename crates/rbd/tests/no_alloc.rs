//! Once `Data` exists, no algorithm allocates: counted by a global allocator around one pass of
//! every per-cycle algorithm on the robot of the paper with each base kind (the wheel-equivalent
//! planar joint, a fixed base, a free floating base: each has its own joint code in every
//! algorithm), and on the free-floating humanoid. Only the counting thread's allocations count
//! (the test harness's own threads allocate when they like, more so on a loaded machine).

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{assert_counter_counts, count};
use gid_rbd::*;
use nalgebra::{DMatrix, Matrix6xX};

#[test]
fn algorithms_do_not_allocate() {
    assert_counter_counts();

    let robots = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let cases = [
        (
            "mobile21.urdf",
            BaseKind::Planar,
            true,
            ["head", "l_hand", "r_hand"],
        ),
        (
            "mobile21.urdf",
            BaseKind::Fixed,
            false,
            ["head", "l_hand", "r_hand"],
        ),
        (
            "mobile21.urdf",
            BaseKind::Free,
            false,
            ["head", "l_hand", "r_hand"],
        ),
        (
            "humanoid38.urdf",
            BaseKind::Free,
            false,
            ["left_sole", "right_sole", "left_hand_tool"],
        ),
    ];
    for (file, base, lock_wheels, frame_names) in cases {
        let opts = UrdfOptions {
            base,
            locked_joints: if lock_wheels {
                vec!["l_wheel_joint".into(), "r_wheel_joint".into()]
            } else {
                vec![]
            },
        };
        let model = Model::from_urdf_file(robots.join(file), &opts).unwrap();
        let n = count_one_pass(&model, &frame_names);
        assert_eq!(
            n, 0,
            "{file} ({base:?} base): {n} allocations inside the algorithms"
        );
    }
}

/// Allocations during one pass of every per-cycle algorithm (setup excluded).
fn count_one_pass(model: &Model, frame_names: &[&str]) -> usize {
    let mut data = Data::new(model);
    let mut rng = Rng::new(1);
    let q = random_configuration(model, &mut rng);
    let v = rng.vector(model.nv, -1.0, 1.0);
    let a = rng.vector(model.nv, -1.0, 1.0);
    let fext = vec![Force::zero(); model.nbodies()];
    let zero = vec![0.0; model.nv];
    let frames: Vec<usize> = frame_names
        .iter()
        .map(|n| model.frame_id(n).unwrap())
        .collect();
    let mut jac = DMatrix::zeros(18, model.nv);
    let mut j6 = Matrix6xX::zeros(model.nv);
    let mut os = OperationalSpace::new(model, 18);
    let mut x = vec![0.0; model.nv];
    let jdqd = vec![0.0; 18];
    let mut q_out = vec![0.0; model.nq];
    let mut dq = vec![0.0; model.nv];

    count(|| {
        rnea(model, &mut data, &q, &v, &a);
        rnea_with_forces(model, &mut data, &q, &v, &a, &fext);
        gravity(model, &mut data, &q);
        nonlinear_effects(model, &mut data, &q, &v);
        aba(model, &mut data, &q, &v, &a, Some(&fext));
        aba(model, &mut data, &q, &v, &a, None);
        crba(model, &mut data, &q);
        factorize_mass_matrix(model, &mut data);
        solve_mass_matrix(model, &data, &mut x);
        forward_kinematics(model, &mut data, &q);
        forward_kinematics_velocity(model, &mut data, &q, &v);
        forward_kinematics_with(model, &mut data, &q, &v, &zero);
        update_frame_placements(model, &mut data);
        compute_joint_jacobians(model, &mut data, &q);
        fill_joint_jacobians(model, &mut data);
        for (n, &f) in frames.iter().enumerate() {
            frame_jacobian(
                model,
                &data,
                f,
                ReferenceFrame::LocalWorldAligned,
                &mut jac.fixed_rows_mut::<6>(6 * n),
            );
            frame_jacobian(model, &data, f, ReferenceFrame::Local, &mut j6);
            let fr = &model.frames[f];
            body_point_jacobian(
                model,
                &data,
                fr.body,
                &fr.placement,
                ReferenceFrame::LocalWorldAligned,
                &mut j6,
            );
            body_point_velocity(&data, fr.body, &fr.placement, ReferenceFrame::Local);
            body_point_bias_acceleration(
                &data,
                fr.body,
                &fr.placement,
                ReferenceFrame::LocalWorldAligned,
            );
        }
        os.compute_inverse_inertia(model, &data, &jac);
        os.compute_bias(model, &data, &jac, &a, &jdqd);
        center_of_mass(model, &mut data, &q);
        jacobian_center_of_mass(model, &mut data, &q);
        centroidal_momentum_matrix(model, &mut data, &q);
        centroidal_momentum_bias(model, &mut data, &q, &v);
        centroidal_momentum(model, &mut data, &q, &v);
        kinetic_energy(model, &data);
        potential_energy(model, &data);
        integrate(model, &q, &v, &mut q_out);
        difference(model, &q, &q_out, &mut dq);
    })
}
