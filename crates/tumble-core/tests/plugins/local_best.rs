//! A toy sampler: draws around the best child a node has had so far. It shows the sampler
//! seam's per-node memo and its view of the node's earlier children (through `observe`).
//!
//! ```text
//! expansion k of a node, with b the targets of its best child so far (by score):
//!   k even, or no child yet:  t_i = lo_i + (hi_i - lo_i) u_i          (the uniform box)
//!   k odd:                    t_i = clamp(b_i + spread (2 u_i - 1), lo_i, hi_i)
//! ```

use rand::RngExt;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use tumble_core::search::{
    own_settings, AnySampler, ControlSpace, Input, NodeRng, NodeView, Registry, Sampler,
    SearchError, TrialOutcome,
};

/// The sampler's own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalBestSettings {
    /// Half-width of the draw around the best child, in the control space's units.
    pub spread: f64,
}

impl Default for LocalBestSettings {
    fn default() -> Self {
        LocalBestSettings { spread: 0.05 }
    }
}

pub struct LocalBest {
    lo: Vec<f64>,
    hi: Vec<f64>,
    settings: LocalBestSettings,
}

pub const NAME: &str = "local_best";

impl LocalBest {
    pub fn build(space: &ControlSpace, settings: &Value) -> Result<Self, SearchError> {
        let settings: LocalBestSettings = own_settings(&format!("sampler {NAME:?}"), settings)?;
        let ControlSpace::Continuous { lo, hi } = space else {
            return Err(SearchError::Settings(format!(
                "{NAME} needs a continuous space"
            )));
        };
        Ok(LocalBest {
            lo: lo.clone(),
            hi: hi.clone(),
            settings,
        })
    }
}

impl Sampler for LocalBest {
    /// The targets and score of the node's best child so far.
    type NodeMemo = Option<(Vec<f64>, f64)>;

    fn settings(&self) -> Value {
        serde_json::to_value(&self.settings).unwrap()
    }

    fn draw(
        &self,
        memo: &mut Self::NodeMemo,
        node: &NodeView<'_>,
        rng: &mut NodeRng,
    ) -> Option<Input> {
        let bounds = self.lo.iter().zip(&self.hi);
        let targets = match memo {
            Some((best, _)) if node.expansions % 2 == 1 => bounds
                .zip(best.iter())
                .map(|((&lo, &hi), &b)| {
                    (b + self.settings.spread * (2.0 * rng.random::<f64>() - 1.0)).clamp(lo, hi)
                })
                .collect(),
            _ => bounds
                .map(|(&lo, &hi)| lo + (hi - lo) * rng.random::<f64>())
                .collect(),
        };
        Some(Input::Targets(targets))
    }

    fn observe(
        &self,
        memo: &mut Self::NodeMemo,
        _: &NodeView<'_>,
        input: &Input,
        outcome: &TrialOutcome,
    ) {
        if let (TrialOutcome::Survived { score, .. }, Input::Targets(t)) = (outcome, input) {
            if memo.as_ref().is_none_or(|(_, best)| score > best) {
                *memo = Some((t.clone(), *score));
            }
        }
    }
}

/// The registry entry.
pub fn register<S: Send + Sync + 'static>(registry: &mut Registry<S>) {
    registry.register_sampler(NAME, |space, settings| {
        Ok(Box::new(LocalBest::build(space, settings)?) as Box<dyn AnySampler>)
    });
}
