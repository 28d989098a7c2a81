//! What a plan gives back, whatever the planner: the status, the path, the statistics, the
//! record of the planner and its settings, and (for the tree search) the trace.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Expansion, Input, Limit, PlannerRecord};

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
    /// Every node's inputs were tried (a discrete control space): the heap is empty and no
    /// node is set aside.
    Exhausted,
    /// A planner without a tree (a sampling planner, a beam) found every sample pruned at
    /// depth `depth` and had no budget to start again with: it may restart only within a
    /// trial, step or time budget.
    Stuck { depth: u32 },
}

/// Counters of one plan. The first group is common to every planner; the tree group is kept by
/// planners that hold a tree or a population of states (others leave it zero); the bound group
/// is best-first search's own; `planner_stats` holds any other planner's own counters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    // Common to every planner.
    /// Stage simulations (expansions).
    pub trials: u64,
    /// Trials whose stage survived (a child entered the tree).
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
    /// Deepest absolute depth a surviving stage reached.
    pub max_depth: u32,
    /// Simulation steps, summed over the start and every expansion.
    pub steps: u64,
    /// Wall time of the plan, s.
    pub wall_seconds: f64,
    /// Wall time spent inside `Problem::expand`, s.
    pub expand_seconds: f64,
    /// The plan ended at a node the problem reported as a goal.
    #[serde(default)]
    pub goal_reached: bool,
    /// The budget that ended the plan, if one did.
    #[serde(default)]
    pub limit: Option<Limit>,

    // Planners that hold states (best-first search: its tree).
    /// Stages committed.
    pub committed: u32,
    /// Most nodes (states) alive at once.
    pub peak_live_nodes: u64,
    /// Nodes (states) alive at the end.
    pub live_nodes: u64,

    // Best-first search's own: branch and bound.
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

    /// Any other planner's own counters, by name (best-first search adds none).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub planner_stats: BTreeMap<String, serde_json::Value>,
}

impl Stats {
    /// Empty counters for a problem with `clauses` prune clauses.
    pub fn new(clauses: usize) -> Self {
        Stats {
            pruned_by_clause: vec![0; clauses],
            ..Stats::default()
        }
    }

    /// Trials pruned by any clause.
    pub fn pruned(&self) -> u64 {
        self.pruned_by_clause.iter().sum()
    }

    /// Counts one trial whose stage ends at absolute `depth` (an expansion already
    /// [`checked`](Expansion::checked)): the trial, its depth, its steps and its outcome.
    pub fn count_trial<S>(&mut self, depth: u32, expansion: &Expansion<S>) {
        self.trials += 1;
        self.trial_depths.push(depth);
        let d = depth as usize;
        if self.depth_histogram.len() <= d {
            self.depth_histogram.resize(d + 1, 0);
        }
        self.depth_histogram[d] += 1;
        self.steps += expansion.steps();
        match *expansion {
            Expansion::Survived { .. } => {
                self.survived += 1;
                self.max_depth = self.max_depth.max(depth);
            }
            Expansion::Pruned { clause, .. } => {
                if self.pruned_by_clause.len() <= clause {
                    self.pruned_by_clause.resize(clause + 1, 0);
                }
                self.pruned_by_clause[clause] += 1;
            }
            Expansion::Failed { .. } => self.failed += 1,
        }
    }
}

/// What one trial produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum TrialOutcome {
    /// The child entered the tree with id `child` and `score`, f(x) + g(depth).
    Survived {
        child: u64,
        score: f64,
    },
    Pruned {
        clause: usize,
    },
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

/// Every trial and commitment of a tree search; the start node has id 0.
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
    /// Present when `Settings::trace` is set and the planner keeps a trace (best-first search
    /// does; a planner without a tree may not).
    pub trace: Option<Trace>,
    /// The planner, its settings and its sampler: enough to make the plan again.
    #[serde(default)]
    pub planner: PlannerRecord,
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

impl Progress {
    /// The snapshot of a plan whose counters are `stats`, started at `started`.
    pub fn of(stats: &Stats, target_depth: u32, started: std::time::Instant) -> Self {
        Progress {
            trials: stats.trials,
            best_depth: stats.max_depth,
            target_depth,
            committed: stats.committed,
            live_nodes: stats.live_nodes,
            elapsed_seconds: started.elapsed().as_secs_f64(),
        }
    }
}
