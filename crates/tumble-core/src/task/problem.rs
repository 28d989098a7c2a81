//! A task as a search problem: one stage is the figure simulated under one input, pruned if any
//! clause holds at any step, scored at its end. Also the replay of a plan's inputs.

use super::vars::Needs;
use super::{Control, Task};
use crate::dynamics::State;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::crew::Crew;
use crate::engine::{run_stage, Engine, Moment, NativeEngine, Quiet, Scratch, StageEnd, StageObserver};
use crate::error::TumbleError;
use crate::search::{BestFirstPlanner, BestFirstSettings, Budget, Choice, Control as RunControl, ControlSpace, Expansion, Input, PlanResult, Problem, Registry, Settings};

/// Scores states, checks prune clauses, and says when a goal is reached and how high a
/// branch's score can go, reading variables from a value slice (indexed by the task's variable
/// ids). The four come from one evaluator, so that a bound always bounds the score in use. The
/// task's own expressions are one evaluator; the Python binding supplies another that calls
/// Python functions.
pub trait Evaluator: Send {
    /// An independent evaluator of the same expressions, for another thread (the parallel
    /// search); `None` when it cannot be copied (Python callables), and stages run one at a time.
    fn fork(&self) -> Option<Box<dyn Evaluator + Sync>> {
        None
    }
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

/// An evaluator behind a pointer is the evaluator (`&mut E`: closed loop's robust replans and
/// the binding lend theirs; `Box<E>`: a parallel batch's copies).
macro_rules! delegate_evaluator {
    ($($t:ty),*) => {$(
        impl<E: Evaluator + ?Sized> Evaluator for $t {
            fn fork(&self) -> Option<Box<dyn Evaluator + Sync>> {
                (**self).fork()
            }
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
    )*};
}

delegate_evaluator!(&mut E, Box<E>);

/// The task file's expressions.
#[derive(Debug, Clone)]
pub struct ExprEvaluator {
    score: super::expr::Expr,
    prune: Vec<super::expr::Expr>,
    /// whether any clause holds, checked at every step (only when one does is the clause
    /// that held looked for in `prune`)
    check: PruneCheck,
    goal: Option<super::expr::Expr>,
    bound: Option<super::expr::Expr>,
    score_needs: Needs,
    prune_needs: Needs,
    goal_needs: Needs,
    bound_needs: Needs,
}

/// How [`ExprEvaluator`] checks whether any prune clause holds.
#[derive(Debug, Clone)]
enum PruneCheck {
    /// every clause comparisons of variables with constants joined by `and` and `or`, some
    /// clause joining several (hop's `foot.y > 0 and foot.vx < -0.1`): all of them as flat
    /// comparisons (`expr/comparisons.rs`), without the interpreter
    Flat(super::expr::Comparisons),
    /// the one-instruction clauses (`head.y < 0.4`) one by one, which the evaluator runs
    /// without its interpreter loop, and the others joined into one program (`prune[i] or
    /// prune[j] or ...`), one loop for them all
    Programs { single: Vec<super::expr::Expr>, any: Option<super::expr::Expr> },
}

impl PruneCheck {
    fn new(prune: &[super::Clause]) -> Self {
        let all: Vec<&super::expr::Expr> = prune.iter().map(|c| &c.expr).collect();
        // (clauses of one comparison each are as quick one by one)
        match super::expr::Expr::comparisons(&all).filter(|c| c.joins_terms()) {
            Some(flat) => PruneCheck::Flat(flat),
            None => PruneCheck::Programs {
                single: all.iter().filter(|e| e.code_len() == 1).map(|&e| e.clone()).collect(),
                any: super::expr::Expr::any(&all.iter().filter(|e| e.code_len() > 1).copied().collect::<Vec<_>>()),
            },
        }
    }

    #[inline(always)]
    fn any(&self, vals: &[f64]) -> bool {
        match self {
            PruneCheck::Programs { single, any } => single.iter().any(|e| e.eval_bool(vals)) || any.as_ref().is_some_and(|e| e.eval_bool(vals)),
            PruneCheck::Flat(c) => c.any(vals),
        }
    }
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
            check: PruneCheck::new(&task.prune),
            goal: task.goal.clone(),
            bound: task.bound.clone(),
        }
    }

