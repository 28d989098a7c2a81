//! Closed loop's binding: `track` and the replay of a tracked motion in its world.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use tumble_core::dynamics::State;
use tumble_core::search::Input;
use tumble_core::task::{Replay, Task};
use tumble_core::track::{self as core_track, Disturbances, Run, TrackOptions, World};

use super::{guard, input_err, inputs_from_json, to_py, typed, PyState, PyTask, PyTerrain};

/// A replay's arrays and records as a dict (what `replay` returns).
pub(crate) fn replay_dict<'py>(py: Python<'py>, t: &Task, r: Replay) -> PyResult<Bound<'py, PyDict>> {
    let rows = r.t.len();
    let (n, nj, nc) = (t.figure.nq(), t.figure.joints.len(), t.figure.contact_points().len());
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, r.t))?;
    d.set_item("q", PyArray1::from_vec(py, r.q).reshape([rows, n])?)?;
    d.set_item("qd", PyArray1::from_vec(py, r.qd).reshape([rows, n])?)?;
    d.set_item("targets", PyArray1::from_vec(py, r.targets).reshape([rows, nj])?)?;
    d.set_item("torque", PyArray1::from_vec(py, r.torque).reshape([rows, nj])?)?;
    let contact: Vec<bool> = r.contact.into_iter().map(|c| c != 0).collect();
    d.set_item("contact", PyArray1::from_vec(py, contact).reshape([rows, nc])?)?;
    d.set_item("stage_starts", r.stage_starts)?;
    d.set_item("inputs", typed(py, &r.inputs)?)?;
    let states: Vec<PyState> = r.stage_states.into_iter().map(|inner| PyState { inner }).collect();
    d.set_item("stage_states", states)?;
    d.set_item("violation", r.violation.map(|(row, c)| (row, t.prune[c].name.clone())))?;
    d.set_item("fault", r.fault)?;
    d.set_item("stage_scores", r.stage_scores)?;
    d.set_item("every", r.every.max(1))?;
    d.set_item("steps", r.steps)?;
    Ok(d)
}

/// A run in the world as a dict: the replay's, with `status`, `seconds`, `clause` and `goal`.
fn run_dict<'py>(py: Python<'py>, t: &Task, run: Run) -> PyResult<Bound<'py, PyDict>> {
    let status = run.ending.as_str();
    let clause = match &run.ending {
        core_track::Ending::Pruned(c) => Some(t.prune[*c].name.clone()),
        _ => None,
    };
    let fault = match &run.ending {
        core_track::Ending::Failed(f) => Some(f.clone()),
        _ => None,
    };
    let d = replay_dict(py, t, run.replay)?;
    d.set_item("status", status)?;
    d.set_item("seconds", run.seconds)?;
    d.set_item("clause", clause)?;
    d.set_item("failure", fault)?;
    d.set_item("goal", run.goal)?;
    Ok(d)
}

/// The input a policy callable returned: a sequence of targets, or a primitive's index.
fn policy_input(t: &Task, r: &Bound<'_, PyAny>) -> PyResult<Input> {
    let input = match &t.control {
        tumble_core::task::Control::Discrete { primitives } => {
            let k: usize = r.extract().map_err(|_| input_err("the policy must return a primitive's index for this task"))?;
            if k >= primitives.len() {
                return Err(input_err(format!("the policy returned primitive {k}; the task has {}", primitives.len())));
            }
            Input::Primitive(k)
        }
        tumble_core::task::Control::Continuous { joints, lo, hi, .. } => {
            let v: Vec<f64> = r.extract().map_err(|_| input_err("the policy must return a sequence of servo targets for this task"))?;
            if v.len() != joints.len() || v.iter().any(|x| !x.is_finite()) {
                return Err(input_err(format!("the policy must return {} finite targets, got {:?}", joints.len(), v)));
            }
            // a policy's target is clipped to the input range, as a drawn one lies in it
            Input::Targets(v.iter().zip(lo.iter().zip(hi)).map(|(x, (a, b))| x.clamp(*a, *b)).collect())
        }
    };
    Ok(input)
}

