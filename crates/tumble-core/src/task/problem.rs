//! A task as a search problem: one stage is the figure simulated under one input, pruned if any
//! clause holds at any step, scored at its end. Also the replay of a plan's inputs.

use super::vars::{Context, Needs, StageStart};
use super::{Control, Task};
use crate::dynamics::{Kinematics, Params, Simulator, State};
use crate::error::TumbleError;
use crate::search::{BestFirstPlanner, BestFirstSettings, Budget, Choice, Control as RunControl, ControlSpace, Expansion, Input, PlanResult, Problem, Registry, Settings};

/// Scores states, checks prune clauses, and says when a goal is reached and how high a
/// branch's score can go, reading variables from a value slice (indexed by the task's variable
/// ids). The four come from one evaluator, so that a bound always bounds the score in use. The
/// task's own expressions are one evaluator; the Python binding supplies another that calls
/// Python functions.
pub trait Evaluator {
    /// Variables the score reads.
    fn score_needs(&self) -> &Needs;
    /// Variables the prune clauses read.
    fn prune_needs(&self) -> &Needs;
    /// Variables the goal reads.
    fn goal_needs(&self) -> &Needs;
    /// Variables the bound reads (with `remaining` set).
    fn bound_needs(&self) -> &Needs;
    /// f(x) + g(depth): the evaluation without the retry term.
    fn score(&mut self, vals: &[f64]) -> f64;
    /// The first prune clause that holds, if any.
    fn prune(&mut self, vals: &[f64]) -> Option<usize>;
    /// Whether there is a goal at all.
    fn has_goal(&self) -> bool;
    /// Whether the goal holds (false when there is none).
    fn goal(&mut self, vals: &[f64]) -> bool;
    /// Whether there is a bound at all (branch and bound is off without one).
    fn has_bound(&self) -> bool;
    /// An upper bound on the score `remaining` stages further down, if there is a bound.
    fn bound(&mut self, vals: &[f64]) -> Option<f64>;
}

impl<E: Evaluator + ?Sized> Evaluator for &mut E {
    fn score_needs(&self) -> &Needs {
        (**self).score_needs()
    }
    fn prune_needs(&self) -> &Needs {
        (**self).prune_needs()
    }
    fn goal_needs(&self) -> &Needs {
        (**self).goal_needs()
    }
    fn bound_needs(&self) -> &Needs {
        (**self).bound_needs()
    }
    fn score(&mut self, vals: &[f64]) -> f64 {
        (**self).score(vals)
    }
    fn prune(&mut self, vals: &[f64]) -> Option<usize> {
        (**self).prune(vals)
    }
    fn has_goal(&self) -> bool {
        (**self).has_goal()
    }
    fn goal(&mut self, vals: &[f64]) -> bool {
        (**self).goal(vals)
    }
    fn has_bound(&self) -> bool {
        (**self).has_bound()
    }
    fn bound(&mut self, vals: &[f64]) -> Option<f64> {
        (**self).bound(vals)
    }
}

/// The task file's expressions.
#[derive(Debug, Clone)]
pub struct ExprEvaluator {
    score: super::expr::Expr,
    prune: Vec<super::expr::Expr>,
    goal: Option<super::expr::Expr>,
    bound: Option<super::expr::Expr>,
    score_needs: Needs,
    prune_needs: Needs,
    goal_needs: Needs,
    bound_needs: Needs,
}

impl ExprEvaluator {
    pub fn new(task: &Task) -> Self {
        let needs_of = |e: &Option<super::expr::Expr>| task.vars.needs(e.iter().flat_map(|e| e.used_vars().iter().copied()));
        ExprEvaluator {
            score_needs: task.vars.needs(task.score.used_vars().iter().copied()),
            prune_needs: task.vars.needs(task.prune.iter().flat_map(|c| c.expr.used_vars().iter().copied())),
            goal_needs: needs_of(&task.goal),
            bound_needs: needs_of(&task.bound),
            score: task.score.clone(),
            prune: task.prune.iter().map(|c| c.expr.clone()).collect(),
            goal: task.goal.clone(),
            bound: task.bound.clone(),
        }
    }
}