    /// The clauses as flat comparisons, when they are checked that way: (groups, terms).
    #[cfg(test)]
    pub(crate) fn flat_clauses(&self) -> Option<(usize, usize)> {
        match &self.check {
            PruneCheck::Flat(c) => Some(c.shape()),
            PruneCheck::Programs { .. } => None,
        }
    }
}

impl Evaluator for ExprEvaluator {
    fn fork(&self) -> Option<Box<dyn Evaluator + Sync>> {
        Some(Box::new(self.clone()))
    }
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
        if !self.check.any(vals) {
            return None;
        }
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

/// The stages of one input: (servo targets for every joint, steps) per phase. `hold` gives the
/// joints that take no input their targets; `from` is the targets in force where the stage
/// begins (the parent stage's last), which a ramping task's targets start from.
pub(super) fn phases(task: &Task, hold: &[f64], from: &[f64], input: &Input) -> Result<Vec<(Vec<f64>, usize)>, String> {
    let mut out = Vec::new();
    fill_phases(task, hold, from, input, &mut Vec::new(), &mut out)?;
    Ok(out)
}

/// [`phases`] into `out`, reusing its vectors and `drawn` (scratch for the targets of every
/// joint): the search's expansions call it for every trial, a ramp with one phase per step.
pub fn fill_phases(
    task: &Task,
    hold: &[f64],
    from: &[f64],
    input: &Input,
    drawn: &mut Vec<f64>,
    out: &mut Vec<(Vec<f64>, usize)>,
) -> Result<(), String> {
    let mut used = 0;
    let mut put = |targets: &mut dyn Iterator<Item = f64>, steps: usize| {
        if let Some((t, n)) = out.get_mut(used) {
            t.clear();
            t.extend(targets);
            *n = steps;
        } else {
            out.push((targets.collect(), steps));
        }
        used += 1;
    };
    match (&task.control, input) {
        (Control::Continuous { joints, steps, ramp, .. }, Input::Targets(v)) => {
            if v.len() != joints.len() {
                return Err(format!("an input needs {} targets, got {}", joints.len(), v.len()));
            }
            // the drawn targets, and the held ones for the joints that take no input
            drawn.clear();
            drawn.extend_from_slice(hold);
            for (k, &j) in joints.iter().enumerate() {
                drawn[j] = v[k];
            }
            // a straight line from `from` to the drawn targets over `ramp` steps, then held
            for k in 1..=*ramp {
                let w = k as f64 / *ramp as f64;
                put(&mut from.iter().zip(drawn.iter()).map(|(a, b)| a + w * (b - a)), 1);
            }
            if *steps > *ramp {
                put(&mut drawn.iter().copied(), steps - ramp);
            }
        }
        (Control::Discrete { primitives }, Input::Primitive(k)) => {
            let p = primitives.get(*k).ok_or_else(|| format!("primitive {k} does not exist ({} primitives)", primitives.len()))?;
            for ph in &p.phases {
                put(&mut ph.targets.iter().copied(), ph.steps);
            }
        }
        (Control::Continuous { .. }, Input::Primitive(_)) => return Err("this task takes target inputs, not primitives".into()),
        (Control::Discrete { .. }, Input::Targets(_)) => return Err("this task takes primitive inputs, not targets".into()),
    }
    out.truncate(used);
    Ok(())
}

/// The targets in force after the stages of `stages` ran (their last phase's), or `from`.
pub(super) fn last_targets(stages: &[(Vec<f64>, usize)], from: &[f64]) -> Vec<f64> {
    stages.last().map_or_else(|| from.to_vec(), |(t, _)| t.clone())
}

/// The search problem of a task: its stages run by an engine (the native one unless given
/// another), judged by the evaluator.
pub struct TaskProblem<'t, E: Evaluator, G: Engine = NativeEngine<'t>> {
    task: &'t Task,
    engine: G,
    eval: E,
    scratch: Scratch,
    hold: Vec<f64>,
    /// everything the evaluator reads
    needs: Needs,
    /// the phases of the stage being expanded and its drawn targets (reused)
    stages: Vec<(Vec<f64>, usize)>,
    drawn: Vec<f64>,
    /// where the search starts instead of the task's start (closed loop's replans), and its
    /// depth: the search's depths count from it, the task's expressions see absolute ones
    from: Option<G::State>,
    depth0: u32,
    /// the path to try first from the start (closed loop: the rest of the last plan)
    warm: Vec<Input>,
    /// copies that expand a batch's stages on other threads (the parallel search), made when
    /// a batch first asks for them
    forks: Vec<Mutex<TaskProblem<'t, Box<dyn Evaluator + Sync>, G>>>,
    /// the threads that run them, kept from batch to batch
    crew: Option<Crew>,
}

impl<'t, E: Evaluator> TaskProblem<'t, E> {
    /// The problem of a task on the native engine.
    pub fn new(task: &'t Task, eval: E) -> Result<Self, TumbleError> {
        Ok(Self::with_engine(task, eval, NativeEngine::new(task)?))
    }
}

impl<'t, E: Evaluator, G: Engine> TaskProblem<'t, E, G> {
    /// The problem of a task on `engine`.
    pub fn with_engine(task: &'t Task, eval: E, mut engine: G) -> Self {
        let mut needs = eval.score_needs().union(eval.prune_needs()).union(eval.goal_needs()).union(eval.bound_needs());
        if let Some(fb) = &task.feedback {
            needs = needs.union(&fb.needs);
        }
        engine.track(&needs, false);
        let scratch = Scratch::for_stages(&task.vars, task.feedback.as_ref(), eval.prune_needs());
        TaskProblem { engine, scratch, hold: task.hold_targets(), task, eval, needs, stages: Vec::new(), drawn: Vec::new(), from: None, depth0: 0, warm: Vec::new(), forks: Vec::new(), crew: None }
    }

