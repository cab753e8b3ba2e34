//! `gid.Controller`: a GID controller from a spec, its cycle, targets, gains and tasks by name.

use std::path::{Path, PathBuf};

use gid_control::spec::ControllerSpec;
use gid_control::{Output, RealForceMethod, Status, TaskId};
use gid_loop::scenario::Scenario;
use gid_robot::RobotFile;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::closed_loop::ClosedLoop;
use crate::convert::{
    array1, os_error, pose, se3_from, to_array, to_vec, value_error, with_slice, wrenches, Vector,
};
use crate::model::Model;

/// Where a Python `Controller` lives: on its own, or inside a `ClosedLoop` (its `controller`).
pub enum Place {
    /// A controller of its own.
    Own(Box<gid_control::Controller>),
    /// The controller of a closed loop.
    InLoop(Py<ClosedLoop>),
    /// Moved into a closed loop built from it.
    Moved,
}

/// A Generalized Inverse Dynamics controller (paper section III).
///
/// Build it with :meth:`Controller.from_spec`; each cycle, :meth:`compute` takes the sensed
/// ``q, v`` and returns the torques, wheel torques, contact wrenches and the report. Tasks are
/// addressed by name (``task_names``).
#[pyclass(module = "gid")]
pub struct Controller {
    pub(crate) place: Place,
    /// The configuration the targets were taken from at construction.
    initial: Vec<f64>,
}

impl Controller {
    /// A controller in a closed loop.
    pub fn in_loop(lp: Py<ClosedLoop>, initial: Vec<f64>) -> Controller {
        Controller {
            place: Place::InLoop(lp),
            initial,
        }
    }

    /// Runs `f` on the Rust controller, wherever it lives.
    pub fn with<R>(
        &mut self,
        py: Python<'_>,
        f: impl FnOnce(&mut gid_control::Controller) -> PyResult<R>,
    ) -> PyResult<R> {
        match &mut self.place {
            Place::Own(c) => f(c),
            Place::InLoop(lp) => {
                let mut lp = lp.borrow_mut(py);
                f(lp.inner.controller())
            }
            Place::Moved => Err(moved()),
        }
    }

    /// Takes the Rust controller out (to build a closed loop), leaving this object unusable.
    pub fn take(&mut self) -> PyResult<(gid_control::Controller, Vec<f64>)> {
        match std::mem::replace(&mut self.place, Place::Moved) {
            Place::Own(c) => Ok((*c, self.initial.clone())),
            other => {
                self.place = other;
                Err(moved())
            }
        }
    }
}

fn moved() -> PyErr {
    value_error(
        "this controller was moved into a ClosedLoop: use that loop's `controller`, or build \
         another with Controller.from_spec",
    )
}

fn task(c: &gid_control::Controller, name: &str) -> PyResult<TaskId> {
    c.task(name).ok_or_else(|| {
        let names: Vec<&str> = c.task_names().collect();
        value_error(format!(
            "unknown task '{name}' (the controller's tasks: {})",
            names.join(", ")
        ))
    })
}

/// Reads `spec` (a file or TOML text) into a controller spec, and the robot file a scenario
/// names, and the scenario's initial posture when it is one.
fn read_spec(spec: &str) -> PyResult<(ControllerSpec, Option<PathBuf>, Option<Scenario>)> {
    let path = Path::new(spec);
    let (text, file) = if path.is_file() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| os_error(format!("{}: cannot read: {e}", path.display())))?;
        (text, path.to_path_buf())
    } else if spec.contains('=') || spec.contains('[') {
        (spec.to_string(), PathBuf::from("./<string>"))
    } else {
        return Err(os_error(format!(
            "{spec}: no such file (and not TOML text)"
        )));
    };
    let file_name = file.display().to_string();
    let table: toml::Table = text
        .parse()
        .map_err(|e| value_error(format!("{file_name}: {e}")))?;
    if table.contains_key("controller") {
        // A scenario file: its [controller] on its robot file.
        let dir = file.parent().unwrap_or(Path::new("."));
        let table = gid_loop::scenario::with_defaults(table);
        let sc = Scenario::from_table(table, &file_name, dir).map_err(value_error)?;
        let robot = sc.robot_path();
        return Ok((sc.controller.clone(), Some(robot), Some(sc)));
    }
    let spec = ControllerSpec::from_toml_str(&text, &file).map_err(value_error)?;
    Ok((spec, None, None))
}

