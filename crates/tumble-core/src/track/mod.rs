//! Closed loop (DESIGN.md section 10): a receding-horizon loop over two simulations, the
//! planner's model (the task as written) and the world (the task as it really is: pushed,
//! heavier or lighter, on perturbed ground, its servos late; `world.rs`).
//!
//! At every stage boundary the controller sees the world's state and chooses the stage's input;
//! the world runs that one stage, checking the prune clauses at every step, and the loop goes
//! on until the duration is reached, the goal holds, or a clause holds in the world (the figure
//! fell: the run ends with that stage). The default controller replans: the task's planner
//! from the world's state, with a per-stage budget of trials or wall time, `horizon` stages
//! ahead, and the first stage of its path is run. Another controller (a learned policy) is any
//! function of the state.
//!
//! Open loop is the nominal plan, made once from the start in the planner's model, its inputs
//! replayed in the same world. Both runs use [`run_inputs`], the stage runner replay uses, so a
//! tracked motion replays bit for bit from its inputs and its [`World`].

mod envs;
mod robust;
mod world;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

pub use envs::{Envs, StepOutcome};
pub use robust::{RobustProblem, Scenarios};
pub use world::{Disturbances, Push, World, WorldEngine};

use crate::dynamics::State;
use crate::error::TumbleError;
use crate::search::{splitmix64, Control, Input, PlanResult, Problem};
use crate::task::{plan, plan_problem, run_inputs, ExprEvaluator, PlanOptions, Replay, Task, TaskProblem};

/// How to track a task.
#[derive(Debug, Clone)]
pub struct TrackOptions {
    /// the task the planner plans with, when not the tracked task itself (the same figure,
    /// inputs and stages; its model, clauses or score may differ: a planner with safety
    /// margins, or a wrong model)
    pub planner_task: Option<Task>,
    /// how long the world runs, s
    pub seconds: f64,
    /// the world's draws and the replans' seeds come from it
    pub seed: u64,
    pub disturbances: Disturbances,
    /// each replan's look-ahead, stages (None: the task's depth_max + 1, the paper's window)
    pub horizon: Option<u32>,
    /// each replan's budget: trials, and wall time, s (neither: [`DEFAULT_REPLAN_TRIALS`])
    pub replan_trials: Option<u64>,
    pub replan_seconds: Option<f64>,
    /// the nominal plan's trial budget (None: the task's default)
    pub nominal_trials: Option<u64>,
    /// also make the nominal plan and replay it in the world (open loop)
    pub open_loop: bool,
    /// replan robustly: a stage must survive the disturbances' scenarios too (`robust.rs`)
    pub robust: bool,
}

/// Trials a replan may spend when the options name no budget.
pub const DEFAULT_REPLAN_TRIALS: u64 = 2000;

impl TrackOptions {
    pub fn new(seconds: f64, seed: u64) -> Self {
        TrackOptions {
            planner_task: None,
            seconds,
            seed,
            disturbances: Disturbances::default(),
            horizon: None,
            replan_trials: None,
            replan_seconds: None,
            nominal_trials: None,
            open_loop: true,
            robust: true,
        }
    }
}

/// How a run in the world ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// no prune clause held for the whole duration (or until the goal held)
    Complete,
    /// a prune clause (its index) held in the world
    Pruned(usize),
    /// a step was rejected
    Failed(String),
    /// the duration ran out before the goal held (a task with a goal)
    Incomplete,
    /// the open-loop inputs ran out before the duration (the nominal plan was not complete)
    OutOfInputs,
    Interrupted,
}

impl Ending {
    pub fn as_str(&self) -> &'static str {
        match self {
            Ending::Complete => "complete",
            Ending::Pruned(_) => "pruned",
            Ending::Failed(_) => "failed",
            Ending::Incomplete => "incomplete",
            Ending::OutOfInputs => "out_of_inputs",
            Ending::Interrupted => "interrupted",
        }
    }
}

/// One run in the world: every step recorded, how it ended, and how long it lasted (s: to the
/// step where a clause held, else the run's end).
#[derive(Debug, Clone)]
pub struct Run {
    pub replay: Replay,
    pub ending: Ending,
    pub seconds: f64,
    /// the goal held at the run's end
    pub goal: bool,
}