    /// The same problem searched from `state`, `depth` stages after the task's start (a
    /// receding-horizon replan): the search's depth 0 is `state`, and the score, goal and bound
    /// read `depth` plus the search's depth.
    pub fn starting_at(mut self, state: G::State, depth: u32) -> Self {
        self.from = Some(state);
        self.depth0 = depth;
        self
    }

    /// The same problem suggesting `path` from its start to a planner ([`Problem::warm_start`]).
    pub fn with_warm_start(mut self, path: Vec<Input>) -> Self {
        self.warm = path;
        self
    }

    /// The engine that runs the stages.
    pub fn engine(&self) -> &G {
        &self.engine
    }

    /// A crew of at least `threads` (more than 1) and a copy of the problem for each member,
    /// made when first needed; `None` (one thread, then) when the evaluator or the engine
    /// cannot be copied or the threads will not start. A crew is kept while it is large enough
    /// (its members beyond a batch's jobs find none), so that a short batch (a small tree, a
    /// budget's last) does not start threads again.
    #[allow(clippy::type_complexity)]
    fn crew_of(&mut self, threads: usize) -> Option<(&mut Crew, &[Mutex<TaskProblem<'t, Box<dyn Evaluator + Sync>, G>>])> {
        if threads <= 1 {
            return None;
        }
        let size = threads.max(self.crew.as_ref().map_or(0, Crew::size));
        while self.forks.len() < size {
            let (eval, engine) = (self.eval.fork()?, self.engine.fork()?);
            let mut fork = TaskProblem::with_engine(self.task, eval, engine);
            fork.from.clone_from(&self.from);
            fork.depth0 = self.depth0;
            self.forks.push(Mutex::new(fork));
        }
        if self.crew.as_ref().is_none_or(|c| c.size() < size) {
            self.crew = Crew::new(size);
        }
        let crew = self.crew.as_mut()?;
        let forks = &self.forks[..crew.size()];
        Some((crew, forks))
    }

    /// The first prune clause that holds at `s`, outside a stage (the start).
    fn check_start(&mut self, s: &G::State) -> Option<usize> {
        let vals = &mut self.scratch.vals;
        self.engine.observe(s, self.eval.prune_needs(), Moment::at(self.depth0), &self.hold, vals);
        self.eval.prune(vals)
    }
}

impl<E: Evaluator, G: Engine> Problem for TaskProblem<'_, E, G> {
    type State = G::State;