impl Evaluator for ExprEvaluator {
    fn score_needs(&self) -> &Needs {
        &self.score_needs
    }
    fn prune_needs(&self) -> &Needs {
        &self.prune_needs
    }
    fn goal_needs(&self) -> &Needs {
        &self.goal_needs
    }
    fn bound_needs(&self) -> &Needs {
        &self.bound_needs
    }
    #[inline]
    fn score(&mut self, vals: &[f64]) -> f64 {
        self.score.eval_num(vals)
    }
    #[inline]
    fn prune(&mut self, vals: &[f64]) -> Option<usize> {
        self.prune.iter().position(|e| e.eval_bool(vals))
    }
    fn has_goal(&self) -> bool {
        self.goal.is_some()
    }
    fn goal(&mut self, vals: &[f64]) -> bool {
        self.goal.as_ref().is_some_and(|g| g.eval_bool(vals))
    }
    fn has_bound(&self) -> bool {
        self.bound.is_some()
    }
    fn bound(&mut self, vals: &[f64]) -> Option<f64> {
        self.bound.as_ref().map(|b| b.eval_num(vals))
    }
}

/// A simulator built for a task: its figure, terrain, integration settings and gains.
pub fn simulator(task: &Task) -> Result<Simulator, TumbleError> {
    let mut sim = Simulator::new(task.figure.clone(), task.terrain.clone(), Params { ..task.params })?;
    sim.set_gains(task.kp, task.kd);
    Ok(sim)
}

/// The stages of one input: (servo targets for every joint, steps) per phase.
fn phases(task: &Task, hold: &[f64], input: &Input) -> Result<Vec<(Vec<f64>, usize)>, String> {
    match (&task.control, input) {
        (Control::Continuous { joints, steps, .. }, Input::Targets(v)) => {
            if v.len() != joints.len() {
                return Err(format!("an input needs {} targets, got {}", joints.len(), v.len()));
            }
            let mut targets = hold.to_vec();
            for (k, &j) in joints.iter().enumerate() {
                targets[j] = v[k];
            }
            Ok(vec![(targets, *steps)])
        }
        (Control::Discrete { primitives }, Input::Primitive(k)) => {
            let p = primitives.get(*k).ok_or_else(|| format!("primitive {k} does not exist ({} primitives)", primitives.len()))?;
            Ok(p.phases.iter().map(|ph| (ph.targets.clone(), ph.steps)).collect())
        }
        (Control::Continuous { .. }, Input::Primitive(_)) => Err("this task takes target inputs, not primitives".into()),
        (Control::Discrete { .. }, Input::Targets(_)) => Err("this task takes primitive inputs, not targets".into()),
    }
}

/// The context of a state: inside a stage that began at `stage`, or not.
fn context<'a>(sim: &'a Simulator, stage: &'a StageStart, depth: u32, in_stage: bool, last: bool) -> Context<'a> {
    Context {
        terrain: sim.terrain(),
        gravity: sim.params().gravity,
        dt: sim.params().dt,
        depth,
        remaining: 0.0,
        stage: in_stage.then_some(stage),
        last,
    }
}

/// The search problem of a task.
pub struct TaskProblem<'t, E: Evaluator> {
    task: &'t Task,
    sim: Simulator,
    eval: E,
    kin: Kinematics,
    vals: Vec<f64>,
    hold: Vec<f64>,
    /// The current stage's start (scratch).
    stage: StageStart,
}

impl<'t, E: Evaluator> TaskProblem<'t, E> {
    pub fn new(task: &'t Task, eval: E) -> Result<Self, TumbleError> {
        let sim = simulator(task)?;
        Ok(TaskProblem {
            stage: StageStart::default(),
            kin: Kinematics::new(&task.figure),
            vals: vec![0.0; task.vars.len()],
            hold: task.hold_targets(),
            task,
            sim,
            eval,
        })
    }

