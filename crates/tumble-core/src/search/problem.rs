//! What a planner searches: a start state, a one-stage transition, the control space its inputs
//! come from, and optionally a goal and a bound.

use serde::{Deserialize, Serialize};

use super::SearchError;

/// The set inputs are drawn from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSpace {
    /// One target per actuated joint, component i in `[lo[i], hi[i])`.
    Continuous { lo: Vec<f64>, hi: Vec<f64> },
    /// `count` named primitives, drawn by index.
    Discrete { count: usize },
}

impl ControlSpace {
    /// Checks that every continuous component has finite bounds with lo <= hi.
    pub fn validate(&self) -> Result<(), SearchError> {
        if let ControlSpace::Continuous { lo, hi } = self {
            if lo.len() != hi.len() {
                return Err(SearchError::ControlSpace(format!(
                    "lo has {} components but hi has {}",
                    lo.len(),
                    hi.len()
                )));
            }
            for (i, (&lo, &hi)) in lo.iter().zip(hi).enumerate() {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(SearchError::ControlSpace(format!(
                        "component {i}: need finite lo <= hi, got [{lo}, {hi}]"
                    )));
                }
            }
        }
        Ok(())
    }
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

    /// The same, with a survived stage whose score is not finite read as numerical trouble:
    /// every planner applies this rule before it counts or keeps a stage.
    pub fn checked(self) -> Self {
        match self {
            Expansion::Survived { score, steps, .. } if !score.is_finite() => {
                Expansion::Failed { steps }
            }
            other => other,
        }
    }
}

/// What a planner searches: a start state and a one-stage transition. Dyn-compatible: planners
/// take `&mut dyn Problem<State = S>`.
pub trait Problem {
    /// A node's state; it may be read from other threads (the parallel search).
    type State: Send + Sync;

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

    /// A path from the start worth trying first (closed loop's replan: the rest of the last
    /// plan); a planner may follow it before it draws anything. Default: none.
    fn warm_start(&mut self) -> Vec<Input> {
        Vec::new()
    }

    /// Appends `state` as numbers to `out`, for a planner that measures distances between
    /// states (SST; the figure's coordinates and velocities for a task). Default: nothing, and
    /// such a planner measures by depth and score alone.
    fn features(&mut self, _state: &Self::State, _out: &mut Vec<f64>) {}

    /// Several stages at once (the parallel search's batch): each job a parent, an input and
    /// the child's depth, the expansions in the jobs' order, each exactly what
    /// [`expand`](Problem::expand) gives. A problem that can copy itself runs them on up to
    /// `threads` threads; the default runs them one after another.
    fn expand_batch(&mut self, jobs: &[(&Self::State, &Input, u32)], _threads: usize) -> Vec<Expansion<Self::State>> {
        jobs.iter().map(|(s, i, d)| self.expand(s, i, *d)).collect()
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

    fn warm_start(&mut self) -> Vec<Input> {
        (**self).warm_start()
    }

    fn features(&mut self, state: &Self::State, out: &mut Vec<f64>) {
        (**self).features(state, out)
    }

    fn expand_batch(&mut self, jobs: &[(&Self::State, &Input, u32)], threads: usize) -> Vec<Expansion<Self::State>> {
        (**self).expand_batch(jobs, threads)
    }
}
