//! tumble._core: the PyO3 binding. Conversion and error mapping only; every computation is in
//! tumble-core.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use tumble_core::builtin;
use tumble_core::contact::{Anchor, Ground, Terrain};
use tumble_core::dynamics::{Integrator, Params, Simulator, State};
use tumble_core::error::{ErrorKind, TumbleError};
use tumble_core::model::{parse_figure, Figure, Root};
use tumble_core::search::{Control, Input, Progress};
use tumble_core::task::{self, parse_task, Evaluator, ExprEvaluator, Needs, PlanOptions, Resolver, Task};

use tumble_core::engine::{ForeignEngine, NativeEngine, Obs, StageBackend};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

mod envs;
mod track;

create_exception!(_core, TumbleErrorPy, PyValueError, "Base class of tumble's errors.");
create_exception!(_core, FigureError, TumbleErrorPy, "A figure file or figure value is invalid.");
create_exception!(_core, TerrainError, TumbleErrorPy, "A terrain file or terrain value is invalid.");
create_exception!(_core, TaskError, TumbleErrorPy, "A task file or task value is invalid.");
create_exception!(_core, MotionError, TumbleErrorPy, "A motion file is invalid or of an unknown version.");
create_exception!(_core, InputError, TumbleErrorPy, "An argument is invalid.");
create_exception!(_core, InternalError, TumbleErrorPy, "A bug in tumble: an internal check failed. Please report it with its message.");

thread_local! {
    /// Set while a guarded call runs: its panic becomes an InternalError, so the panic hook
    /// need not print it.
    static GUARDED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `f`, turning a panic in the core into an `InternalError` with the panic's message, so
/// that no panic crosses into Python (PyO3 would raise a `PanicException`, a BaseException).
fn guard<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    let outer = GUARDED.with(|g| g.replace(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(outer));
    r.map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        InternalError::new_err(format!("internal error (a bug in tumble, please report it): {msg}"))
    })
}

/// The panic hook: silent inside a guarded call (the message travels in the InternalError),
/// the previous hook's everywhere else (other code in the process keeps its reports).
fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !GUARDED.with(|g| g.get()) {
            previous(info);
        }
    }));
}

/// Panics inside the core, through the same guard as every entry point: the test of the guard.
#[pyfunction]
fn _force_internal_error(message: &str) -> PyResult<()> {
    guard(|| panic!("{message}"))
}

/// The one place core errors become Python exceptions.
fn to_py(e: TumbleError) -> PyErr {
    let msg = e.to_string();
    match e.kind {
        ErrorKind::Figure => FigureError::new_err(msg),
        ErrorKind::Terrain => TerrainError::new_err(msg),
        ErrorKind::Task => TaskError::new_err(msg),
        ErrorKind::Motion => MotionError::new_err(msg),
        ErrorKind::Input => InputError::new_err(msg),
    }
}