fn status(s: &Status) -> String {
    match s {
        Status::Ok => "ok".into(),
        Status::Degraded => "degraded".into(),
        Status::Safe(r) => format!("safe: {r:?}"),
    }
}

/// The output of a cycle as a dict of numpy arrays and the report.
pub fn output_dict<'py>(py: Python<'py>, out: &Output) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tau", array1(py, out.tau.as_slice()))?;
    d.set_item("virtual_tau", array1(py, out.virtual_tau.as_slice()))?;
    d.set_item("wheel_torques", out.wheel_torques.map(|w| array1(py, &w)))?;
    d.set_item("contact_wrenches", wrenches(py, &out.contact_wrenches)?)?;
    d.set_item(
        "contact_wrenches_world",
        wrenches(py, &out.contact_wrenches_world)?,
    )?;
    d.set_item("report", report_dict(py, out)?)?;
    Ok(d)
}

fn report_dict<'py>(py: Python<'py>, out: &Output) -> PyResult<Bound<'py, PyDict>> {
    let r = &out.report;
    let d = PyDict::new(py);
    d.set_item("status", status(&r.status))?;
    let levels = PyList::empty(py);
    for l in &r.levels {
        let x = PyDict::new(py);
        x.set_item("level", l.level)?;
        x.set_item("rows", l.rows)?;
        x.set_item("status", format!("{:?}", l.status))?;
        x.set_item("iterations", l.iterations)?;
        x.set_item("dependent_rows", l.dependent_rows)?;
        x.set_item("bound_rows", l.bound_rows)?;
        x.set_item("max_residual", l.max_residual)?;
        x.set_item("time_ns", l.time_ns)?;
        levels.append(x)?;
    }
    d.set_item("levels", levels)?;
    let rf = &r.real_force;
    let x = PyDict::new(py);
    x.set_item(
        "method",
        match rf.method {
            RealForceMethod::Direct => "direct",
            RealForceMethod::Qp => "qp",
            RealForceMethod::QpAdjusted => "qp_adjusted",
        },
    )?;
    x.set_item("qp_status", rf.qp_status.map(|s| format!("{s:?}")))?;
    x.set_item("qp_iterations", rf.qp_iterations)?;
    x.set_item("reduced", rf.reduced)?;
    x.set_item("adjustment_norm", rf.adjustment_norm)?;
    x.set_item("residual_norm", rf.residual_norm)?;
    d.set_item("real_force", x)?;
    let sats = PyList::empty(py);
    for s in &r.saturations {
        let x = PyDict::new(py);
        let dof = match s.dof {
            gid_control::Saturation::LEFT_WHEEL => "left_wheel".into_pyobject(py)?.into_any(),
            gid_control::Saturation::RIGHT_WHEEL => "right_wheel".into_pyobject(py)?.into_any(),
            k => k.into_pyobject(py)?.into_any(),
        };
        x.set_item("dof", dof)?;
        x.set_item("requested", s.requested)?;
        x.set_item("applied", s.applied)?;
        sats.append(x)?;
    }
    d.set_item("saturations", sats)?;
    let t = &r.timings;
    let x = PyDict::new(py);
    x.set_item("kinematics_ns", t.kinematics_ns)?;
    x.set_item("dynamics_ns", t.dynamics_ns)?;
    x.set_item("levels_ns", t.levels_ns)?;
    x.set_item("real_force_ns", t.real_force_ns)?;
    x.set_item("total_ns", t.total_ns)?;
    d.set_item("timings", x)?;
    Ok(d)
}