    fn control_space(&self) -> &ControlSpace {
        &self.task.space
    }

    fn clause_names(&self) -> Vec<String> {
        self.task.clause_names()
    }

    fn start(&mut self) -> Expansion<G::State> {
        let s = match &self.from {
            Some(s) => s.clone(),
            None => match self.engine.start(&self.task.q0, &self.task.qd0) {
                Ok(s) => s,
                Err(_) => return Expansion::Failed { steps: 0 },
            },
        };
        // a resumed start is where the world is: the world judged it, with its own clauses (the
        // planner's may be stricter, to keep a margin ahead; they cannot undo the present)
        if self.from.is_none() {
            if let Some(clause) = self.check_start(&s) {
                return Expansion::Pruned { clause, steps: 0 };
            }
        }
        let vals = &mut self.scratch.vals;
        self.engine.observe(&s, self.eval.score_needs(), Moment::at(self.depth0), &self.hold, vals);
        let score = self.eval.score(vals);
        Expansion::Survived { state: s, score, steps: 0 }
    }

    fn expand(&mut self, parent: &G::State, input: &Input, depth: u32) -> Expansion<G::State> {
        let from = if self.task.ramps() {
            match self.engine.targets_in_force(parent) {
                Some(t) => t,
                // an engine that does not keep the targets cannot run a ramping task's stages
                None => return Expansion::Failed { steps: 0 },
            }
        } else {
            &self.hold
        };
        if fill_phases(self.task, &self.hold, from, input, &mut self.drawn, &mut self.stages).is_err() {
            return Expansion::Failed { steps: 0 };
        }
        match run_stage(&mut self.engine, &mut self.eval, self.task.feedback.as_ref(), parent, &self.stages, self.depth0 + depth, true, &mut self.scratch, &mut Quiet) {
            StageEnd::Survived { state, score, steps } => Expansion::Survived { state, score, steps },
            StageEnd::Pruned { clause, steps } => Expansion::Pruned { clause, steps },
            StageEnd::Failed { steps, .. } => Expansion::Failed { steps },
        }
    }

    fn has_goal(&self) -> bool {
        self.eval.has_goal()
    }

    /// The evaluator's goal, at the end of a stage (the servo targets read as the start's).
    fn is_goal(&mut self, state: &G::State, depth: u32) -> bool {
        if !self.eval.has_goal() {
            return false;
        }
        let vals = &mut self.scratch.vals;
        self.engine.observe(state, self.eval.goal_needs(), Moment::at(self.depth0 + depth), &self.hold, vals);
        self.eval.goal(vals)
    }

    fn warm_start(&mut self) -> Vec<Input> {
        self.warm.clone()
    }

    fn features(&mut self, state: &G::State, out: &mut Vec<f64>) {
        self.engine.features(state, out);
    }

