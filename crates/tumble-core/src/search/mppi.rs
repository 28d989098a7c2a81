//! Model predictive path integral control (Williams et al. 2017, "Information theoretic MPC for
//! model-based reinforcement learning"; MuJoCo MPC's `mppi` planner): the rollouts of CEM's
//! Gaussian per stage, but every rollout weighted by exp(-cost / lambda) and the mean moved to
//! the weighted average, the spread fixed.
//!
//! The cost is the negated objective. Its scale differs from task to task, so it is normalised
//! over each iteration's rollouts to [0, 1] (0 the best) before the temperature applies, as
//! many implementations do; a rollout pruned earlier than the best is an infinite cost, weight
//! 0. Defaults: 64 samples and lambda 0.1 (implementations use 24 to 1024 and near 0.1), noise
//! 0.1 of half the range. For primitives the distribution per stage is categorical, moved to
//! the weighted frequencies. The first stage of the best rollout of the last iteration (the
//! mean is rolled out as rollout 0) is committed.

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use super::cem::{Sequence, SequenceShooter};
use super::predictive_sampling::{check_fraction, check_shooting};
use super::rollouts::{record, shoot, Horizon, Moves, Objective, Value};
use super::{own_settings, Control, Input, PlanResult, Planner, Problem, SearchError, Settings};

/// MPPI's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MppiSettings {
    pub samples: usize,
    /// The temperature, on costs normalised to [0, 1].
    pub lambda: f64,
    /// Standard deviation of the noise, a fraction of half each input's range.
    pub noise: f64,
    pub horizon: usize,
    pub iterations: usize,
    pub objective: Objective,
}

impl Default for MppiSettings {
    fn default() -> Self {
        MppiSettings { samples: 64, lambda: 0.1, noise: 0.1, horizon: 5, iterations: 1, objective: Objective::End }
    }
}

/// MPPI behind the planner seam.
#[derive(Clone, Debug)]
pub struct Mppi {
    pub settings: Settings,
    pub own: MppiSettings,
}

impl Mppi {
    pub const NAME: &'static str = "mppi";

    pub fn build(settings: Settings, own: &Json) -> Result<Self, SearchError> {
        let own: MppiSettings = own_settings(&format!("planner {:?}", Self::NAME), own)?;
        check_shooting(Self::NAME, own.samples, own.horizon, own.iterations)?;
        check_fraction(Self::NAME, "noise", own.noise)?;
        if !(own.lambda.is_finite() && own.lambda > 0.0) {
            return Err(SearchError::Settings(format!("planner \"mppi\": lambda must be positive, got {}", own.lambda)));
        }
        Ok(Mppi { settings, own })
    }
}

/// The weights of MPPI's update: exp(-c / lambda) over the costs normalised to [0, 1] among the
/// rollouts that survived as long as the best, 0 for the others; summing to 1.
pub(crate) fn path_integral_weights(values: &[Value], lambda: f64) -> Vec<f64> {
    let Some(longest) = values.iter().map(|v| v.survived).max() else {
        return Vec::new();
    };
    let scores: Vec<f64> = values.iter().filter(|v| v.survived == longest).map(|v| v.score).filter(|s| s.is_finite()).collect();
    let hi = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = scores.iter().copied().fold(f64::INFINITY, f64::min);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut w: Vec<f64> = values
        .iter()
        .map(|v| {
            if v.survived == longest && v.score.is_finite() {
                (-((hi - v.score) / span) / lambda).exp()
            } else {
                0.0
            }
        })
        .collect();
    let total: f64 = w.iter().sum();
    if total > 0.0 {
        for x in &mut w {
            *x /= total;
        }
    }
    w
}

/// MPPI's update: each stage's mean (or probabilities) moved to the path-integral weighted
/// average of the proposals' inputs; the spread stays fixed.
fn move_to_weighted_mean(lambda: f64, seq: &mut Sequence, moves: &Moves, proposals: &[Vec<Input>], values: &[Value]) {
    let w = path_integral_weights(values, lambda);
    if w.iter().sum::<f64>() <= 0.0 {
        return;
    }
    for (k, dist) in seq.stages.iter_mut().enumerate() {
        let (inputs, weights): (Vec<&Input>, Vec<f64>) =
            proposals.iter().zip(&w).filter_map(|(p, &w)| p.get(k).map(|u| (u, w))).unzip();
        let std = dist.std.clone();
        dist.refit(moves, &inputs, &weights, 0.01, 0.0);
        dist.std = std;
    }
}

impl<S: Clone + Send + Sync> Planner<S> for Mppi {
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
            seq: Sequence { stages: Vec::new(), std_initial: o.noise },
            samples: o.samples,
            learn: |seq: &mut Sequence, moves: &Moves, p: &[Vec<Input>], v: &[Value]| move_to_weighted_mean(o.lambda, seq, moves, p, v),
        };
        shoot(problem, control, self.settings.clone(), horizon, &mut shooter, rec)
    }
}
