//! The settings every planner takes (seed, budget, target depth, trace), and the budget check
//! they all share; a planner's own settings live beside it.

use std::time::Instant;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::SearchError;

/// Limits that end a plan early with [`Status::BudgetExhausted`](super::Status).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Budget {
    /// Maximum number of trials (stage simulations).
    pub max_trials: Option<u64>,
    /// Maximum wall time from the planner's creation, s.
    pub max_seconds: Option<f64>,
    /// Maximum nodes alive in the tree at once: bounds the plan's memory when no trial budget
    /// does (each node holds a full simulator state). A planner without a tree counts the
    /// states it holds.
    pub max_live_nodes: Option<u64>,
    /// Maximum simulation steps, summed over every stage the planner simulates: the currency
    /// that compares planners however they spend it. A planner stops before a stage that could
    /// take it past the limit (judged by the longest stage it has simulated so far).
    pub max_steps: Option<u64>,
}

impl Budget {
    /// The limit already reached, for a planner that does not count steps: trials, seconds,
    /// live nodes (a step budget is not checked).
    pub fn spent(&self, trials: u64, started: Instant, live_nodes: u64) -> Option<Limit> {
        let steps = Budget {
            max_steps: None,
            ..self.clone()
        };
        steps.spent_at(trials, 0, 0, started, live_nodes)
    }

    /// The limit already reached, checked in this order: trials, steps, seconds, live nodes.
    /// `steps` is what the plan has simulated, `next_stage` the most one stage has taken: the
    /// step budget is spent when another such stage would exceed it.
    pub fn spent_at(
        &self,
        trials: u64,
        steps: u64,
        next_stage: u64,
        started: Instant,
        live_nodes: u64,
    ) -> Option<Limit> {
        if self.max_trials.is_some_and(|max| trials >= max) {
            Some(Limit::Trials)
        } else if self
            .max_steps
            .is_some_and(|max| steps.saturating_add(next_stage.max(1)) > max)
        {
            Some(Limit::Steps)
        } else if self
            .max_seconds
            .is_some_and(|max| started.elapsed().as_secs_f64() >= max)
        {
            Some(Limit::Seconds)
        } else if self.max_live_nodes.is_some_and(|max| live_nodes >= max) {
            Some(Limit::LiveNodes)
        } else {
            None
        }
    }
}

/// Which budget ended a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    Trials,
    Steps,
    Seconds,
    LiveNodes,
}

/// Settings every planner takes; a planner's own come beside them (for the paper's search,
/// [`BestFirstSettings`](super::BestFirstSettings)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Requested number of stages; the plan is complete when a path reaches this depth.
    pub target_depth: u32,
    /// Seed of every random stream of the plan.
    pub seed: u64,
    pub budget: Budget,
    /// Record every trial (see [`Trace`](super::Trace)), for planners that keep a trace.
    pub trace: bool,
}

impl Default for Settings {
    /// 50 stages (10 s of 0.2-s stages); seed 0; no budget; no trace.
    fn default() -> Self {
        Settings {
            target_depth: 50,
            seed: 0,
            budget: Budget::default(),
            trace: false,
        }
    }
}

impl Settings {
    pub fn validate(&self) -> Result<(), SearchError> {
        if let Some(max) = self.budget.max_seconds {
            if max.is_nan() || max < 0.0 {
                return Err(SearchError::Settings(format!(
                    "budget.max_seconds must be >= 0, got {max}"
                )));
            }
        }
        Ok(())
    }
}

/// Reads a planner's or a sampler's own settings from a table (`null` reads as an empty one):
/// missing keys take their defaults, and an unknown key is an error that names it (the types
/// deny unknown fields).
pub fn own_settings<T: DeserializeOwned>(
    owner: &str,
    table: &serde_json::Value,
) -> Result<T, SearchError> {
    let table = match table {
        serde_json::Value::Null => serde_json::Value::Object(Default::default()),
        other => other.clone(),
    };
    serde_json::from_value(table).map_err(|e| SearchError::Settings(format!("{owner}: {e}")))
}