    /// On `threads` copies of the problem (the same task and start on fresh engines, copies of
    /// the evaluator, made once and kept) run by a crew of threads kept from batch to batch,
    /// the calling thread among them: each copy takes the next job not yet taken until none is
    /// left, and each result goes in its job's place, so which copy ran a job changes nothing.
    /// One after another when the evaluator (Python callables) or the engine cannot be copied.
    /// No more threads than the machine has cores: the crew's waiting helpers would take the
    /// cores from the working ones.
    fn expand_batch(&mut self, jobs: &[(&G::State, &Input, u32)], threads: usize) -> Vec<Expansion<G::State>> {
        let threads = threads.min(jobs.len()).min(crate::crew::cores());
        let Some((crew, forks)) = self.crew_of(threads) else {
            return jobs.iter().map(|(s, i, d)| self.expand(s, i, *d)).collect();
        };
        let next = AtomicUsize::new(0);
        let done: Vec<Mutex<Option<Expansion<G::State>>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
        crew.run(&|k| {
            let mut fork = forks[k].lock().unwrap_or_else(|e| e.into_inner());
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some((s, input, d)) = jobs.get(i) else { break };
                let e = fork.expand(s, input, *d);
                *done[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
            }
        });
        done.into_iter().map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every job taken")).collect()
    }

    /// The evaluator's bound (the task's `[search] bound`) with `remaining` set.
    fn bound(&mut self, state: &G::State, depth: u32, remaining: u32) -> Option<f64> {
        if !self.eval.has_bound() {
            return None;
        }
        let moment = Moment { remaining: remaining as f64, ..Moment::at(self.depth0 + depth) };
        let vals = &mut self.scratch.vals;
        self.engine.observe(state, self.eval.bound_needs(), moment, &self.hold, vals);
        self.eval.bound(vals)
    }
}

/// The most stages one plan may ask for (about 23 days of 0.2-s stages).
pub const MAX_PLAN_STAGES: u64 = 10_000_000;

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
    /// budget of simulation steps, over every stage the planner simulates (the arena's
    /// currency)
    pub max_steps: Option<u64>,
    /// record every trial for viewers
    pub trace: bool,
    /// most nodes alive at once (None: no limit)
    pub max_nodes: Option<u64>,
    /// the planner by its registry name (None: the paper's best-first search)
    pub planner: Option<String>,
    /// the planner's own settings over the task's (a JSON object; misspelt keys are errors)
    pub planner_settings: Option<serde_json::Value>,
    /// the input space (sampler) by its registry name (None: the task's `[inputs] space`)
    pub space: Option<String>,
    /// the space's settings over the task's when it is the task's space (a JSON object;
    /// per-joint values as tables by joint name or vectors in `[inputs]` order)
    pub space_settings: Option<serde_json::Value>,
}

impl PlanOptions {
    /// Nodes alive at once by default: about a gigabyte of tree for a figure of a few links.
    pub const DEFAULT_MAX_NODES: u64 = 2_000_000;

    /// `seconds` of the task's own planner and space, with these budgets and no trace.
    pub fn budgeted(seconds: f64, seed: u64, trials: Option<u64>, time_limit: Option<f64>) -> Self {
        PlanOptions {
            seconds,
            seed,
            trials,
            time_limit,
            max_steps: None,
            trace: false,
            max_nodes: Some(Self::DEFAULT_MAX_NODES),
            planner: None,
            planner_settings: None,
            space: None,
            space_settings: None,
        }
    }
}

/// Plan a task: the task's planner (default the paper's best-first search) drawing with the
/// task's input space, either replaced by `opts`.
pub fn plan<E: Evaluator>(task: &Task, eval: E, opts: &PlanOptions, control: &mut RunControl<'_>) -> Result<PlanResult, TumbleError> {
    plan_on(task, eval, opts, control, NativeEngine::new(task)?)
}

/// The problem of a task on `engine`, once the engine can compute every variable the
/// evaluator reads.
fn problem_on<E: Evaluator, G: Engine<State = State>>(task: &Task, eval: E, engine: G) -> Result<TaskProblem<'_, E, G>, TumbleError> {
    let p = TaskProblem::with_engine(task, eval, engine);
    p.engine.supports(&p.needs).map_err(|name| TumbleError::input(format!("task '{}': variable '{name}' is not available on the {} engine", task.name, task.engine)))?;
    if task.feedback.is_some() && !p.engine.takes_feedback() {
        return Err(TumbleError::input(format!("task '{}': [feedback] needs an engine that takes its targets step by step (the native engine), not the {} engine", task.name, task.engine)));
    }
    Ok(p)
}

