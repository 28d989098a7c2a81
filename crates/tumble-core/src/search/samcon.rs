//! SAMCON-style elite sampling (Liu, Yin, van de Panne and Guo 2010, "Sampling-based contact-rich
//! motion control", SIGGRAPH): a beam over stages. At each stage every one of the `kept`
//! samples is perturbed into `samples / kept` children (its last stage input plus noise),
//! every child simulated one stage, and the `kept` best children by the problem's score kept
//! for the next stage. The plan is complete when a sample reaches the target depth (or a goal).
//!
//! SAMCON perturbs a reference motion's PD targets; tumble's tasks have no reference, so a
//! child perturbs the targets of the stage that made its parent (the first stage, the middle of
//! the box). Defaults here: 200 samples per stage, the best 20 kept (10%), noise 0.1 of half
//! the range. For primitives a child draws its primitive uniformly (a perturbation of a
//! primitive is another primitive), so a beam over primitives is a randomised breadth-first beam. A beam whose every child is pruned is stuck, and starts again from the start.

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use super::predictive_sampling::check_fraction;
use super::rollouts::{finished_status, open, record, Moves, Opening, Value};
use super::registry::SamplerSpec;
use super::{
    own_settings, Choice, Control, Expansion, Infeasibility, Input, NodeKey, NodeMemo, NodeView, PlanResult, Planner, Problem,
    SearchError, Settings, Status, TrialOutcome,
};

/// How SAMCON draws a child's input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamconDraw {
    /// A perturbation of the parent's last input (SAMCON's).
    #[default]
    Perturb,
    /// The task's input space (its sampler: `poses`, `adaptive` ...), each beam sample a node
    /// of that sampler with its own stream: a beam over the space the paper's search draws from.
    Space,
}

/// SAMCON's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamconSettings {
    /// Children simulated per stage, over the whole beam.
    pub samples: usize,
    /// Samples kept from one stage to the next.
    pub kept: usize,
    /// Standard deviation of a perturbation, a fraction of half each input's range.
    pub noise: f64,
    pub draw: SamconDraw,
}

impl Default for SamconSettings {
    fn default() -> Self {
        SamconSettings { samples: 200, kept: 20, noise: 0.1, draw: SamconDraw::Perturb }
    }
}

/// SAMCON behind the planner seam.
#[derive(Clone, Debug)]
pub struct Samcon {
    pub settings: Settings,
    pub own: SamconSettings,
    /// The sampler of `draw = "space"`.
    pub sampler: SamplerSpec,
}

impl Samcon {
    pub const NAME: &'static str = "samcon";

    pub fn build(settings: Settings, own: &Json, sampler: SamplerSpec) -> Result<Self, SearchError> {
        let own: SamconSettings = own_settings(&format!("planner {:?}", Self::NAME), own)?;
        if own.kept == 0 || own.samples < own.kept {
            return Err(SearchError::Settings(format!(
                "planner \"samcon\": need 1 <= kept <= samples, got kept {} and samples {}",
                own.kept, own.samples
            )));
        }
        check_fraction(Self::NAME, "noise", own.noise)?;
        Ok(Samcon { settings, own, sampler })
    }
}

/// A sample of the beam: its state, its path from the start and its score, and as a node of
/// the space's sampler its key and memo.
struct Sample<S> {
    state: S,
    path: Vec<Input>,
    score: f64,
    key: NodeKey,
    memo: NodeMemo,
}

impl<S: Clone + Send + Sync> Planner<S> for Samcon {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn settings(&self) -> Json {
        serde_json::to_value(&self.own).unwrap_or_default()
    }