/// A serde value (the core's statistics, inputs, traces) as plain Python objects: dicts, lists,
/// floats, ints, strings, bools, None.
fn to_object<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i), _) => i.into_pyobject(py)?.into_any(),
            (_, _, f) => f.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_object(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_object(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Anything the core can serialize, as plain Python objects.
fn typed<'py, T: serde::Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(x).map_err(|e| InternalError::new_err(format!("internal error: {e}")))?;
    to_object(py, &v)
}

fn input_err(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

#[pyclass(name = "Figure", module = "tumble._core", frozen)]
#[derive(Clone)]
struct PyFigure {
    inner: Figure,
}

#[pymethods]
impl PyFigure {
    /// Parse a figure from TOML source; `file` names it in errors.
    #[staticmethod]
    fn from_toml(src: &str, file: &str) -> PyResult<Self> {
        guard(|| parse_figure(src, file))?.map(|inner| PyFigure { inner }).map_err(to_py)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    #[getter]
    fn source(&self) -> &str {
        &self.inner.source
    }

    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }

    #[getter]
    fn coord_names(&self) -> Vec<String> {
        self.inner.coord_names()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints.iter().map(|j| j.name.clone()).collect()
    }

    #[getter]
    fn point_names(&self) -> Vec<String> {
        self.inner.points.iter().map(|p| p.name.clone()).collect()
    }

    #[getter]
    fn contact_names(&self) -> Vec<String> {
        self.inner.points.iter().filter(|p| p.contact).map(|p| p.name.clone()).collect()
    }

    #[getter]
    fn pinned(&self) -> Option<(f64, f64)> {
        match self.inner.root {
            Root::Free => None,
            Root::Pinned { at } => Some((at[0], at[1])),
        }
    }

    /// Links, joints and points as plain dicts (for drawing and inspection).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = &self.inner;
        let d = PyDict::new(py);
        d.set_item("name", &f.name)?;
        d.set_item("description", &f.description)?;
        d.set_item("coord_names", f.coord_names())?;
        d.set_item("pinned", self.pinned())?;
        d.set_item("body", &f.links[f.body].name)?;
        let links = PyList::empty(py);
        for l in &f.links {
            let x = PyDict::new(py);
            x.set_item("name", &l.name)?;
            x.set_item("length", l.length)?;
            x.set_item("mass", l.mass)?;
            x.set_item("com", (l.com_local[0], l.com_local[1]))?;
            x.set_item("inertia", l.inertia)?;
            x.set_item("parent_joint", l.parent_joint)?;
            links.append(x)?;
        }
        d.set_item("links", links)?;
        let joints = PyList::empty(py);
        for j in &f.joints {
            let x = PyDict::new(py);
            x.set_item("name", &j.name)?;
            x.set_item("parent", j.parent)?;
            x.set_item("child", j.child)?;
            x.set_item("at", (j.at_parent[0], j.at_parent[1]))?;
            x.set_item("kp", j.servo.kp)?;
            x.set_item("kd", j.servo.kd)?;
            x.set_item("torque_limit", j.servo.torque_limit)?;
            x.set_item("limits", j.limits)?;
            x.set_item("armature", j.armature)?;
            x.set_item("damping", j.damping)?;
            x.set_item("stiffness", j.stiffness)?;
            x.set_item("spring_angle", j.spring_angle)?;
            x.set_item("coord", j.coord)?;
            joints.append(x)?;
        }
        d.set_item("joints", joints)?;
        let points = PyList::empty(py);
        for p in &f.points {
            let x = PyDict::new(py);
            x.set_item("name", &p.name)?;
            x.set_item("link", p.link)?;
            x.set_item("at", (p.at_local[0], p.at_local[1]))?;
            x.set_item("contact", p.contact)?;
            points.append(x)?;
        }
        d.set_item("points", points)?;
        Ok(d)
    }
}

#[pyclass(name = "Terrain", module = "tumble._core", frozen)]
#[derive(Clone)]
struct PyTerrain {
    inner: Terrain,
}

#[pymethods]
impl PyTerrain {
    #[staticmethod]
    fn from_toml(src: &str, file: &str) -> PyResult<Self> {
        guard(|| Terrain::parse(src, file))?.map(|inner| PyTerrain { inner }).map_err(to_py)
    }

    #[staticmethod]
    fn flat(y: f64) -> Self {
        PyTerrain { inner: Terrain::flat(y) }
    }

    /// A terrain from (x, y) vertices and ground material (None keeps the default).
    #[staticmethod]
    #[pyo3(signature = (name, points, stiffness=None, damping=None, friction=None))]
    fn from_points(name: &str, points: Vec<(f64, f64)>, stiffness: Option<f64>, damping: Option<f64>, friction: Option<f64>) -> PyResult<Self> {
        let d = Ground::default();
        let g = Ground {
            stiffness: stiffness.unwrap_or(d.stiffness),
            damping: damping.unwrap_or(d.damping),
            friction: friction.unwrap_or(d.friction),
            ..d
        };
        let pts = points.into_iter().map(|(x, y)| [x, y]).collect();
        guard(|| Terrain::from_points(name, pts, g))?.map(|inner| PyTerrain { inner }).map_err(to_py)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    #[getter]
    fn source(&self) -> &str {
        &self.inner.source
    }

    #[getter]
    fn points(&self) -> Vec<(f64, f64)> {
        self.inner.points.iter().map(|p| (p[0], p[1])).collect()
    }

    #[getter]
    fn ground<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.inner.ground;
        let d = PyDict::new(py);
        d.set_item("stiffness", g.stiffness)?;
        d.set_item("damping", g.damping)?;
        d.set_item("tangential_stiffness", g.tangential_stiffness)?;
        d.set_item("tangential_damping", g.tangential_damping)?;
        d.set_item("friction", g.friction)?;
        Ok(d)
    }

    fn height(&self, x: f64) -> PyResult<f64> {
        guard(|| self.inner.height(x))
    }
}

/// The whole simulator state: step count, time (step * dt), q, qd and the contact anchors.
#[pyclass(name = "State", module = "tumble._core", frozen)]
#[derive(Clone)]
struct PyState {
    inner: State,
}

#[pymethods]
impl PyState {
    /// A state from its parts (as a motion file or `to_dict` gives them); `anchors` is one
    /// (active, x, y) per contact point.
    #[new]
    #[pyo3(signature = (step, t, q, qd, anchors))]
    fn new(step: u64, t: f64, q: Vec<f64>, qd: Vec<f64>, anchors: Vec<(bool, f64, f64)>) -> PyResult<Self> {
        if q.len() != qd.len() || q.iter().chain(&qd).any(|x| !x.is_finite()) || !t.is_finite() {
            return Err(input_err("a state needs finite q and qd of one length and a finite t"));
        }
        if anchors.iter().any(|a| !(a.1.is_finite() && a.2.is_finite())) {
            return Err(input_err("a state's anchors must be finite"));
        }
        let anchors = anchors.into_iter().map(|(active, x, y)| Anchor { active, at: [x, y] }).collect();
        Ok(PyState { inner: State { step, t, q, qd, anchors, targets: Vec::new(), ext: Vec::new() } })
    }
    #[getter]
    fn step(&self) -> u64 {
        self.inner.step
    }
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t
    }
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.q)
    }
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.qd)
    }
    /// (active, x, y) per contact point.
    #[getter]
    fn anchors(&self) -> Vec<(bool, f64, f64)> {
        self.inner.anchors.iter().map(|a| (a.active, a.at[0], a.at[1])).collect()
    }
    fn __eq__(&self, other: &PyState) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!("State(step={}, t={}, q={:?})", self.inner.step, self.inner.t, self.inner.q)
    }
}

#[pyclass(name = "Simulator", module = "tumble._core")]
struct PySimulator {
    inner: Simulator,
}