    /// The first prune clause that holds at `s`; `in_stage` and `last` say where `s` is.
    fn check(&mut self, s: &State, targets: &[f64], depth: u32, in_stage: bool, last: bool) -> Option<usize> {
        let ctx = context(&self.sim, &self.stage, depth, in_stage, last);
        self.task.vars.fill(self.eval.prune_needs(), &self.task.figure, &ctx, &mut self.kin, s, targets, &mut self.vals);
        self.eval.prune(&self.vals)
    }

    fn score(&mut self, s: &State, targets: &[f64], depth: u32, in_stage: bool) -> f64 {
        let ctx = context(&self.sim, &self.stage, depth, in_stage, in_stage);
        self.task.vars.fill(self.eval.score_needs(), &self.task.figure, &ctx, &mut self.kin, s, targets, &mut self.vals);
        self.eval.score(&self.vals)
    }
}

impl<E: Evaluator> Problem for TaskProblem<'_, E> {
    type State = State;

    fn control_space(&self) -> &ControlSpace {
        &self.task.space
    }

    fn clause_names(&self) -> Vec<String> {
        self.task.clause_names()
    }

    fn start(&mut self) -> Expansion<State> {
        let s = match self.sim.state(&self.task.q0, &self.task.qd0) {
            Ok(s) => s,
            Err(_) => return Expansion::Failed { steps: 0 },
        };
        let hold = self.hold.clone();
        if let Some(clause) = self.check(&s, &hold, 0, false, false) {
            return Expansion::Pruned { clause, steps: 0 };
        }
        let score = self.score(&s, &hold, 0, false);
        Expansion::Survived { state: s, score, steps: 0 }
    }

    fn expand(&mut self, parent: &State, input: &Input, depth: u32) -> Expansion<State> {
        let task = self.task;
        let Ok(stages) = phases(task, &self.hold, input) else {
            return Expansion::Failed { steps: 0 };
        };
        self.stage.set(&task.figure, &mut self.kin, parent);
        let total: u64 = stages.iter().map(|(_, n)| *n as u64).sum();
        let mut s = parent.clone();
        let mut steps = 0u64;
        for (targets, n) in &stages {
            for _ in 0..*n {
                steps += 1;
                if self.sim.step(&mut s, targets).is_err() {
                    return Expansion::Failed { steps };
                }
                if let Some(clause) = self.check(&s, targets, depth, true, steps == total) {
                    return Expansion::Pruned { clause, steps };
                }
            }
        }
        let last = &stages.last().expect("an input has at least one phase").0;
        let score = self.score(&s, last, depth, true);
        Expansion::Survived { state: s, score, steps }
    }

    fn has_goal(&self) -> bool {
        self.eval.has_goal()
    }

    /// The evaluator's goal, at the end of a stage (the servo targets read as the start's).
    fn is_goal(&mut self, state: &State, depth: u32) -> bool {
        if !self.eval.has_goal() {
            return false;
        }
        let ctx = context(&self.sim, &self.stage, depth, false, false);
        self.task.vars.fill(self.eval.goal_needs(), &self.task.figure, &ctx, &mut self.kin, state, &self.hold, &mut self.vals);
        self.eval.goal(&self.vals)
    }

    /// The evaluator's bound (the task's `[search] bound`) with `remaining` set.
    fn bound(&mut self, state: &State, depth: u32, remaining: u32) -> Option<f64> {
        if !self.eval.has_bound() {
            return None;
        }
        let ctx = Context { remaining: remaining as f64, ..context(&self.sim, &self.stage, depth, false, false) };
        self.task.vars.fill(self.eval.bound_needs(), &self.task.figure, &ctx, &mut self.kin, state, &self.hold, &mut self.vals);
        self.eval.bound(&self.vals)
    }
}

/// How to plan a task.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// motion length to plan, s
    pub seconds: f64,
    pub seed: u64,
    /// trial budget
    pub trials: Option<u64>,
    /// wall-clock budget, s
    pub time_limit: Option<f64>,
    /// record every trial for viewers
    pub trace: bool,
    /// most nodes alive at once (None: no limit)
    pub max_nodes: Option<u64>,
}

impl PlanOptions {
    /// Nodes alive at once by default: about a gigabyte of tree for a figure of a few links.
    pub const DEFAULT_MAX_NODES: u64 = 2_000_000;
}