#[pymethods]
impl Controller {
    /// Builds a controller from a spec: a file path or TOML text.
    ///
    /// The spec is a controller file (the ``gid_control::spec`` form: ``urdf`` + ``base`` or
    /// ``robot``, ``[[task]]``, ``[[contact]]``, ``[settings]``), or a scenario file, whose
    /// ``[controller]`` is built on the robot file it names. ``robot``: a robot file to build
    /// the spec's tasks on instead (its model, passive joints and wheel map). The targets are
    /// set from the initial configuration (a scenario's ``[initial]`` posture, else neutral),
    /// so that the controller holds it. Raises ``ValueError`` naming the file, key, task,
    /// joint or link at fault.
    #[staticmethod]
    #[pyo3(signature = (spec, robot = None))]
    fn from_spec(spec: PathBuf, robot: Option<PathBuf>) -> PyResult<Controller> {
        let spec_str = spec.to_string_lossy().into_owned();
        let (cs, scenario_robot, scenario) = read_spec(&spec_str)?;
        let robot = robot.or(scenario_robot);
        let (mut ctrl, urdf) = match &robot {
            Some(path) => {
                let rf = RobotFile::load(path).map_err(value_error)?;
                let cm = rf.controller_model().map_err(value_error)?;
                (cs.build_for_robot(&cm).map_err(value_error)?, rf.urdf)
            }
            None => (
                cs.build_with_own_model().map_err(value_error)?,
                cs.urdf.clone().unwrap_or_default(),
            ),
        };
        let initial = match &scenario {
            Some(sc) => sc
                .initial_configuration(ctrl.model(), &urdf)
                .map_err(value_error)?,
            None => gid_rbd::neutral(ctrl.model()),
        };
        ctrl.set_targets_from_state(&initial).map_err(value_error)?;
        Ok(Controller {
            place: Place::Own(Box::new(ctrl)),
            initial,
        })
    }

    /// A copy of the controller's model (its own buffers): the model GID computes with.
    #[getter]
    fn model(&mut self, py: Python<'_>) -> PyResult<Model> {
        self.with(py, |c| Ok(Model::wrap(c.model().clone())))
    }

