//! The immutable [`Model`] of a branched rigid-body system and the [`ModelBuilder`] that makes it.
//!
//! Bodies are numbered with the world as body 0 and `parent(i) < i`. Each body `i ≥ 1` is
//! attached to its parent by exactly one moving joint (fixed joints are merged away, their child
//! links kept as [`Frame`]s). The body frame of body `i` is its joint's child frame.

use std::collections::HashSet;

use nalgebra::{DVector, Matrix3, Vector3};

use crate::error::ModelError;
use crate::joint::JointKind;
use crate::spatial::{Inertia, Se3};

/// Index meaning "no parent DOF" in [`Model::dof_parent`].
pub const NO_DOF: usize = usize::MAX;

/// A moving joint of the model and the limits the URDF gave it.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// The pose of the joint frame in the parent body frame (at `q = 0`).
    pub placement: Se3,
    /// The link the joint hangs from (a URDF link, possibly merged into the parent body).
    pub parent_link: String,
    /// First index in `q`.
    pub q_index: usize,
    /// First index in `v`.
    pub v_index: usize,
    /// Lower position limit (1-DOF joints), if any.
    pub lower: Option<f64>,
    /// Upper position limit (1-DOF joints), if any.
    pub upper: Option<f64>,
    /// Effort limit [N·m or N] (1-DOF joints), if any.
    pub effort: Option<f64>,
    /// Velocity limit [rad/s or m/s] (1-DOF joints), if any.
    pub velocity: Option<f64>,
}

impl Joint {
    /// `nq` of this joint.
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    /// `nv` of this joint.
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
    /// The pose of the child body in the parent body at the joint configuration `q` (this
    /// joint's `nq` entries): `placement ∘ kind.transform(q)`. A revolute joint about a
    /// coordinate axis (±x, ±y or ±z, the usual URDF case) mixes two columns of the placement
    /// rotation instead of multiplying two 3×3 matrices; the result agrees to rounding.
    #[inline]
    pub fn local_transform(&self, q: &[f64]) -> Se3 {
        if let JointKind::Revolute { axis } = &self.kind {
            if let Some((k, sign)) = coordinate_axis(axis) {
                let (s, c) = q[0].sin_cos();
                let s = sign * s;
                // With (a, b) the axes after k in cyclic order, R = I except
                // R[a][a] = R[b][b] = c, R[b][a] = s, R[a][b] = −s.
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                let p = &self.placement.rot;
                let mut rot = *p;
                let (pa, pb) = (p.column(a), p.column(b));
                rot.set_column(a, &(pa * c + pb * s));
                rot.set_column(b, &(pb * c - pa * s));
                return Se3::new(rot, self.placement.trans);
            }
        }
        self.placement.compose(&self.kind.transform(q))
    }
}

/// `Some((k, ±1))` when `axis` is exactly `±e_k`.
#[inline]
fn coordinate_axis(axis: &Vector3<f64>) -> Option<(usize, f64)> {
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let unit = |v: f64| v == 1.0 || v == -1.0;
    if y == 0.0 && z == 0.0 && unit(x) {
        Some((0, x))
    } else if x == 0.0 && z == 0.0 && unit(y) {
        Some((1, y))
    } else if x == 0.0 && y == 0.0 && unit(z) {
        Some((2, z))
    } else {
        None
    }
}

/// What a [`Frame`] stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The frame of a body (a URDF link that a moving joint drives, or the world / fixed root).
    Body,
    /// A URDF link merged into a body through fixed joints.
    FixedLink,
}

/// A named frame rigidly attached to a body.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Its name (the URDF link name).
    pub name: String,
    /// The body it is attached to.
    pub body: usize,
    /// Its pose in the body frame.
    pub placement: Se3,
    /// What it stands for.
    pub kind: FrameKind,
    /// The mass of the URDF link it stands for (merged into `body`).
    pub link_mass: f64,
}