    fn plan(&mut self, problem: &mut dyn Problem<State = S>, control: &mut Control<'_>) -> Result<PlanResult, SearchError> {
        let mut rec = record(Self::NAME, &self.own, &self.settings);
        let moves = Moves::new(problem.control_space())?;
        let space = match self.own.draw {
            SamconDraw::Perturb => None,
            SamconDraw::Space => {
                let chosen = self.sampler.build(problem.control_space())?;
                rec.sampler = Some(Choice::with_settings(chosen.name.clone(), chosen.sampler.settings()));
                Some(chosen)
            }
        };
        let (mut ledger, start, score) = match open(problem, self.settings.clone(), &rec, control)? {
            Opening::Go(ledger, start, score) => (ledger, start, score),
            Opening::Done(result) => return Ok(result),
        };
        let target = ledger.settings.target_depth;
        let has_goal = problem.has_goal();
        let (kept, per) = (self.own.kept, self.own.samples.div_ceil(self.own.kept));
        let root = NodeKey::root(ledger.settings.seed);
        let mut deepest: (Value, Vec<Input>) = (Value::WORST, Vec::new());
        for restart in 0u32.. {
            let key = root.child(restart);
            let mut beam = vec![Sample { state: start.clone(), path: Vec::new(), score, key: key.child(0), memo: NodeMemo::default() }];
            let mut depth = 0u32;
            let stuck_at = loop {
                let d = depth + 1;
                let mut children: Vec<Sample<S>> = Vec::with_capacity(beam.len() * per);
                for parent in beam.iter_mut() {
                    for j in 0..per {
                        if let Some(status) = ledger.stop(control) {
                            return Ok(ledger.finish(status, None, deepest.1, rec, control));
                        }
                        let child_key = parent.key.child(j as u32);
                        let mut rng = child_key.rng();
                        let view = NodeView { key: parent.key, depth, expansions: j as u32, value: parent.score, input: parent.path.last() };
                        let drawn = match (&space, &moves) {
                            (Some(s), _) => s.sampler.draw(&mut parent.memo, &view, &mut rng),
                            (None, Moves::Discrete { .. }) => Some(moves.uniform(&mut rng)),
                            (None, Moves::Continuous { .. }) => Some(match parent.path.last() {
                                Some(last) => moves.perturb(last, self.own.noise, &mut rng),
                                None => moves.perturb(&moves.middle(), self.own.noise, &mut rng),
                            }),
                        };
                        // a sampler with nothing left to draw (primitives all tried) ends this
                        // sample's children
                        let Some(input) = drawn else { break };
                        let expansion = ledger.expand(problem, &parent.state, &input, d);
                        if let Some(s) = &space {
                            let outcome = match &expansion {
                                Expansion::Survived { score, .. } => TrialOutcome::Survived { child: 0, score: *score },
                                Expansion::Pruned { clause, .. } => TrialOutcome::Pruned { clause: *clause },
                                Expansion::Failed { .. } => TrialOutcome::Failed,
                            };
                            s.sampler.observe(&mut parent.memo, &view, &input, &outcome);
                        }
                        if let Expansion::Survived { state, score, .. } = expansion {
                            let mut path = parent.path.clone();
                            path.push(input);
                            let at_goal = has_goal && problem.is_goal(&state, d);
                            let v = Value { survived: d as usize, score };
                            if v.better(&deepest.0) {
                                deepest = (v, path.clone());
                            }
                            if at_goal || d >= target {
                                ledger.stats.goal_reached = at_goal;
                                ledger.stats.committed = d;
                                return Ok(ledger.finish(finished_status(has_goal, at_goal), None, path, rec, control));
                            }
                            children.push(Sample { state, path, score, key: child_key, memo: NodeMemo::default() });
                            ledger.hold((kept + children.len()) as u64);
                        }
                    }
                }
                if children.is_empty() {
                    break depth;
                }
                // the best `kept` by score; equal scores keep the order they were made in
                children.sort_by(|a, b| b.score.total_cmp(&a.score));
                children.truncate(kept);
                beam = children;
                ledger.hold(beam.len() as u64);
                depth = d;
            };
            if !ledger.may_restart() {
                return Ok(ledger.finish(Status::Infeasible, Some(Infeasibility::Stuck { depth: stuck_at }), deepest.1, rec, control));
            }
            ledger.count("restarts");
        }
        unreachable!("the restarts end on a budget")
    }
}
