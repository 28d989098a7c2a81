//! A variant of the paper's draw (Figure 5, step 2, `generate_input`) for many servos: an input
//! is a blend of two named key poses (target vectors), so that the search tries postures a
//! person would name ("stand", "tuck") and the segments between them instead of the whole box.
//!
//! ```text
//! P_0 .. P_{m-1}: the poses, in name order (m >= 2)
//! a ~ U{0, .., m - 1},  b ~ U{0, .., m - 1}     independently; a == b gives the pose itself
//! w ~ U[0, 1)
//! target_i = clip(P_a,i + w (P_b,i - P_a,i), lo_i, hi_i)
//! ```
//!
//! except that, with `hold`, the first expansion of a node other than the start draws the
//! targets that made it: the pose it is in is kept for another stage (a landing absorbed, a
//! stand held, a tuck kept) before new blends are dealt. Only the first: a node's later
//! expansions would make the same child again. Without `hold` (the default) the draws are the
//! plain blend's, bit for bit.
//!
//! The space stays continuous (every point of every segment can be drawn) and the input is
//! plain targets, so motion files and their replay do not change. Settings: `poses`, a table of
//! name to targets (one per component, each inside its range: a pose outside is refused, not
//! clipped); `hold`, true or false (the default).

use std::collections::BTreeMap;

use rand::RngExt;
use serde::Deserialize;
use serde_json::json;

use super::local::{clip, continuous_box};
use super::sampler::{NodeRng, NodeView, Sampler};
use super::{own_settings, ControlSpace, Input, SearchError};

/// Blends of two key poses; keeps nothing per node.
#[derive(Clone, Debug, PartialEq)]
pub struct Poses {
    lo: Vec<f64>,
    hi: Vec<f64>,
    names: Vec<String>,
    poses: Vec<Vec<f64>>,
    hold: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PosesSettings {
    #[serde(default)]
    poses: BTreeMap<String, Vec<f64>>,
    #[serde(default)]
    hold: bool,
}

impl Poses {
    pub const NAME: &'static str = "poses";

    /// The registry's factory: `poses`, at least two.
    pub fn build(space: &ControlSpace, settings: &serde_json::Value) -> Result<Self, SearchError> {
        let owner = format!("sampler {:?}", Self::NAME);
        let s: PosesSettings = own_settings(&owner, settings)?;
        let (lo, hi) = continuous_box(space, Self::NAME)?;
        if s.poses.len() < 2 {
            return Err(SearchError::Settings(format!(
                "{owner}: needs at least two poses to blend, got {}",
                s.poses.len()
            )));
        }
        for (name, p) in &s.poses {
            if p.len() != lo.len() {
                return Err(SearchError::Settings(format!(
                    "{owner}: pose {name:?} has {} targets; the inputs are {}",
                    p.len(),
                    lo.len()
                )));
            }
            for (i, &x) in p.iter().enumerate() {
                if !(x.is_finite() && lo[i] <= x && x <= hi[i]) {
                    return Err(SearchError::Settings(format!(
                        "{owner}: pose {name:?} target {i} = {x} is outside its range [{}, {}]",
                        lo[i], hi[i]
                    )));
                }
            }
        }
        let (names, poses) = s.poses.into_iter().unzip();
        Ok(Poses {
            lo,
            hi,
            names,
            poses,
            hold: s.hold,
        })
    }
}

impl Sampler for Poses {
    type NodeMemo = ();

    fn settings(&self) -> serde_json::Value {
        let poses: serde_json::Map<String, serde_json::Value> = self
            .names
            .iter()
            .zip(&self.poses)
            .map(|(n, p)| (n.clone(), json!(p)))
            .collect();
        json!({ "poses": poses, "hold": self.hold })
    }

    fn draw(&self, _: &mut (), node: &NodeView<'_>, rng: &mut NodeRng) -> Option<Input> {
        if let (true, 0, Some(Input::Targets(own))) = (self.hold, node.expansions, node.input) {
            return Some(Input::Targets(own.clone()));
        }
        let m = self.poses.len() as u64;
        let a = &self.poses[rng.random_range(0..m) as usize];
        let b = &self.poses[rng.random_range(0..m) as usize];
        let w: f64 = rng.random();
        let x = a.iter().zip(b).map(|(pa, pb)| pa + w * (pb - pa)).collect();
        Some(Input::Targets(clip(x, &self.lo, &self.hi)))
    }
}
