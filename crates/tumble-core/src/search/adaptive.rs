//! A variant of the paper's draw (Figure 5, step 2, `generate_input`) for many servos, in the
//! manner of the cross-entropy method: each node keeps a normal distribution over its inputs
//! and moves it toward its best children so far, so that a node retried many times draws more
//! and more like the inputs that worked from it.
//!
//! ```text
//! on the node's first draw:  mean = c (the targets its stage held; `start` for the start)
//!                            spread = the initial spread
//! draw:      target_i = clip(mean_i + spread_i z_i, lo_i, hi_i)     z_i ~ N(0, 1), as `local`
//! observe:   rank the child: its score if it survived; below every score if pruned or failed
//!            E = the `elite` best children so far (ties: the earlier); after every `batch`
//!            expansions, once some child has survived:
//!              mean   <- mean + smoothing (mean(E) - mean)
//!              spread <- max(std(E), min_spread)        (std over E, per component)
//!            a batch that adds no surviving child to E is stale; after `patience` stale
//!            batches in a row: mean <- c, spread <- the initial spread, E emptied
//! ```
//!
//! Why the restart: in the paper's best-first loop a node is expanded again when it is still
//! the best of the frontier, that is when nothing its children so far led to scores higher. A
//! node retried over and over is one whose best children lead nowhere, and a distribution that
//! keeps narrowing around them keeps dealing their near copies (on the acrobot's hop, seeds 3
//! and 6 ran out of 10,000,000 trials that way, the whole tree converged onto states that could
//! not hop on).
//! For the same reason the spread's floor is a share of the initial spread, not a few per cent
//! of the range: by default the acrobot's one servo never steps by less than a fifth of its
//! range.
//!
//! Settings and defaults: `spread` (the initial spread, rad, one number or one per component;
//! default 0.5 (hi_i - lo_i) / sqrt(n), as `local`), `start` (as `local`), `elite` = 3,
//! `batch` = 4, `smoothing` = 0.7 (in [0, 1]), `min_spread` (rad, one number or one per
//! component; default 0.4 of the initial spread: 0.2 (hi_i - lo_i) / sqrt(n) when that is the
//! default), `patience` = 2 (stale batches before a restart; 0: never). A node keeps its mean,
//! its spread and its `elite` best children: its memory stays bounded however often it is
//! expanded.

use serde::Deserialize;
use serde_json::json;

use super::local::{
    continuous_box, default_spread, normal_around, stage_targets, start_targets, PerComponent,
};
use super::sampler::{NodeRng, NodeView, Sampler};
use super::{own_settings, ControlSpace, Input, SearchError, TrialOutcome};

/// The default floor on the spread, as a share of the initial spread.
pub const DEFAULT_MIN_SPREAD: f64 = 0.4;

/// The default number of stale batches in a row before a node's distribution starts afresh.
pub const DEFAULT_PATIENCE: u32 = 2;

/// The default floor on the spread when the spread is the default too: `DEFAULT_MIN_SPREAD`
/// times `default_spread`, that is `0.2 (hi_i - lo_i) / sqrt(n)` (a `min_spread` table's
/// joints that are left out).
pub fn default_min_spread(lo: &[f64], hi: &[f64]) -> Vec<f64> {
    default_spread(lo, hi).into_iter().map(|s| DEFAULT_MIN_SPREAD * s).collect()
}

/// A per-node normal that follows the node's best children.
#[derive(Clone, Debug, PartialEq)]
pub struct Adaptive {
    lo: Vec<f64>,
    hi: Vec<f64>,
    start: Vec<f64>,
    spread: Vec<f64>,
    min_spread: Vec<f64>,
    elite: usize,
    batch: u32,
    smoothing: f64,
    patience: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AdaptiveSettings {
    spread: Option<PerComponent>,
    start: Option<Vec<f64>>,
    elite: Option<usize>,
    batch: Option<u32>,
    smoothing: Option<f64>,
    min_spread: Option<PerComponent>,
    patience: Option<u32>,
}

/// What a node keeps: its distribution (empty until its first draw), its best children so far
/// (best first) and its expansions observed.
#[derive(Debug, Default)]
pub struct AdaptiveMemo {
    pub mean: Vec<f64>,
    pub spread: Vec<f64>,
    elites: Vec<(f64, Vec<f64>)>,
    observed: u32,
    stale: u32,
    fresh: bool,
}

impl Adaptive {
    pub const NAME: &'static str = "adaptive";

    /// The adaptive draw with every setting at its default.
    pub fn new(space: &ControlSpace) -> Result<Self, SearchError> {
        Self::build(space, &serde_json::Value::Null)
    }

