//! Planning over simulated stages: the `Problem` a planner searches, settings, results and the
//! best-first decision-tree search of Huang & van de Panne (1996), Figure 5.
//!
//! A [`Problem`] turns a state and an [`Input`] into the next stage's state, score and prune
//! verdict; the search knows nothing about figures or physics. [`BestFirst`] is the paper's
//! planner as a stepping object (one trial per [`BestFirst::step`]); [`Planner`] is the seam other
//! planners plug into. "No plan" is a result: every ending carries a [`Status`] and the best
//! partial path.
//!
//! Readings of the paper taken here (see `best_first.rs` for where each lives):
//! - node choice: the highest score; equal scores go to the larger id, i.e. the newer node;
//! - discrete control spaces draw without replacement per node: the simulation is
//!   deterministic, so drawing a primitive twice from one node would only duplicate a child; a
//!   node whose primitives are all tried leaves the heap (it stays in the tree);
//! - a survived stage whose score is not finite counts as a numerical failure;
//! - the best partial path ends at the deepest live node (ties: higher score, then newer id).
//!
//! Three additions the paper suggests or implies, all off unless the problem or the settings
//! ask for them (docs/luxo.md has the rules in full):
//! - a goal: a problem may report a surviving node as a goal reached ([`Problem::is_goal`]);
//!   the plan then ends `Complete` with the path to that node. For a problem with a goal the
//!   target depth is a cap: reaching it without the goal ends the plan `BudgetExhausted`;
//! - the whole-window search ([`Commit::Best`]): every node above the window's last depth H
//!   (`depth_max + 1` below the root) is expanded until done, and the root's child on the path
//!   to the best node at H is committed (the reading of Luxo's "plan ahead a maximum of 4
//!   jumps"; [`Commit::First`], Figure 5's rule, is the default);
//! - branch and bound (Section 5: "branches which could not possibly obtain the current maximum
//!   distance, even with future maximum-size jumps, can then be pruned"): a problem may give an
//!   upper bound on the score a node's descendants can reach a number of stages further down
//!   ([`Problem::bound`]). A node at depth d whose bound for `H - d` stages is below the
//!   reference V is set aside (taken out of the heap, kept in the tree) when it is created and
//!   whenever its turn to be expanded comes. In the whole-window search V is the best score of a
//!   node at H so far (ties go to the smaller sequence of primitives), and a set-aside node
//!   could not have changed the committed stage; but the bound is on the score, not the goal:
//!   a goal below a set-aside node is not looked for, so with a goal the plan may end at
//!   another stage (a node that is itself a goal still ends it). Under
//!   Figure 5's rule V is the best score (without the retry term) of a live node that is not
//!   dead, and set-aside nodes return to the heap when the branch holding V dies, when the
//!   window moves on, or when nothing else is left; so there it changes the order of the search,
//!   never which nodes of the window it can reach, and never makes a plan infeasible.

mod best_first;
#[cfg(test)]
mod bound_tests;
#[cfg(test)]
mod tests;
mod tree;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use serde::{Deserialize, Serialize};

pub use best_first::{BestFirst, NodeInfo};

/// The set inputs are drawn from, uniformly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSpace {
    /// One target per actuated joint, component i uniform in `[lo[i], hi[i])`.
    Continuous { lo: Vec<f64>, hi: Vec<f64> },
    /// `count` named primitives, drawn by index.
    Discrete { count: usize },
}

/// One stage's control decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// Servo targets held for the stage (continuous control space), rad.
    Targets(Vec<f64>),
    /// Index of a motion primitive (discrete control space).
    Primitive(usize),
}

/// What simulating one stage gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Expansion<S> {
    /// Every step of the stage passed the prune clauses; `score` is f(x) + g(depth), the
    /// evaluation without the retry term.
    Survived { state: S, score: f64, steps: u64 },
    /// Prune clause `clause` held at some step of the stage.
    Pruned { clause: usize, steps: u64 },
    /// The simulation hit numerical trouble (NaN, runaway energy); the stage is rejected.
    Failed { steps: u64 },
}