/// What tracking gave.
#[derive(Debug, Clone)]
pub struct TrackResult {
    pub world: World,
    pub closed: Run,
    /// the nominal plan replayed in the world (when asked for)
    pub open: Option<Run>,
    pub nominal: Option<PlanResult>,
    /// wall time of each stage's choice (a replan, or the policy's call), s
    pub choose_seconds: Vec<f64>,
    /// trials each replan spent, and how many stages its path reached (empty for another
    /// controller)
    pub replan_trials: Vec<u64>,
    pub replan_reach: Vec<u32>,
    /// the closed loop's wall time, world simulation included, s
    pub wall_seconds: f64,
}

/// Chooses each stage's input from the world's state: `input(stage index, state)`, None to stop.
pub type Controller<'c> = dyn FnMut(usize, &State) -> Option<Input> + 'c;

/// The receding-horizon replanner: the task's planner from the given state, `horizon` stages
/// ahead (fewer near the end), the first stage of its path. Each replan is warm-started with
/// the rest of the last plan ([`Resume::warm`]): the search follows it from the new state
/// first and goes on from every node of it that survives, so what the last search found is
/// not thrown away. When nothing survives a stage, the start's pose is held.
pub struct Replanner<'t> {
    task: &'t Task,
    opts: PlanOptions,
    horizon: u32,
    total: u32,
    seed: u64,
    tail: std::collections::VecDeque<Input>,
    pub trials: Vec<u64>,
    /// stages each replan's path reached (the horizon when it completed)
    pub reach: Vec<u32>,
    interrupt: Option<Arc<AtomicBool>>,
    /// the world's ground, when it is not the model's
    ground: Option<crate::contact::Terrain>,
    /// the scenarios a robust replan checks its stages in
    scenarios: Option<Scenarios>,
}

impl<'t> Replanner<'t> {
    pub fn new(task: &'t Task, o: &TrackOptions, interrupt: Option<Arc<AtomicBool>>) -> Self {
        let horizon = o.horizon.unwrap_or(task.depth_max + 1).max(1);
        let trials = if o.replan_trials.is_none() && o.replan_seconds.is_none() { Some(DEFAULT_REPLAN_TRIALS) } else { o.replan_trials };
        let opts = PlanOptions::budgeted(0.0, 0, trials, o.replan_seconds);
        Replanner { task, opts, horizon, total: task.stages_for(o.seconds), seed: o.seed, tail: Default::default(), trials: Vec::new(), reach: Vec::new(), interrupt, ground: None, scenarios: None }
    }

    /// Start from a nominal plan: the first replan follows it, and so does every later one
    /// as long as the world keeps to it.
    pub fn follow(&mut self, nominal: &[Input]) {
        self.tail = nominal.iter().cloned().collect();
    }

    /// Replan robustly against the disturbances `d` names the sizes of (`robust.rs`).
    pub fn robust_to(&mut self, d: &Disturbances) -> Result<(), TumbleError> {
        let sc = Scenarios::new(self.task, d)?;
        self.scenarios = (!sc.is_empty()).then_some(sc);
        Ok(())
    }

    /// Plan on the model's ground where the world's differs (terrain noise): each replan starts
    /// from the world's state moved up or down by how far the model's ground lies from the
    /// world's below the points touching it. A figure feels the ground it stands on, not the
    /// ground ahead.
    pub fn feel_ground(&mut self, world: crate::contact::Terrain) {
        self.ground = Some(world);
    }

    /// The world's state as the model should see it: with a free root, shifted vertically so
    /// that the points touching the world's ground touch the model's (see `feel_ground`).
    fn in_model(&self, s: &State) -> State {
        let Some(world) = &self.ground else { return s.clone() };
        if !matches!(self.task.figure.root, crate::model::Root::Free) {
            return s.clone();
        }
        let (sum, n) = s.anchors.iter().filter(|a| a.active).fold((0.0, 0usize), |(sum, n), a| (sum + self.task.terrain.height(a.at[0]) - world.height(a.at[0]), n + 1));
        if n == 0 {
            return s.clone();
        }
        let dy = sum / n as f64;
        let mut m = s.clone();
        m.q[1] += dy;
        for a in &mut m.anchors {
            a.at[1] += dy;
        }
        m
    }

