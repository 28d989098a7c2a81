//! Planning over simulated stages: the [`Problem`] a planner searches, the planner and sampler
//! seams with their registry, the settings, results and statistics every planner shares, and
//! the best-first decision-tree search of Huang & van de Panne (1996), Figure 5.
//!
//! A [`Problem`] turns a state and an [`Input`] into the next stage's state, score and prune
//! verdict; the search knows nothing about figures or physics. A [`Planner`] searches a
//! `&mut dyn Problem`; [`Registry`] builds one by name from the common [`Settings`] and the
//! planner's own settings table, and code outside the search registers more. A [`Sampler`] is
//! Figure 5's `generate_input`, chosen by name too. [`BestFirst`] is the paper's planner as a
//! stepping object (one trial per [`BestFirst::step`]), [`BestFirstPlanner`] the same behind the
//! seam. "No plan" is a result: every ending carries a [`Status`] and the best partial path.
//!
//! Files: `problem.rs` (the problem and its spaces), `settings.rs` (common settings, budget),
//! `control.rs` (interrupt and progress), `result.rs` (status, statistics, trace),
//! `planner.rs` (the planner trait, choices and records), `registry.rs`, `sampler.rs` (the
//! sampler trait and the per-node streams), `uniform_box.rs` and `primitives.rs` (the paper's
//! draws), `local.rs`, `poses.rs` and `adaptive.rs` (its variants for many servos),
//! `best_first.rs` (Figure 5's loop), `frontier.rs` (heap, shelf and bound), `tree.rs` (the
//! arena and commitment), `best_first_planner.rs` (its own settings and registry entry).
//!
//! The seams:
//! - planners: [`Planner<S>`] is object-safe (`plan(&mut self, &mut dyn Problem<State = S>,
//!   &mut Control)`). A [`Registry<S>`] maps names to factories that build a
//!   `Box<dyn Planner<S>>` from a [`Setup`]: the common [`Settings`] (seed, budget with the
//!   live-node limit, target depth, trace), the planner's own settings table (a JSON value,
//!   read with [`own_settings`] into a type that denies unknown fields, so a misspelt key is
//!   an error naming it) and the chosen sampler. Every result records the planner, its
//!   resolved settings, the common settings and the sampler ([`PlannerRecord`]);
//! - samplers: [`Sampler`] names the state it keeps per node as an associated type
//!   (`NodeMemo`), which the tree stores in the node, type-erased ([`NodeMemo`]), and drops
//!   with it: no side table to keep in step with commitments. A sampler sees a node's earlier
//!   children through [`Sampler::observe`] (every expansion's input and outcome, the pruned
//!   ones included) and says when a node is exhausted. The registry holds samplers by name
//!   too; with none named, a continuous space gets `uniform` and a discrete one `primitives`;
//! - statistics ([`Stats`]): the counters every planner keeps (trials, outcomes, depths,
//!   steps, times, goal, limit), those of planners that hold states (committed, live nodes),
//!   best-first search's own branch-and-bound counters, and `planner_stats` for any other
//!   planner's own. The trace ([`Trace`]) is the tree search's; a planner without a tree
//!   returns none.
//!
//! Readings of the paper taken here (`best_first.rs`, `frontier.rs` and the samplers hold them):
//! - node choice: the highest score; equal scores go to the larger id, i.e. the newer node;
//! - every expansion is charged v_retry, whether or not its child survives;
//! - inputs: a continuous space draws every component uniformly in its range (`uniform`, the
//!   paper's); a discrete space draws primitives without replacement per node (`primitives`):
//!   the simulation is deterministic, so drawing a primitive twice from one node would only
//!   duplicate a child; a node whose primitives are all tried leaves the heap (it stays in the
//!   tree). Three variants of the continuous draw for many servos, chosen by name: `local`
//!   (normal around the node's stage targets), `poses` (a blend of two named key poses) and
//!   `adaptive` (a per-node normal that follows the node's best children, cross-entropy style);
//! - random numbers: each expansion draws from its own stream, seeded from the plan's seed and
//!   the expansion's address in the tree (the expansion numbers from the start; `sampler.rs`
//!   has the derivation), never from a stream the whole search shares. A tree position draws
//!   the same inputs whatever order the search expands it in, so branch and bound or the
//!   commitment rule change which positions are reached, not what is drawn there;
//! - commitment (Figure 5's step 7): when a new node is more than `depth_max` below the root,
//!   the root's child on the path to it is committed and every other subtree discarded;
//! - completion: the plan ends as soon as a stage reaches the target depth (counted from the
//!   start, committed stages included);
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

mod adaptive;
mod best_first;
mod best_first_planner;
#[cfg(test)]
mod bound_tests;
#[cfg(test)]
mod baseline_tests;
mod cem;
mod control;
mod frontier;
mod local;
mod mppi;
mod planner;
mod poses;
mod predictive_sampling;
mod primitives;
mod problem;
mod registry;
mod result;
mod rollouts;
mod samcon;
mod sampler;
mod settings;
mod nearest;
mod sst;
#[cfg(test)]
mod sampler_tests;
#[cfg(test)]
mod stream_tests;
#[cfg(test)]
mod test_util;
#[cfg(test)]
mod tests;
mod tree;
mod uniform_box;

pub use adaptive::{default_min_spread, Adaptive, AdaptiveMemo, DEFAULT_MIN_SPREAD, DEFAULT_PATIENCE};
pub use best_first::{BestFirst, NodeInfo, Opened};
pub use best_first_planner::{BestFirstPlanner, BestFirstSettings, Commit};
pub use cem::{Cem, CemSettings};
pub use mppi::{Mppi, MppiSettings};
pub use predictive_sampling::{PredictiveSampling, PredictiveSamplingSettings};
pub use rollouts::Objective;
pub use samcon::{Samcon, SamconSettings};
pub use sst::{Sst, SstSettings};
pub use control::{Control, ProgressFn};
pub use local::{default_spread, Local, DEFAULT_SPREAD};
pub use planner::{Choice, Planner, PlannerRecord};
pub use primitives::Primitives;
pub use poses::Poses;
pub use problem::{ControlSpace, Expansion, Input, Problem};
pub use registry::{ChosenSampler, PlannerFactory, Registry, SamplerFactory, SamplerSpec, Setup};
pub use result::{
    CommitRecord, Infeasibility, PlanResult, Progress, Stats, Status, Trace, TrialOutcome,
    TrialRecord,
};
pub use sampler::{splitmix64, AnySampler, NodeKey, NodeMemo, NodeRng, NodeView, Sampler};
pub use settings::{own_settings, Budget, Limit, Settings};
pub use uniform_box::UniformBox;

/// Settings, a name or a control space a plan cannot start from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SearchError {
    #[error("invalid control space: {0}")]
    ControlSpace(String),
    #[error("invalid search settings: {0}")]
    Settings(String),
    /// A planner or sampler name the registry does not know.
    #[error("{0}")]
    Unknown(String),
}
