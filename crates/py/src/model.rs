//! `gid.Model`: a rigid-body model and the algorithms of `gid-rbd` on numpy arrays.

use gid_rbd::{
    aba_checked, center_of_mass, check_configuration, check_vector, compute_joint_jacobians, crba,
    difference, forward_kinematics, frame_jacobian, gravity, integrate, neutral,
    random_configuration, read_urdf_file_with, rnea, BaseKind, Data, InertiaPolicy, MimicPolicy,
    ReferenceFrame, Rng, UrdfChecks, UrdfOptions,
};
use nalgebra::Matrix6xX;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{
    array1, array2, model_error, pose, rows_array, value_error, with_slice, Vector,
};

/// A rigid-body model (from a URDF) with its own buffers: every call reuses them.
///
/// Conventions: SI units, world z up, spatial vectors ``[angular; linear]``, joints depth-first in
/// the URDF's order. A free base adds ``root_joint`` with ``q = [x, y, z, qx, qy, qz, qw]`` and
/// ``v = [ω; v]`` in the base frame; a planar base the wheel-equivalent joint of eq. 8 with
/// ``q = [x, y, θ]`` and ``v = [ω_z, v_x]``.
#[pyclass(module = "gid")]
pub struct Model {
    pub(crate) model: gid_rbd::Model,
    data: Data,
    jac: Matrix6xX<f64>,
    qbuf: Vec<f64>,
    /// The moving mass as the centre-of-mass pass sums it (subtrees, leaves first).
    mass: f64,
}

impl Model {
    /// Wraps a model (a controller's, say) with fresh buffers.
    pub fn wrap(model: gid_rbd::Model) -> Model {
        let mut data = Data::new(&model);
        // The masses do not depend on q; the pass fixes the order of their sum (as `gid model
        // eval`'s "mass").
        center_of_mass(&model, &mut data, &neutral(&model));
        Model {
            mass: data.mass,
            data,
            jac: Matrix6xX::zeros(model.nv),
            qbuf: vec![0.0; model.nq],
            model,
        }
    }

    fn check_q(&self, q: &[f64]) -> PyResult<()> {
        check_configuration(&self.model, q).map_err(value_error)
    }

    fn check_nv(&self, what: &'static str, x: &[f64]) -> PyResult<()> {
        check_vector(what, x, self.model.nv).map_err(value_error)
    }

    /// Runs `f` on a checked state `q` (nq), `v` and `x` (nv each; `x` is called `what`).
    fn with_state<R>(
        &mut self,
        q: &Vector<'_>,
        v: &Vector<'_>,
        x: &Vector<'_>,
        what: &'static str,
        f: impl FnOnce(&mut Self, &[f64], &[f64], &[f64]) -> PyResult<R>,
    ) -> PyResult<R> {
        with_slice(q, |q| {
            with_slice(v, |v| {
                with_slice(x, |x| {
                    self.check_q(q)?;
                    self.check_nv("v", v)?;
                    self.check_nv(what, x)?;
                    f(self, q, v, x)
                })
            })
        })
    }

    fn frame(&self, name: &str) -> PyResult<usize> {
        self.model.require_frame(name).map_err(model_error)
    }
}

fn parse<T: std::str::FromStr<Err = String>>(s: &str) -> PyResult<T> {
    s.parse().map_err(value_error)
}

#[pymethods]
impl Model {
    /// Loads a URDF.
    ///
    /// ``base``: ``"fixed"`` (the root link is the world), ``"free"`` (a 6-DOF ``root_joint``) or
    /// ``"planar"`` (the wheel-equivalent 2-DOF joint of eq. 8). ``lock``: joints held at zero
    /// (e.g. the wheels a planar base stands for). ``inertia``: ``"refuse"`` or ``"repair"``;
    /// ``mimic``: ``"independent"`` or ``"refuse"`` (as ``gid model``). Raises ``ValueError``
    /// naming the file, line, link or joint at fault, ``OSError`` when the file cannot be read.
    #[staticmethod]
    #[pyo3(signature = (path, base = "fixed", lock = Vec::new(), inertia = "refuse", mimic = "independent"))]
    fn from_urdf(
        path: std::path::PathBuf,
        base: &str,
        lock: Vec<String>,
        inertia: &str,
        mimic: &str,
    ) -> PyResult<Model> {
        let options = UrdfOptions {
            base: parse::<BaseKind>(base)?,
            locked_joints: lock,
        };
        let checks = UrdfChecks {
            inertia: parse::<InertiaPolicy>(inertia)?,
            mimic: parse::<MimicPolicy>(mimic)?,
        };
        let um = read_urdf_file_with(&path, &options, &checks).map_err(model_error)?;
        Ok(Model::wrap(um.model))
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Configuration dimension.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }

    /// Velocity dimension.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }

