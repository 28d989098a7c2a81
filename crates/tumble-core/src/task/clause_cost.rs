//! What checking the prune clauses at every step costs: a plan's stages run again through the
//! search's own stage runner, once with the task's clauses and once without, timed.
//!
//! Both runs make the same steps (a planned path survives every clause), the same engine
//! observations for the score and the same end-of-stage checks; they differ only in the
//! per-step observation and evaluation of the clauses. `tumble bench --only clauses` reports
//! the ratio of the two step rates.

use super::problem::{phases, Evaluator, ExprEvaluator};
use super::vars::Needs;
use super::Task;
use crate::engine::{run_stage, Engine, NativeEngine, Quiet, Scratch, StageEnd};
use crate::error::TumbleError;
use crate::search::Input;
use std::time::Instant;

/// The task's expressions with no prune clauses.
struct WithoutClauses {
    inner: ExprEvaluator,
    none: Needs,
}

impl Evaluator for WithoutClauses {
    fn score_needs(&self) -> &Needs {
        self.inner.score_needs()
    }
    fn prune_needs(&self) -> &Needs {
        &self.none
    }
    fn goal_needs(&self) -> &Needs {
        self.inner.goal_needs()
    }
    fn bound_needs(&self) -> &Needs {
        self.inner.bound_needs()
    }
    fn score(&mut self, vals: &[f64]) -> f64 {
        self.inner.score(vals)
    }
    fn prune(&mut self, _vals: &[f64]) -> Option<usize> {
        None
    }
    fn has_goal(&self) -> bool {
        self.inner.has_goal()
    }
    fn goal(&mut self, vals: &[f64]) -> bool {
        self.inner.goal(vals)
    }
    fn has_bound(&self) -> bool {
        self.inner.has_bound()
    }
    fn bound(&mut self, vals: &[f64]) -> Option<f64> {
        self.inner.bound(vals)
    }
}

/// Step rates of a plan's stages with and without the task's prune clauses.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClauseCost {
    /// steps in one pass over the stages
    pub steps: u64,
    /// passes timed for each rate (the fastest counts)
    pub repeat: usize,
    /// steps per second with the clauses checked at every step
    pub with_clauses: f64,
    /// steps per second without them
    pub without_clauses: f64,
}

impl ClauseCost {
    /// The share of the clause-free rate kept with the clauses (1 is free).
    pub fn ratio(&self) -> f64 {
        self.with_clauses / self.without_clauses
    }
}

/// One pass: every stage of `inputs` from the last one's end; the steps made, and the seconds.
#[inline(never)]
fn pass<E: Evaluator>(task: &Task, eval: &mut E, inputs: &[Input]) -> Result<(u64, f64), TumbleError> {
    let hold = task.hold_targets();
    let stages: Vec<_> = inputs
        .iter()
        .enumerate()
        .map(|(i, input)| phases(task, &hold, input).map_err(|m| TumbleError::input(format!("input {i}: {m}"))))
        .collect::<Result<_, _>>()?;
    let mut engine = NativeEngine::new(task)?;
    let needs = eval.score_needs().union(eval.prune_needs()).union(eval.goal_needs()).union(eval.bound_needs());
    engine.track(&needs, false);
    let mut scratch = Scratch { vals: vec![0.0; task.vars.len()] };
    let mut s = engine.start(&task.q0, &task.qd0)?;
    let mut steps = 0u64;
    let t0 = Instant::now();
    for (i, st) in stages.iter().enumerate() {
        match run_stage(&mut engine, eval, &s, st, i as u32 + 1, true, &mut scratch, &mut Quiet) {
            StageEnd::Survived { state, steps: n, .. } => {
                steps += n;
                s = state;
            }
            StageEnd::Pruned { clause, steps: n } => {
                return Err(TumbleError::input(format!(
                    "stage {i} is pruned by clause '{}' after {n} steps: not a plan of this task",
                    task.prune[clause].name
                )))
            }
            StageEnd::Failed { fault, steps: n } => return Err(TumbleError::input(format!("stage {i} failed after {n} steps: {fault}"))),
        }
    }
    Ok((steps, t0.elapsed().as_secs_f64()))
}

/// Time `repeat` passes over a plan's stages with the task's clauses and as many without,
/// alternating; the fastest pass of each gives its rate.
pub fn clause_cost(task: &Task, inputs: &[Input], repeat: usize) -> Result<ClauseCost, TumbleError> {
    let repeat = repeat.max(1);
    let mut with = ExprEvaluator::new(task);
    let mut without = WithoutClauses { inner: ExprEvaluator::new(task), none: Needs::default() };
    let (mut best_with, mut best_without, mut steps) = (f64::INFINITY, f64::INFINITY, 0);
    for _ in 0..repeat {
        let (n, a) = pass(task, &mut with, inputs)?;
        let (m, b) = pass(task, &mut without, inputs)?;
        debug_assert_eq!(n, m);
        steps = n;
        best_with = best_with.min(a);
        best_without = best_without.min(b);
    }
    let rate = |secs: f64| if secs > 0.0 { steps as f64 / secs } else { f64::INFINITY };
    Ok(ClauseCost { steps, repeat, with_clauses: rate(best_with), without_clauses: rate(best_without) })
}