fn vec_of(a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    Ok(a.as_array().iter().copied().collect())
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (figure, terrain, dt=0.001, integrator="euler", kp=None, kd=None, implicit=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(figure: &PyFigure, terrain: &PyTerrain, dt: f64, integrator: &str, kp: Option<f64>, kd: Option<f64>, implicit: bool) -> PyResult<Self> {
        let integrator = Integrator::parse(integrator).map_err(to_py)?;
        let params = Params { dt, integrator, implicit, ..Params::default() };
        let mut inner = Simulator::new(figure.inner.clone(), terrain.inner.clone(), params).map_err(to_py)?;
        inner.set_gains(kp, kd);
        Ok(PySimulator { inner })
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.inner.params().dt
    }

    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.params().integrator.name()
    }

    #[getter]
    fn implicit(&self) -> bool {
        self.inner.params().implicit
    }

    #[getter]
    fn gains(&self) -> Vec<(f64, f64)> {
        self.inner.servos().iter().map(|s| (s.kp, s.kd)).collect()
    }

    /// The state at step 0 from (q, qd), with no contact anchors.
    fn start(&self, q: PyReadonlyArray1<'_, f64>, qd: PyReadonlyArray1<'_, f64>) -> PyResult<PyState> {
        Ok(PyState { inner: self.inner.state(&vec_of(&q)?, &vec_of(&qd)?).map_err(to_py)? })
    }

    /// Step once per row of `targets` from `state`; returns a dict of arrays t, q, qd, contact,
    /// the fault (None, or (step, reason)) and `final`, the state after the last row (anchors
    /// and step count included, so a rollout resumed from it continues this one exactly).
    /// Releases the GIL.
    fn rollout<'py>(&mut self, py: Python<'py>, state: &PyState, targets: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.nq();
        if state.inner.q.len() != n || state.inner.anchors.len() != self.inner.n_contacts() {
            return Err(input_err(format!(
                "the state has {} coordinates and {} anchors; this figure has {n} and {}",
                state.inner.q.len(),
                state.inner.anchors.len(),
                self.inner.n_contacts()
            )));
        }
        let nt = self.inner.n_targets();
        let shape = targets.shape();
        if shape[1] != nt && !(nt == 0 && shape[1] <= 1) {
            return Err(input_err(format!("targets must have {nt} columns (one per joint), got {}", shape[1])));
        }
        let steps = shape[0];
        let flat: Vec<f64> = if nt == 0 { vec![0.0; steps] } else { targets.as_array().iter().copied().collect() };
        if flat.iter().any(|x| !x.is_finite()) {
            return Err(input_err("targets must be finite"));
        }
        let mut state = state.inner.clone();
        let sim = &mut self.inner;
        let (r, state) = py.detach(move || guard(|| (sim.rollout(&mut state, &flat), state)))?;
        let rows = r.t.len();
        let nc = self.inner.n_contacts();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, r.t))?;
        d.set_item("q", PyArray1::from_vec(py, r.q).reshape([rows, n])?)?;
        d.set_item("qd", PyArray1::from_vec(py, r.qd).reshape([rows, n])?)?;
        let contact: Vec<bool> = r.contact.into_iter().map(|c| c != 0).collect();
        d.set_item("contact", PyArray1::from_vec(py, contact).reshape([rows, nc])?)?;
        // after a fault the state is part-way through the rejected step: there is no final state
        let fin = r.fault.is_none().then(|| PyState { inner: state });
        d.set_item("fault", r.fault.map(|(k, f)| (k, f.to_string())))?;
        d.set_item("final", fin)?;
        Ok(d)
    }

    /// Measurements of a batch of states (rows of q and qd): named points (x, y, vx, vy),
    /// centre of mass (x, y, vx, vy), angular momentum about it, kinetic and potential energy.
    fn measure<'py>(&mut self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, qd: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.nq();
        if q.shape() != qd.shape() || q.shape()[1] != n {
            return Err(input_err(format!("q and qd must both have shape (rows, {n})")));
        }
        let rows = q.shape()[0];
        let np = self.inner.figure().points.len();
        let (qv, qdv): (Vec<f64>, Vec<f64>) = (q.as_array().iter().copied().collect(), qd.as_array().iter().copied().collect());
        let sim = &mut self.inner;
        let m = py.detach(|| guard(|| sim.measure_batch(&qv, &qdv)))?;
        let (points, com, l, ke, pe) = (m.points, m.com, m.angular_momentum, m.kinetic, m.potential);
        let d = PyDict::new(py);
        let pts: Bound<'py, PyArray3<f64>> = PyArray1::from_vec(py, points).reshape([rows, np, 4])?;
        d.set_item("points", pts)?;
        let c: Bound<'py, PyArray2<f64>> = PyArray1::from_vec(py, com).reshape([rows, 4])?;
        d.set_item("com", c)?;
        d.set_item("L", PyArray1::from_vec(py, l))?;
        d.set_item("kinetic", PyArray1::from_vec(py, ke))?;
        d.set_item("potential", PyArray1::from_vec(py, pe))?;
        Ok(d)
    }

    /// The mass matrix M(q), (nq, nq).
    fn mass_matrix<'py>(&mut self, py: Python<'py>, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec_of(&q)?;
        let n = self.inner.nq();
        if q.len() != n || q.iter().any(|x| !x.is_finite()) {
            return Err(input_err(format!("q must have {n} finite entries")));
        }
        let m = guard(|| self.inner.mass_matrix(&q))?;
        Ok(PyArray1::from_vec(py, m).reshape([n, n])?)
    }

    /// Generalized accelerations at (q, qd) under the servo targets plus optional joint torques.
    #[pyo3(signature = (q, qd, targets, torque=None))]
    fn accelerations<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
        targets: PyReadonlyArray1<'py, f64>,
        torque: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let st = self.inner.state(&vec_of(&q)?, &vec_of(&qd)?).map_err(to_py)?;
        let nt = self.inner.n_targets();
        let targets = vec_of(&targets)?;
        let torque = torque.map(|t| vec_of(&t)).transpose()?;
        if targets.len() != nt || torque.as_ref().is_some_and(|t| t.len() != nt) {
            return Err(input_err(format!("targets and torque must have {nt} entries (one per joint)")));
        }
        let qdd = guard(|| self.inner.accelerations(&st, &targets, torque.as_deref()))?.map_err(|f| input_err(f.to_string()))?;
        Ok(PyArray1::from_vec(py, qdd))
    }
}

