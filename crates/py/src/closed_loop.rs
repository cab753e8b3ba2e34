//! `gid.ClosedLoop` (gid-loop's closed loop stepped from Python) and `gid.run` (a scenario run
//! with overrides).

use std::path::{Path, PathBuf};

use gid_loop::scenario::{self, EventSpec, Scenario};
use gid_loop::LoopSettings;
use gid_robot::RobotFile;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};
use toml::{Table, Value};

use crate::controller::{output_dict, Controller};
use crate::convert::{array1, json_to_py, os_error, pose, to_array, to_vec, value_error, Vector};
use crate::model::Model;

/// Two numpy vectors (a force and a moment).
type VectorPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The whole robot in closed loop: the plant of ``gid-sim`` (truth, for evaluation only), one
/// board per drive (an IJU or a current drive, as the robot file says), the state estimate from
/// the encoders and odometry, and GID at its own rate.
///
/// Build it from a robot file and a :class:`Controller` (``ClosedLoop(robot, controller)``), or
/// from a scenario file (:meth:`from_scenario`). Step it with :meth:`step`; push it with
/// :meth:`apply`.
#[pyclass(module = "gid", unsendable)]
pub struct ClosedLoop {
    pub(crate) inner: gid_loop::ClosedLoop,
    initial: Vec<f64>,
}

fn settings(observer: Option<bool>, friction_compensation: Option<f64>) -> LoopSettings {
    let mut s = LoopSettings::default();
    if let Some(o) = observer {
        s.observer = o;
    }
    if let Some(f) = friction_compensation {
        s.friction_compensation = f;
    }
    s
}

/// A scenario's source: a built-in name (a file of the checkout's `scenarios/`) or a path.
fn scenario_file(spec: &Path) -> PyResult<PathBuf> {
    if spec.is_file() {
        return Ok(spec.to_path_buf());
    }
    let builtin = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(spec)
        .with_extension("toml");
    if spec.components().count() == 1 && builtin.is_file() {
        return Ok(builtin);
    }
    Err(os_error(format!(
        "{}: no such scenario file (nor a scenario of {})",
        spec.display(),
        builtin.parent().unwrap_or(Path::new(".")).display()
    )))
}

/// Reads a scenario: the file, its optional tables' defaults, `set` by dotted path, then the
/// duration. Returns it with its name (the file's stem, as `gid run` names it).
fn resolve(
    spec: &Path,
    set: Option<&Bound<'_, PyDict>>,
    duration: Option<f64>,
) -> PyResult<(Scenario, String)> {
    let path = scenario_file(spec)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(&path)
        .map_err(|e| os_error(format!("{file}: cannot read: {e}")))?;
    let table: Table = text
        .parse()
        .map_err(|e| value_error(format!("{file}: {e}")))?;
    let mut table = scenario::with_defaults(table);
    if let Some(set) = set {
        for (k, v) in set.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error("set: every key is a dotted path string"))?;
            set_key(&mut table, &key, &v)?;
        }
    }
    if let Some(d) = duration {
        table.insert("duration".into(), Value::Float(d));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let sc = Scenario::from_table(table, &name, dir).map_err(value_error)?;
    Ok((sc, name))
}

/// `table[key] = value`, the value read as the type the key holds.
fn set_key(table: &mut Table, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    if key == "kind" {
        return Err(value_error("set: the kind of a scenario cannot be set"));
    }
    let slot = scenario::value_at_mut(table, key).ok_or_else(|| {
        value_error(format!(
            "set: unknown key '{key}' (a dotted path of the scenario, e.g. plant.mass_scale or \
             controller.task.NAME.stiffness)"
        ))
    })?;
    *slot = to_toml(key, slot, value)?;
    Ok(())
}

