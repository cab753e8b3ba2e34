//! [`Data`]: every buffer the algorithms write, made once per model.
//!
//! Spatial quantities of body `i` are in body `i`'s own frame unless the field says "world".

use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3};

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};

/// Results and scratch space of the algorithms for one [`Model`].
#[derive(Clone, Debug)]
pub struct Data {
    /// Pose of body `i` in its parent body (`forward_kinematics`).
    pub li_m_i: Vec<Se3>,
    /// Pose of body `i` in the world (`forward_kinematics`).
    pub o_m_i: Vec<Se3>,
    /// Pose of frame `k` in the world (`update_frame_placements`).
    pub o_m_f: Vec<Se3>,
    /// Spatial velocity of body `i`, body frame (`forward_kinematics_with`, `rnea`).
    pub v: Vec<Motion>,
    /// Spatial acceleration of body `i`, body frame, gravity excluded (`forward_kinematics_with`).
    /// Inside `rnea` it temporarily holds the acceleration offset by gravity.
    pub a: Vec<Motion>,
    /// Spatial force transmitted by joint `i` to body `i`, body frame (`rnea`).
    pub f: Vec<Force>,
    /// Joint forces (`rnea`).
    pub tau: DVector<f64>,
    /// Generalized gravity `g(q)` (`gravity`).
    pub g: DVector<f64>,
    /// Nonlinear effects `b(q, q̇)`: Coriolis, centrifugal, gravity and viscosity (`nonlinear_effects`).
    pub nle: DVector<f64>,
    /// Joint accelerations (`aba`).
    pub ddq: DVector<f64>,
    /// Joint-space inertia matrix `H`, symmetric, armature included (`crba`).
    pub mass_matrix: DMatrix<f64>,
    /// Joint Jacobian columns in world coordinates at the world origin ("WORLD" reference), one
    /// column per DOF (`compute_joint_jacobians`).
    pub joint_jacobian: Matrix6xX<f64>,
    /// Composite (subtree) inertia of body `i`, body frame (`crba`), or world frame
    /// (`centroidal_momentum_matrix`).
    pub composite: Vec<Inertia>,
    /// Composite inertia of the subtree of body `i` about the world origin, world axes (`crba`).
    pub(crate) world_composite: Vec<crate::crba::WorldInertia>,
    /// For each body, one past the last DOF of its subtree, whose DOFs are then
    /// `v_index..subtree_dof_end[i]`; empty when some subtree's DOFs are not one such range
    /// (`crba` then walks the DOF parent chains). Fixed by the model's topology.
    pub(crate) subtree_dof_end: Vec<usize>,
    /// The spatial force `Iᶜ S` of each DOF, world (`crba`): six values per DOF, DOF `c` at
    /// `6 c..6 c + 6`, so that the forces of a subtree's DOFs are contiguous.
    pub(crate) crba_force: Vec<f64>,
    /// Centre of mass of the subtree of body `i`, world (`center_of_mass`).
    pub subtree_com: Vec<Vector3<f64>>,
    /// Mass of the subtree of body `i` (`center_of_mass`).
    pub subtree_mass: Vec<f64>,
    /// Centre of mass of the whole model, world (`center_of_mass`).
    pub com: Vector3<f64>,
    /// Mass of the moving bodies (`center_of_mass`).
    pub mass: f64,
    /// Jacobian of the centre of mass, world (`jacobian_center_of_mass`).
    pub com_jacobian: Matrix3xX<f64>,
    /// Centroidal momentum matrix `A_G`, `[angular; linear]` about the centre of mass,
    /// world-aligned (`centroidal_momentum_matrix`).
    pub centroidal_matrix: Matrix6xX<f64>,
    /// The joint (body index) whose articulated inertia `D = Sᵀ Iᴬ S` was singular in the last
    /// [`crate::aba`] call, the one nearest the leaves; `None` when every `D` was invertible.
    /// When set, `ddq` holds non-finite values on that joint and the joints it hangs from, and
    /// [`crate::aba_checked`] returns an error naming the joint.
    pub aba_singular: Option<usize>,
    /// Articulated inertias, world axes about the world origin (`aba`).
    pub(crate) ia: Vec<Matrix6<f64>>,
    /// Articulated bias forces, world (`aba`).
    pub(crate) pa: Vec<Force>,
    /// Body velocities, world (`aba`).
    pub(crate) ov: Vec<Motion>,
    /// Velocity-product accelerations, then accelerations offset by gravity, world (`aba`).
    pub(crate) oa: Vec<Motion>,
    /// Motion subspace columns, world, one per DOF (`aba`).
    pub(crate) aba_s: Matrix6xX<f64>,
    /// `U = I^A S`, one column per DOF (`aba`).
    pub(crate) u: Matrix6xX<f64>,
    /// `D⁻¹` per body, top-left `nv_i × nv_i` block used (`aba`).
    pub(crate) dinv: Vec<Matrix6<f64>>,
    /// `u = τ − Sᵀ p` (`aba`).
    pub(crate) uu: DVector<f64>,
    /// `L` (strict lower part) and `D` (diagonal) of `H = Lᵀ D L` (`factorize_mass_matrix`).
    pub ltdl: DMatrix<f64>,
}

impl Data {
    /// Allocates every buffer for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.nbodies();
        let nv = model.nv;
        Data {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            tau: DVector::zeros(nv),
            g: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            joint_jacobian: Matrix6xX::zeros(nv),
            composite: vec![Inertia::zero(); nb],
            world_composite: vec![crate::crba::WorldInertia::zero(); nb],
            subtree_dof_end: crate::crba::subtree_dof_ranges(model),
            crba_force: vec![0.0; 6 * nv],
            subtree_com: vec![Vector3::zeros(); nb],
            subtree_mass: vec![0.0; nb],
            com: Vector3::zeros(),
            mass: model.moving_mass(),
            com_jacobian: Matrix3xX::zeros(nv),
            centroidal_matrix: Matrix6xX::zeros(nv),
            aba_singular: None,
            ia: vec![Matrix6::zeros(); nb],
            pa: vec![Force::zero(); nb],
            ov: vec![Motion::zero(); nb],
            oa: vec![Motion::zero(); nb],
            aba_s: Matrix6xX::zeros(nv),
            u: Matrix6xX::zeros(nv),
            dinv: vec![Matrix6::zeros(); nb],
            uu: DVector::zeros(nv),
            ltdl: DMatrix::zeros(nv, nv),
        }
    }
}
