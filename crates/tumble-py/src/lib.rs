//! tumble._core: the PyO3 binding. Conversion and error mapping only; every computation is in
//! tumble-core.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use tumble_core::builtin;
use tumble_core::contact::{Ground, Terrain};
use tumble_core::dynamics::{Integrator, Params, Simulator};
use tumble_core::error::{ErrorKind, TumbleError};
use tumble_core::model::{parse_figure, Figure, Root};

create_exception!(_core, TumbleErrorPy, PyValueError, "Base class of tumble's errors.");
create_exception!(_core, FigureError, TumbleErrorPy, "A figure file or figure value is invalid.");
create_exception!(_core, TerrainError, TumbleErrorPy, "A terrain file or terrain value is invalid.");
create_exception!(_core, TaskError, TumbleErrorPy, "A task file or task value is invalid.");
create_exception!(_core, MotionError, TumbleErrorPy, "A motion file is invalid or of an unknown version.");
create_exception!(_core, InputError, TumbleErrorPy, "An argument is invalid.");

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
        parse_figure(src, file).map(|inner| PyFigure { inner }).map_err(to_py)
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
        Terrain::parse(src, file).map(|inner| PyTerrain { inner }).map_err(to_py)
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
        Terrain::from_points(name, pts, g).map(|inner| PyTerrain { inner }).map_err(to_py)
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

    fn height(&self, x: f64) -> f64 {
        self.inner.height(x)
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
    #[pyo3(signature = (figure, terrain, dt=0.001, integrator="euler", kp=None, kd=None))]
    fn new(figure: &PyFigure, terrain: &PyTerrain, dt: f64, integrator: &str, kp: Option<f64>, kd: Option<f64>) -> PyResult<Self> {
        let integrator = Integrator::parse(integrator).map_err(to_py)?;
        let params = Params { dt, integrator, ..Params::default() };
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
    fn gains(&self) -> Vec<(f64, f64)> {
        self.inner.servos().iter().map(|s| (s.kp, s.kd)).collect()
    }

    /// Step once per row of `targets` from (q0, qd0); returns a dict of arrays t, q, qd,
    /// contact and the fault (None, or (step, reason)). Releases the GIL.
    fn rollout<'py>(
        &mut self,
        py: Python<'py>,
        q0: PyReadonlyArray1<'py, f64>,
        qd0: PyReadonlyArray1<'py, f64>,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (q0, qd0) = (vec_of(&q0)?, vec_of(&qd0)?);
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
        let mut state = self.inner.state(&q0, &qd0).map_err(to_py)?;
        let sim = &mut self.inner;
        let r = py.detach(move || sim.rollout(&mut state, &flat));
        let n = q0.len();
        let rows = r.t.len();
        let nc = self.inner.n_contacts();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, r.t))?;
        d.set_item("q", PyArray1::from_vec(py, r.q).reshape([rows, n])?)?;
        d.set_item("qd", PyArray1::from_vec(py, r.qd).reshape([rows, n])?)?;
        let contact: Vec<bool> = r.contact.into_iter().map(|c| c != 0).collect();
        d.set_item("contact", PyArray1::from_vec(py, contact).reshape([rows, nc])?)?;
        d.set_item("fault", r.fault.map(|(k, f)| (k, f.to_string())))?;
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
        let (qa, qda) = (q.as_array(), qd.as_array());
        let fig = self.inner.figure().clone();
        let g = self.inner.params().gravity;
        let np = fig.points.len();
        let mut points = Vec::with_capacity(rows * np * 4);
        let mut com = Vec::with_capacity(rows * 4);
        let (mut l, mut ke, mut pe) = (Vec::with_capacity(rows), Vec::with_capacity(rows), Vec::with_capacity(rows));
        for r in 0..rows {
            let qr: Vec<f64> = qa.row(r).to_vec();
            let qdr: Vec<f64> = qda.row(r).to_vec();
            let k = self.inner.measure(&qr, &qdr);
            for p in &fig.points {
                let x = k.point(p.link, p.at_local);
                let v = k.point_vel(p.link, p.at_local);
                points.extend_from_slice(&[x[0], x[1], v[0], v[1]]);
            }
            let (c, cv) = k.total_com(&fig);
            com.extend_from_slice(&[c[0], c[1], cv[0], cv[1]]);
            l.push(k.angular_momentum(&fig));
            ke.push(k.kinetic_energy(&fig));
            pe.push(k.potential_energy(&fig, g));
        }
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
        let qdd = self.inner.accelerations(&st, &targets, torque.as_deref()).map_err(|f| input_err(f.to_string()))?;
        Ok(PyArray1::from_vec(py, qdd))
    }
}

/// (name, TOML source) pairs of the built-in figures, terrains and tasks.
#[pyfunction]
fn builtins(kind: &str) -> PyResult<Vec<(&'static str, &'static str)>> {
    match kind {
        "figures" => Ok(builtin::FIGURES.to_vec()),
        "terrains" => Ok(builtin::TERRAINS.to_vec()),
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
    m.add_class::<PyFigure>()?;
    m.add_class::<PyTerrain>()?;
    m.add_class::<PySimulator>()?;
    m.add_function(wrap_pyfunction!(builtins, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
