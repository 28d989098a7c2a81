//! What the planners without a tree share (predictive sampling, CEM, MPPI, SAMCON's elites,
//! SST): the bookkeeping of a plan (statistics, budgets, interrupt and progress), the moves in
//! a control space (a uniform draw, a perturbation, a Gaussian or categorical distribution per
//! stage), the value of a rollout, and the receding-horizon loop the three shooting planners
//! run.
//!
//! Readings shared by every planner here (docs/arena.md):
//! - the objective is the problem's score, f(x) + g(depth), at a rollout's last stage (each
//!   planner may sum it over the horizon instead: `objective = "sum"`);
//! - a prune clause is an infinite cost: a rollout pruned at stage k is worse than every rollout
//!   that survives k stages or more, whatever their scores, and among the pruned ones the one
//!   that got further is the better (so an iteration whose every sample is pruned still ranks
//!   them);
//! - the plan is complete as soon as a rollout reaches the target depth (or a goal): its path
//!   from the start, every stage simulated and unpruned, is the motion;
//! - when every sample of a stage is pruned at once the planner is stuck; it starts again from
//!   the start with fresh random streams while a budget remains (`restarts` in its statistics),
//!   so that success grows with the budget as best-first search's does by backtracking;
//! - randomness: every draw comes from a stream keyed by the plan's seed, the restart and the
//!   commitment (or iteration), never from the order anything else ran in.

use std::cmp::Ordering;
use std::time::Instant;

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::local::standard_normal;
use super::{
    Control, ControlSpace, Expansion, Infeasibility, Input, PlanResult, PlannerRecord, Problem,
    Progress, SearchError, Settings, Stats, Status,
};

/// The statistics and budgets of one plan, for a planner without a tree.
pub(crate) struct Ledger {
    pub settings: Settings,
    pub stats: Stats,
    started: Instant,
    /// The most steps one stage has taken.
    largest_stage: u64,
}

impl Ledger {
    pub fn new(settings: Settings, clauses: usize) -> Self {
        Ledger {
            settings,
            stats: Stats::new(clauses),
            started: Instant::now(),
            largest_stage: 0,
        }
    }

    /// The start state and its score, or the infeasible result when the start is rejected.
    pub fn start<S: Send + Sync>(
        &mut self,
        problem: &mut dyn Problem<State = S>,
    ) -> Result<(S, f64), Infeasibility> {
        let start = problem.start().checked();
        self.stats.steps += start.steps();
        match start {
            Expansion::Survived { state, score, .. } => {
                self.hold(1);
                Ok((state, score))
            }
            Expansion::Pruned { clause, .. } => Err(Infeasibility::StartPruned { clause }),
            Expansion::Failed { .. } => Err(Infeasibility::StartFailed),
        }
    }

    /// Records that the planner holds `live` states now.
    pub fn hold(&mut self, live: u64) {
        self.stats.live_nodes = live;
        self.stats.peak_live_nodes = self.stats.peak_live_nodes.max(live);
    }

    /// Whether the plan must end before the next stage: the interrupt, the progress callback
    /// or a budget; `None` while it may go on.
    pub fn stop(&mut self, control: &mut Control<'_>) -> Option<Status> {
        if control.interrupted() {
            return Some(Status::Interrupted);
        }
        if let Some(limit) = self.settings.budget.spent_at(
            self.stats.trials,
            self.stats.steps,
            self.largest_stage,
            self.started,
            self.stats.live_nodes,
        ) {
            self.stats.limit = Some(limit);
            return Some(Status::BudgetExhausted);
        }
        let progress = self.progress();
        if !control.tick(|| progress) {
            return Some(Status::Interrupted);
        }
        None
    }

    /// One stage from `parent` (at depth `depth - 1`) holding `input`: timed, checked and
    /// counted.
    pub fn expand<S: Send + Sync>(
        &mut self,
        problem: &mut dyn Problem<State = S>,
        parent: &S,
        input: &Input,
        depth: u32,
    ) -> Expansion<S> {
        let clock = Instant::now();
        let expansion = problem.expand(parent, input, depth).checked();
        self.stats.expand_seconds += clock.elapsed().as_secs_f64();
        self.stats.count_trial(depth, &expansion);
        self.largest_stage = self.largest_stage.max(expansion.steps());
        expansion
    }

    pub fn progress(&self) -> Progress {
        Progress::of(&self.stats, self.settings.target_depth, self.started)
    }