    /// The input of stage `k` from `s`.
    pub fn input(&mut self, k: usize, s: &State) -> Result<Input, TumbleError> {
        let ahead = self.horizon.min(self.total.saturating_sub(k as u32)).max(1);
        let mut opts = self.opts.clone();
        opts.seconds = ahead as f64 * self.task.stage;
        opts.seed = splitmix64(self.seed ^ splitmix64(k as u64 + 1));
        let mut control = Control::new();
        if let Some(f) = &self.interrupt {
            control = control.with_interrupt(f.clone());
        }
        let warm: Vec<Input> = self.tail.iter().cloned().collect();
        let at = self.in_model(s);
        let model = TaskProblem::new(self.task, ExprEvaluator::new(self.task))?.starting_at(at.clone(), k as u32).with_warm_start(warm);
        let r = match &self.scenarios {
            Some(sc) => plan_problem(self.task, &opts, &mut control, &mut RobustProblem::new(model, sc, &at, k as u32)?)?,
            None => plan_problem(self.task, &opts, &mut control, &mut { model })?,
        };
        self.trials.push(r.stats.trials);
        self.reach.push(r.inputs.len() as u32);
        if let Some(first) = r.inputs.first() {
            // a plan that kept to the last one's path as far as it followed it keeps all of
            // it, beyond its own horizon too (the nominal plan in an undisturbed world)
            let kept = r.inputs.iter().zip(&self.tail).take_while(|(a, b)| a == b).count();
            if kept > 0 && kept >= r.inputs.len().min(self.tail.len()).min(self.task.depth_max as usize) {
                self.tail.pop_front();
            } else {
                self.tail = r.inputs[1..].iter().cloned().collect();
            }
            return Ok(first.clone());
        }
        // nothing survives a stage from here: hold the pose (the world will judge it)
        self.tail.clear();
        Ok(hold_input(self.task))
    }
}

/// The input that holds the start's pose (the first primitive of a discrete task).
pub fn hold_input(task: &Task) -> Input {
    match &task.control {
        crate::task::Control::Continuous { joints, .. } => {
            let hold = task.hold_targets();
            Input::Targets(joints.iter().map(|&j| hold[j]).collect())
        }
        crate::task::Control::Discrete { .. } => Input::Primitive(0),
    }
}

/// Run stages in `world` (of `task`) with each input from `choose` until the duration, the goal
/// or a prune clause in the world ends it.
pub fn run_world(task: &Task, world: &World, seconds: f64, choose: &mut Controller<'_>, interrupt: Option<&AtomicBool>) -> Result<Run, TumbleError> {
    let wtask = world.task(task)?;
    let total = task.stages_for(seconds) as usize;
    let mut goal_check = TaskProblem::new(&wtask, ExprEvaluator::new(&wtask))?;
    let has_goal = goal_check.has_goal();
    let mut goal = false;
    let mut interrupted = false;
    let mut out_of_inputs = false;
    let engine = WorldEngine::new(&wtask, world)?;
    // every step recorded: the run's end is read from the rows of its violation or fault
    let replay = run_inputs(&wtask, ExprEvaluator::new(&wtask), engine, None, true, 1, &mut |k, s| {
        if has_goal && goal_check.is_goal(s, k as u32) {
            goal = true;
            return None;
        }
        if k >= total {
            return None;
        }
        if interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
            interrupted = true;
            return None;
        }
        let input = choose(k, s);
        out_of_inputs = input.is_none();
        input
    })?;
    let end_t = replay.t.last().copied().unwrap_or(0.0);
    let (ending, seconds) = if let Some((row, fault)) = &replay.fault {
        (Ending::Failed(fault.clone()), replay.t.get(*row).copied().unwrap_or(end_t))
    } else if let Some((row, clause)) = replay.violation {
        (Ending::Pruned(clause), replay.t.get(row).copied().unwrap_or(end_t))
    } else if interrupted {
        (Ending::Interrupted, end_t)
    } else if goal || (!has_goal && replay.inputs.len() >= total) {
        (Ending::Complete, end_t)
    } else if out_of_inputs {
        (Ending::OutOfInputs, end_t)
    } else {
        (Ending::Incomplete, end_t)
    };
    Ok(Run { replay, ending, seconds, goal })
}