/// `plan` on another engine than the native one (a foreign engine: MuJoCo).
pub fn plan_on<E: Evaluator, G: Engine<State = State>>(task: &Task, eval: E, opts: &PlanOptions, control: &mut RunControl<'_>, engine: G) -> Result<PlanResult, TumbleError> {
    plan_from(task, eval, opts, control, engine, None)
}

/// Where a plan starts other than at the task's start: a receding-horizon replan.
#[derive(Debug, Clone)]
pub struct Resume {
    /// the state, and its depth: stages after the task's start (what `depth` reads)
    pub state: State,
    pub depth: u32,
    /// a path from it the planner may try first (the rest of the last plan)
    pub warm: Vec<Input>,
}

/// `plan_on` from `start` rather than the task's start, `opts.seconds` beyond it (closed
/// loop's replans); the result's inputs start there.
pub fn plan_from<E: Evaluator, G: Engine<State = State>>(
    task: &Task,
    eval: E,
    opts: &PlanOptions,
    control: &mut RunControl<'_>,
    engine: G,
    start: Option<Resume>,
) -> Result<PlanResult, TumbleError> {
    let mut problem = problem_on(task, eval, engine)?;
    if let Some(r) = start {
        problem = problem.starting_at(r.state, r.depth).with_warm_start(r.warm);
    }
    plan_problem(task, opts, control, &mut problem)
}

/// Plan `problem`, a problem of `task` (its own, or one built around it: closed loop's robust
/// replans), with the task's planner and input space, either replaced by `opts`.
pub fn plan_problem(task: &Task, opts: &PlanOptions, control: &mut RunControl<'_>, problem: &mut dyn Problem<State = State>) -> Result<PlanResult, TumbleError> {
    if !(opts.seconds.is_finite() && opts.seconds > 0.0) {
        return Err(TumbleError::input(format!("seconds must be positive, got {}", opts.seconds)));
    }
    // a target depth the search can count in u32 (a plan that long ends on its budgets anyway)
    if opts.seconds / task.stage > MAX_PLAN_STAGES as f64 {
        return Err(TumbleError::input(format!(
            "seconds {} is {} stages of {} s, more than the {MAX_PLAN_STAGES} a plan may have",
            opts.seconds,
            (opts.seconds / task.stage).ceil(),
            task.stage
        )));
    }
    let settings = Settings {
        target_depth: task.stages_for(opts.seconds),
        seed: opts.seed,
        // the task's default budget holds when the caller names no trials, time limit or steps
        budget: Budget {
            max_trials: if opts.trials.is_none() && opts.time_limit.is_none() && opts.max_steps.is_none() { task.trials } else { opts.trials },
            max_seconds: opts.time_limit,
            max_live_nodes: opts.max_nodes,
            max_steps: opts.max_steps,
        },
        trace: opts.trace,
    };
    let name = opts.planner.clone().unwrap_or_else(|| task.planner.clone());
    let own = planner_settings_of(task, Some(&name), opts.planner_settings.as_ref()).map_err(TumbleError::input)?;
    let planner = Choice::with_settings(name, own);
    let sampler = task.sampler_choice(opts.space.as_deref(), opts.space_settings.as_ref()).map_err(TumbleError::input)?;
    let registry = Registry::new();
    let result = registry.planner(&planner, Some(&sampler), &settings).and_then(|mut p| p.plan(problem, control));
    result.map_err(|e| TumbleError::input(e.to_string()))
}