    /// Adds one to a counter of the planner's own.
    pub fn count(&mut self, name: &str) {
        let entry = self
            .stats
            .planner_stats
            .entry(name.to_string())
            .or_insert(serde_json::Value::from(0u64));
        *entry = serde_json::Value::from(entry.as_u64().unwrap_or(0) + 1);
    }

    /// The result: `inputs` is the path from the start.
    pub fn finish(
        mut self,
        status: Status,
        infeasible: Option<Infeasibility>,
        inputs: Vec<Input>,
        planner: PlannerRecord,
        control: &mut Control<'_>,
    ) -> PlanResult {
        self.stats.wall_seconds = self.started.elapsed().as_secs_f64();
        control.end(&self.progress());
        PlanResult {
            status,
            infeasible,
            inputs,
            stats: self.stats,
            trace: None,
            planner,
        }
    }

    /// Whether the planner may start again after getting stuck: only within a budget, which
    /// ends it.
    pub fn may_restart(&self) -> bool {
        let b = &self.settings.budget;
        b.max_trials.is_some() || b.max_steps.is_some() || b.max_seconds.is_some()
    }
}

/// How a plan without a tree opens: its ledger and start state with the start's score, or the
/// result already (the start rejected: infeasible; the start the end already: complete).
pub(crate) enum Opening<S> {
    Go(Ledger, S, f64),
    Done(PlanResult),
}

/// Checks the settings, evaluates the start, and ends the plan at once where it must.
pub(crate) fn open<S: Send + Sync>(
    problem: &mut dyn Problem<State = S>,
    settings: Settings,
    record: &PlannerRecord,
    control: &mut Control<'_>,
) -> Result<Opening<S>, SearchError> {
    settings.validate()?;
    let mut ledger = Ledger::new(settings, problem.clause_names().len());
    Ok(match ledger.start(problem) {
        Err(why) => Opening::Done(ledger.finish(Status::Infeasible, Some(why), Vec::new(), record.clone(), control)),
        Ok((start, _)) if ledger.settings.target_depth == 0 || (problem.has_goal() && problem.is_goal(&start, 0)) => {
            Opening::Done(ledger.finish(Status::Complete, None, Vec::new(), record.clone(), control))
        }
        Ok((start, score)) => Opening::Go(ledger, start, score),
    })
}

/// The record of a planner without a sampler.
pub(crate) fn record(name: &str, own: &impl Serialize, settings: &Settings) -> PlannerRecord {
    PlannerRecord {
        name: name.to_string(),
        settings: serde_json::to_value(own).unwrap_or_default(),
        common: settings.clone(),
        sampler: None,
    }
}

/// How a rollout is valued.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The score at the rollout's last surviving stage.
    #[default]
    End,
    /// The scores of its surviving stages summed.
    Sum,
}

/// A rollout's value: the stages it survived first (a prune is an infinite cost), then the
/// objective. Greater is better.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Value {
    pub survived: usize,
    pub score: f64,
}

impl Value {
    pub const WORST: Value = Value {
        survived: 0,
        score: f64::NEG_INFINITY,
    };

    pub fn cmp(&self, other: &Value) -> Ordering {
        self.survived
            .cmp(&other.survived)
            .then(self.score.total_cmp(&other.score))
    }

    pub fn better(&self, other: &Value) -> bool {
        self.cmp(other) == Ordering::Greater
    }
}

/// Moves in a control space: the draws the planners here make.
#[derive(Clone, Debug)]
pub(crate) enum Moves {
    /// One target per input in `[lo, hi]`.
    Continuous { lo: Vec<f64>, hi: Vec<f64> },
    /// `count` primitives.
    Discrete { count: usize },
}

impl Moves {
    pub fn new(space: &ControlSpace) -> Result<Self, SearchError> {
        space.validate()?;
        Ok(match space {
            ControlSpace::Continuous { lo, hi } => Moves::Continuous {
                lo: lo.clone(),
                hi: hi.clone(),
            },
            ControlSpace::Discrete { count } if *count == 0 => {
                return Err(SearchError::ControlSpace("no primitives to draw".into()))
            }
            ControlSpace::Discrete { count } => Moves::Discrete { count: *count },
        })
    }

