//! The cross-entropy method over a horizon of stage inputs, as MuJoCo MPC's cross-entropy
//! planner runs it (`mjpc/planners/cross_entropy`; Rubinstein 1999, "The cross-entropy method
//! for combinatorial and continuous optimization"): a Gaussian per stage input over the horizon;
//! each iteration rolls out its mean and `samples - 1` draws, refits the mean and the standard
//! deviation to the elites (the best `elites`, MuJoCo MPC's max(samples / 10, 2)) and keeps
//! `smoothing` of the old distribution; the first stage of the best rollout is committed.
//!
//! MuJoCo MPC's defaults: 10 trajectories, an initial standard deviation of 0.1 and a minimum
//! of 0.01 (fractions of half the control range here), no smoothing. For primitives the
//! distribution per stage is categorical, refitted to the elites' frequencies (every primitive
//! keeps at least `std_min` of the uniform probability). After a commitment the distribution
//! shifts by a stage; the new last stage copies the old last's mean with the initial spread.

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use super::predictive_sampling::{check_fraction, check_shooting};
use super::rollouts::{record, shoot, Horizon, Moves, Objective, Shooter, StageDist, Value};
use super::{own_settings, Control, Input, NodeRng, PlanResult, Planner, Problem, SearchError, Settings};

/// CEM's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CemSettings {
    /// Rollouts per iteration, the mean included (MuJoCo MPC: 10).
    pub samples: usize,
    /// Elites refitted to; `None`: max(samples / 10, 2).
    pub elites: Option<usize>,
    /// Initial standard deviation, a fraction of half each input's range (0.1).
    pub std_initial: f64,
    /// Least standard deviation, the same fraction (0.01).
    pub std_min: f64,
    /// Weight of the old distribution in a refit (0: none).
    pub smoothing: f64,
    pub horizon: usize,
    pub iterations: usize,
    pub objective: Objective,
}

impl Default for CemSettings {
    fn default() -> Self {
        CemSettings {
            samples: 10,
            elites: None,
            std_initial: 0.1,
            std_min: 0.01,
            smoothing: 0.0,
            horizon: 5,
            iterations: 1,
            objective: Objective::End,
        }
    }
}

/// CEM behind the planner seam.
#[derive(Clone, Debug)]
pub struct Cem {
    pub settings: Settings,
    pub own: CemSettings,
}

impl Cem {
    pub const NAME: &'static str = "cem";

    pub fn build(settings: Settings, own: &Json) -> Result<Self, SearchError> {
        let mut own: CemSettings = own_settings(&format!("planner {:?}", Self::NAME), own)?;
        check_shooting(Self::NAME, own.samples, own.horizon, own.iterations)?;
        for (what, x) in [("std_initial", own.std_initial), ("std_min", own.std_min), ("smoothing", own.smoothing)] {
            check_fraction(Self::NAME, what, x)?;
        }
        if own.smoothing >= 1.0 {
            return Err(SearchError::Settings(format!("planner \"cem\": smoothing must be below 1, got {}", own.smoothing)));
        }
        let elites = own.elites.unwrap_or((own.samples / 10).max(2)).clamp(1, own.samples);
        own.elites = Some(elites);
        Ok(Cem { settings, own })
    }
}

/// A distribution per stage of the horizon: what CEM and MPPI move.
pub(crate) struct Sequence {
    pub stages: Vec<StageDist>,
    pub std_initial: f64,
}

impl Sequence {
    pub fn reset(&mut self, moves: &Moves, horizon: usize) {
        self.stages = vec![StageDist::initial(moves, self.std_initial); horizon];
    }

    /// The mean sequence, then `samples - 1` draws.
    pub fn propose(&self, moves: &Moves, samples: usize, rng: &mut NodeRng) -> Vec<Vec<Input>> {
        let mut out = vec![self.stages.iter().map(|d| d.mode(moves)).collect()];
        for _ in 1..samples {
            out.push(self.stages.iter().map(|d| d.draw(moves, rng)).collect());
        }
        out
    }

    pub fn shift(&mut self, moves: &Moves) {
        if self.stages.is_empty() {
            return;
        }
        self.stages.remove(0);
        let mut last = self.stages.last().cloned().unwrap_or_else(|| StageDist::initial(moves, self.std_initial));
        last.std = StageDist::initial(moves, self.std_initial).std;
        self.stages.push(last);
    }
}

/// A shooter that moves a [`Sequence`]: CEM's refit to the elites, MPPI's weighted mean, as
/// `learn`.
pub(crate) struct SequenceShooter<L> {
    pub seq: Sequence,
    pub samples: usize,
    pub learn: L,
}

impl<L: FnMut(&mut Sequence, &Moves, &[Vec<Input>], &[Value])> Shooter for SequenceShooter<L> {
    fn reset(&mut self, moves: &Moves, horizon: usize) {
        self.seq.reset(moves, horizon);
    }

    fn propose(&mut self, moves: &Moves, rng: &mut NodeRng) -> Vec<Vec<Input>> {
        self.seq.propose(moves, self.samples, rng)
    }

    fn learn(&mut self, moves: &Moves, proposals: &[Vec<Input>], values: &[Value]) {
        (self.learn)(&mut self.seq, moves, proposals, values)
    }

    fn shift(&mut self, moves: &Moves) {
        self.seq.shift(moves);
    }
}

/// CEM's update: each stage's distribution refitted to the elites' inputs (the best `elites`
/// rollouts; equal values keep the proposal order).
fn refit_to_elites(own: &CemSettings, seq: &mut Sequence, moves: &Moves, proposals: &[Vec<Input>], values: &[Value]) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[b].cmp(&values[a]));
    let elites = own.elites.unwrap_or(2).min(order.len());
    if elites == 0 {
        return;
    }
    let w = vec![1.0 / elites as f64; elites];
    for (k, dist) in seq.stages.iter_mut().enumerate() {
        let inputs: Vec<&Input> = order[..elites].iter().filter_map(|&e| proposals[e].get(k)).collect();
        if inputs.len() == elites {
            dist.refit(moves, &inputs, &w, own.std_min, own.smoothing);
        }
    }
}

impl<S: Clone + Send + Sync> Planner<S> for Cem {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn settings(&self) -> Json {
        serde_json::to_value(&self.own).unwrap_or_default()
    }

    fn plan(&mut self, problem: &mut dyn Problem<State = S>, control: &mut Control<'_>) -> Result<PlanResult, SearchError> {
        let o = self.own.clone();
        let horizon = Horizon { stages: o.horizon, iterations: o.iterations, objective: o.objective };
        let rec = record(Self::NAME, &o, &self.settings);
        let mut shooter = SequenceShooter {
            seq: Sequence { stages: Vec::new(), std_initial: o.std_initial },
            samples: o.samples,
            learn: |seq: &mut Sequence, moves: &Moves, p: &[Vec<Input>], v: &[Value]| refit_to_elites(&o, seq, moves, p, v),
        };
        shoot(problem, control, self.settings.clone(), horizon, &mut shooter, rec)
    }
}