#[pyclass(name = "Task", module = "tumble._core", frozen)]
struct PyTask {
    inner: Task,
}

#[pymethods]
impl PyTask {
    /// Parse a task from TOML source. `base_dir` resolves relative figure and terrain paths;
    /// `figure` and `terrain`, as (label, source), replace what the task names.
    #[staticmethod]
    #[pyo3(signature = (src, file, base_dir=None, figure=None, terrain=None, engine=None))]
    fn from_toml(src: &str, file: &str, base_dir: Option<String>, figure: Option<(String, String)>, terrain: Option<(String, String)>, engine: Option<String>) -> PyResult<Self> {
        let resolver = Resolver { base_dir: base_dir.map(Into::into), figure, terrain, engine };
        guard(|| parse_task(src, file, &resolver))?.map(|inner| PyTask { inner }).map_err(to_py)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }
    #[getter]
    fn file(&self) -> &str {
        &self.inner.file
    }
    #[getter]
    fn source(&self) -> &str {
        &self.inner.source
    }
    #[getter]
    fn figure(&self) -> PyFigure {
        PyFigure { inner: self.inner.figure.clone() }
    }
    #[getter]
    fn terrain(&self) -> PyTerrain {
        PyTerrain { inner: self.inner.terrain.clone() }
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.params.dt
    }
    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.params.integrator.name()
    }
    #[getter]
    fn gains(&self) -> (Option<f64>, Option<f64>) {
        (self.inner.kp, self.inner.kd)
    }
    #[getter]
    fn q0(&self) -> Vec<f64> {
        self.inner.q0.clone()
    }
    #[getter]
    fn qd0(&self) -> Vec<f64> {
        self.inner.qd0.clone()
    }
    #[getter]
    fn stage(&self) -> f64 {
        self.inner.stage
    }
    #[getter]
    fn depth_max(&self) -> u32 {
        self.inner.depth_max
    }
    /// The trial budget of a plan that names neither trials nor a time limit (`[search]
    /// trials`), or None: such a plan runs until it completes or reaches the live-node limit.
    #[getter]
    fn trials(&self) -> Option<u64> {
        self.inner.trials
    }
    #[getter]
    fn v_retry(&self) -> f64 {
        self.inner.v_retry
    }
    /// What simulates the task: "native" or "mujoco" (`engine`).
    #[getter]
    fn engine(&self) -> &str {
        &self.inner.engine
    }
    /// The planner the task names (`[search] planner`, default "best_first").
    #[getter]
    fn planner(&self) -> &str {
        &self.inner.planner
    }
    /// The input space the task's inputs are drawn from (`[inputs] space`: "uniform", the
    /// paper's and the default, "local", "poses", "adaptive"; "primitives" for a discrete task).
    #[getter]
    fn space(&self) -> &str {
        &self.inner.input_space.name
    }
    /// The space's settings from the task file, as JSON (per-joint values in input order).
    #[getter]
    fn space_settings(&self) -> String {
        self.inner.input_space.settings.to_string()
    }
    /// The named key poses (the figure's, then the task's): (name, one target per input joint).
    #[getter]
    fn poses(&self) -> Vec<(String, Vec<f64>)> {
        self.inner.poses.clone()
    }
    /// When a window ends: "first" (the paper's Figure 5) or "best" (the whole window searched).
    #[getter]
    fn commit(&self) -> &'static str {
        self.inner.commit.as_str()
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    #[getter]
    fn score(&self) -> &str {
        self.inner.score.source()
    }
    #[getter]
    fn prune(&self) -> Vec<(String, String)> {
        self.inner.prune.iter().map(|c| (c.name.clone(), c.expr.source().to_string())).collect()
    }
    #[getter]
    fn lets(&self) -> Vec<(String, String)> {
        self.inner.lets.clone()
    }
    #[getter]
    fn variables(&self) -> Vec<String> {
        self.inner.vars.names()
    }
    #[getter]
    fn input_joints(&self) -> Vec<String> {
        self.inner.input_joints()
    }
    #[getter]
    fn primitives(&self) -> Vec<String> {
        self.inner.primitive_names()
    }
    /// (name, [(duration s, targets for every joint), ...]) of each primitive, as the core
    /// parsed them (a joint a phase leaves out holds its start angle); empty for a continuous
    /// control space.
    #[getter]
    fn primitive_phases(&self) -> Vec<(String, Vec<(f64, Vec<f64>)>)> {
        match &self.inner.control {
            task::Control::Discrete { primitives } => primitives
                .iter()
                .map(|p| (p.name.clone(), p.phases.iter().map(|ph| (ph.duration, ph.targets.clone())).collect()))
                .collect(),
            task::Control::Continuous { .. } => Vec::new(),
        }
    }
    /// Whether the task has a goal expression, and a branch-and-bound bound.
    #[getter]
    fn has_goal(&self) -> bool {
        self.inner.goal.is_some()
    }
    #[getter]
    fn has_bound(&self) -> bool {
        self.inner.bound.is_some()
    }
    /// The control space as JSON: {"continuous": {"lo": [..], "hi": [..]}} or {"discrete": {"count": n}}.
    #[getter]
    fn control_space(&self) -> String {
        serde_json::to_string(&self.inner.space).unwrap_or_default()
    }
    fn stages_for(&self, seconds: f64) -> u32 {
        self.inner.stages_for(seconds)
    }
}