    /// Uniform over the space (the paper's draw).
    pub fn uniform(&self, rng: &mut impl rand::Rng) -> Input {
        match self {
            Moves::Continuous { lo, hi } => Input::Targets(
                lo.iter()
                    .zip(hi)
                    .map(|(&lo, &hi)| lo + (hi - lo) * rng.random::<f64>())
                    .collect(),
            ),
            Moves::Discrete { count } => Input::Primitive(rng.random_range(0..*count)),
        }
    }

    /// The middle of the space (the first primitive of a discrete one).
    pub fn middle(&self) -> Input {
        match self {
            Moves::Continuous { lo, hi } => {
                Input::Targets(lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect())
            }
            Moves::Discrete { .. } => Input::Primitive(0),
        }
    }

    /// `input` perturbed by `noise`: continuous, every target plus a normal of standard
    /// deviation `noise` times half its range, clipped; discrete, the primitive redrawn
    /// uniformly with probability `noise`.
    pub fn perturb(&self, input: &Input, noise: f64, rng: &mut super::NodeRng) -> Input {
        match (self, input) {
            (Moves::Continuous { lo, hi }, Input::Targets(t)) => Input::Targets(
                t.iter()
                    .zip(lo.iter().zip(hi))
                    .map(|(&x, (&lo, &hi))| {
                        (x + noise * 0.5 * (hi - lo) * standard_normal(rng)).clamp(lo, hi)
                    })
                    .collect(),
            ),
            (Moves::Discrete { count }, Input::Primitive(p)) => {
                if rng.random::<f64>() < noise {
                    Input::Primitive(rng.random_range(0..*count))
                } else {
                    Input::Primitive(*p)
                }
            }
            _ => self.uniform(rng),
        }
    }

    /// Half of each input's range (1 per primitive of a discrete space).
    pub fn half_ranges(&self) -> Vec<f64> {
        match self {
            Moves::Continuous { lo, hi } => lo.iter().zip(hi).map(|(a, b)| 0.5 * (b - a)).collect(),
            Moves::Discrete { count } => vec![1.0; *count],
        }
    }
}

/// A distribution over one stage's input: a Gaussian per target (continuous; `mean` and
/// `std` in the inputs' units) or a categorical one over the primitives (`mean` holds the
/// probabilities, `std` is unused).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StageDist {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

impl StageDist {
    /// Centred in the space, each spread `std` times half the range; uniform over primitives.
    pub fn initial(moves: &Moves, std: f64) -> Self {
        match moves {
            Moves::Continuous { .. } => {
                let Input::Targets(mean) = moves.middle() else {
                    unreachable!("a continuous middle is targets")
                };
                let std = moves.half_ranges().iter().map(|h| std * h).collect();
                StageDist { mean, std }
            }
            Moves::Discrete { count } => StageDist {
                mean: vec![1.0 / *count as f64; *count],
                std: Vec::new(),
            },
        }
    }

    /// A draw: the mean plus Gaussian noise, clipped; a primitive by its probability.
    pub fn draw(&self, moves: &Moves, rng: &mut super::NodeRng) -> Input {
        match moves {
            Moves::Continuous { lo, hi } => Input::Targets(
                self.mean
                    .iter()
                    .zip(&self.std)
                    .zip(lo.iter().zip(hi))
                    .map(|((&m, &s), (&lo, &hi))| (m + s * standard_normal(rng)).clamp(lo, hi))
                    .collect(),
            ),
            Moves::Discrete { .. } => {
                let u: f64 = rng.random();
                let mut acc = 0.0;
                for (k, p) in self.mean.iter().enumerate() {
                    acc += p;
                    if u < acc {
                        return Input::Primitive(k);
                    }
                }
                Input::Primitive(self.mean.len() - 1)
            }
        }
    }

    /// The most likely input: the mean, or the most probable primitive.
    pub fn mode(&self, moves: &Moves) -> Input {
        match moves {
            Moves::Continuous { .. } => Input::Targets(self.mean.clone()),
            Moves::Discrete { .. } => Input::Primitive(
                self.mean
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
                    .map_or(0, |(k, _)| k),
            ),
        }
    }

