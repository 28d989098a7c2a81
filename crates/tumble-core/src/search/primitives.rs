//! The draw for a discrete control space: a primitive uniform among those the node has not
//! tried yet (without replacement: the simulation is deterministic, so a repeat would only
//! duplicate a child). A node that has tried them all is exhausted and leaves the heap.
//!
//! ```text
//! untried(node) = [0, 1, .., count - 1]        on the node's first draw
//! j ~ U{0, .., len(untried) - 1}               from the expansion's own stream
//! input = untried.swap_remove(j)
//! ```

use rand::RngExt;
use serde::Deserialize;

use super::sampler::{NodeRng, NodeView, Sampler};
use super::{own_settings, ControlSpace, Input, SearchError};

/// Primitives without replacement, per node.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitives {
    count: u32,
}

/// The primitives sampler has no settings; any key is an error.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoSettings {}

impl Primitives {
    pub const NAME: &'static str = "primitives";

    pub fn new(space: &ControlSpace) -> Result<Self, SearchError> {
        match *space {
            ControlSpace::Discrete { count } => Ok(Primitives {
                count: u32::try_from(count).map_err(|_| {
                    SearchError::ControlSpace(format!("{count} primitives is too many"))
                })?,
            }),
            ControlSpace::Continuous { .. } => Err(SearchError::Settings(format!(
                "sampler {:?} needs a discrete control space (primitives)",
                Self::NAME
            ))),
        }
    }

    /// The registry's factory: no settings.
    pub fn build(space: &ControlSpace, settings: &serde_json::Value) -> Result<Self, SearchError> {
        let NoSettings {} = own_settings(&format!("sampler {:?}", Self::NAME), settings)?;
        Self::new(space)
    }
}

impl Sampler for Primitives {
    /// The primitives not yet tried; `None` until the node's first draw.
    type NodeMemo = Option<Vec<u32>>;

    fn draw(
        &self,
        memo: &mut Self::NodeMemo,
        _: &NodeView<'_>,
        rng: &mut NodeRng,
    ) -> Option<Input> {
        let untried = memo.get_or_insert_with(|| (0..self.count).collect());
        if untried.is_empty() {
            return None;
        }
        let j = rng.random_range(0..untried.len() as u64) as usize;
        let primitive = untried.swap_remove(j);
        if untried.is_empty() {
            // an exhausted node keeps no list
            *untried = Vec::new();
        }
        Some(Input::Primitive(primitive as usize))
    }

    fn exhausted(&self, memo: &Self::NodeMemo, _: &NodeView<'_>) -> bool {
        match memo {
            None => self.count == 0,
            Some(untried) => untried.is_empty(),
        }
    }
}