impl<S> Expansion<S> {
    /// Simulation steps spent on this expansion.
    pub fn steps(&self) -> u64 {
        match self {
            Expansion::Survived { steps, .. }
            | Expansion::Pruned { steps, .. }
            | Expansion::Failed { steps } => *steps,
        }
    }
}

/// What a planner searches: a start state and a one-stage transition.
pub trait Problem {
    type State;

    /// The inputs a stage may take; read once when a plan starts.
    fn control_space(&self) -> &ControlSpace;

    /// Names of the prune clauses, indexed as in [`Expansion::Pruned`]; sizes the stats.
    fn clause_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// The start state (depth 0) and its score f(x) + g(0); `Pruned` or `Failed` if the start
    /// itself is rejected, which makes the plan infeasible.
    fn start(&mut self) -> Expansion<Self::State>;

    /// Simulates one stage from `parent` holding `input`; `depth` is the child's absolute depth
    /// (stages from the start).
    fn expand(&mut self, parent: &Self::State, input: &Input, depth: u32)
        -> Expansion<Self::State>;

    /// Whether the problem has a goal. With one, the target depth is a cap: a path that
    /// reaches it without reaching the goal ends the plan `BudgetExhausted`. Default: no goal.
    fn has_goal(&self) -> bool {
        false
    }

    /// Whether a surviving state (the start, or a child that entered the tree) is a goal: the
    /// plan then ends `Complete` with the path to it. Default: never.
    fn is_goal(&mut self, _state: &Self::State, _depth: u32) -> bool {
        false
    }

    /// An upper bound on the score (f(x) + g(depth), no retry term) that any node `remaining`
    /// stages below `state` (at `depth`) can have, for branch and bound; `None` when there is
    /// none. It must be conservative for branch and bound to cut only hopeless branches.
    /// Default: none, and the search never sets a node aside.
    fn bound(&mut self, _state: &Self::State, _depth: u32, _remaining: u32) -> Option<f64> {
        None
    }
}

impl<P: Problem + ?Sized> Problem for &mut P {
    type State = P::State;

    fn control_space(&self) -> &ControlSpace {
        (**self).control_space()
    }

    fn clause_names(&self) -> Vec<String> {
        (**self).clause_names()
    }

    fn start(&mut self) -> Expansion<Self::State> {
        (**self).start()
    }

    fn expand(
        &mut self,
        parent: &Self::State,
        input: &Input,
        depth: u32,
    ) -> Expansion<Self::State> {
        (**self).expand(parent, input, depth)
    }

    fn has_goal(&self) -> bool {
        (**self).has_goal()
    }

    fn is_goal(&mut self, state: &Self::State, depth: u32) -> bool {
        (**self).is_goal(state, depth)
    }

    fn bound(&mut self, state: &Self::State, depth: u32, remaining: u32) -> Option<f64> {
        (**self).bound(state, depth, remaining)
    }
}

/// Limits that end a plan early with [`Status::BudgetExhausted`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Budget {
    /// Maximum number of trials (stage simulations).
    pub max_trials: Option<u64>,
    /// Maximum wall time from the planner's creation, s.
    pub max_seconds: Option<f64>,
    /// Maximum nodes alive in the tree at once: bounds the plan's memory when no trial budget
    /// does (each node holds a full simulator state).
    pub max_live_nodes: Option<u64>,
}

/// Which budget ended a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    Trials,
    Seconds,
    LiveNodes,
}

/// Settings of the best-first search (paper, Figure 7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Added to a node's score each time it is expanded (paper: -4).
    pub v_retry: f64,
    /// Planning window: commit once the tree is deeper than this below its root (paper: 20).
    pub depth_max: u32,
    /// Requested number of stages; the plan is complete when a path reaches this depth.
    pub target_depth: u32,
    /// Seed of the input generator.
    pub seed: u64,
    pub budget: Budget,
    /// Record every trial (see [`Trace`]).
    pub trace: bool,
    /// Branch and bound with the problem's [`Problem::bound`], when it gives one.
    pub branch_and_bound: bool,
    /// When a window ends and a stage is committed (see [`Commit`]).
    pub commit: Commit,
}