    /// Refit to `inputs` weighted by `weights` (summing to 1): the weighted mean and standard
    /// deviation (at least `std_min` times half the range), or the weighted frequencies; then
    /// `smoothing` of the old distribution kept.
    pub fn refit(
        &mut self,
        moves: &Moves,
        inputs: &[&Input],
        weights: &[f64],
        std_min: f64,
        smoothing: f64,
    ) {
        let n = self.mean.len();
        let mut mean = vec![0.0; n];
        match moves {
            Moves::Continuous { .. } => {
                for (input, &w) in inputs.iter().zip(weights) {
                    if let Input::Targets(t) = input {
                        for (m, x) in mean.iter_mut().zip(t) {
                            *m += w * x;
                        }
                    }
                }
                let mut var = vec![0.0; n];
                for (input, &w) in inputs.iter().zip(weights) {
                    if let Input::Targets(t) = input {
                        for ((v, x), m) in var.iter_mut().zip(t).zip(&mean) {
                            *v += w * (x - m) * (x - m);
                        }
                    }
                }
                let half = moves.half_ranges();
                for k in 0..n {
                    let std = var[k].sqrt().max(std_min * half[k]);
                    self.mean[k] = smoothing * self.mean[k] + (1.0 - smoothing) * mean[k];
                    self.std[k] = smoothing * self.std[k] + (1.0 - smoothing) * std;
                }
            }
            Moves::Discrete { .. } => {
                for (input, &w) in inputs.iter().zip(weights) {
                    if let Input::Primitive(p) = input {
                        if *p < n {
                            mean[*p] += w;
                        }
                    }
                }
                // a floor keeps every primitive drawable: std_min of the uniform probability
                let floor = std_min / n as f64;
                let total: f64 = mean.iter().map(|p| p.max(floor)).sum();
                for k in 0..n {
                    let p = mean[k].max(floor) / total;
                    self.mean[k] = smoothing * self.mean[k] + (1.0 - smoothing) * p;
                }
            }
        }
    }
}

/// A rollout from a state: the inputs it ran, the states after each surviving stage and its
/// value.
pub(crate) struct Rollout<S> {
    pub inputs: Vec<Input>,
    pub states: Vec<S>,
    pub value: Value,
    /// The rollout reached the target depth or a goal at its last state.
    pub finished: bool,
    /// It reached a goal there.
    pub goal: bool,
}

/// What rolling out gave: a rollout, or the plan's end (a budget, the interrupt).
pub(crate) enum Rolled<S> {
    Done(Rollout<S>),
    Stop(Status),
}

/// Runs `inputs` from `state` at `depth` until a stage is pruned, the inputs end, the target
/// depth or a goal is reached, or the plan must stop.
pub(crate) fn roll_out<S: Clone + Send + Sync>(
    problem: &mut dyn Problem<State = S>,
    ledger: &mut Ledger,
    control: &mut Control<'_>,
    state: &S,
    depth: u32,
    inputs: &[Input],
    objective: Objective,
) -> Rolled<S> {
    let target = ledger.settings.target_depth;
    let goal = problem.has_goal();
    let mut states: Vec<S> = Vec::with_capacity(inputs.len());
    let mut value = Value {
        survived: 0,
        score: f64::NEG_INFINITY,
    };
    let mut sum = 0.0;
    let mut finished = false;
    let mut at_goal = false;
    for (k, input) in inputs.iter().enumerate() {
        if let Some(status) = ledger.stop(control) {
            return Rolled::Stop(status);
        }
        let d = depth + k as u32 + 1;
        let parent = states.last().unwrap_or(state);
        let Expansion::Survived { state: s, score, .. } = ledger.expand(problem, parent, input, d) else {
            break;
        };
        sum += score;
        value = Value {
            survived: k + 1,
            score: match objective {
                Objective::End => score,
                Objective::Sum => sum,
            },
        };
        at_goal = goal && problem.is_goal(&s, d);
        states.push(s);
        if at_goal || d >= target {
            finished = true;
            break;
        }
    }
    Rolled::Done(Rollout {
        inputs: inputs[..states.len()].to_vec(),
        states,
        value,
        finished,
        goal: at_goal,
    })
}

/// How a plan ends when a path reached the target depth or a goal: a problem with a goal is
/// complete only at the goal (the target depth is its cap).
pub(crate) fn finished_status(has_goal: bool, at_goal: bool) -> Status {
    if has_goal && !at_goal {
        Status::BudgetExhausted
    } else {
        Status::Complete
    }
}

/// The part of a shooting planner that differs between predictive sampling, CEM and MPPI:
/// how it proposes a horizon of inputs and learns from the rollouts.
pub(crate) trait Shooter {
    /// Forget everything: a start or a restart, `horizon` stages ahead.
    fn reset(&mut self, moves: &Moves, horizon: usize);