    /// Configuration dimension.
    #[getter]
    fn nq(&mut self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |c| Ok(c.model().nq))
    }

    /// Velocity dimension.
    #[getter]
    fn nv(&mut self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |c| Ok(c.model().nv))
    }

    /// The task names, in priority-file order.
    #[getter]
    fn task_names(&mut self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.with(py, |c| Ok(c.task_names().map(str::to_string).collect()))
    }

    /// The configuration the targets were set from at construction.
    #[getter]
    fn initial_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.initial)
    }

    /// One control cycle from the sensed ``q`` (nq) and ``v`` (nv).
    ///
    /// Returns a dict: ``tau`` (nv; a wheel-equivalent base's ``(m_z, f_x)`` included),
    /// ``virtual_tau``, ``wheel_torques`` (``[τ_L, τ_R]`` by eq. 9, or None), ``contact_wrenches``
    /// and ``contact_wrenches_world`` (one ``[moment; force]`` row per contact) and ``report``
    /// (``status``, ``levels``, ``real_force``, ``saturations``, ``timings``). A state of the
    /// wrong size or with a non-finite entry raises ``ValueError``.
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        q: Vector<'py>,
        v: Vector<'py>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.with(py, |c| {
            // The state is read in place while the cycle runs, then the dict is built.
            with_slice(&q, |q| with_slice(&v, |v| c.compute(q, v).map(|_| ())))
                .map_err(value_error)?;
            output_dict(py, c.output())
        })
    }

    /// The last cycle's output (as :meth:`compute` returns it).
    fn output<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.with(py, |c| output_dict(py, c.output()))
    }

    /// Sets every target from configuration ``q`` (frames: their pose; joints: ``q``; CoM: its
    /// position) and zeroes the velocity and acceleration targets and force objectives.
    fn set_targets_from_state(&mut self, py: Python<'_>, q: Vector<'_>) -> PyResult<()> {
        self.with(py, |c| {
            with_slice(&q, |q| c.set_targets_from_state(q).map_err(value_error))
        })
    }

    /// The full dimension of a task's space (the length of its target, gain and force vectors).
    fn task_dim(&mut self, py: Python<'_>, name: &str) -> PyResult<usize> {
        self.with(py, |c| {
            let id = task(c, name)?;
            c.task_dim(id).map_err(value_error)
        })
    }

    /// The current value of a frame, points or CoM task's space at ``q``:
    /// ``(rotation, translation)`` in the world.
    fn task_pose<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: Vector<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.with(py, |c| {
            let id = task(c, name)?;
            let m = with_slice(&q, |q| c.task_pose(id, q)).map_err(value_error)?;
            pose(py, &m)
        })
    }

    /// Sets the world pose target of a frame task (``rotation`` 3×3, ``translation`` 3).
    fn set_pose_target(
        &mut self,
        py: Python<'_>,
        name: &str,
        rotation: &Bound<'_, PyAny>,
        translation: Vector<'_>,
    ) -> PyResult<()> {
        let m = se3_from(rotation, &translation)?;
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_pose_target(id, &m).map_err(value_error)
        })
    }

    /// Sets the world position target of a frame, points or CoM task.
    fn set_position_target(&mut self, py: Python<'_>, name: &str, p: Vector<'_>) -> PyResult<()> {
        let p = nalgebra::Vector3::from(to_array::<3>(&p, "position")?);
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_position_target(id, &p).map_err(value_error)
        })
    }

    /// Sets the joint-position target of a joint-space task (its joints' ``q`` concatenated).
    fn set_joint_target(&mut self, py: Python<'_>, name: &str, q: Vector<'_>) -> PyResult<()> {
        let q = to_vec(&q);
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_joint_target(id, &q).map_err(value_error)
        })
    }

    /// Sets the velocity target (the task's full dimension).
    fn set_velocity_target(&mut self, py: Python<'_>, name: &str, v: Vector<'_>) -> PyResult<()> {
        let v = to_vec(&v);
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_velocity_target(id, &v).map_err(value_error)
        })
    }

    /// Sets the acceleration target (the task's full dimension).
    fn set_acceleration_target(
        &mut self,
        py: Python<'_>,
        name: &str,
        a: Vector<'_>,
    ) -> PyResult<()> {
        let a = to_vec(&a);
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_acceleration_target(id, &a).map_err(value_error)
        })
    }

    /// Sets the force objective added to the task's virtual force (``[moment; force]`` for a
    /// pose, in the task's axes).
    fn set_force(&mut self, py: Python<'_>, name: &str, f: Vector<'_>) -> PyResult<()> {
        let f = to_vec(&f);
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_force(id, &f).map_err(value_error)
        })
    }

    /// Sets a task's stiffness ``K_p`` and damping ``K_v`` (full dimension each, or one number
    /// for every axis).
    fn set_gains(
        &mut self,
        py: Python<'_>,
        name: &str,
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        self.with(py, |c| {
            let id = task(c, name)?;
            let dim = c.task_dim(id).map_err(value_error)?;
            let k = per_axis(stiffness, dim, name, "stiffness")?;
            let d = per_axis(damping, dim, name, "damping")?;
            c.set_gains(id, &k, &d).map_err(value_error)
        })
    }

    /// Switches a task on or off (a disabled task's rows carry no force).
    fn set_enabled(&mut self, py: Python<'_>, name: &str, enabled: bool) -> PyResult<()> {
        self.with(py, |c| {
            let id = task(c, name)?;
            c.set_enabled(id, enabled).map_err(value_error)
        })
    }

    /// Whether a task is enabled.
    fn enabled(&mut self, py: Python<'_>, name: &str) -> PyResult<bool> {
        self.with(py, |c| {
            let id = task(c, name)?;
            c.enabled(id).map_err(value_error)
        })
    }

    fn __repr__(&mut self, py: Python<'_>) -> PyResult<String> {
        self.with(py, |c| {
            let names: Vec<&str> = c.task_names().collect();
            Ok(format!(
                "gid.Controller(model='{}', nv={}, tasks=[{}])",
                c.model().name,
                c.model().nv,
                names.join(", ")
            ))
        })
    }
}

/// A gain argument: one number for every axis, or `dim` numbers.
fn per_axis(x: &Bound<'_, PyAny>, dim: usize, task: &str, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(k) = x.extract::<f64>() {
        return Ok(vec![k; dim]);
    }
    let v: Vec<f64> = x.extract().map_err(|_| {
        value_error(format!(
            "task '{task}': {what} must be a number or {dim} numbers"
        ))
    })?;
    Ok(v)
}