/// Plan a task with the paper's best-first search.
pub fn plan<E: Evaluator>(task: &Task, eval: E, opts: &PlanOptions, control: &mut RunControl<'_>) -> Result<PlanResult, TumbleError> {
    if !(opts.seconds.is_finite() && opts.seconds > 0.0) {
        return Err(TumbleError::input(format!("seconds must be positive, got {}", opts.seconds)));
    }
    let settings = Settings {
        target_depth: task.stages_for(opts.seconds),
        seed: opts.seed,
        budget: Budget { max_trials: opts.trials, max_seconds: opts.time_limit, max_live_nodes: opts.max_nodes },
        trace: opts.trace,
    };
    let own = BestFirstSettings { v_retry: task.v_retry, depth_max: task.depth_max, commit: task.commit, branch_and_bound: true };
    let planner = Choice::with_settings(BestFirstPlanner::NAME, serde_json::to_value(own).map_err(|e| TumbleError::input(e.to_string()))?);
    let mut problem = TaskProblem::new(task, eval)?;
    let registry = Registry::new();
    let result = registry.planner(&planner, None, &settings).and_then(|mut p| p.plan(&mut problem, control));
    result.map_err(|e| TumbleError::input(e.to_string()))
}

/// Every step of a plan's inputs re-simulated from the start: rows 0..=steps.
#[derive(Debug, Clone, Default)]
pub struct Replay {
    pub t: Vec<f64>,
    /// rows x nq
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// rows x joints: the commanded servo targets in force from each row to the next
    pub targets: Vec<f64>,
    /// rows x contact points
    pub contact: Vec<u8>,
    /// the row each input's stage starts at
    pub stage_starts: Vec<usize>,
    /// the first row where a prune clause held, and the clause
    pub violation: Option<(usize, usize)>,
    /// the row where a step was rejected, and why
    pub fault: Option<(usize, String)>,
}

/// Re-simulate `inputs` from the task's start, checking the prune clauses at every step as the
/// search does, and record every state.
pub fn replay<E: Evaluator>(task: &Task, eval: E, inputs: &[Input]) -> Result<Replay, TumbleError> {
    let mut p = TaskProblem::new(task, eval)?;
    let mut s = p.sim.state(&task.q0, &task.qd0)?;
    let mut r = Replay::default();
    let hold = p.hold.clone();
    let nj = task.figure.joints.len();
    if let Some(c) = p.check(&s, &hold, 0, false, false) {
        r.violation = Some((0, c));
    }
    for (i, input) in inputs.iter().enumerate() {
        let depth = i as u32 + 1;
        let stages = phases(task, &hold, input).map_err(|m| TumbleError::input(format!("input {i}: {m}")))?;
        r.stage_starts.push(r.t.len());
        p.stage.set(&task.figure, &mut p.kin, &s);
        let total: usize = stages.iter().map(|(_, n)| *n).sum();
        let mut step = 0;
        for (targets, n) in &stages {
            for _ in 0..*n {
                step += 1;
                r.t.push(s.t);
                r.q.extend_from_slice(&s.q);
                r.qd.extend_from_slice(&s.qd);
                r.targets.extend_from_slice(&targets[..nj]);
                let res = p.sim.step(&mut s, targets);
                r.contact.extend(s.anchors.iter().map(|a| a.active as u8));
                if let Err(f) = res {
                    r.fault = Some((r.t.len(), f.to_string()));
                    return Ok(r);
                }
                if r.violation.is_none() {
                    if let Some(c) = p.check(&s, targets, depth, true, step == total) {
                        r.violation = Some((r.t.len(), c));
                    }
                }
            }
        }
    }
    r.t.push(s.t);
    r.q.extend_from_slice(&s.q);
    r.qd.extend_from_slice(&s.qd);
    let last = r.targets.len().checked_sub(nj).map(|k| r.targets[k..].to_vec()).unwrap_or(hold);
    r.targets.extend_from_slice(&last);
    let flags = p.sim.in_contact(&s);
    r.contact.extend(flags.iter().map(|&b| b as u8));
    Ok(r)
}
