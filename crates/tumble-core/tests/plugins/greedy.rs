//! A toy planner: greedy stage by stage, restarting from the start when it is stuck. It shows
//! the planner seam for a planner without a tree: its own settings, the chosen sampler, the
//! shared budget, statistics and control, its own counter, and no trace.
//!
//! ```text
//! attempt r plays from the start with the key key(start) . r
//! each stage: draw `width` inputs from the current node (expansion k from key . k's stream),
//!             simulate each, move to the best surviving child (by score);
//!             if none survives, attempt r + 1 begins
//! the plan is complete when an attempt reaches the target depth (or a goal)
//! ```

use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use tumble_core::search::{
    own_settings, Choice, ChosenSampler, Control, Expansion, Infeasibility, Input, NodeKey,
    NodeMemo, NodeView, PlanResult, Planner, PlannerRecord, Problem, Progress, Registry,
    SamplerSpec, SearchError, Settings, Stats, Status, TrialOutcome,
};

pub const NAME: &str = "greedy";

/// The planner's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GreedySettings {
    /// Inputs tried at each stage.
    pub width: u32,
    /// Attempts before the plan is infeasible.
    pub attempts: u32,
}

impl Default for GreedySettings {
    fn default() -> Self {
        GreedySettings {
            width: 4,
            attempts: 100,
        }
    }
}

pub struct Greedy {
    settings: Settings,
    own: GreedySettings,
    sampler: SamplerSpec,
}

/// The registry entry.
pub fn register<S: Send + Sync + 'static>(registry: &mut Registry<S>) {
    registry.register(NAME, |setup| {
        let own: GreedySettings = own_settings(&format!("planner {NAME:?}"), &setup.own)?;
        setup.settings.validate()?;
        if own.width == 0 {
            return Err(SearchError::Settings(format!(
                "{NAME}: width must be at least 1"
            )));
        }
        Ok(Box::new(Greedy {
            settings: setup.settings,
            own,
            sampler: setup.sampler,
        }) as Box<dyn Planner<S>>)
    });
}

/// A plan's running totals.
struct Run {
    stats: Stats,
    started: Instant,
    /// The longest path an attempt has reached.
    path: Vec<Input>,
}

impl Run {
    fn keep(&mut self, inputs: Vec<Input>) {
        if inputs.len() >= self.path.len() {
            self.path = inputs;
        }
    }

    fn progress(&self, target_depth: u32) -> Progress {
        Progress {
            trials: self.stats.trials,
            best_depth: self.stats.max_depth,
            target_depth,
            committed: 0,
            live_nodes: 0,
            elapsed_seconds: self.started.elapsed().as_secs_f64(),
        }
    }
}

impl<S: Send + Sync> Planner<S> for Greedy {
    fn name(&self) -> &str {
        NAME
    }

    fn settings(&self) -> Value {
        serde_json::to_value(&self.own).unwrap()
    }

    fn plan(
        &mut self,
        problem: &mut dyn Problem<State = S>,
        control: &mut Control<'_>,
    ) -> Result<PlanResult, SearchError> {
        let sampler = self.sampler.build(problem.control_space())?;
        let mut run = Run {
            stats: Stats::new(problem.clause_names().len()),
            started: Instant::now(),
            path: Vec::new(),
        };
        let root = NodeKey::root(self.settings.seed);
        let mut ending = (Status::Infeasible, Some(Infeasibility::Exhausted));
        let mut attempts = 0;
        while attempts < self.own.attempts {
            attempts += 1;
            if let Some(end) = self.attempt(
                problem,
                control,
                &sampler,
                root.child(attempts - 1),
                &mut run,
            ) {
                ending = end;
                break;
            }
        }
        run.stats
            .planner_stats
            .insert("attempts".into(), json!(attempts));
        run.stats.wall_seconds = run.started.elapsed().as_secs_f64();
        control.end(&run.progress(self.settings.target_depth));
        Ok(PlanResult {
            status: ending.0,
            infeasible: ending.1,
            inputs: run.path,
            stats: run.stats,
            trace: None,
            planner: PlannerRecord {
                name: NAME.into(),
                settings: serde_json::to_value(&self.own).unwrap(),
                common: self.settings.clone(),
                sampler: Some(Choice::with_settings(
                    sampler.name.clone(),
                    sampler.sampler.settings(),
                )),
            },
        })
    }
}

impl Greedy {
    /// One attempt from the start; the plan's ending, or `None` when the attempt is stuck.
    fn attempt<S: Send + Sync>(
        &self,
        problem: &mut dyn Problem<State = S>,
        control: &mut Control<'_>,
        sampler: &ChosenSampler,
        mut key: NodeKey,
        run: &mut Run,
    ) -> Option<(Status, Option<Infeasibility>)> {
        let start = problem.start().checked();
        run.stats.steps += start.steps();
        let (mut state, mut score) = match start {
            Expansion::Survived { state, score, .. } => (state, score),
            Expansion::Pruned { clause, .. } => {
                return Some((
                    Status::Infeasible,
                    Some(Infeasibility::StartPruned { clause }),
                ))
            }
            Expansion::Failed { .. } => {
                return Some((Status::Infeasible, Some(Infeasibility::StartFailed)))
            }
        };
        let target = self.settings.target_depth;
        let mut inputs: Vec<Input> = Vec::new();
        loop {
            let depth = inputs.len() as u32;
            let goal = problem.is_goal(&state, depth);
            if goal || depth >= target {
                run.stats.goal_reached = goal;
                run.path = inputs;
                let capped = problem.has_goal() && !goal;
                return Some((
                    if capped {
                        Status::BudgetExhausted
                    } else {
                        Status::Complete
                    },
                    None,
                ));
            }
            let mut memo = NodeMemo::default();
            let mut best: Option<(S, f64, Input, u32)> = None;
            for k in 0..self.own.width {
                if let Some(limit) = self.settings.budget.spent(run.stats.trials, run.started, 0) {
                    run.stats.limit = Some(limit);
                    run.keep(inputs);
                    return Some((Status::BudgetExhausted, None));
                }
                if control.interrupted() {
                    run.keep(inputs);
                    return Some((Status::Interrupted, None));
                }
                let view = NodeView {
                    key,
                    depth,
                    expansions: k,
                    value: score,
                    input: inputs.last(),
                };
                let Some(input) = sampler
                    .sampler
                    .draw(&mut memo, &view, &mut key.child(k).rng())
                else {
                    break;
                };
                let expansion = problem.expand(&state, &input, depth + 1).checked();
                run.stats.count_trial(depth + 1, &expansion);
                let outcome = match &expansion {
                    Expansion::Survived { score, .. } => TrialOutcome::Survived {
                        child: 0,
                        score: *score,
                    },
                    Expansion::Pruned { clause, .. } => TrialOutcome::Pruned { clause: *clause },
                    Expansion::Failed { .. } => TrialOutcome::Failed,
                };
                sampler.sampler.observe(&mut memo, &view, &input, &outcome);
                if let Expansion::Survived {
                    state: s, score: v, ..
                } = expansion
                {
                    if best.as_ref().is_none_or(|b| v > b.1) {
                        best = Some((s, v, input, k));
                    }
                }
                if !control.tick(|| run.progress(target)) {
                    run.keep(inputs);
                    return Some((Status::Interrupted, None));
                }
            }
            let Some((next, value, input, k)) = best else {
                run.keep(inputs);
                return None;
            };
            (state, score, key) = (next, value, key.child(k));
            inputs.push(input);
        }
    }
}