    /// The registry's factory.
    pub fn build(space: &ControlSpace, settings: &serde_json::Value) -> Result<Self, SearchError> {
        let owner = format!("sampler {:?}", Self::NAME);
        let s: AdaptiveSettings = own_settings(&owner, settings)?;
        let (lo, hi) = continuous_box(space, Self::NAME)?;
        let n = lo.len();
        let spread = match &s.spread {
            Some(p) => p.resolve(n, &format!("{owner}: spread"))?,
            None => default_spread(&lo, &hi),
        };
        let min_spread = match &s.min_spread {
            Some(p) => p.resolve(n, &format!("{owner}: min_spread"))?,
            None => spread.iter().map(|s| DEFAULT_MIN_SPREAD * s).collect(),
        };
        let elite = s.elite.unwrap_or(3);
        let batch = s.batch.unwrap_or(4);
        let smoothing = s.smoothing.unwrap_or(0.7);
        let patience = s.patience.unwrap_or(DEFAULT_PATIENCE);
        if elite == 0 || batch == 0 {
            return Err(SearchError::Settings(format!(
                "{owner}: elite and batch must be at least 1, got {elite} and {batch}"
            )));
        }
        if !(0.0..=1.0).contains(&smoothing) {
            return Err(SearchError::Settings(format!(
                "{owner}: smoothing must be in [0, 1], got {smoothing}"
            )));
        }
        let start = start_targets(s.start.as_deref(), &lo, &hi, &owner)?;
        Ok(Adaptive {
            lo,
            hi,
            start,
            spread,
            min_spread,
            elite,
            batch,
            smoothing,
            patience,
        })
    }

    /// A node's distribution on its first touch: centred on its stage's targets.
    fn init(&self, memo: &mut AdaptiveMemo, node: &NodeView<'_>) {
        if memo.mean.is_empty() {
            self.start_afresh(memo, node);
        }
    }

    /// The node's first distribution: centred on its stage's targets, the initial spread.
    fn start_afresh(&self, memo: &mut AdaptiveMemo, node: &NodeView<'_>) {
        memo.mean = stage_targets(node, &self.start).to_vec();
        memo.spread = self.spread.clone();
    }

    /// Moves the distribution toward the elites' mean and spread.
    fn update(&self, memo: &mut AdaptiveMemo) {
        let k = memo.elites.len() as f64;
        for i in 0..memo.mean.len() {
            let m = memo.elites.iter().map(|(_, x)| x[i]).sum::<f64>() / k;
            let var = memo
                .elites
                .iter()
                .map(|(_, x)| (x[i] - m).powi(2))
                .sum::<f64>()
                / k;
            memo.mean[i] += self.smoothing * (m - memo.mean[i]);
            memo.spread[i] = var.sqrt().max(self.min_spread[i]);
        }
    }
}

impl Sampler for Adaptive {
    type NodeMemo = AdaptiveMemo;

    fn settings(&self) -> serde_json::Value {
        json!({
            "spread": self.spread,
            "start": self.start,
            "elite": self.elite,
            "batch": self.batch,
            "smoothing": self.smoothing,
            "min_spread": self.min_spread,
            "patience": self.patience,
        })
    }

    fn draw(
        &self,
        memo: &mut AdaptiveMemo,
        node: &NodeView<'_>,
        rng: &mut NodeRng,
    ) -> Option<Input> {
        self.init(memo, node);
        Some(Input::Targets(normal_around(
            &memo.mean,
            &memo.spread,
            &self.lo,
            &self.hi,
            rng,
        )))
    }

    fn observe(
        &self,
        memo: &mut AdaptiveMemo,
        node: &NodeView<'_>,
        input: &Input,
        outcome: &TrialOutcome,
    ) {
        self.init(memo, node);
        let Input::Targets(x) = input else { return };
        if x.len() != memo.mean.len() {
            return;
        }
        let rank = match outcome {
            TrialOutcome::Survived { score, .. } => *score,
            TrialOutcome::Pruned { .. } | TrialOutcome::Failed => f64::NEG_INFINITY,
        };
        // after every elite of rank >= this one: ties go to the earlier child
        let at = memo.elites.partition_point(|(r, _)| *r >= rank);
        if at < self.elite {
            memo.elites.insert(at, (rank, x.clone()));
            memo.elites.truncate(self.elite);
            memo.fresh |= rank.is_finite();
        }
        memo.observed += 1;
        if memo.observed % self.batch != 0 {
            return;
        }
        // a batch that found no new surviving elite: the node's subtree has failed from where
        // its distribution points; after `patience` such batches in a row, it starts afresh
        memo.stale = if memo.fresh { 0 } else { memo.stale + 1 };
        memo.fresh = false;
        if self.patience > 0 && memo.stale >= self.patience {
            self.start_afresh(memo, node);
            memo.elites.clear();
            memo.stale = 0;
            return;
        }
        let scored = memo.elites.first().is_some_and(|(r, _)| r.is_finite());
        if scored {
            self.update(memo);
        }
    }
}