/// Scores, prunes, goals and bounds with Python callables where given, the task's expressions
/// elsewhere. Callables receive a dict of every task variable. A score callable without a bound
/// callable turns branch and bound off: the task's bound bounds the task's score, not this one.
/// The first exception stops the plan.
struct PyEvaluator {
    base: ExprEvaluator,
    score: Option<Py<PyAny>>,
    prune: Option<Vec<Py<PyAny>>>,
    goal: Option<Py<PyAny>>,
    bound: Option<Py<PyAny>>,
    names: Vec<String>,
    all: Needs,
    error: Option<PyErr>,
    stop: Arc<AtomicBool>,
}

/// The Python callables that replace parts of a task's evaluation.
#[derive(Default)]
struct Callables {
    score: Option<Py<PyAny>>,
    prune: Option<Vec<Py<PyAny>>>,
    goal: Option<Py<PyAny>>,
    bound: Option<Py<PyAny>>,
}

impl PyEvaluator {
    fn new(task: &Task, c: Callables, stop: Arc<AtomicBool>) -> PyResult<Self> {
        if let Some(p) = &c.prune {
            if p.len() != task.prune.len() {
                return Err(input_err(format!(
                    "prune needs {} callables, one per clause ({}), got {}",
                    task.prune.len(),
                    task.clause_names().join(", "),
                    p.len()
                )));
            }
        }
        Ok(PyEvaluator {
            base: ExprEvaluator::new(task),
            score: c.score,
            prune: c.prune,
            goal: c.goal,
            bound: c.bound,
            names: task.vars.names(),
            all: Needs::all(&task.vars),
            error: None,
            stop,
        })
    }

    /// Callables see only the variables `available` marks (an engine that cannot compute the
    /// others: MuJoCo's).
    fn only(&mut self, task: &Task, available: &[bool]) {
        self.all = task.vars.needs((0..available.len()).filter(|&i| available[i]).map(task::expr::VarId));
        for (n, a) in self.names.iter_mut().zip(available) {
            if !a {
                n.clear();
            }
        }
    }

    fn call(&mut self, f: &Py<PyAny>, vals: &[f64]) -> Option<Py<PyAny>> {
        if self.error.is_some() {
            return None;
        }
        Python::attach(|py| {
            let d = PyDict::new(py);
            for (n, v) in self.names.iter().zip(vals).filter(|(n, _)| !n.is_empty()) {
                d.set_item(n, v).ok()?;
            }
            match f.call1(py, (d,)) {
                Ok(r) => Some(r),
                Err(e) => {
                    self.error = Some(e);
                    self.stop.store(true, Ordering::SeqCst);
                    None
                }
            }
        })
    }

    fn extract<T: for<'a, 'py> pyo3::FromPyObject<'a, 'py>>(&mut self, r: Py<PyAny>, what: &str) -> Option<T> {
        Python::attach(|py| match r.bind(py).extract::<T>() {
            Ok(v) => Some(v),
            Err(_) => {
                self.error = Some(TaskError::new_err(format!("the {what} callable must return a {}", std::any::type_name::<T>())));
                self.stop.store(true, Ordering::SeqCst);
                None
            }
        })
    }

    /// Call the callable `f` (cloned out of self by the caller) and extract a `T`.
    fn ask<T: for<'a, 'py> pyo3::FromPyObject<'a, 'py>>(&mut self, f: &Py<PyAny>, vals: &[f64], what: &str) -> Option<T> {
        let r = self.call(f, vals)?;
        self.extract::<T>(r, what)
    }
}

