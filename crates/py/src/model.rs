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
    array1, array2, model_error, output, pose, rows_array, value_error, with_slice, Vector,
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
    vbuf: Vec<f64>,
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
            vbuf: vec![0.0; model.nv],
            model,
        }
    }

    fn check_q(&self, q: &[f64]) -> PyResult<()> {
        check_configuration(&self.model, q).map_err(value_error)
    }

    fn check_nv(&self, what: &'static str, x: &[f64]) -> PyResult<()> {
        check_vector(what, x, self.model.nv).map_err(value_error)
    }

    /// Runs `f` on a checked state `q` (nq), `v` and `x` (nv each; `x` is called `what`). `f`
    /// computes into the model's buffers and makes no Python object: the inputs are read in place
    /// while it runs (see [`with_slice`]).
    fn with_state(
        &mut self,
        q: &Vector<'_>,
        v: &Vector<'_>,
        x: &Vector<'_>,
        what: &'static str,
        f: impl FnOnce(&mut Self, &[f64], &[f64], &[f64]) -> PyResult<()>,
    ) -> PyResult<()> {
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

    /// Runs `f` on a checked configuration `q` (as [`Model::with_state`]).
    fn with_q(
        &mut self,
        q: &Vector<'_>,
        f: impl FnOnce(&mut Self, &[f64]) -> PyResult<()>,
    ) -> PyResult<()> {
        with_slice(q, |q| {
            self.check_q(q)?;
            f(self, q)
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
    ///
    /// ``out``: a writeable contiguous ``float64`` array of ``nv`` entries to write ``τ`` into
    /// (and return), instead of a new array.
    #[pyo3(signature = (q, v, a, out = None))]
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
        a: Vector<'py>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_state(&q, &v, &a, "a", |m, q, v, a| {
            rnea(&m.model, &mut m.data, q, v, a);
            Ok(())
        })?;
        output(py, self.data.tau.as_slice(), out)
    }

    /// The Rust cost of :meth:`rnea` without Python, for measuring the binding's overhead: runs
    /// ``rnea`` on each state (row) of ``qs`` (``n × nq``), ``vs`` and ``accs`` (``n × nv``)
    /// in turn, ``rounds`` times, and returns the mean wall time per call [ns].
    #[pyo3(signature = (qs, vs, accs, rounds = 1000))]
    fn rnea_rust_ns(
        &mut self,
        qs: Vec<Vec<f64>>,
        vs: Vec<Vec<f64>>,
        accs: Vec<Vec<f64>>,
        rounds: u32,
    ) -> PyResult<f64> {
        if qs.is_empty() || qs.len() != vs.len() || qs.len() != accs.len() {
            return Err(value_error(format!(
                "rnea_rust_ns: qs, vs and accs need the same number (> 0) of states; got {}, \
                 {} and {}",
                qs.len(),
                vs.len(),
                accs.len()
            )));
        }
        for ((q, v), a) in qs.iter().zip(&vs).zip(&accs) {
            self.check_q(q)?;
            self.check_nv("v", v)?;
            self.check_nv("a", a)?;
        }
        let start = std::time::Instant::now();
        for _ in 0..rounds {
            for ((q, v), a) in qs.iter().zip(&vs).zip(&accs) {
                std::hint::black_box(rnea(&self.model, &mut self.data, q, v, a));
            }
        }
        let calls = f64::from(rounds) * qs.len() as f64;
        Ok(start.elapsed().as_nanos() as f64 / calls.max(1.0))
    }

    /// The joint-space inertia matrix ``H(q)`` (CRBA), ``nv × nv``, armature included.
    fn crba<'py>(&mut self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.with_q(&q, |m, q| {
            crba(&m.model, &mut m.data, q);
            Ok(())
        })?;
        array2(py, &self.data.mass_matrix)
    }

    /// Forward dynamics ``q̈ = H⁻¹ (τ − b)`` (ABA). Raises ``ValueError`` naming the joint when
    /// its articulated inertia is singular (a massless leaf link without armature). ``out`` as
    /// for :meth:`rnea`.
    #[pyo3(signature = (q, v, tau, out = None))]
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
        tau: Vector<'py>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_state(&q, &v, &tau, "tau", |m, q, v, tau| {
            aba_checked(&m.model, &mut m.data, q, v, tau, None).map_err(value_error)?;
            Ok(())
        })?;
        output(py, self.data.ddq.as_slice(), out)
    }

    /// The generalized gravity ``g(q)``. ``out`` as for :meth:`rnea`.
    #[pyo3(signature = (q, out = None))]
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_q(&q, |m, q| {
            gravity(&m.model, &mut m.data, q);
            Ok(())
        })?;
        output(py, self.data.g.as_slice(), out)
    }

    /// The centre of mass of the moving bodies in the world [m].
    fn com<'py>(&mut self, py: Python<'py>, q: Vector<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.with_q(&q, |m, q| {
            center_of_mass(&m.model, &mut m.data, q);
            Ok(())
        })?;
        Ok(array1(py, self.data.com.as_slice()))
    }

    /// The world pose of link (frame) ``name`` at ``q``: ``(rotation 3×3, translation 3)``.
    fn frame_placement<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let k = self.frame(name)?;
        self.with_q(&q, |m, q| {
            forward_kinematics(&m.model, &mut m.data, q);
            Ok(())
        })?;
        let f = &self.model.frames[k];
        pose(py, &self.data.o_m_i[f.body].compose(&f.placement))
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
        self.with_q(&q, |m, q| {
            compute_joint_jacobians(&m.model, &mut m.data, q);
            frame_jacobian(&m.model, &m.data, k, rf, &mut m.jac);
            Ok(())
        })?;
        let jac = &self.jac;
        rows_array(py, 6, self.model.nv, |r, c| jac[(r, c)])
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
                PyResult::Ok(())
            })
        })?;
        Ok(array1(py, &self.qbuf))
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
                difference(&self.model, q0, q1, &mut self.vbuf);
                PyResult::Ok(())
            })
        })?;
        Ok(array1(py, &self.vbuf))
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