/// A Python value as a TOML value of the type of `slot` (an integer is accepted for a number).
fn to_toml(key: &str, slot: &Value, x: &Bound<'_, PyAny>) -> PyResult<Value> {
    let wrong = |expected: &str| {
        value_error(format!(
            "set: '{key}' is {expected}, not {}",
            x.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    let is_bool = x.is_instance_of::<PyBool>();
    Ok(match slot {
        Value::Float(_)
            if !is_bool
                && (x.is_instance_of::<PyFloat>()
                    || x.is_instance_of::<PyInt>()
                    || x.hasattr("__float__")?) =>
        {
            Value::Float(x.extract::<f64>().map_err(|_| wrong("a number"))?)
        }
        Value::Float(_) => return Err(wrong("a number")),
        Value::Integer(_) if !is_bool => {
            Value::Integer(x.extract::<i64>().map_err(|_| wrong("an integer"))?)
        }
        Value::Integer(_) => return Err(wrong("an integer")),
        Value::Boolean(_) if is_bool => Value::Boolean(x.extract()?),
        Value::Boolean(_) => return Err(wrong("true or false")),
        Value::String(_) if x.is_instance_of::<PyString>() => Value::String(x.extract()?),
        Value::String(_) => return Err(wrong("a string")),
        Value::Array(items) => {
            if x.is_instance_of::<PyString>() {
                return Err(wrong("an array"));
            }
            let elements: Vec<Bound<'_, PyAny>> = x
                .try_iter()
                .map_err(|_| wrong("an array"))?
                .collect::<PyResult<_>>()?;
            let mut out = Vec::with_capacity(elements.len());
            for e in &elements {
                // Each element takes the type of the key's first element (a number by default).
                let elem_slot = items.first().cloned().unwrap_or(Value::Float(0.0));
                out.push(to_toml(key, &elem_slot, e)?);
            }
            Value::Array(out)
        }
        Value::Table(_) => {
            return Err(wrong(
                "a table (set its keys one by one, e.g. key.sub=value)",
            ))
        }
        Value::Datetime(_) => return Err(wrong("a date")),
    })
}

/// The summary of a run, in the shape of `gid run`'s `summary.json` (a missing value is None).
fn summary<'py>(
    py: Python<'py>,
    name: &str,
    duration: f64,
    r: &scenario::RunResult,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("scenario", name)?;
    d.set_item("duration_s", duration)?;
    d.set_item("wall_time_s", r.wall_s)?;
    let rtf = if r.wall_s > 0.0 {
        r.simulated_s / r.wall_s
    } else {
        0.0
    };
    d.set_item("real_time_factor", rtf)?;
    if r.interrupted {
        d.set_item("interrupted", true)?;
        d.set_item("time_reached_s", r.simulated_s)?;
    }
    let metrics = PyDict::new(py);
    for (k, v) in &r.metrics {
        metrics.set_item(k, json_to_py(py, v)?)?;
    }
    d.set_item("metrics", metrics)?;
    let checks = PyList::empty(py);
    for c in &r.checks {
        let x = PyDict::new(py);
        x.set_item("name", &c.name)?;
        x.set_item("value", c.value.filter(|v| v.is_finite()))?;
        x.set_item("threshold", c.threshold)?;
        x.set_item("pass", c.pass)?;
        if let Some(n) = &c.note {
            x.set_item("note", n)?;
        }
        if let Some(l) = &c.link {
            x.set_item("link", l)?;
        }
        checks.append(x)?;
    }
    d.set_item("checks", checks)?;
    Ok(d)
}

/// The log as a dict of numpy columns, by header (``"t [s]"`` first).
fn log_columns<'py>(py: Python<'py>, log: &scenario::Log) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (c, h) in log.headers.iter().enumerate() {
        let col: Vec<f64> = log.rows().map(|r| r[c]).collect();
        d.set_item(h, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// Runs a closed-loop scenario to its end, as ``gid run`` does, without writing files.
///
/// ``scenario``: a scenario file, or the name of one of the checkout's ``scenarios/``.
/// ``set``: overrides by dotted path, as ``gid run --set`` (``{"plant.mass_scale": 1.1,
/// "events.push.force": [50.0, 0.0, 0.0], "controller.task.head.stiffness": [...]}``), each
/// value read as the type its key holds. ``duration``: the simulated time [s].
///
/// Returns ``(summary, log)``: the summary as ``summary.json`` has it (``metrics``, ``checks``
/// with ``name``, ``value``, ``threshold``, ``pass``) and the log as a dict of numpy columns by
/// header. Ctrl-C stops the run at its next 0.1 s; the summary then says ``interrupted``.
#[pyfunction]
#[pyo3(signature = (scenario, set = None, duration = None))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    set: Option<&Bound<'py, PyDict>>,
    duration: Option<f64>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (sc, name) = resolve(&scenario, set, duration)?;
    let r = scenario::run_with(&sc, &mut |_| py.check_signals().is_ok()).map_err(value_error)?;
    Ok((
        summary(py, &name, sc.duration, &r)?,
        log_columns(py, &r.log)?,
    ))
}

#[pymethods]
impl ClosedLoop {
    /// A closed loop of the robot file ``robot`` driven by ``controller`` (built for that robot,
    /// e.g. ``Controller.from_spec(spec, robot=robot)``), which moves into the loop (use the
    /// loop's :attr:`controller` afterwards). ``q0``: the controller configuration to start at
    /// (default: the one the controller's targets were set from); the plant starts at the same
    /// joint values, its base at the origin. ``observer``: the IJUs' disturbance observers;
    /// ``friction_compensation``: the fraction of catalogue friction the current drives add.
    #[new]
    #[pyo3(signature = (robot, controller, q0 = None, observer = None, friction_compensation = None))]
    fn new(
        robot: PathBuf,
        mut controller: PyRefMut<'_, Controller>,
        q0: Option<Vector<'_>>,
        observer: Option<bool>,
        friction_compensation: Option<f64>,
    ) -> PyResult<ClosedLoop> {
        let rf = RobotFile::load(&robot).map_err(value_error)?;
        let (ctrl, initial) = controller.take()?;
        let q0 = q0.map(|q| to_vec(&q)).unwrap_or(initial);
        let inner =
            gid_loop::ClosedLoop::new(&rf, ctrl, &q0, settings(observer, friction_compensation))
                .map_err(value_error)?;
        Ok(ClosedLoop { inner, initial: q0 })
    }

    /// The closed loop of a scenario file (or a built-in's name): its robot file, its
    /// ``[controller]`` holding its ``[initial]`` posture, its ``[loop]`` and ``[plant]``
    /// settings and its ``[events]`` as interactions. ``set`` and ``duration`` as for
    /// :func:`run`. Its integral supervisors, log and checks are :func:`run`'s, not the loop's.
    #[staticmethod]
    #[pyo3(signature = (scenario, set = None))]
    fn from_scenario(scenario: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<ClosedLoop> {
        let (sc, _) = resolve(&scenario, set, None)?;
        let scenario::Start {
            robot: rf,
            ctrl,
            q0,
        } = scenario::build_controller(&sc).map_err(value_error)?;
        let s = sc.loop_.settings(sc.plant.settings());
        let mut inner = gid_loop::ClosedLoop::new(&rf, ctrl, &q0, s).map_err(value_error)?;
        for (name, e) in &sc.events {
            let i = e.interaction(name).map_err(value_error)?;
            inner.add_interaction(name, &i).map_err(value_error)?;
        }
        Ok(ClosedLoop { inner, initial: q0 })
    }

    /// The loop's controller: set its targets, gains and tasks between steps.
    #[getter]
    fn controller(slf: Bound<'_, Self>) -> Controller {
        let initial = slf.borrow().initial.clone();
        Controller::in_loop(slf.unbind(), initial)
    }

    /// Runs ``n`` board periods (each: estimate, GID when due, boards, plant).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, n: u64) {
        for _ in 0..n {
            self.inner.tick();
        }
    }

    /// Runs for ``seconds`` of simulated time (whole board periods); returns the time reached.
    fn run_for(&mut self, py: Python<'_>, seconds: f64) -> PyResult<f64> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(value_error(format!(
                "run_for: {seconds} s must be finite and >= 0"
            )));
        }
        let n = (seconds / self.inner.board_dt()).round() as u64;
        for k in 0..n {
            if k % 4000 == 0 {
                py.check_signals()?;
            }
            self.inner.tick();
        }
        Ok(self.inner.time())
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Board period [s].
    #[getter]
    fn board_dt(&self) -> f64 {
        self.inner.board_dt()
    }

    /// GID period [s].
    #[getter]
    fn control_dt(&self) -> f64 {
        self.inner.control_dt()
    }

    /// What the sensors read at the end of the last board period: ``encoder_counts`` and
    /// ``joint_torque`` [N·m] (NaN without a torque sensor), one per drive of ``drive_names``;
    /// and the controller's estimate from them, ``estimated_q`` and ``estimated_v``.
    fn sensors<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let s = self.inner.sensors();
        d.set_item(
            "encoder_counts",
            PyArray1::from_slice(py, &s.encoder_counts),
        )?;
        d.set_item("joint_torque", array1(py, &s.joint_torque))?;
        let names: Vec<String> = self
            .inner
            .plant()
            .drive_names()
            .into_iter()
            .map(str::to_string)
            .collect();
        d.set_item("drive_names", names)?;
        d.set_item("estimated_q", array1(py, self.inner.estimated_q()))?;
        d.set_item("estimated_v", array1(py, self.inner.estimated_v()))?;
        Ok(d)
    }

    /// The plant's truth, for evaluation only (the controller never reads it): ``t``, ``q`` and
    /// ``v`` in the plant model's layout (:attr:`plant_model`), its kinetic energy.
    fn truth<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let p = self.inner.plant();
        d.set_item("t", p.time())?;
        d.set_item("q", array1(py, p.q()))?;
        d.set_item("v", array1(py, p.v()))?;
        d.set_item("kinetic_energy", p.kinetic_energy())?;
        Ok(d)
    }

    /// A copy of the plant's model (the URDF on a free base for a wheeled robot, nothing
    /// locked): the layout of ``truth()["q"]``.
    #[getter]
    fn plant_model(&mut self) -> Model {
        Model::wrap(self.inner.plant().model().clone())
    }

    /// The true world pose of link ``name`` in the plant: ``(rotation, translation)``.
    fn frame_pose<'py>(&mut self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let p = self.inner.plant();
        let k = p.model().require_frame(name).map_err(value_error)?;
        pose(py, &p.frame_pose(k))
    }

    /// The controller's last output and report (as :meth:`Controller.compute` returns it).
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        output_dict(py, self.inner.report())
    }

    /// The last GID joint torques (controller order).
    #[getter]
    fn gid_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.gid_torques())
    }

    /// The last wheel torques of eq. 9, ``[left, right]`` (zero without wheels).
    #[getter]
    fn wheel_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.wheel_torques())
    }

    /// Counters of the run so far: GID cycles, safe outputs, IJU saturations, GID wall time.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("gid_cycles", s.gid_cycles)?;
        d.set_item("gid_safe", s.gid_safe)?;
        d.set_item("gid_wall_s", s.gid_wall)?;
        d.set_item("iju_saturations", s.iju_saturations)?;
        Ok(d)
    }

    /// Applies a named interaction, as a scenario's ``[events.NAME]``: a force [N] and moment
    /// [N·m] (world axes) at ``point`` (link frame) of ``link``, or, with a ``stiffness``
    /// [N/m], a spring-damper pulling the point toward a target that starts at its position
    /// plus ``offset`` and moves at ``velocity``. It starts at ``start`` (default: now), lasts
    /// ``duration`` seconds (default: until removed) with ``ramp`` seconds at each end.
    #[pyo3(signature = (name, link, force = None, torque = None, point = None, start = None,
        duration = 1e6, ramp = 0.0, stiffness = 0.0, damping = 0.0, offset = None, velocity = None))]
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &mut self,
        name: &str,
        link: &str,
        force: Option<Vector<'_>>,
        torque: Option<Vector<'_>>,
        point: Option<Vector<'_>>,
        start: Option<f64>,
        duration: f64,
        ramp: f64,
        stiffness: f64,
        damping: f64,
        offset: Option<Vector<'_>>,
        velocity: Option<Vector<'_>>,
    ) -> PyResult<()> {
        let three = |x: Option<Vector<'_>>, what: &str| -> PyResult<[f64; 3]> {
            x.map_or(Ok([0.0; 3]), |x| to_array::<3>(&x, what))
        };
        let e = EventSpec {
            link: link.to_string(),
            point: three(point, "point")?,
            force: three(force, "force")?,
            torque: three(torque, "torque")?,
            start: start.unwrap_or(self.inner.time()),
            duration,
            ramp,
            stiffness,
            damping,
            offset: three(offset, "offset")?,
            velocity: three(velocity, "velocity")?,
        };
        let i = e.interaction(name).map_err(value_error)?;
        self.inner.add_interaction(name, &i).map_err(value_error)
    }

    /// Removes the interaction ``name``.
    fn remove(&mut self, name: &str) -> PyResult<()> {
        if self.inner.remove_interaction(name) {
            Ok(())
        } else {
            Err(value_error(format!("no interaction named '{name}'")))
        }
    }

    /// The force and moment ``(force, moment)`` [N, N·m] (world axes, the moment about the
    /// point) that interaction ``name`` applied in the last step: truth, for evaluation.
    fn interaction_wrench<'py>(&self, py: Python<'py>, name: &str) -> PyResult<VectorPair<'py>> {
        let (f, m) = self
            .inner
            .interaction_wrench(name)
            .ok_or_else(|| value_error(format!("no interaction named '{name}'")))?;
        Ok((array1(py, f.as_slice()), array1(py, m.as_slice())))
    }

    fn __repr__(&self) -> String {
        format!(
            "gid.ClosedLoop(t={:.4} s, board_dt={} s, control_dt={} s)",
            self.inner.time(),
            self.inner.board_dt(),
            self.inner.control_dt()
        )
    }
}