impl Evaluator for PyEvaluator {
    /// Without callables, the task's own evaluator, which needs no Python (so the parallel
    /// search runs its batches on threads); with any, none: callables run on the caller's
    /// thread, one stage after another.
    fn fork(&self) -> Option<Box<dyn Evaluator + Sync>> {
        let none = self.score.is_none() && self.prune.is_none() && self.goal.is_none() && self.bound.is_none();
        none.then(|| Box::new(self.base.clone()) as Box<dyn Evaluator + Sync>)
    }
    fn score_needs(&self) -> &Needs {
        if self.score.is_some() { &self.all } else { self.base.score_needs() }
    }
    fn prune_needs(&self) -> &Needs {
        if self.prune.is_some() { &self.all } else { self.base.prune_needs() }
    }
    fn goal_needs(&self) -> &Needs {
        if self.goal.is_some() { &self.all } else { self.base.goal_needs() }
    }
    fn bound_needs(&self) -> &Needs {
        if self.bound.is_some() { &self.all } else { self.base.bound_needs() }
    }
    fn score(&mut self, vals: &[f64]) -> f64 {
        match self.score.as_ref().map(|f| Python::attach(|py| f.clone_ref(py))) {
            Some(f) => self.ask::<f64>(&f, vals, "score").unwrap_or(f64::NAN),
            None => self.base.score(vals),
        }
    }
    fn prune(&mut self, vals: &[f64]) -> Option<usize> {
        let Some(fs) = self.prune.as_ref().map(|fs| Python::attach(|py| fs.iter().map(|f| f.clone_ref(py)).collect::<Vec<_>>())) else {
            return self.base.prune(vals);
        };
        for (i, f) in fs.iter().enumerate() {
            match self.ask::<bool>(f, vals, "prune") {
                Some(false) => {}
                Some(true) | None => return Some(i),
            }
        }
        None
    }
    fn has_goal(&self) -> bool {
        self.goal.is_some() || self.base.has_goal()
    }
    fn goal(&mut self, vals: &[f64]) -> bool {
        match self.goal.as_ref().map(|f| Python::attach(|py| f.clone_ref(py))) {
            Some(f) => self.ask::<bool>(&f, vals, "goal").unwrap_or(false),
            None => self.base.goal(vals),
        }
    }
    fn has_bound(&self) -> bool {
        self.bound.is_some() || (self.score.is_none() && self.base.has_bound())
    }
    fn bound(&mut self, vals: &[f64]) -> Option<f64> {
        match self.bound.as_ref().map(|f| Python::attach(|py| f.clone_ref(py))) {
            // an unusable bound (an exception, a wrong type) bounds nothing
            Some(f) => Some(self.ask::<f64>(&f, vals, "bound").unwrap_or(f64::INFINITY)),
            None if self.score.is_none() => self.base.bound(vals),
            None => None,
        }
    }
}

/// A plan's inputs from JSON, checked against the task (kind, count, finiteness, range);
/// errors name `file`.
fn inputs_from_json(task: &Task, s: &str, file: &str) -> PyResult<Vec<Input>> {
    guard(|| task::parse_inputs(task, s, file))?.map_err(to_py)
}

/// A foreign engine's stages run by a Python object (tumble.mjcf.engine.MujocoEngine):
/// `start(qpos, qvel) -> (state, obs)` and `rollout(state, ctrl, steps) -> (states, obs)`,
/// numpy arrays; it describes itself by `sources` (JSON: an `Obs` or null per task variable),
/// `controls`, `contacts`, `nstate` and `nobs`. Each call takes the GIL for its own length
/// (MuJoCo's rollout releases it again while it simulates).
struct PyBackend {
    obj: Py<PyAny>,
}

impl PyBackend {
    fn call(&self, name: &str, args: impl for<'py> FnOnce(Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>>) -> Result<(Vec<f64>, Vec<f64>), String> {
        Python::attach(|py| -> PyResult<(Vec<f64>, Vec<f64>)> {
            let r = self.obj.bind(py).call_method1(name, args(py)?)?;
            let (a, b): (PyReadonlyArray1<f64>, PyReadonlyArray1<f64>) = r.extract()?;
            Ok((a.as_slice()?.to_vec(), b.as_slice()?.to_vec()))
        })
        .map_err(|e| e.to_string())
    }
}

impl StageBackend for PyBackend {
    fn start(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
        self.call("start", |py| pyo3::types::PyTuple::new(py, [PyArray1::from_slice(py, qpos), PyArray1::from_slice(py, qvel)]))
    }

    fn rollout(&mut self, state: &[f64], ctrl: &[f64], steps: usize, states: &mut Vec<f64>, obs: &mut Vec<f64>) -> Result<(), String> {
        let (a, b) = self.call("rollout_flat", |py| {
            let s = PyArray1::from_slice(py, state).into_any();
            let c = PyArray1::from_slice(py, ctrl).into_any();
            pyo3::types::PyTuple::new(py, [s, c, steps.into_pyobject(py)?.into_any()])
        })?;
        *states = a;
        *obs = b;
        Ok(())
    }
}

/// The foreign engine a Python backend describes, for `task`.
fn foreign_engine<'t>(py: Python<'_>, task: &'t Task, obj: Py<PyAny>) -> PyResult<ForeignEngine<'t, PyBackend>> {
    let b = obj.bind(py);
    let sources: String = b.getattr("sources")?.extract()?;
    let sources: Vec<Option<Obs>> = serde_json::from_str(&sources).map_err(|e| input_err(format!("engine sources: {e}")))?;
    let controls: Vec<usize> = b.getattr("controls")?.extract()?;
    let contacts: Vec<Option<usize>> = b.getattr("contacts")?.extract()?;
    let nstate: usize = b.getattr("nstate")?.extract()?;
    let nobs: usize = b.getattr("nobs")?.extract()?;
    ForeignEngine::new(task, PyBackend { obj }, sources, controls, contacts, nstate, nobs).map_err(to_py)
}