/// When the search commits a stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Commit {
    /// The paper's Figure 5: as soon as one node is more than `depth_max` stages below the
    /// root, commit the root's child on the path to it.
    #[default]
    First,
    /// Search the whole window first: expand every node above the window's last depth (the
    /// horizon, `depth_max + 1` stages below the root) until each has tried every primitive or
    /// branch and bound has ruled it out, then commit the root's child on the path to the
    /// highest-scoring node at the horizon. Needs a discrete control space (a continuous node
    /// is never done). The reading for Luxo's four-jump look-ahead: docs/decisions.md.
    Best,
}

impl Commit {
    pub fn as_str(self) -> &'static str {
        match self {
            Commit::First => "first",
            Commit::Best => "best",
        }
    }
}

impl Default for Settings {
    /// The paper's v_retry and depth_max; 50 stages (10 s of 0.2-s stages); seed 0; no budget;
    /// branch and bound on (it acts only when the problem gives a bound).
    fn default() -> Self {
        Settings {
            v_retry: -4.0,
            depth_max: 20,
            target_depth: 50,
            seed: 0,
            budget: Budget::default(),
            trace: false,
            branch_and_bound: true,
            commit: Commit::First,
        }
    }
}

/// How a plan ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A path from the start reached the target depth, or a goal.
    Complete,
    /// The trial or wall-time budget ran out, or (for a problem with a goal) a path reached the
    /// target depth without reaching the goal.
    BudgetExhausted,
    /// The interrupt flag, the progress callback or the caller stopped it.
    Interrupted,
    /// No path can be extended: see [`Infeasibility`].
    Infeasible,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Complete => "complete",
            Status::BudgetExhausted => "budget_exhausted",
            Status::Interrupted => "interrupted",
            Status::Infeasible => "infeasible",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a plan is infeasible.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum Infeasibility {
    /// The start state violates prune clause `clause`.
    StartPruned { clause: usize },
    /// The start state is numerically invalid.
    StartFailed,
    /// Every node's primitives were tried (discrete control space): the heap is empty and no
    /// node is set aside.
    Exhausted,
}

/// Counters of one plan.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Stage simulations (expansions).
    pub trials: u64,
    /// Trials whose child entered the tree.
    pub survived: u64,
    /// Trials pruned, by clause index.
    pub pruned_by_clause: Vec<u64>,
    /// Trials rejected for numerical trouble.
    pub failed: u64,
    /// Absolute depth of every trial's child, in trial order (the paper's Figure 11). Kept in
    /// memory (4 bytes a trial); motion files save it only for a traced plan.
    pub trial_depths: Vec<u32>,
    /// Trials by the absolute depth of their child: entry d counts the trials at depth d.
    #[serde(default)]
    pub depth_histogram: Vec<u64>,
    /// Deepest absolute depth a surviving node reached.
    pub max_depth: u32,
    /// Stages committed.
    pub committed: u32,
    /// Most nodes alive in the tree at once.
    pub peak_live_nodes: u64,
    /// Nodes alive in the tree at the end.
    pub live_nodes: u64,
    /// Simulation steps, summed over the start and every expansion.
    pub steps: u64,
    /// Wall time of the plan, s.
    pub wall_seconds: f64,
    /// Wall time spent inside `Problem::expand`, s.
    pub expand_seconds: f64,
    /// Branch and bound: times a node was set aside (when created or when its turn came; in the
    /// whole-window search a node can be set aside again in a later window).
    #[serde(default)]
    pub bound_cuts: u64,
    /// Branch and bound: times a set-aside node returned to the heap.
    #[serde(default)]
    pub bound_revived: u64,
    /// Branch and bound: surviving stages whose score beat their parent's bound for one stage
    /// (beyond round-off). Non-zero means the bound is not conservative, and branch and bound
    /// may have cut the best path; zero does not prove it is (cut branches are not simulated).
    #[serde(default)]
    pub bound_exceeded: u64,
    /// The plan ended at a node the problem reported as a goal.
    #[serde(default)]
    pub goal_reached: bool,
    /// The budget that ended the plan, if one did.
    #[serde(default)]
    pub limit: Option<Limit>,
}

