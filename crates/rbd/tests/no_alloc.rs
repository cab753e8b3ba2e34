//! Once `Data` exists, no algorithm allocates: counted by a global allocator around one pass of
//! every per-cycle algorithm on the robot of the paper. (One test function in this binary, so no
//! other test thread allocates while counting.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use gid_rbd::*;
use nalgebra::{DMatrix, Matrix6xX};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn algorithms_do_not_allocate() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/mobile21.urdf");
    let opts = UrdfOptions {
        base: BaseKind::Planar,
        locked_joints: vec!["l_wheel_joint".into(), "r_wheel_joint".into()],
    };
    let model = Model::from_urdf_file(path, &opts).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(1);
    let q = random_configuration(&model, &mut rng);
    let v = rng.vector(model.nv, -1.0, 1.0);
    let a = rng.vector(model.nv, -1.0, 1.0);
    let fext = vec![Force::zero(); model.nbodies()];
    let zero = vec![0.0; model.nv];
    let frames: Vec<usize> = ["head", "l_hand", "r_hand"]
        .iter()
        .map(|n| model.frame_id(n).unwrap())
        .collect();
    let mut jac = DMatrix::zeros(18, model.nv);
    let mut j6 = Matrix6xX::zeros(model.nv);
    let mut os = OperationalSpace::new(&model, 18);
    let mut x = vec![0.0; model.nv];
    let jdqd = vec![0.0; 18];

    ON.store(true, Ordering::SeqCst);
    rnea(&model, &mut data, &q, &v, &a);
    rnea_with_forces(&model, &mut data, &q, &v, &a, &fext);
    gravity(&model, &mut data, &q);
    nonlinear_effects(&model, &mut data, &q, &v);
    aba(&model, &mut data, &q, &v, &a, Some(&fext));
    crba(&model, &mut data, &q);
    factorize_mass_matrix(&model, &mut data);
    solve_mass_matrix(&model, &data, &mut x);
    forward_kinematics_with(&model, &mut data, &q, &v, &zero);
    update_frame_placements(&model, &mut data);
    compute_joint_jacobians(&model, &mut data, &q);
    for (n, &f) in frames.iter().enumerate() {
        frame_jacobian(
            &model,
            &data,
            f,
            ReferenceFrame::LocalWorldAligned,
            &mut jac.fixed_rows_mut::<6>(6 * n),
        );
        frame_jacobian(&model, &data, f, ReferenceFrame::Local, &mut j6);
        let fr = &model.frames[f];
        body_point_bias_acceleration(
            &data,
            fr.body,
            &fr.placement,
            ReferenceFrame::LocalWorldAligned,
        );
    }
    os.compute_inverse_inertia(&model, &data, &jac);
    os.compute_bias(&model, &data, &jac, &a, &jdqd);
    center_of_mass(&model, &mut data, &q);
    jacobian_center_of_mass(&model, &mut data, &q);
    centroidal_momentum_matrix(&model, &mut data, &q);
    centroidal_momentum_bias(&model, &mut data, &q, &v);
    centroidal_momentum(&model, &mut data, &q, &v);
    ON.store(false, Ordering::SeqCst);
    assert_eq!(
        COUNT.load(Ordering::SeqCst),
        0,
        "allocations inside the algorithms"
    );
}
