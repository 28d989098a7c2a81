//! `tumble.gym`'s core: many copies of a task stepped a stage at a time, in one call without
//! the GIL.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

use tumble_core::search::Input;
use tumble_core::task::{Control, Task};
use tumble_core::track::Envs;

use super::{guard, input_err, to_py, PyState, PyTask};

/// `n` copies of a task (`tumble.gym`'s environments): `reset(mask)`, `step(actions, mask)`,
/// `observe()`; each stage is the search's own.
#[pyclass(name = "Envs", module = "tumble._core")]
pub(crate) struct PyEnvs {
    // declared before `task`, so dropped first: it borrows the task `task` keeps alive
    envs: Envs<'static>,
    task: Arc<Task>,
}

impl PyEnvs {
    fn input(&self, row: &[f64]) -> PyResult<Input> {
        match &self.task.control {
            Control::Discrete { primitives } => {
                let k = row[0];
                if !(k >= 0.0 && k.fract() == 0.0 && (k as usize) < primitives.len()) {
                    return Err(input_err(format!("an action is a primitive's index below {}, got {k}", primitives.len())));
                }
                Ok(Input::Primitive(k as usize))
            }
            Control::Continuous { lo, hi, .. } => {
                if row.iter().any(|x| !x.is_finite()) {
                    return Err(input_err(format!("an action must be finite, got {row:?}")));
                }
                // an action outside the input range is clipped to it, as Box spaces are
                Ok(Input::Targets(row.iter().zip(lo.iter().zip(hi)).map(|(x, (a, b))| x.clamp(*a, *b)).collect()))
            }
        }
    }

    fn obs<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (n, d) = (self.envs.len(), self.envs.obs_len());
        let mut out = vec![0.0; n * d];
        for i in 0..n {
            self.envs.observe(i, &mut out[i * d..(i + 1) * d]);
        }
        PyArray1::from_vec(py, out).reshape([n, d])
    }
}

#[pymethods]
impl PyEnvs {
    #[new]
    fn new(task: &PyTask, n: usize, seconds: f64) -> PyResult<Self> {
        if n == 0 {
            return Err(input_err("at least one environment"));
        }
        let task = Arc::new(task.inner.clone());
        // SAFETY: `envs` borrows the task in `task`'s allocation, which never moves and
        // outlives `envs` (fields drop in declaration order; neither is ever replaced)
        let t: &'static Task = unsafe { &*Arc::as_ptr(&task) };
        let envs = guard(|| Envs::new(t, n, seconds))?.map_err(to_py)?;
        Ok(PyEnvs { envs, task })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    #[getter]
    fn obs_names(&self) -> Vec<String> {
        self.envs.obs_names()
    }

    /// The observations, (n, obs_len).
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.obs(py)
    }

    /// Put the environments where `mask` is true (all when None) back at the start; returns
    /// every observation.
    #[pyo3(signature = (mask=None))]
    fn reset<'py>(&mut self, py: Python<'py>, mask: Option<PyReadonlyArray1<'py, bool>>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        for i in 0..self.envs.len() {
            if mask.as_ref().is_none_or(|m| m.get(i).copied().unwrap_or(false)) {
                self.envs.reset(i);
            }
        }
        self.obs(py)
    }

    /// One stage of every environment whose `skip` is not set, with the action of its row of
    /// `actions` ((n, inputs) targets, or (n, 1) primitive indices), without the GIL. Returns
    /// a dict: obs (n, d), reward, terminated, truncated (n,), clause (n names or None).
    #[pyo3(signature = (actions, skip=None))]
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f64>, skip: Option<PyReadonlyArray1<'py, bool>>) -> PyResult<Bound<'py, PyDict>> {
        let a = actions.as_array();
        let n = self.envs.len();
        if a.nrows() != n {
            return Err(input_err(format!("{} rows of actions for {n} environments", a.nrows())));
        }
        let skip: Vec<bool> = skip.map(|m| m.as_array().to_vec()).unwrap_or_else(|| vec![false; n]);
        let mut inputs = Vec::with_capacity(n);
        for i in 0..n {
            let row: Vec<f64> = a.row(i).to_vec();
            inputs.push(if skip.get(i).copied().unwrap_or(false) { None } else { Some(self.input(&row)?) });
        }
        let envs = &mut self.envs;
        let outcomes = py.detach(|| guard(|| inputs.iter().enumerate().map(|(i, inp)| inp.as_ref().map(|x| envs.step(i, x))).collect::<Vec<_>>()))?;
        let d = PyDict::new(py);
        let names: Vec<Option<String>> = outcomes.iter().map(|o| o.and_then(|o| o.clause).map(|c| self.task.prune[c].name.clone())).collect();
        d.set_item("reward", outcomes.iter().map(|o| o.map_or(0.0, |o| o.reward)).collect::<Vec<f64>>())?;
        d.set_item("terminated", outcomes.iter().map(|o| o.is_some_and(|o| o.terminated)).collect::<Vec<bool>>())?;
        d.set_item("truncated", outcomes.iter().map(|o| o.is_some_and(|o| o.truncated)).collect::<Vec<bool>>())?;
        d.set_item("clause", names)?;
        d.set_item("obs", self.obs(py)?)?;
        Ok(d)
    }

    /// Environment `i`'s whole state.
    fn state(&self, i: usize) -> PyResult<PyState> {
        if i >= self.envs.len() {
            return Err(input_err(format!("no environment {i} of {}", self.envs.len())));
        }
        Ok(PyState { inner: self.envs.state(i).clone() })
    }

    /// Stages environment `i` has run since its reset.
    fn depth(&self, i: usize) -> PyResult<u32> {
        if i >= self.envs.len() {
            return Err(input_err(format!("no environment {i} of {}", self.envs.len())));
        }
        Ok(self.envs.depth(i))
    }
}