/// The own settings of planner `name` (None: the task's) for a plan of `task`: best-first's from
/// the task's `[search]` table, the task's `[search.settings]` when it is the task's planner,
/// then `given` (the caller's) over them.
pub fn planner_settings_of(task: &Task, name: Option<&str>, given: Option<&serde_json::Value>) -> Result<serde_json::Value, String> {
    let name = name.unwrap_or(&task.planner);
    let mut own = serde_json::Map::new();
    if name == BestFirstPlanner::NAME {
        let task_own = BestFirstSettings { v_retry: task.v_retry, depth_max: task.depth_max, commit: task.commit, ..BestFirstSettings::default() };
        if let Ok(serde_json::Value::Object(m)) = serde_json::to_value(task_own) {
            own = m;
        }
    }
    if name == task.planner {
        if let serde_json::Value::Object(m) = &task.planner_settings {
            own.extend(m.clone());
        }
    }
    match given {
        None | Some(serde_json::Value::Null) => {}
        Some(serde_json::Value::Object(m)) => own.extend(m.clone()),
        Some(other) => return Err(format!("planner settings must be a table of names and values, got {other}")),
    }
    Ok(serde_json::Value::Object(own))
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
    /// rows x joints: the servo torques each row's step applied, N m (`j.torque`: after
    /// saturation, with the implicit damping, without the joint-limit spring); the last row
    /// repeats the one before it (no step follows it; zeros when there was no step), and the
    /// row of a rejected step is NaN
    pub torque: Vec<f64>,
    /// rows x contact points
    pub contact: Vec<u8>,
    /// the inputs the stages ran, one per stage
    pub inputs: Vec<Input>,
    /// the step each input's stage starts at (its row when every step is recorded)
    pub stage_starts: Vec<usize>,
    /// the whole state (anchors and step count included) where each input's stage starts
    pub stage_states: Vec<State>,
    /// each stage's score f(x) + g(depth) at its end, as the search scored it
    pub stage_scores: Vec<f64>,
    /// the first step where a prune clause held (its row when every step is recorded), and
    /// the clause
    pub violation: Option<(usize, usize)>,
    /// the step that was rejected (its row when every step is recorded), and why
    pub fault: Option<(usize, String)>,
    /// the rows are the states at steps 0, every, 2 every, ... and the last (0 or 1: every
    /// step, the rows and the steps the same)
    pub every: usize,
    /// the steps simulated
    pub steps: usize,
}

/// Records the states of a replay (every `r.every`-th step's), and the first violation.
struct Recorder<'r> {
    r: &'r mut Replay,
    nj: usize,
    /// steps before this stage
    base: usize,
    /// whether the step under way has its row
    row: bool,
}

impl StageObserver<State> for Recorder<'_> {
    fn before_step(&mut self, s: &State, targets: &[f64]) {
        self.row = self.r.steps % self.r.every.max(1) == 0;
        if self.row {
            self.r.t.push(s.t);
            self.r.q.extend_from_slice(&s.q);
            self.r.qd.extend_from_slice(&s.qd);
            self.r.targets.extend_from_slice(&targets[..self.nj]);
        }
    }

    fn after_step(&mut self, s: &State, _ok: bool) {
        // the step's first force evaluation saw the recorded state: its anchors say which
        // points were in the ground there
        if self.row {
            self.r.contact.extend(s.anchors.iter().map(|a| a.active as u8));
        }
        self.r.steps += 1;
    }

    fn servo_torques(&mut self, torque: &[f64]) {
        if self.row {
            self.r.torque.extend_from_slice(&torque[..self.nj]);
        }
    }

    fn violation(&mut self, clause: usize, steps: u64) {
        if self.r.violation.is_none() {
            self.r.violation = Some((self.base + steps as usize, clause));
        }
    }
}

/// Re-simulate `inputs` from the task's start with the search's own stage runner, checking the
/// prune clauses at every step, and record every state.
pub fn replay<E: Evaluator>(task: &Task, eval: E, inputs: &[Input]) -> Result<Replay, TumbleError> {
    replay_on(task, eval, inputs, NativeEngine::new(task)?)
}

/// `replay` on another engine than the native one.
pub fn replay_on<E: Evaluator, G: Engine<State = State>>(task: &Task, eval: E, inputs: &[Input], engine: G) -> Result<Replay, TumbleError> {
    replay_sampled(task, eval, inputs, engine, 1)
}

