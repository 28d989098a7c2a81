//! The paper's best-first search behind the planner seam: its own settings (Figure 7's v_retry
//! and depth_max, the commitment rule, branch and bound) and its registry entry.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::best_first::{BestFirst, Opened};
use super::registry::{SamplerSpec, Setup};
use super::{own_settings, Control, PlanResult, Planner, Problem, Progress, SearchError, Settings};

/// Best-first search's own settings (paper, Figure 7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BestFirstSettings {
    /// Added to a node's score each time it is expanded (paper: -4).
    pub v_retry: f64,
    /// Planning window: commit once the tree is deeper than this below its root (paper: 20).
    pub depth_max: u32,
    /// When a window ends and a stage is committed (see [`Commit`]).
    pub commit: Commit,
    /// Branch and bound with the problem's [`Problem::bound`], when it gives one.
    pub branch_and_bound: bool,
    /// The parallel search: this many of the best nodes chosen at once, their stages simulated
    /// together, their children entered in the order they were chosen (1: the paper's
    /// sequential search). The plan depends on the batch, never on `threads`.
    pub batch: u32,
    /// Threads that simulate a batch's stages (each on its own copy of the problem, when the
    /// problem can be copied: [`Problem::fork`]); the plan is the same for any number.
    pub threads: u32,
}

impl Default for BestFirstSettings {
    /// The paper's v_retry and depth_max, Figure 5's commitment; branch and bound on (it acts
    /// only when the problem gives a bound).
    fn default() -> Self {
        BestFirstSettings {
            v_retry: -4.0,
            depth_max: 20,
            commit: Commit::First,
            branch_and_bound: true,
            batch: 1,
            threads: 1,
        }
    }
}

impl BestFirstSettings {
    pub fn validate(&self) -> Result<(), SearchError> {
        if self.batch == 0 || self.threads == 0 {
            return Err(SearchError::Settings(format!(
                "batch and threads must be at least 1, got {} and {}",
                self.batch, self.threads
            )));
        }
        if !self.v_retry.is_finite() {
            return Err(SearchError::Settings(format!(
                "v_retry must be finite, got {}",
                self.v_retry
            )));
        }
        Ok(())
    }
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

/// The paper's best-first search as a [`Planner`].
#[derive(Clone, Debug, Default)]
pub struct BestFirstPlanner {
    pub settings: Settings,
    pub own: BestFirstSettings,
    pub sampler: SamplerSpec,
}

impl BestFirstPlanner {
    /// The registry name.
    pub const NAME: &'static str = "best_first";

    /// With the control space's default sampler.
    pub fn new(settings: Settings, own: BestFirstSettings) -> Self {
        BestFirstPlanner {
            settings,
            own,
            sampler: SamplerSpec::default(),
        }
    }

    pub fn with_sampler(mut self, sampler: SamplerSpec) -> Self {
        self.sampler = sampler;
        self
    }

    /// The registry's factory: own settings from the table, checked.
    pub fn build(setup: Setup) -> Result<Self, SearchError> {
        let own: BestFirstSettings =
            own_settings(&format!("planner {:?}", Self::NAME), &setup.own)?;
        setup.settings.validate()?;
        own.validate()?;
        Ok(BestFirstPlanner {
            settings: setup.settings,
            own,
            sampler: setup.sampler,
        })
    }
}

impl<S: Send + Sync> Planner<S> for BestFirstPlanner {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn settings(&self) -> Value {
        serde_json::to_value(&self.own).unwrap_or_default()
    }

    fn plan(
        &mut self,
        problem: &mut dyn Problem<State = S>,
        control: &mut Control<'_>,
    ) -> Result<PlanResult, SearchError> {
        let opened = BestFirst::open_with_sampler(
            problem,
            self.settings.clone(),
            self.own.clone(),
            &self.sampler,
        )?;
        Ok(match opened {
            Opened::Search(mut search) => {
                search.run(control);
                search.into_result()
            }
            Opened::Rejected(result) => {
                control.end(&Progress {
                    trials: 0,
                    best_depth: 0,
                    target_depth: self.settings.target_depth,
                    committed: 0,
                    live_nodes: 0,
                    elapsed_seconds: result.stats.wall_seconds,
                });
                result
            }
        })
    }
}
