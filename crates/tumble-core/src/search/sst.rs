//! Stable sparse RRT (Li, Littlefield and Bekris 2016, "Asymptotically optimal sampling-based
//! kinodynamic planning"), read from OMPL's `control/planners/sst/SST.cpp`: a tree of simulated
//! stages grown towards random state targets. Each iteration draws a target (with probability
//! `goal_bias` the best node instead: OMPL samples the goal region), selects the best node
//! within `selection_radius` of it (the nearest node when none is that close), simulates one
//! stage of a uniformly random input from it, and keeps the child only if it is the best node
//! near its witness: the nearest witness within `pruning_radius`, or a new one. A kept child
//! that beats its witness's representative makes the old one inactive, and inactive leaves are
//! removed (their states freed), up the tree while their parents become inactive leaves.
//!
//! Readings: "best" is the greater (depth, score) (deeper first, then the problem's score), the
//! opposite of OMPL's least path cost; a node's point in the state space is its depth over the
//! target depth followed by the problem's features (a task's coordinates and velocities), each
//! coordinate scaled by the range the tree has seen, and distances are root-mean-square over
//! the coordinates, so OMPL's radii (0.2 and 0.1) read as fractions of those ranges. A target is
//! uniform in that box. A stage is the control duration (OMPL draws a random number of steps).

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use super::nearest::{Index, Points, Scale};
use super::predictive_sampling::check_fraction;
use super::rollouts::{finished_status, open, record, Moves, Opening, Value};
use super::{own_settings, Control, Expansion, Input, NodeKey, PlanResult, Planner, Problem, SearchError, Settings};
use rand::RngExt;

/// SST's own settings (OMPL's defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SstSettings {
    pub goal_bias: f64,
    pub selection_radius: f64,
    pub pruning_radius: f64,
}

impl Default for SstSettings {
    fn default() -> Self {
        SstSettings { goal_bias: 0.05, selection_radius: 0.2, pruning_radius: 0.1 }
    }
}

/// SST behind the planner seam.
#[derive(Clone, Debug)]
pub struct Sst {
    pub settings: Settings,
    pub own: SstSettings,
}

impl Sst {
    pub const NAME: &'static str = "sst";

    pub fn build(settings: Settings, own: &Json) -> Result<Self, SearchError> {
        let own: SstSettings = own_settings(&format!("planner {:?}", Self::NAME), own)?;
        for (what, x) in [("goal_bias", own.goal_bias), ("selection_radius", own.selection_radius), ("pruning_radius", own.pruning_radius)] {
            check_fraction(Self::NAME, what, x)?;
        }
        if own.goal_bias > 1.0 {
            return Err(SearchError::Settings(format!("planner \"sst\": goal_bias must be at most 1, got {}", own.goal_bias)));
        }
        Ok(Sst { settings, own })
    }
}

struct Node<S> {
    /// `None` once the node is removed.
    state: Option<S>,
    parent: Option<usize>,
    input: Option<Input>,
    depth: u32,
    value: Value,
    point: Vec<f64>,
    active: bool,
    children: u32,
}

impl<S> Points for Vec<Node<S>> {
    fn point(&self, id: usize) -> &[f64] {
        &self[id].point
    }

    /// The better value, the first of equals (a scan in id order keeps the first).
    fn wins(&self, a: usize, b: usize) -> bool {
        match self[a].value.cmp(&self[b].value) {
            Ordering::Greater => true,
            Ordering::Equal => a < b,
            Ordering::Less => false,
        }
    }
}

/// The witnesses: a point and the node that represents it.
struct Witnesses(Vec<(Vec<f64>, usize)>);

impl Points for Witnesses {
    fn point(&self, id: usize) -> &[f64] {
        &self.0[id].0
    }
}

fn point<S: Send + Sync>(problem: &mut dyn Problem<State = S>, state: &S, depth: u32, target: u32) -> Vec<f64> {
    let mut p = vec![f64::from(depth) / f64::from(target.max(1))];
    problem.features(state, &mut p);
    p
}

fn path_to<S>(nodes: &[Node<S>], mut at: usize) -> Vec<Input> {
    let mut path = Vec::new();
    while let (Some(parent), Some(input)) = (nodes[at].parent, nodes[at].input.as_ref()) {
        path.push(input.clone());
        at = parent;
    }
    path.reverse();
    path
}

impl<S: Clone + Send + Sync> Planner<S> for Sst {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn settings(&self) -> Json {
        serde_json::to_value(&self.own).unwrap_or_default()
    }