/// The constant description of a rigid-body tree: topology, joints, inertias, limits, and each
/// DOF's assigned inertia (armature) and viscosity of eq. 11.
#[derive(Clone, Debug)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// `parents[i]` is the parent body of body `i` (`parents[0] = 0`, the world).
    pub parents: Vec<usize>,
    /// `joints[i]` drives body `i`; `joints[0]` is a placeholder for the world.
    pub joints: Vec<Joint>,
    /// Body names (`body_names[0]` is the world, or the fixed root link).
    pub body_names: Vec<String>,
    /// Each body's inertia in its own frame; `inertias[0]` holds links fixed to the world.
    pub inertias: Vec<Inertia>,
    /// Named frames: every link, including those merged through fixed joints.
    pub frames: Vec<Frame>,
    /// Configuration dimension.
    pub nq: usize,
    /// Velocity dimension.
    pub nv: usize,
    /// Gravity acceleration in the world [m/s²].
    pub gravity: Vector3<f64>,
    /// Assigned inertia `I_a` added to each DOF's diagonal of `H` (eq. 11) [kg·m² or kg].
    pub armature: DVector<f64>,
    /// Viscosity `ν_a` of each DOF (eq. 11): adds `ν_a q̇` to the bias force [N·m·s or N·s/m].
    pub damping: DVector<f64>,
    /// For each DOF, the DOF it hangs from (`NO_DOF` at the root): the expanded parent array of
    /// the branch-induced sparsity of `H` (RBDA section 6.5).
    pub dof_parent: Vec<usize>,
    /// For each DOF, the body whose joint it belongs to.
    pub dof_body: Vec<usize>,
}

impl Model {
    /// Number of bodies, the world included.
    pub fn nbodies(&self) -> usize {
        self.parents.len()
    }
    /// The index of the joint (equivalently of the body it drives) called `name`.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints
            .iter()
            .skip(1)
            .position(|j| j.name == name)
            .map(|i| i + 1)
    }
    /// The index of the frame called `name`.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// The index of the frame called `name`, as a typed error when absent.
    pub fn require_frame(&self, name: &str) -> Result<usize, ModelError> {
        self.frame_id(name).ok_or_else(|| ModelError::UnknownName {
            what: "frame",
            name: name.into(),
        })
    }
    /// The index of the joint called `name`, as a typed error when absent.
    pub fn require_joint(&self, name: &str) -> Result<usize, ModelError> {
        self.joint_id(name).ok_or_else(|| ModelError::UnknownName {
            what: "joint",
            name: name.into(),
        })
    }
    /// Total mass of every body, the world's merged links included [kg].
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }
    /// Mass of the moving bodies (those driven by a joint) [kg].
    pub fn moving_mass(&self) -> f64 {
        self.inertias.iter().skip(1).map(|i| i.mass).sum()
    }
    /// Returns this model with the assigned inertia `armature` and viscosity `damping` (eq. 11)
    /// on every DOF of the joint `name`.
    pub fn with_joint_dynamics(
        mut self,
        name: &str,
        armature: f64,
        damping: f64,
    ) -> Result<Model, ModelError> {
        let j = self.require_joint(name)?;
        if !(armature.is_finite() && armature >= 0.0 && damping.is_finite() && damping >= 0.0) {
            return Err(ModelError::Builder(format!(
                "joint '{name}': armature {armature} and damping {damping} must be finite and non-negative"
            )));
        }
        let (iv, nv) = (self.joints[j].v_index, self.joints[j].nv());
        for k in iv..iv + nv {
            self.armature[k] = armature;
            self.damping[k] = damping;
        }
        Ok(self)
    }
    /// Returns this model with another gravity vector.
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Model {
        self.gravity = g;
        self
    }
    /// Whether body `a` is `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = self.parents[b];
        }
    }
}

/// Builds a [`Model`] body by body, checking each addition.
#[derive(Clone, Debug)]
pub struct ModelBuilder {
    model: Model,
    /// The joint and frame names so far, for the duplicate checks (linear in the model size
    /// where a scan of the names would be quadratic).
    joint_names: HashSet<String>,
    frame_names: HashSet<String>,
}

impl ModelBuilder {
    /// An empty model: the world alone, named `world_name`.
    pub fn new(name: &str, world_name: &str) -> Self {
        let world_joint = Joint {
            name: "universe".into(),
            kind: JointKind::Revolute { axis: Vector3::z() },
            placement: Se3::identity(),
            parent_link: String::new(),
            q_index: 0,
            v_index: 0,
            lower: None,
            upper: None,
            effort: None,
            velocity: None,
        };
        ModelBuilder::from_model(Model {
            name: name.into(),
            parents: vec![0],
            joints: vec![world_joint],
            body_names: vec![world_name.into()],
            inertias: vec![Inertia::zero()],
            frames: vec![Frame {
                name: world_name.into(),
                body: 0,
                placement: Se3::identity(),
                kind: FrameKind::Body,
                link_mass: 0.0,
            }],
            nq: 0,
            nv: 0,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            armature: DVector::zeros(0),
            damping: DVector::zeros(0),
            dof_parent: vec![],
            dof_body: vec![],
        })
    }