/// Plan a task. Returns a dict: status, infeasible, inputs, stats, trace (plain Python values;
/// trace None unless asked for), interrupted (Ctrl-C stopped it). Releases the GIL; `progress(dict) -> bool` is called
/// about every 0.1 s (False stops). An exception raised by a callable, the progress callback
/// included, is raised to the caller; only Ctrl-C counts as an interruption.
#[pyfunction]
#[pyo3(signature = (task, seconds, seed=0, trials=None, time_limit=None, trace=false, progress=None, score=None, prune=None, goal=None, bound=None, max_nodes=Some(PlanOptions::DEFAULT_MAX_NODES), planner=None, planner_settings=None, space=None, space_settings=None, engine=None, max_steps=None))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    task: &PyTask,
    seconds: f64,
    seed: u64,
    trials: Option<u64>,
    time_limit: Option<f64>,
    trace: bool,
    progress: Option<Py<PyAny>>,
    score: Option<Py<PyAny>>,
    prune: Option<Vec<Py<PyAny>>>,
    goal: Option<Py<PyAny>>,
    bound: Option<Py<PyAny>>,
    max_nodes: Option<u64>,
    planner: Option<String>,
    planner_settings: Option<&str>,
    space: Option<String>,
    space_settings: Option<&str>,
    engine: Option<Py<PyAny>>,
    max_steps: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = &task.inner;
    let foreign = engine.map(|e| foreign_engine(py, t, e)).transpose()?;
    let planner_settings = planner_settings
        .map(serde_json::from_str::<serde_json::Value>)
        .transpose()
        .map_err(|e| input_err(format!("planner settings: {e}")))?;
    let space_settings = space_settings
        .map(serde_json::from_str::<serde_json::Value>)
        .transpose()
        .map_err(|e| input_err(format!("space settings: {e}")))?;
    let stop = Arc::new(AtomicBool::new(false));
    let mut eval = PyEvaluator::new(t, Callables { score, prune, goal, bound }, stop.clone())?;
    if let Some(f) = &foreign {
        eval.only(t, &f.available());
    }
    let opts = PlanOptions { seconds, seed, trials, time_limit, max_steps, trace, max_nodes, planner, planner_settings, space, space_settings };
    let (result, err, interrupted) = py.detach(move || {
        // Ctrl-C (an interruption) and an exception of the callback (an error) are told apart
        let mut interrupted = false;
        let mut callback_error: Option<PyErr> = None;
        let mut cb = |p: &Progress| -> bool {
            Python::attach(|py| {
                if py.check_signals().is_err() {
                    interrupted = true;
                    return false;
                }
                let Some(f) = &progress else {
                    return true;
                };
                let d = PyDict::new(py);
                let _ = d.set_item("trials", p.trials);
                let _ = d.set_item("best_depth", p.best_depth);
                let _ = d.set_item("target_depth", p.target_depth);
                let _ = d.set_item("committed", p.committed);
                let _ = d.set_item("live_nodes", p.live_nodes);
                let _ = d.set_item("elapsed", p.elapsed_seconds);
                match f.call1(py, (d,)) {
                    Ok(r) => !matches!(r.bind(py).extract::<bool>(), Ok(false)),
                    // Ctrl-C while the callback ran is still Ctrl-C: an interruption
                    Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => {
                        interrupted = true;
                        false
                    }
                    Err(e) => {
                        callback_error = Some(e);
                        false
                    }
                }
            })
        };
        let mut eval = eval;
        let r = guard(|| {
            let mut control = Control::new().with_interrupt(stop).with_progress(&mut cb);
            match foreign {
                Some(engine) => task::plan_on(t, &mut eval, &opts, &mut control, engine),
                None => task::plan(t, &mut eval, &opts, &mut control),
            }
        });
        (r, eval.error.take().or(callback_error), interrupted)
    });
    if let Some(e) = err {
        return Err(e);
    }
    let result = result?.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("status", result.status.as_str())?;
    d.set_item("infeasible", result.infeasible.as_ref().map(|i| typed(py, i)).transpose()?)?;
    d.set_item("inputs", typed(py, &result.inputs)?)?;
    d.set_item("stats", typed(py, &result.stats)?)?;
    d.set_item("trace", result.trace.as_ref().map(|tr| typed(py, tr)).transpose()?)?;
    d.set_item("planner", typed(py, &result.planner)?)?;
    d.set_item("interrupted", interrupted)?;
    Ok(d)
}

