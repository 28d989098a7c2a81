//! The paper's draw for a continuous control space: every component uniform in its range.
//!
//! ```text
//! u_i ~ U[0, 1)                  (53-bit floats, in component order)
//! target_i = lo_i + (hi_i - lo_i) u_i
//! ```

use rand::RngExt;
use serde::Deserialize;

use super::local::continuous_box;
use super::sampler::{NodeRng, NodeView, Sampler};
use super::{own_settings, ControlSpace, Input, SearchError};

/// Uniform in the box `[lo, hi)` of a continuous control space; keeps nothing per node and
/// never runs out.
#[derive(Clone, Debug, PartialEq)]
pub struct UniformBox {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// The uniform sampler has no settings; any key is an error.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoSettings {}

impl UniformBox {
    pub const NAME: &'static str = "uniform";

    pub fn new(space: &ControlSpace) -> Result<Self, SearchError> {
        let (lo, hi) = continuous_box(space, Self::NAME)?;
        Ok(UniformBox { lo, hi })
    }

    /// The registry's factory: no settings.
    pub fn build(space: &ControlSpace, settings: &serde_json::Value) -> Result<Self, SearchError> {
        let NoSettings {} = own_settings(&format!("sampler {:?}", Self::NAME), settings)?;
        Self::new(space)
    }
}

impl Sampler for UniformBox {
    type NodeMemo = ();

    fn draw(&self, _: &mut (), _: &NodeView<'_>, rng: &mut NodeRng) -> Option<Input> {
        Some(Input::Targets(
            self.lo
                .iter()
                .zip(&self.hi)
                .map(|(&lo, &hi)| lo + (hi - lo) * rng.random::<f64>())
                .collect(),
        ))
    }
}