    /// Continues building from an existing model: add more bodies (a grasped object on its own
    /// free joint, a tool) to a model read from a URDF. Armature and viscosity already set are
    /// kept.
    pub fn from_model(model: Model) -> Self {
        ModelBuilder {
            joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
            frame_names: model.frames.iter().map(|f| f.name.clone()).collect(),
            model,
        }
    }

    /// Adds a body driven by a joint of `kind` placed at `placement` in the parent body's frame.
    /// Returns the new body's index.
    pub fn add_body(
        &mut self,
        parent: usize,
        joint_name: &str,
        kind: JointKind,
        placement: Se3,
        body_name: &str,
        inertia: Inertia,
    ) -> Result<usize, ModelError> {
        let m = &mut self.model;
        if parent >= m.parents.len() {
            return Err(ModelError::Builder(format!(
                "joint '{joint_name}': parent body {parent} does not exist (the model has {} bodies)",
                m.parents.len()
            )));
        }
        if self.joint_names.contains(joint_name) {
            return Err(ModelError::Builder(format!(
                "joint '{joint_name}' is defined twice"
            )));
        }
        if self.frame_names.contains(body_name) {
            return Err(ModelError::Builder(format!(
                "link '{body_name}' is defined twice"
            )));
        }
        check_inertia(&inertia)
            .map_err(|what| ModelError::Builder(format!("link '{body_name}': {what}")))?;
        let kind = match kind {
            JointKind::Revolute { axis } => JointKind::Revolute {
                axis: unit_axis(joint_name, axis)?,
            },
            JointKind::Prismatic { axis } => JointKind::Prismatic {
                axis: unit_axis(joint_name, axis)?,
            },
            k => k,
        };
        let id = m.parents.len();
        let (iq, iv) = (m.nq, m.nv);
        m.parents.push(parent);
        self.joint_names.insert(joint_name.into());
        self.frame_names.insert(body_name.into());
        m.joints.push(Joint {
            name: joint_name.into(),
            kind,
            placement,
            parent_link: m.body_names[parent].clone(),
            q_index: iq,
            v_index: iv,
            lower: None,
            upper: None,
            effort: None,
            velocity: None,
        });
        m.body_names.push(body_name.into());
        m.inertias.push(inertia);
        m.frames.push(Frame {
            name: body_name.into(),
            body: id,
            placement: Se3::identity(),
            kind: FrameKind::Body,
            link_mass: inertia.mass,
        });
        // The DOF this joint hangs from: the last DOF of the nearest ancestor with DOFs.
        let parent_dof = if parent == 0 {
            NO_DOF
        } else {
            m.joints[parent].v_index + m.joints[parent].nv() - 1
        };
        for k in 0..kind.nv() {
            m.dof_parent
                .push(if k == 0 { parent_dof } else { iv + k - 1 });
            m.dof_body.push(id);
        }
        m.nq += kind.nq();
        m.nv += kind.nv();
        // New DOFs start with no armature or viscosity; those already set are kept.
        // (Grown in place, amortized: a copy per body would be quadratic in a long chain.)
        let grow = |x: &mut DVector<f64>, n: usize| {
            let mut v: Vec<f64> = std::mem::replace(x, DVector::zeros(0)).data.into();
            v.resize(n, 0.0);
            *x = DVector::from_vec(v);
        };
        grow(&mut m.armature, m.nv);
        grow(&mut m.damping, m.nv);
        Ok(id)
    }

    /// Sets the limits of the 1-DOF joint driving body `body`.
    pub fn set_limits(
        &mut self,
        body: usize,
        lower: Option<f64>,
        upper: Option<f64>,
        effort: Option<f64>,
        velocity: Option<f64>,
    ) -> Result<(), ModelError> {
        let j = self
            .model
            .joints
            .get_mut(body)
            .filter(|_| body > 0)
            .ok_or_else(|| ModelError::Builder(format!("set_limits: body {body} has no joint")))?;
        if let (Some(l), Some(u)) = (lower, upper) {
            if l > u {
                return Err(ModelError::Builder(format!(
                    "joint '{}': lower limit {l} above upper {u}",
                    j.name
                )));
            }
        }
        j.lower = lower;
        j.upper = upper;
        j.effort = effort;
        j.velocity = velocity;
        Ok(())
    }