    /// The input sequences of one iteration, each the horizon long, drawn from `rng`.
    fn propose(&mut self, moves: &Moves, rng: &mut super::NodeRng) -> Vec<Vec<Input>>;

    /// The values of the proposals' rollouts, in their order (a rollout stops where it was
    /// pruned).
    fn learn(&mut self, moves: &Moves, proposals: &[Vec<Input>], values: &[Value]);

    /// After a commitment: drop the first stage, add one at the end.
    fn shift(&mut self, moves: &Moves);
}

/// The settings every shooting planner takes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Horizon {
    /// Stages ahead each rollout looks.
    pub stages: usize,
    /// Iterations between two commitments.
    pub iterations: usize,
    pub objective: Objective,
}

/// The receding-horizon loop of a shooting planner: from the committed state, `iterations`
/// rounds of proposals rolled out over the horizon; the first stage of the best rollout of the
/// last round is committed (it was simulated and survived), and the horizon moves on. Stuck
/// (every rollout pruned at its first stage), it starts again from the start.
pub(crate) fn shoot<S: Clone + Send + Sync>(
    problem: &mut dyn Problem<State = S>,
    control: &mut Control<'_>,
    settings: Settings,
    horizon: Horizon,
    shooter: &mut dyn Shooter,
    record: PlannerRecord,
) -> Result<PlanResult, SearchError> {
    let moves = Moves::new(problem.control_space())?;
    let (mut ledger, start) = match open(problem, settings, &record, control)? {
        Opening::Go(ledger, start, _) => (ledger, start),
        Opening::Done(result) => return Ok(result),
    };
    let target = ledger.settings.target_depth;
    let root = super::NodeKey::root(ledger.settings.seed);
    let h = horizon.stages.max(1);
    let mut deepest: (Value, Vec<Input>) = (Value::WORST, Vec::new());
    for restart in 0u32.. {
        let key = root.child(restart);
        shooter.reset(&moves, h);
        let mut state = start.clone();
        let mut committed: Vec<Input> = Vec::new();
        let mut commit = 0u32;
        let stuck_at = loop {
            let depth = committed.len() as u32;
            let ahead = h.min((target - depth) as usize);
            let mut best: Option<Rollout<S>> = None;
            for it in 0..horizon.iterations.max(1) {
                let mut rng = key.child(commit.wrapping_add(1)).child(it as u32).rng();
                let proposals = shooter.propose(&moves, &mut rng);
                let mut values = Vec::with_capacity(proposals.len());
                let mut last_best: Option<Rollout<S>> = None;
                for p in &proposals {
                    let inputs = &p[..ahead.min(p.len())];
                    let rollout = match roll_out(problem, &mut ledger, control, &state, depth, inputs, horizon.objective) {
                        Rolled::Done(r) => r,
                        Rolled::Stop(status) => {
                            return Ok(ledger.finish(status, None, deepest.1, record, control));
                        }
                    };
                    let reached = Value { survived: depth as usize + rollout.value.survived, score: rollout.value.score };
                    if reached.better(&deepest.0) {
                        deepest = (reached, committed.iter().chain(&rollout.inputs).cloned().collect());
                    }
                    if rollout.finished {
                        ledger.stats.committed = committed.len() as u32;
                        let mut path = committed;
                        path.extend(rollout.inputs);
                        ledger.stats.goal_reached = rollout.goal;
                        let status = finished_status(problem.has_goal(), rollout.goal);
                        return Ok(ledger.finish(status, None, path, record, control));
                    }
                    values.push(rollout.value);
                    if last_best.as_ref().is_none_or(|b| rollout.value.better(&b.value)) {
                        last_best = Some(rollout);
                    }
                }
                shooter.learn(&moves, &proposals, &values);
                best = last_best;
            }
            let Some(best) = best.filter(|b| b.value.survived > 0) else {
                break depth;
            };
            let mut states = best.states.into_iter();
            state = states.next().unwrap_or_else(|| unreachable!("a surviving rollout has a state"));
            committed.push(best.inputs[0].clone());
            ledger.stats.committed = ledger.stats.committed.max(committed.len() as u32);
            commit += 1;
            shooter.shift(&moves);
        };
        if !ledger.may_restart() {
            return Ok(ledger.finish(
                Status::Infeasible,
                Some(Infeasibility::Stuck { depth: stuck_at }),
                deepest.1,
                record,
                control,
            ));
        }
        ledger.count("restarts");
    }
    unreachable!("the restarts end on a budget")
}