    fn plan(&mut self, problem: &mut dyn Problem<State = S>, control: &mut Control<'_>) -> Result<PlanResult, SearchError> {
        let rec = record(Self::NAME, &self.own, &self.settings);
        let moves = Moves::new(problem.control_space())?;
        let (mut ledger, start, score) = match open(problem, self.settings.clone(), &rec, control)? {
            Opening::Go(ledger, start, score) => (ledger, start, score),
            Opening::Done(result) => return Ok(result),
        };
        let target = ledger.settings.target_depth;
        let has_goal = problem.has_goal();
        let p0 = point(problem, &start, 0, target);
        let mut scale = Scale::default();
        scale.grow(&p0);
        let value0 = Value { survived: 0, score };
        let mut nodes = vec![Node { state: Some(start), parent: None, input: None, depth: 0, value: value0, point: p0.clone(), active: true, children: 0 }];
        // the active nodes and the witnesses, each in a nearest-neighbour index (search/nearest.rs:
        // the answers of scans over them in id order, faster)
        let mut active = Index::default();
        active.insert(0, &nodes, &scale);
        let mut witnesses = Witnesses(vec![(p0, 0)]);
        let mut near_witnesses = Index::default();
        near_witnesses.insert(0, &witnesses, &scale);
        let mut best = 0usize;
        let (mut live, mut iteration) = (1u64, 0u32);
        let key = NodeKey::root(ledger.settings.seed);
        loop {
            if let Some(status) = ledger.stop(control) {
                return Ok(ledger.finish(status, None, path_to(&nodes, best), rec, control));
            }
            let mut rng = key.child(iteration).rng();
            iteration = iteration.wrapping_add(1);
            // select: the best node near a random target (the first of equals), else the
            // nearest, or the best of all (goal bias)
            let from = if rng.random::<f64>() < self.own.goal_bias {
                best
            } else {
                let sample: Vec<f64> = scale.lo.iter().zip(&scale.hi).map(|(&lo, &hi)| lo + (hi - lo) * rng.random::<f64>()).collect();
                let near = active.best_within(&sample, self.own.selection_radius, &nodes, &scale);
                near.unwrap_or_else(|| active.nearest(&sample, &nodes, &scale).map_or(0, |(_, k)| k))
            };
            if nodes[from].depth >= target {
                continue;
            }
            let input = moves.uniform(&mut rng);
            let d = nodes[from].depth + 1;
            let Some(parent) = nodes[from].state.as_ref() else { continue };
            let expansion = ledger.expand(problem, parent, &input, d);
            let Expansion::Survived { state, score, .. } = expansion else { continue };
            let at_goal = has_goal && problem.is_goal(&state, d);
            let v = Value { survived: d as usize, score };
            let p = point(problem, &state, d, target);
            scale.grow(&p);
            // the witness: the nearest within the pruning radius, or a new one
            let mut witness: Option<(f64, usize)> = None;
            near_witnesses.within(&p, self.own.pruning_radius, &witnesses, &scale, |w, dist| {
                if witness.is_none_or(|(bd, bw)| dist < bd || (dist == bd && w < bw)) {
                    witness = Some((dist, w));
                }
            });
            let rep = witness.map(|(_, w)| witnesses.0[w].1);
            let finished = at_goal || d >= target;
            if !finished && rep.is_some_and(|r| nodes[r].active && !v.better(&nodes[r].value)) {
                ledger.count("dropped");
                continue;
            }
            let id = nodes.len();
            nodes.push(Node { state: Some(state), parent: Some(from), input: Some(input), depth: d, value: v, point: p.clone(), active: true, children: 0 });
            nodes[from].children += 1;
            active.insert(id, &nodes, &scale);
            live += 1;
            if v.better(&nodes[best].value) {
                best = id;
            }
            match witness {
                Some((_, w)) => {
                    let old = witnesses.0[w].1;
                    witnesses.0[w].1 = id;
                    if old != id && nodes[old].active {
                        nodes[old].active = false;
                        active.remove(old, &nodes);
                        // inactive leaves go, and their parents with them while they become
                        // inactive leaves
                        let mut at = old;
                        while nodes[at].children == 0 && !nodes[at].active && at != best {
                            if nodes[at].state.take().is_some() {
                                live -= 1;
                                ledger.count("removed");
                            }
                            let Some(parent) = nodes[at].parent else { break };
                            nodes[parent].children -= 1;
                            at = parent;
                        }
                    }
                }
                None => {
                    witnesses.0.push((p, id));
                    near_witnesses.insert(witnesses.0.len() - 1, &witnesses, &scale);
                }
            }
            ledger.hold(live);
            if finished {
                ledger.stats.goal_reached = at_goal;
                ledger.stats.committed = d;
                return Ok(ledger.finish(finished_status(has_goal, at_goal), None, path_to(&nodes, id), rec, control));
            }
        }
    }
}