    /// Records the link the joint of `body` hangs from (when it is a link merged into the parent body).
    pub fn set_parent_link(&mut self, body: usize, link: &str) {
        if let Some(j) = self.model.joints.get_mut(body) {
            j.parent_link = link.into();
        }
    }

    /// Adds inertia to a body (e.g. a link merged through a fixed joint), expressed in its frame.
    pub fn add_inertia(&mut self, body: usize, inertia: &Inertia) -> Result<(), ModelError> {
        let b = self.model.inertias.get_mut(body).ok_or_else(|| {
            ModelError::Builder(format!("add_inertia: body {body} does not exist"))
        })?;
        *b = b.add(inertia);
        Ok(())
    }

    /// Adds a named frame on `body` at `placement` (a link merged through fixed joints).
    pub fn add_frame(
        &mut self,
        name: &str,
        body: usize,
        placement: Se3,
        link_mass: f64,
    ) -> Result<usize, ModelError> {
        let m = &mut self.model;
        if body >= m.parents.len() {
            return Err(ModelError::Builder(format!(
                "frame '{name}': body {body} does not exist"
            )));
        }
        if self.frame_names.contains(name) {
            return Err(ModelError::Builder(format!(
                "link '{name}' is defined twice"
            )));
        }
        self.frame_names.insert(name.into());
        m.frames.push(Frame {
            name: name.into(),
            body,
            placement,
            kind: FrameKind::FixedLink,
            link_mass,
        });
        Ok(m.frames.len() - 1)
    }

    /// Renames the world body (the fixed root link of a fixed-base model).
    pub fn set_world_name(&mut self, name: &str) {
        self.frame_names.remove(&self.model.frames[0].name);
        self.frame_names.insert(name.into());
        self.model.body_names[0] = name.into();
        self.model.frames[0].name = name.into();
    }

    /// Sets the mass recorded for the world frame's own link.
    pub fn set_world_link_mass(&mut self, mass: f64) {
        self.model.frames[0].link_mass = mass;
    }

    /// The model so far.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Finishes the model.
    pub fn build(self) -> Result<Model, ModelError> {
        Ok(self.model)
    }
}

/// Relative round-off tolerance of the inertia checks: a principal moment may be negative, or
/// exceed the sum of the other two, by this fraction of the link's largest principal moment.
pub const INERTIA_REL_TOL: f64 = 1e-9;

/// Absolute round-off tolerance of the inertia checks [kg·m²]: the rotational inertia of 1 mg at
/// 1 µm. A principal moment this small is zero written with round-off (an exporter's
/// `2.4e-35, -2.4e-35, 0` of a massless link), whatever the link's largest moment.
pub const INERTIA_ABS_TOL: f64 = 1e-18;

/// The tolerance of the inertia checks for a rotational inertia whose principal moments are
/// `moments`: [`INERTIA_REL_TOL`] of the largest in magnitude plus [`INERTIA_ABS_TOL`].
pub fn inertia_tolerance(moments: &[f64; 3]) -> f64 {
    let largest = moments.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    INERTIA_REL_TOL * largest + INERTIA_ABS_TOL
}