/// Track `task` for `opts.seconds` in a world drawn from `opts.seed`: closed loop with
/// `controller` (None: the [`Replanner`]), and open loop (the nominal plan replayed in the same
/// world) when asked for.
/// `tick` is called before every stage's choice (a binding looks for Ctrl-C there and sets
/// `interrupt`).
pub fn track(
    task: &Task,
    opts: &TrackOptions,
    controller: Option<&mut Controller<'_>>,
    interrupt: Option<Arc<AtomicBool>>,
    tick: &mut dyn FnMut(),
) -> Result<TrackResult, TumbleError> {
    if !(opts.seconds.is_finite() && opts.seconds > 0.0) {
        return Err(TumbleError::input(format!("seconds must be positive, got {}", opts.seconds)));
    }
    if task.engine != "native" {
        return Err(TumbleError::input(format!("task '{}': closed loop runs on the native engine, not {} (a task on a MuJoCo model tracks on its import: --engine native)", task.name, task.engine)));
    }
    if let Some(s) = opts.replan_seconds {
        if !(s.is_finite() && s > 0.0) {
            return Err(TumbleError::input(format!("the replan time budget must be positive, got {s} s")));
        }
    }
    let world = World::draw(task, &opts.disturbances, opts.seed, opts.seconds)?;
    // the planner's task: the caller's, or this one with its [track.prune] clauses
    let margins;
    let model = match &opts.planner_task {
        Some(m) => {
            compatible(task, m)?;
            m
        }
        None if task.track_prune.is_some() => {
            margins = Task { prune: task.track_prune.clone().unwrap_or_default(), ..task.clone() };
            &margins
        }
        None => task,
    };
    // the nominal plan: open loop's inputs, and where closed loop's replanning starts from
    let nominal = if opts.open_loop {
        let popts = PlanOptions::budgeted(opts.seconds, opts.seed, opts.nominal_trials, None);
        let mut control = Control::new();
        if let Some(f) = &interrupt {
            control = control.with_interrupt(f.clone());
        }
        Some(plan(model, ExprEvaluator::new(model), &popts, &mut control)?)
    } else {
        None
    };
    let mut replanner = Replanner::new(model, opts, interrupt.clone());
    if let Some(n) = &nominal {
        replanner.follow(&n.inputs);
    }
    if world.terrain_noise > 0.0 {
        replanner.feel_ground(world.task(task)?.terrain);
    }
    if opts.robust {
        replanner.robust_to(&opts.disturbances)?;
    }
    let mut error: Option<TumbleError> = None;
    let mut choose_seconds = Vec::new();
    let started = Instant::now();
    let closed = {
        let mut replan = |k: usize, s: &State| match replanner.input(k, s) {
            Ok(i) => Some(i),
            Err(e) => {
                error.get_or_insert(e);
                None
            }
        };
        let choose: &mut Controller<'_> = match controller {
            Some(c) => c,
            None => &mut replan,
        };
        let mut timed = |k: usize, s: &State| {
            tick();
            let t0 = Instant::now();
            let i = choose(k, s);
            choose_seconds.push(t0.elapsed().as_secs_f64());
            i
        };
        run_world(task, &world, opts.seconds, &mut timed, interrupt.as_deref())?
    };
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(e) = error {
        return Err(e);
    }
    let open = match &nominal {
        Some(n) => Some(run_world(task, &world, opts.seconds, &mut |k, _| n.inputs.get(k).cloned(), interrupt.as_deref())?),
        None => None,
    };
    let replan_trials = std::mem::take(&mut replanner.trials);
    let replan_reach = std::mem::take(&mut replanner.reach);
    Ok(TrackResult { world, closed, open, nominal, choose_seconds, replan_trials, replan_reach, wall_seconds })
}

/// Whether a planner's task can steer the tracked one: the same coordinates, joints, inputs
/// and stages.
fn compatible(task: &Task, model: &Task) -> Result<(), TumbleError> {
    let what = if task.figure.nq() != model.figure.nq() || task.figure.joints.len() != model.figure.joints.len() {
        Some("figure")
    } else if task.space != model.space || task.primitive_names() != model.primitive_names() {
        Some("inputs")
    } else if task.stage != model.stage || task.params.dt != model.params.dt {
        Some("stage or time step")
    } else {
        None
    };
    match what {
        Some(w) => Err(TumbleError::input(format!("the planner's task '{}' has another {w} than the tracked task '{}'", model.name, task.name))),
        None => Ok(()),
    }
}