impl Stats {
    /// Trials pruned by any clause.
    pub fn pruned(&self) -> u64 {
        self.pruned_by_clause.iter().sum()
    }
}

/// What one trial produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum TrialOutcome {
    Survived { child: u64, score: f64 },
    Pruned { clause: usize },
    Failed,
}

/// One trial: enough to re-simulate the branch (a node's state is the replay of its path).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Trial index, from 0.
    pub trial: u64,
    /// Id of the expanded node.
    pub parent: u64,
    /// Absolute depth of the expanded node.
    pub parent_depth: u32,
    pub input: Input,
    pub outcome: TrialOutcome,
}

/// A commitment: after trial `trial`, node `root` (at absolute depth `root_depth`) is the root.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommitRecord {
    pub trial: u64,
    pub root: u64,
    pub root_depth: u32,
}

/// Every trial and commitment of a plan; the start node has id 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Score of the start node; `None` when the start was rejected.
    pub start_score: Option<f64>,
    pub trials: Vec<TrialRecord>,
    pub commits: Vec<CommitRecord>,
}

/// The outcome of a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    pub status: Status,
    /// Set when `status` is `Infeasible`.
    pub infeasible: Option<Infeasibility>,
    /// The path from the start: committed inputs, then the tree path to the complete node (or,
    /// when incomplete, to the deepest live node). Every stage of it simulated and unpruned.
    pub inputs: Vec<Input>,
    pub stats: Stats,
    /// Present when `Settings::trace` is set.
    pub trace: Option<Trace>,
}

/// A snapshot handed to the progress callback.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub trials: u64,
    /// Deepest absolute depth reached so far.
    pub best_depth: u32,
    pub target_depth: u32,
    pub committed: u32,
    pub live_nodes: u64,
    pub elapsed_seconds: f64,
}

/// Progress callback: return `false` to interrupt the plan.
pub type ProgressFn<'a> = dyn FnMut(&Progress) -> bool + 'a;

/// External control of a running plan: an interrupt flag and a progress callback.
pub struct Control<'a> {
    /// Checked before every trial; when set, the plan ends `Interrupted`.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Called about every `progress_interval` of wall time and once at the end.
    pub progress: Option<&'a mut ProgressFn<'a>>,
    pub progress_interval: Duration,
}

impl Default for Control<'_> {
    fn default() -> Self {
        Control {
            interrupt: None,
            progress: None,
            progress_interval: Duration::from_millis(100),
        }
    }
}

impl<'a> Control<'a> {
    /// No interrupt flag, no callback.
    pub fn new() -> Self {
        Self::default()
    }

    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    pub fn with_progress(mut self, callback: &'a mut ProgressFn<'a>) -> Self {
        self.progress = Some(callback);
        self
    }

    pub fn with_progress_interval(mut self, interval: Duration) -> Self {
        self.progress_interval = interval;
        self
    }

    pub(crate) fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// Settings or control space a plan cannot start from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SearchError {
    #[error("invalid control space: {0}")]
    ControlSpace(String),
    #[error("invalid search settings: {0}")]
    Settings(String),
}

/// A planner: searches a problem until complete, infeasible, out of budget or interrupted.
pub trait Planner {
    fn name(&self) -> &str;

    fn plan<P: Problem>(
        &mut self,
        problem: P,
        control: &mut Control<'_>,
    ) -> Result<PlanResult, SearchError>;
}

/// The paper's best-first search behind the [`Planner`] seam.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BestFirstPlanner {
    pub settings: Settings,
}

impl BestFirstPlanner {
    pub fn new(settings: Settings) -> Self {
        BestFirstPlanner { settings }
    }
}

impl Planner for BestFirstPlanner {
    fn name(&self) -> &str {
        "best_first"
    }

    fn plan<P: Problem>(
        &mut self,
        problem: P,
        control: &mut Control<'_>,
    ) -> Result<PlanResult, SearchError> {
        let mut search = BestFirst::new(problem, self.settings.clone())?;
        search.run(control);
        Ok(search.into_result())
    }
}
