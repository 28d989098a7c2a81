//! Predictive sampling, MuJoCo MPC's simplest planner (Howell et al. 2022, "Predictive
//! Sampling: Real-time Behaviour Synthesis with MuJoCo", and `mjpc/planners/sampling`): a
//! nominal sequence of stage inputs; each iteration rolls out the nominal and `samples - 1`
//! noisy copies of it over the horizon, and the best becomes the nominal; the first stage of
//! the best is committed.
//!
//! MuJoCo MPC's defaults: 10 trajectories, noise of standard deviation 0.1 of half the control
//! range on spline knots, the nominal kept as trajectory 0. Here a knot is a stage's input
//! (held or ramped as the task says), the noise is added to every target of every stage and
//! clipped to the range, and for primitives each stage's primitive is redrawn with probability
//! `noise`. The nominal starts in the middle of the box (the first primitive), as MuJoCo MPC's
//! starts from zero controls; after a commitment it shifts by a stage, its last stage repeated.

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use super::rollouts::{record, shoot, Horizon, Moves, Objective, Shooter, Value};
use super::{own_settings, Control, Input, NodeRng, PlanResult, Planner, Problem, SearchError, Settings};

/// Predictive sampling's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictiveSamplingSettings {
    /// Rollouts per iteration, the nominal included (MuJoCo MPC: 10).
    pub samples: usize,
    /// Standard deviation of the noise, a fraction of half each input's range (0.1); for
    /// primitives, the probability a stage's primitive is redrawn.
    pub noise: f64,
    /// Stages each rollout looks ahead.
    pub horizon: usize,
    /// Iterations between two commitments.
    pub iterations: usize,
    pub objective: Objective,
}

impl Default for PredictiveSamplingSettings {
    fn default() -> Self {
        PredictiveSamplingSettings {
            samples: 10,
            noise: 0.1,
            horizon: 5,
            iterations: 1,
            objective: Objective::End,
        }
    }
}

/// Checks the settings every shooting planner has.
pub(crate) fn check_shooting(name: &str, samples: usize, horizon: usize, iterations: usize) -> Result<(), SearchError> {
    if samples == 0 || horizon == 0 || iterations == 0 {
        return Err(SearchError::Settings(format!(
            "planner {name:?}: samples, horizon and iterations must be at least 1, got {samples}, {horizon} and {iterations}"
        )));
    }
    Ok(())
}

pub(crate) fn check_fraction(name: &str, what: &str, x: f64) -> Result<(), SearchError> {
    if !(x.is_finite() && x >= 0.0) {
        return Err(SearchError::Settings(format!("planner {name:?}: {what} must be finite and >= 0, got {x}")));
    }
    Ok(())
}

/// Predictive sampling behind the planner seam.
#[derive(Clone, Debug)]
pub struct PredictiveSampling {
    pub settings: Settings,
    pub own: PredictiveSamplingSettings,
}

impl PredictiveSampling {
    pub const NAME: &'static str = "predictive_sampling";

    pub fn build(settings: Settings, own: &Json) -> Result<Self, SearchError> {
        let own: PredictiveSamplingSettings = own_settings(&format!("planner {:?}", Self::NAME), own)?;
        check_shooting(Self::NAME, own.samples, own.horizon, own.iterations)?;
        check_fraction(Self::NAME, "noise", own.noise)?;
        Ok(PredictiveSampling { settings, own })
    }
}

struct Nominal {
    noise: f64,
    samples: usize,
    nominal: Vec<Input>,
}

impl Shooter for Nominal {
    fn reset(&mut self, moves: &Moves, horizon: usize) {
        self.nominal = vec![moves.middle(); horizon];
    }

    fn propose(&mut self, moves: &Moves, rng: &mut NodeRng) -> Vec<Vec<Input>> {
        let mut out = vec![self.nominal.clone()];
        for _ in 1..self.samples {
            out.push(self.nominal.iter().map(|u| moves.perturb(u, self.noise, rng)).collect());
        }
        out
    }

    fn learn(&mut self, _moves: &Moves, proposals: &[Vec<Input>], values: &[Value]) {
        let mut best = 0;
        for k in 1..values.len() {
            if values[k].better(&values[best]) {
                best = k;
            }
        }
        if let Some(p) = proposals.get(best) {
            self.nominal.clone_from(p);
        }
    }

    /// The nominal (the best of the last round: the committed rollout) one stage on, its last
    /// stage repeated.
    fn shift(&mut self, moves: &Moves) {
        let h = self.nominal.len();
        self.nominal.remove(0);
        let last = self.nominal.last().cloned().unwrap_or_else(|| moves.middle());
        self.nominal.resize(h, last);
    }
}

impl<S: Clone + Send + Sync> Planner<S> for PredictiveSampling {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn settings(&self) -> Json {
        serde_json::to_value(&self.own).unwrap_or_default()
    }

    fn plan(&mut self, problem: &mut dyn Problem<State = S>, control: &mut Control<'_>) -> Result<PlanResult, SearchError> {
        let o = &self.own;
        let mut shooter = Nominal { noise: o.noise, samples: o.samples, nominal: Vec::new() };
        let horizon = Horizon { stages: o.horizon, iterations: o.iterations, objective: o.objective };
        let rec = record(Self::NAME, o, &self.settings);
        shoot(problem, control, self.settings.clone(), horizon, &mut shooter, rec)
    }
}