/// The principal moments (eigenvalues, ascending) and principal axes (columns, same order) of a
/// symmetric rotational inertia. Its entries must be finite.
pub fn principal_moments(rot: &Matrix3<f64>) -> ([f64; 3], Matrix3<f64>) {
    let sym = (rot + rot.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let moments = order.map(|k| eig.eigenvalues[k]);
    let axes = Matrix3::from_columns(&order.map(|k| eig.eigenvectors.column(k).into_owned()));
    (moments, axes)
}

/// Checks that an inertia is physical: finite, mass ≥ 0, rotational inertia symmetric positive
/// semidefinite (a point mass, with zero rotational inertia, is allowed). Negative principal
/// moments within round-off ([`inertia_tolerance`]) pass; the triangle inequality is not checked
/// here (see [`is_physically_consistent`]).
pub fn check_inertia(i: &Inertia) -> Result<(), String> {
    let finite = i.mass.is_finite()
        && i.com.iter().all(|x| x.is_finite())
        && i.rot.iter().all(|x| x.is_finite());
    if !finite {
        return Err("inertia has a non-finite value".into());
    }
    if i.mass < 0.0 {
        return Err(format!("mass {} is negative", i.mass));
    }
    let asym = (i.rot - i.rot.transpose()).abs().max();
    if asym > 1e-12 * (1.0 + i.rot.abs().max()) {
        return Err("rotational inertia is not symmetric".into());
    }
    let (eig, _) = principal_moments(&i.rot);
    let tol = inertia_tolerance(&eig);
    if eig[0] < -tol {
        return Err(format!(
            "rotational inertia is not positive semidefinite (principal moments {:.4e}, {:.4e}, {:.4e} kg·m²; \
             the negative one is beyond round-off, {tol:.1e})",
            eig[0], eig[1], eig[2]
        ));
    }
    Ok(())
}

/// Whether principal moments (in any order) are those of a real mass distribution within
/// round-off: each ≥ 0 and none larger than the sum of the other two (the triangle inequality).
pub fn is_physically_consistent(moments: &[f64; 3]) -> bool {
    let tol = inertia_tolerance(moments);
    let [a, b, c] = *moments;
    a >= -tol && b >= -tol && c >= -tol && a + b >= c - tol && a + c >= b - tol && b + c >= a - tol
}

/// The nearest physically consistent principal moments to `moments` (Euclidean distance): the
/// projection onto the cone where every moment is at most the sum of the other two (which makes
/// each ≥ 0). Kept with the same principal axes, this is the nearest physically consistent
/// rotational inertia in the Frobenius norm. Consistent moments come back unchanged.
pub fn nearest_consistent_moments(moments: &[f64; 3]) -> [f64; 3] {
    if is_physically_consistent(moments) {
        return *moments;
    }
    // Moments are λ = A σ with A = 1·1ᵀ − I and σ ≥ 0 (σᵢ are the mass distribution's second
    // moments along the principal axes): a 3-variable non-negative least squares, solved by
    // trying every set of free σ and keeping the best feasible one.
    let lambda = Vector3::from(*moments);
    let a = Matrix3::from_element(1.0) - Matrix3::identity();
    let mut best = (f64::INFINITY, Vector3::zeros());
    for mask in 0u8..8 {
        let free: Vec<usize> = (0..3).filter(|k| mask & (1 << k) != 0).collect();
        let mut sigma = Vector3::zeros();
        if !free.is_empty() {
            let n = free.len();
            let cols = nalgebra::DMatrix::from_fn(3, n, |r, c| a[(r, free[c])]);
            let normal = cols.transpose() * &cols;
            let rhs = cols.transpose() * lambda;
            let Some(sol) = normal.lu().solve(&rhs) else {
                continue;
            };
            if sol.iter().any(|&x| x < 0.0) {
                continue;
            }
            for (c, &k) in free.iter().enumerate() {
                sigma[k] = sol[c];
            }
        }
        let fit = a * sigma;
        let r = (fit - lambda).norm_squared();
        if r < best.0 {
            best = (r, fit);
        }
    }
    [best.1[0], best.1[1], best.1[2]]
}

/// The nearest physically consistent rotational inertia to `rot` (same principal axes, moments
/// by [`nearest_consistent_moments`]), with the principal moments before and after and the axes
/// (columns). `rot` must be finite.
pub fn repair_rotational_inertia(
    rot: &Matrix3<f64>,
) -> (Matrix3<f64>, [f64; 3], [f64; 3], Matrix3<f64>) {
    let (before, axes) = principal_moments(rot);
    let after = nearest_consistent_moments(&before);
    let fixed = axes * Matrix3::from_diagonal(&Vector3::from(after)) * axes.transpose();
    (fixed, before, after, axes)
}

fn unit_axis(joint: &str, axis: Vector3<f64>) -> Result<Vector3<f64>, ModelError> {
    let n = axis.norm();
    if !n.is_finite() || n < 1e-12 {
        return Err(ModelError::Builder(format!(
            "joint '{joint}': axis {:?} is zero or not finite",
            axis.as_slice()
        )));
    }
    Ok(axis / n)
}
