//! A variant of the paper's draw (Figure 5, step 2, `generate_input`) for many servos: each
//! target drawn around the target the node's own stage held, so that a motion changes its
//! posture a little per stage instead of jumping anywhere in the box.
//!
//! ```text
//! c = the input that made the node (its stage's targets); for the start, `start`
//! z_i = sqrt(-2 ln(1 - u_i)) cos(2 pi v_i)     u_i, v_i ~ U[0, 1), in component order
//! target_i = clip(c_i + spread_i z_i, lo_i, hi_i)
//! ```
//!
//! Settings: `spread` (rad; one number for every component, or one per component; default
//! 0.5 (hi_i - lo_i) / sqrt(n) for n components: [`default_spread`]), `start` (the start's
//! targets, one per component, clipped to the range; default the middle of each range; a task
//! gives its start angles).

use rand::RngExt;
use serde::Deserialize;
use serde_json::json;

use super::sampler::{NodeRng, NodeView, Sampler};
use super::{own_settings, ControlSpace, Input, SearchError};

/// The default spread of `local` and `adaptive`: this fraction of each range, over the square
/// root of the number of components ([`default_spread`]).
pub const DEFAULT_SPREAD: f64 = 0.5;

/// Normal around the node's stage targets, clipped to the box; keeps nothing per node.
#[derive(Clone, Debug, PartialEq)]
pub struct Local {
    lo: Vec<f64>,
    hi: Vec<f64>,
    start: Vec<f64>,
    spread: Vec<f64>,
}

/// A setting for every component: one number, or one per component.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub(super) enum PerComponent {
    All(f64),
    Each(Vec<f64>),
}

impl PerComponent {
    /// One value per component, each finite and at least 0.
    pub(super) fn resolve(&self, n: usize, what: &str) -> Result<Vec<f64>, SearchError> {
        let v = match self {
            PerComponent::All(x) => vec![*x; n],
            PerComponent::Each(v) if v.len() == n => v.clone(),
            PerComponent::Each(v) => {
                return Err(SearchError::Settings(format!(
                    "{what}: one number or {n} (one per input), got {}",
                    v.len()
                )))
            }
        };
        match v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
            Some(x) => Err(SearchError::Settings(format!(
                "{what} must be finite and at least 0, got {x}"
            ))),
            None => Ok(v),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LocalSettings {
    spread: Option<PerComponent>,
    start: Option<Vec<f64>>,
}

/// The continuous box of a space, or an error naming the sampler.
pub(super) fn continuous_box(
    space: &ControlSpace,
    name: &str,
) -> Result<(Vec<f64>, Vec<f64>), SearchError> {
    space.validate()?;
    match space {
        ControlSpace::Continuous { lo, hi } => Ok((lo.clone(), hi.clone())),
        ControlSpace::Discrete { .. } => Err(SearchError::Settings(format!(
            "sampler {name:?} needs a continuous control space, not primitives"
        ))),
    }
}

/// The start's targets: `start` (checked, clipped to the box) or the middle of each range.
pub(super) fn start_targets(
    start: Option<&[f64]>,
    lo: &[f64],
    hi: &[f64],
    owner: &str,
) -> Result<Vec<f64>, SearchError> {
    match start {
        None => Ok(lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect()),
        Some(s) if s.len() != lo.len() => Err(SearchError::Settings(format!(
            "{owner}: start needs {} targets (one per input), got {}",
            lo.len(),
            s.len()
        ))),
        Some(s) if s.iter().any(|x| !x.is_finite()) => Err(SearchError::Settings(format!(
            "{owner}: start targets must be finite"
        ))),
        Some(s) => Ok(clip(s.to_vec(), lo, hi)),
    }
}

/// The default spread: `DEFAULT_SPREAD (hi_i - lo_i) / sqrt(n)` for n components, so that a
/// step's length over all the components is the same share of the box whatever their number
/// (the scaling of a random-walk proposal with its dimension). One servo steps by half its range
/// (the acrobot swings its waist from one end to the other in a stage or two, as its flips
/// need); five step by 0.22 of each range.
pub fn default_spread(lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let per = DEFAULT_SPREAD / (lo.len().max(1) as f64).sqrt();
    lo.iter().zip(hi).map(|(a, b)| per * (b - a)).collect()
}

/// Each component clipped to `[lo_i, hi_i]`.
pub(super) fn clip(mut x: Vec<f64>, lo: &[f64], hi: &[f64]) -> Vec<f64> {
    for ((x, &lo), &hi) in x.iter_mut().zip(lo).zip(hi) {
        *x = x.clamp(lo, hi);
    }
    x
}

/// A standard normal by Box and Muller's transform, from two uniforms of the stream.
pub(super) fn standard_normal(rng: &mut NodeRng) -> f64 {
    let u: f64 = rng.random();
    let v: f64 = rng.random();
    (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// `target_i = clip(mean_i + spread_i z_i)` with z_i standard normal, in component order.
pub(super) fn normal_around(
    mean: &[f64],
    spread: &[f64],
    lo: &[f64],
    hi: &[f64],
    rng: &mut NodeRng,
) -> Vec<f64> {
    let x = mean
        .iter()
        .zip(spread)
        .map(|(&m, &s)| m + s * standard_normal(rng))
        .collect();
    clip(x, lo, hi)
}

/// The targets the node's own stage held: its input, or `start` for the start.
pub(super) fn stage_targets<'a>(node: &'a NodeView<'_>, start: &'a [f64]) -> &'a [f64] {
    match node.input {
        Some(Input::Targets(t)) if t.len() == start.len() => t,
        _ => start,
    }
}

impl Local {
    pub const NAME: &'static str = "local";

    /// The local draw with its default spread and start.
    pub fn new(space: &ControlSpace) -> Result<Self, SearchError> {
        Self::build(space, &serde_json::Value::Null)
    }

    /// The registry's factory: `spread` and `start`, both optional.
    pub fn build(space: &ControlSpace, settings: &serde_json::Value) -> Result<Self, SearchError> {
        let owner = format!("sampler {:?}", Self::NAME);
        let s: LocalSettings = own_settings(&owner, settings)?;
        let (lo, hi) = continuous_box(space, Self::NAME)?;
        let spread = match &s.spread {
            Some(p) => p.resolve(lo.len(), &format!("{owner}: spread"))?,
            None => default_spread(&lo, &hi),
        };
        let start = start_targets(s.start.as_deref(), &lo, &hi, &owner)?;
        Ok(Local {
            lo,
            hi,
            start,
            spread,
        })
    }
}

impl Sampler for Local {
    type NodeMemo = ();

    fn settings(&self) -> serde_json::Value {
        json!({ "spread": self.spread, "start": self.start })
    }

    fn draw(&self, _: &mut (), node: &NodeView<'_>, rng: &mut NodeRng) -> Option<Input> {
        let centre = stage_targets(node, &self.start);
        Some(Input::Targets(normal_around(
            centre,
            &self.spread,
            &self.lo,
            &self.hi,
            rng,
        )))
    }
}