/// Re-simulate a plan's inputs (JSON) from the task's start, every step; returns arrays and
/// the first prune violation and fault, if any. The callables are those the plan was made with.
/// The arrays hold every step's state, or with `every` > 1 the states at steps 0, every,
/// 2 every, ... and the last (a motion's frames; `stage_starts`, `violation` and `fault` count
/// steps either way, and `steps` is how many were simulated).
#[pyfunction]
#[pyo3(signature = (task, inputs, score=None, prune=None, goal=None, bound=None, file="<inputs>", engine=None, every=1))]
#[allow(clippy::too_many_arguments)]
fn replay<'py>(
    py: Python<'py>,
    task: &PyTask,
    inputs: &str,
    score: Option<Py<PyAny>>,
    prune: Option<Vec<Py<PyAny>>>,
    goal: Option<Py<PyAny>>,
    bound: Option<Py<PyAny>>,
    file: &str,
    engine: Option<Py<PyAny>>,
    every: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let t = &task.inner;
    let inputs = inputs_from_json(t, inputs, file)?;
    if every == 0 {
        return Err(input_err("every must be at least 1"));
    }
    let stop = Arc::new(AtomicBool::new(false));
    let mut eval = PyEvaluator::new(t, Callables { score, prune, goal, bound }, stop)?;
    let foreign = engine.map(|e| foreign_engine(py, t, e)).transpose()?;
    if let Some(f) = &foreign {
        eval.only(t, &f.available());
    }
    let r = py.detach(|| {
        guard(|| match foreign {
            Some(engine) => task::replay_sampled(t, &mut eval, &inputs, engine, every),
            None => NativeEngine::new(t).and_then(|engine| task::replay_sampled(t, &mut eval, &inputs, engine, every)),
        })
    });
    if let Some(e) = eval.error.take() {
        return Err(e);
    }
    let r = r?.map_err(to_py)?;
    track::replay_dict(py, t, r)
}

/// What a task's prune clauses cost: a plan's inputs (JSON) run again through the search's
/// stage runner `repeat` times with the task's clauses and as many times without (fastest of
/// each). Returns a dict: steps (one pass), repeat, with_clauses and without_clauses (steps
/// per second), ratio. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (task, inputs, repeat=20, file="<inputs>"))]
fn clause_cost<'py>(py: Python<'py>, task: &PyTask, inputs: &str, repeat: usize, file: &str) -> PyResult<Bound<'py, PyDict>> {
    let t = &task.inner;
    let inputs = inputs_from_json(t, inputs, file)?;
    let c = py.detach(|| guard(|| task::clause_cost(t, &inputs, repeat)))?.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("steps", c.steps)?;
    d.set_item("repeat", c.repeat)?;
    d.set_item("with_clauses", c.with_clauses)?;
    d.set_item("without_clauses", c.without_clauses)?;
    d.set_item("ratio", c.ratio())?;
    Ok(d)
}

/// (name, TOML source) pairs of the built-in figures, terrains and tasks.
#[pyfunction]
fn builtins(kind: &str) -> PyResult<Vec<(&'static str, &'static str)>> {
    match kind {
        "figures" => Ok(builtin::FIGURES.to_vec()),
        "terrains" => Ok(builtin::TERRAINS.to_vec()),
        "tasks" => Ok(builtin::TASKS.to_vec()),
        _ => Err(input_err(format!("unknown kind of built-in '{kind}'"))),
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TumbleError", py.get_type::<TumbleErrorPy>())?;
    m.add("FigureError", py.get_type::<FigureError>())?;
    m.add("TerrainError", py.get_type::<TerrainError>())?;
    m.add("TaskError", py.get_type::<TaskError>())?;
    m.add("MotionError", py.get_type::<MotionError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    install_panic_hook();
    m.add_class::<PyFigure>()?;
    m.add_class::<PyTerrain>()?;
    m.add_class::<PySimulator>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PyTask>()?;
    m.add_class::<envs::PyEnvs>()?;
    m.add_function(wrap_pyfunction!(builtins, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(track::track, m)?)?;
    m.add_function(wrap_pyfunction!(track::replay_world, m)?)?;
    m.add_function(wrap_pyfunction!(track::world_terrain, m)?)?;
    m.add_function(wrap_pyfunction!(track::replan, m)?)?;
    m.add_function(wrap_pyfunction!(clause_cost, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(_force_internal_error, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// Analyse a sampled motion of a task's figure on its terrain: `t` (rows,), `q` and `qd`
/// (rows, nq), `contact` (rows, contact points) flags, optionally `targets` (rows, joints), the
/// servo targets in force from each row to the next (for the servo torques); `settings` is a
/// JSON object of analysis settings (defaults for what it leaves out). Returns the analysis as
/// JSON. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (task, t, q, qd, contact, settings=None, targets=None))]
#[allow(clippy::too_many_arguments)]
fn analyze<'py>(
    py: Python<'py>,
    task: &PyTask,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    qd: PyReadonlyArray2<'py, f64>,
    contact: PyReadonlyArray2<'py, bool>,
    settings: Option<&str>,
    targets: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<String> {
    use tumble_core::analysis::{self, Samples, Settings};
    let settings: Settings = match settings {
        Some(s) => serde_json::from_str(s).map_err(|e| input_err(format!("analysis settings: {e}")))?,
        None => Settings::default(),
    };
    let (t, q, qd) = (vec_of(&t)?, q.as_array().iter().copied().collect::<Vec<f64>>(), qd.as_array().iter().copied().collect::<Vec<f64>>());
    let contact: Vec<u8> = contact.as_array().iter().map(|&c| c as u8).collect();
    let targets: Option<Vec<f64>> = targets.map(|a| a.as_array().iter().copied().collect());
    let tk = &task.inner;
    let r = py.detach(|| guard(|| {
        let samples = Samples { t: &t, q: &q, qd: &qd, contact: &contact, targets: targets.as_deref() };
        analysis::analyze(&tk.figure_in_force(), &tk.terrain, &samples, &settings)
    }));
    let a = r?.map_err(to_py)?;
    serde_json::to_string(&a).map_err(|e| input_err(format!("analysis: {e}")))
}
