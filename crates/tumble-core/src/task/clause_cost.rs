//! What checking the prune clauses at every step costs: a plan's stages run again through the
//! search's own stage runner, once with the task's clauses and once without, timed.
//!
//! Each stage is expanded as the search expands a node (`TaskProblem::expand`). Both runs
//! make the same steps (a planned path survives every clause), the same engine
//! observations for the score and the same end-of-stage checks; they differ only in the
//! per-step observation and evaluation of the clauses. `tumble bench --only clauses` reports
//! the ratio of the two step rates.

use super::problem::{last_targets, phases, Evaluator, ExprEvaluator, TaskProblem};
use super::vars::Needs;
use super::Task;
use crate::error::TumbleError;
use crate::search::{Expansion, Input, Problem};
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

/// One pass: every stage of `inputs` from the last one's end, each expanded as the search
/// expands a node; the steps made, and the seconds.
#[inline(never)]
fn pass<E: Evaluator>(task: &Task, eval: E, inputs: &[Input]) -> Result<(u64, f64), TumbleError> {
    let mut problem = TaskProblem::new(task, eval)?;
    let Expansion::Survived { state: mut s, .. } = problem.start() else {
        return Err(TumbleError::input("the task's start is pruned or fails: no stage to run"));
    };
    let mut steps = 0u64;
    let t0 = Instant::now();
    for (i, input) in inputs.iter().enumerate() {
        match problem.expand(&s, input, i as u32 + 1) {
            Expansion::Survived { state, steps: n, .. } => {
                steps += n;
                s = state;
            }
            Expansion::Pruned { clause, steps: n } => {
                return Err(TumbleError::input(format!(
                    "stage {i} is pruned by clause '{}' after {n} steps: not a plan of this task",
                    task.prune[clause].name
                )))
            }
            Expansion::Failed { steps: n } => return Err(TumbleError::input(format!("stage {i} failed after {n} steps"))),
        }
    }
    Ok((steps, t0.elapsed().as_secs_f64()))
}

/// A pass with the clauses, under a name of its own (an instruction counter can tell the two
/// passes apart: benches/clause_instructions.sh).
#[inline(never)]
fn pass_with_clauses(task: &Task, eval: &mut ExprEvaluator, inputs: &[Input]) -> Result<(u64, f64), TumbleError> {
    pass(task, eval, inputs)
}

/// A pass without the clauses (see `pass_with_clauses`).
#[inline(never)]
fn pass_without_clauses(task: &Task, eval: &mut WithoutClauses, inputs: &[Input]) -> Result<(u64, f64), TumbleError> {
    pass(task, eval, inputs)
}

/// Time `repeat` passes over a plan's stages with the task's clauses and as many without,
/// alternating; the fastest pass of each gives its rate.
pub fn clause_cost(task: &Task, inputs: &[Input], repeat: usize) -> Result<ClauseCost, TumbleError> {
    let repeat = repeat.max(1);
    let mut with = ExprEvaluator::new(task);
    let mut without = WithoutClauses { inner: ExprEvaluator::new(task), none: Needs::default() };
    let (mut best_with, mut best_without, mut steps) = (f64::INFINITY, f64::INFINITY, 0);
    for _ in 0..repeat {
        let (n, a) = pass_with_clauses(task, &mut with, inputs)?;
        let (m, b) = pass_without_clauses(task, &mut without, inputs)?;
        debug_assert_eq!(n, m);
        steps = n;
        best_with = best_with.min(a);
        best_without = best_without.min(b);
    }
    let rate = |secs: f64| if secs > 0.0 { steps as f64 / secs } else { f64::INFINITY };
    Ok(ClauseCost { steps, repeat, with_clauses: rate(best_with), without_clauses: rate(best_without) })
}

/// The stages of `inputs` stepped by the task's simulator alone, from the task's start: no
/// observation, no clauses, no score, no tree; what the physics of a plan costs, for the
/// benchmarks that split a plan's cost (`benches/instruction_split.sh`). Returns the steps.
#[inline(never)]
pub fn bare_rollout(task: &Task, inputs: &[Input]) -> Result<u64, TumbleError> {
    let mut sim = task.simulator()?;
    let hold = task.hold_targets();
    let mut s = sim.state(&task.q0, &task.qd0)?;
    let mut steps = 0u64;
    let mut from = hold.clone();
    for input in inputs {
        let stages = phases(task, &hold, &from, input).map_err(TumbleError::input)?;
        from = last_targets(&stages, &from);
        for (targets, n) in stages {
            for _ in 0..n {
                sim.step(&mut s, &targets).map_err(|f| TumbleError::input(format!("the rollout failed: {f:?}")))?;
                steps += 1;
            }
        }
    }
    Ok(steps)
}