/// Track a task: closed loop (replanning every stage, or `policy(k, t, q, qd)` returning each
/// stage's input) and open loop (the nominal plan replayed) in one disturbed world. Returns a
/// dict: world (JSON), closed and open (runs: the replay's arrays and records, status,
/// seconds, clause), nominal (status, inputs, stats), choose_seconds, replan_trials,
/// wall_seconds, interrupted. Releases the GIL while it simulates and plans.
#[pyfunction]
#[pyo3(signature = (task, seconds, seed=0, disturbances=None, horizon=None, replan_trials=None, replan_seconds=None, nominal_trials=None, open_loop=true, policy=None, planner_task=None, robust=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn track<'py>(
    py: Python<'py>,
    task: &PyTask,
    seconds: f64,
    seed: u64,
    disturbances: Option<&str>,
    horizon: Option<u32>,
    replan_trials: Option<u64>,
    replan_seconds: Option<f64>,
    nominal_trials: Option<u64>,
    open_loop: bool,
    policy: Option<Py<PyAny>>,
    planner_task: Option<&PyTask>,
    robust: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let t = &task.inner;
    let disturbances: Disturbances = match disturbances {
        Some(s) => serde_json::from_str(s).map_err(|e| input_err(format!("disturbances: {e}")))?,
        None => Disturbances::default(),
    };
    let opts = TrackOptions { planner_task: planner_task.map(|p| p.inner.clone()), seconds, seed, disturbances, horizon, replan_trials, replan_seconds, nominal_trials, open_loop, robust };
    let stop = Arc::new(AtomicBool::new(false));
    let mut policy_error: Option<PyErr> = None;
    let (result, interrupted) = {
        let stop2 = stop.clone();
        let mut interrupted = false;
        // every stage looks for Ctrl-C; a policy is called with the GIL
        let mut check = || {
            if Python::attach(|py| py.check_signals()).is_err() {
                interrupted = true;
                stop2.store(true, Ordering::SeqCst);
            }
        };
        let mut call_policy = |k: usize, s: &State| -> Option<Input> {
            let f = policy.as_ref()?;
            Python::attach(|py| {
                let q = PyArray1::from_slice(py, &s.q);
                let qd = PyArray1::from_slice(py, &s.qd);
                match f.call1(py, (k, s.t, q, qd)).and_then(|r| policy_input(t, r.bind(py))) {
                    Ok(i) => Some(i),
                    Err(e) => {
                        policy_error.get_or_insert(e);
                        None
                    }
                }
            })
        };
        let has_policy = policy.is_some();
        let r = py.detach(|| {
            guard(|| {
                let controller: Option<&mut core_track::Controller<'_>> = if has_policy { Some(&mut call_policy) } else { None };
                core_track::track(t, &opts, controller, Some(stop.clone()), &mut check)
            })
        });
        (r, interrupted)
    };
    if let Some(e) = policy_error {
        return Err(e);
    }
    let r = result?.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("world", serde_json::to_string(&r.world).map_err(|e| input_err(e.to_string()))?)?;
    d.set_item("closed", run_dict(py, t, r.closed)?)?;
    match r.open {
        Some(open) => d.set_item("open", run_dict(py, t, open)?)?,
        None => d.set_item("open", py.None())?,
    }
    match &r.nominal {
        Some(n) => {
            let nd = PyDict::new(py);
            nd.set_item("status", n.status.as_str())?;
            nd.set_item("inputs", typed(py, &n.inputs)?)?;
            nd.set_item("stats", typed(py, &n.stats)?)?;
            nd.set_item("planner", typed(py, &n.planner)?)?;
            d.set_item("nominal", nd)?;
        }
        None => d.set_item("nominal", py.None())?,
    }
    d.set_item("choose_seconds", r.choose_seconds)?;
    d.set_item("replan_trials", r.replan_trials)?;
    d.set_item("wall_seconds", r.wall_seconds)?;
    d.set_item("interrupted", interrupted)?;
    Ok(d)
}

/// Re-run a tracked motion's inputs (JSON) in its world (JSON, as `track` returned it) from the
/// task's start: the world's run again, step for step.
#[pyfunction]
#[pyo3(signature = (task, world, inputs, seconds, file="<inputs>"))]
pub(crate) fn replay_world<'py>(py: Python<'py>, task: &PyTask, world: &str, inputs: &str, seconds: f64, file: &str) -> PyResult<Bound<'py, PyDict>> {
    let t = &task.inner;
    let world: World = serde_json::from_str(world).map_err(|e| input_err(format!("{file}: world: {e}")))?;
    let inputs = inputs_from_json(t, inputs, file)?;
    let run = py.detach(|| guard(|| core_track::run_world(t, &world, seconds, &mut |k, _| inputs.get(k).cloned(), None)))?.map_err(to_py)?;
    run_dict(py, t, run)
}

/// The world's terrain (the task's, perturbed as `world`, JSON, says).
#[pyfunction]
pub(crate) fn world_terrain(task: &PyTask, world: &str) -> PyResult<PyTerrain> {
    let world: World = serde_json::from_str(world).map_err(|e| input_err(format!("world: {e}")))?;
    let w = guard(|| world.task(&task.inner))?.map_err(to_py)?;
    Ok(PyTerrain { inner: w.terrain })
}

/// One receding-horizon replan from `state` at `depth` (stages after the start), `seconds`
/// ahead: the task's planner with `trials`. Returns a dict: status, inputs (the path), trials.
/// Releases the GIL.
#[pyfunction]
#[pyo3(signature = (task, state, depth, seconds, seed=0, trials=2000))]
pub(crate) fn replan<'py>(py: Python<'py>, task: &PyTask, state: &PyState, depth: u32, seconds: f64, seed: u64, trials: u64) -> PyResult<Bound<'py, PyDict>> {
    use tumble_core::engine::NativeEngine;
    use tumble_core::task::{plan_from, ExprEvaluator, PlanOptions, Resume};
    let t = &task.inner;
    let opts = PlanOptions::budgeted(seconds, seed, Some(trials), None);
    let from = Resume { state: state.inner.clone(), depth, warm: Vec::new() };
    let r = py
        .detach(|| guard(|| NativeEngine::new(t).and_then(|e| plan_from(t, ExprEvaluator::new(t), &opts, &mut tumble_core::search::Control::new(), e, Some(from)))))?
        .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("status", r.status.as_str())?;
    d.set_item("inputs", typed(py, &r.inputs)?)?;
    d.set_item("trials", r.stats.trials)?;
    Ok(d)
}