/// `replay_on`, recording the states at steps 0, `every`, 2 `every`, ... and the last (a motion's
/// frames) instead of every step's: the same simulation, a tenth of the memory at `every` 10.
pub fn replay_sampled<E: Evaluator, G: Engine<State = State>>(task: &Task, eval: E, inputs: &[Input], engine: G, every: usize) -> Result<Replay, TumbleError> {
    run_inputs(task, eval, engine, None, false, every, &mut |k, _| inputs.get(k).cloned())
}

/// Run stages from `start` (a state and its depth; the task's start when None) on `engine`, each stage's input from
/// `source` (given the stage's index and the state it starts from; None ends the run), with
/// the search's own stage runner, checking the prune clauses at every step, and record the
/// state of every `every`-th step and the last (every step's with `every` 1). With
/// `stop_at_violation` the run ends with the stage in which a clause first held (closed loop:
/// the figure has fallen), else it runs on (a replay shows the whole plan).
pub fn run_inputs<E: Evaluator, G: Engine<State = State>>(
    task: &Task,
    eval: E,
    engine: G,
    start: Option<(State, u32)>,
    stop_at_violation: bool,
    every: usize,
    source: &mut dyn FnMut(usize, &State) -> Option<Input>,
) -> Result<Replay, TumbleError> {
    let mut p = problem_on(task, eval, engine)?;
    // the engine keeps the applied torques too, for the record (the states are the same)
    p.engine.track(&p.needs, true);
    let (mut s, first) = match start {
        Some(start) => start,
        None => (p.engine.start(&task.q0, &task.qd0)?, 0),
    };
    p.depth0 = first;
    let mut r = Replay { every: every.max(1), ..Replay::default() };
    let hold = p.hold.clone();
    let nj = task.figure.joints.len();
    if let Some(c) = p.check_start(&s) {
        r.violation = Some((0, c));
    }
    let mut from = crate::engine::in_force(&s, &hold).to_vec();
    let mut i = 0;
    while !(stop_at_violation && r.violation.is_some()) {
        let Some(input) = source(i, &s) else { break };
        let stages = phases(task, &hold, &from, &input).map_err(|m| TumbleError::input(format!("input {i}: {m}")))?;
        from = last_targets(&stages, &from);
        r.inputs.push(input);
        r.stage_starts.push(r.steps);
        r.stage_states.push(s.clone());
        let base = r.steps;
        let mut rec = Recorder { r: &mut r, nj, base, row: false };
        let end = run_stage(&mut p.engine, &mut p.eval, task.feedback.as_ref(), &s, &stages, first + i as u32 + 1, false, &mut p.scratch, &mut rec);
        match end {
            StageEnd::Survived { state, score, .. } => {
                r.stage_scores.push(score);
                s = state;
            }
            StageEnd::Pruned { .. } => unreachable!("a replay's stages run on past a prune"),
            StageEnd::Failed { fault, steps } => {
                r.fault = Some((base + steps as usize, fault.to_string()));
                r.torque.resize(r.targets.len(), f64::NAN);
                return Ok(r);
            }
        }
        i += 1;
    }
    r.t.push(s.t);
    r.q.extend_from_slice(&s.q);
    r.qd.extend_from_slice(&s.qd);
    let last = r.targets.len().checked_sub(nj).map(|k| r.targets[k..].to_vec()).unwrap_or(hold);
    r.targets.extend_from_slice(&last);
    // an engine that does not keep the servo torques leaves them unknown
    r.torque.resize(r.targets.len() - nj, f64::NAN);
    let last = r.torque.len().checked_sub(nj).map(|k| r.torque[k..].to_vec()).unwrap_or_else(|| vec![0.0; nj]);
    r.torque.extend_from_slice(&last);
    let flags = p.engine.in_contact(&s);
    r.contact.extend(flags.iter().map(|&b| b as u8));
    Ok(r)
}