    /// The moving joints, in order (the world's placeholder left out).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joints
            .iter()
            .skip(1)
            .map(|j| j.name.clone())
            .collect()
    }

    /// Every link (frame) name: the bodies and the links merged into them by fixed joints.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The mass of the moving bodies [kg] (links welded to the world by a fixed base left out).
    #[getter]
    fn mass(&self) -> f64 {
        self.mass
    }

    /// Gravity in the world [m/s²].
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.model.gravity.as_slice())
    }

    /// The index of joint ``name``'s first entry in ``q``.
    fn idx_q(&self, name: &str) -> PyResult<usize> {
        let j = self.model.require_joint(name).map_err(model_error)?;
        Ok(self.model.joints[j].q_index)
    }

    /// The index of joint ``name``'s first entry in ``v``.
    fn idx_v(&self, name: &str) -> PyResult<usize> {
        let j = self.model.require_joint(name).map_err(model_error)?;
        Ok(self.model.joints[j].v_index)
    }

    /// Inverse dynamics ``τ = H(q) a + b(q, v)`` (RNEA), armature and viscosity included.
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
        a: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_state(&q, &v, &a, "a", |m, q, v, a| {
            Ok(array1(py, rnea(&m.model, &mut m.data, q, v, a).as_slice()))
        })
    }

    /// The joint-space inertia matrix ``H(q)`` (CRBA), ``nv × nv``, armature included.
    fn crba<'py>(&mut self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_slice(&q, |q| {
            self.check_q(q)?;
            array2(py, crba(&self.model, &mut self.data, q))
        })
    }

    /// Forward dynamics ``q̈ = H⁻¹ (τ − b)`` (ABA). Raises ``ValueError`` naming the joint when
    /// its articulated inertia is singular (a massless leaf link without armature).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
        tau: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_state(&q, &v, &tau, "tau", |m, q, v, tau| {
            let qdd = aba_checked(&m.model, &mut m.data, q, v, tau, None).map_err(value_error)?;
            Ok(array1(py, qdd.as_slice()))
        })
    }

    /// The generalized gravity ``g(q)``.
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_slice(&q, |q| {
            self.check_q(q)?;
            Ok(array1(
                py,
                gravity(&self.model, &mut self.data, q).as_slice(),
            ))
        })
    }

    /// The centre of mass of the moving bodies in the world [m].
    fn com<'py>(&mut self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_slice(&q, |q| {
            self.check_q(q)?;
            Ok(array1(
                py,
                center_of_mass(&self.model, &mut self.data, q).as_slice(),
            ))
        })
    }

    /// The world pose of link (frame) ``name`` at ``q``: ``(rotation 3×3, translation 3)``.
    fn frame_placement<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let k = self.frame(name)?;
        with_slice(&q, |q| {
            self.check_q(q)?;
            forward_kinematics(&self.model, &mut self.data, q);
            let f = &self.model.frames[k];
            pose(py, &self.data.o_m_i[f.body].compose(&f.placement))
        })
    }

    /// The ``6 × nv`` Jacobian ``[angular; linear]`` of link (frame) ``name`` at ``q``.
    ///
    /// ``reference``: ``"local_world_aligned"`` (world axes, the velocity of the frame's
    /// origin), ``"world"`` (world axes about the world origin) or ``"local"`` (the frame's
    /// own axes).
    #[pyo3(signature = (name, q, reference = "local_world_aligned"))]
    fn frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: Vector<'py>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rf = match reference {
            "local_world_aligned" => ReferenceFrame::LocalWorldAligned,
            "world" => ReferenceFrame::World,
            "local" => ReferenceFrame::Local,
            other => {
                return Err(value_error(format!(
                    "unknown reference '{other}': expected local_world_aligned, world or local"
                )))
            }
        };
        let k = self.frame(name)?;
        with_slice(&q, |q| {
            self.check_q(q)?;
            compute_joint_jacobians(&self.model, &mut self.data, q);
            frame_jacobian(&self.model, &self.data, k, rf, &mut self.jac);
            let jac = &self.jac;
            rows_array(py, 6, self.model.nv, |r, c| jac[(r, c)])
        })
    }

    /// ``q ⊕ v``: the configuration reached from ``q`` with velocity ``v`` in unit time (scale
    /// ``v`` by ``dt`` for a step); quaternions stay unit.
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_slice(&q, |q| {
            with_slice(&v, |v| {
                self.check_q(q)?;
                self.check_nv("v", v)?;
                integrate(&self.model, q, v, &mut self.qbuf);
                Ok(array1(py, &self.qbuf))
            })
        })
    }

    /// ``q1 ⊖ q0``: the velocity that takes ``q0`` to ``q1`` in unit time.
    fn difference<'py>(
        &mut self,
        py: Python<'py>,
        q0: Vector<'py>,
        q1: Vector<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_slice(&q0, |q0| {
            with_slice(&q1, |q1| {
                self.check_q(q0)?;
                self.check_q(q1)?;
                let mut out = vec![0.0; self.model.nv];
                difference(&self.model, q0, q1, &mut out);
                Ok(PyArray1::from_vec(py, out))
            })
        })
    }

    /// The neutral configuration: zeros, identity quaternions.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, neutral(&self.model))
    }

    /// A random configuration from ``seed`` (uniform within joint limits, ``[-π, π]`` for
    /// unbounded revolute joints, a uniform unit quaternion for a free base); the same seed
    /// gives the same configuration as ``gid-rbd``'s ``random_configuration(Rng::new(seed))``.
    fn random_configuration<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, random_configuration(&self.model, &mut Rng::new(seed)))
    }

    fn __repr__(&self) -> String {
        format!(
            "gid.Model('{}', nq={}, nv={}, {} links)",
            self.model.name,
            self.model.nq,
            self.model.nv,
            self.model.frames.len()
        )
    }
}
