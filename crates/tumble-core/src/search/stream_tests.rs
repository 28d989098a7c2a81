//! Tests that every expansion draws from its own stream: a tree position draws the same inputs
//! (and so reaches the same states) whatever order the search expands the tree in, and the
//! stream of a position is the one `sampler.rs` derives from the seed and the address.

use std::collections::HashMap;

use super::test_util::{plan, Config};
use super::*;

fn unit(key: u64) -> f64 {
    (key >> 11) as f64 / (1u64 << 53) as f64
}

#[derive(Clone, Debug, PartialEq)]
pub(super) struct Spot {
    x: f64,
    key: u64,
}

/// A line with pits: a stage moves 0.1 to 0.7 m (a continuous target in [0, 1), or one of five
/// primitives) times a state-dependent factor in [0.8, 1.2); a landing in a pit is pruned. The
/// score is the distance; the bound is the distance plus the longest stage for every stage
/// left, so branch and bound sets nodes aside and changes the order of the search.
pub(super) struct Pits {
    space: ControlSpace,
    pits: Vec<(f64, f64)>,
}

const LENGTHS: [f64; 5] = [0.1, 0.25, 0.4, 0.55, 0.7];

impl Pits {
    pub(super) fn new(space: ControlSpace) -> Self {
        let pits = (0..40)
            .map(|i| {
                let a = 0.9 + 1.3 * i as f64 + 0.4 * unit(splitmix64(i));
                (a, a + 0.3)
            })
            .collect();
        Pits { space, pits }
    }
}

impl Problem for Pits {
    type State = Spot;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn clause_names(&self) -> Vec<String> {
        vec!["pit".into()]
    }
    fn start(&mut self) -> Expansion<Spot> {
        Expansion::Survived {
            state: Spot { x: 0.0, key: 1 },
            score: 0.0,
            steps: 1,
        }
    }
    fn expand(&mut self, parent: &Spot, input: &Input, _depth: u32) -> Expansion<Spot> {
        let (length, bits) = match input {
            Input::Targets(t) => (0.1 + 0.6 * t[0], t[0].to_bits()),
            Input::Primitive(k) => (LENGTHS[*k], *k as u64),
        };
        let key = splitmix64(parent.key ^ splitmix64(bits));
        let x = parent.x + length * (0.8 + 0.4 * unit(key));
        if self.pits.iter().any(|&(a, b)| x > a && x < b) {
            return Expansion::Pruned {
                clause: 0,
                steps: 1,
            };
        }
        Expansion::Survived {
            state: Spot { x, key },
            score: x,
            steps: 1,
        }
    }
    fn bound(&mut self, state: &Spot, _depth: u32, remaining: u32) -> Option<f64> {
        Some(state.x + remaining as f64 * 0.7 * 1.2)
    }
}

/// An expansion's address: the expansion numbers from the start, its own last.
type Address = Vec<u32>;

/// What a trial gave, without the ids (which depend on the order).
#[derive(Clone, Debug, PartialEq)]
enum Seen {
    Survived(f64),
    Pruned(usize),
    Failed,
}

/// The trace read by address: every expansion's input and outcome, and the order of the
/// expansions.
struct ByAddress {
    drawn: HashMap<Address, (Input, Seen)>,
    order: Vec<Address>,
}

fn by_address(trace: &Trace) -> ByAddress {
    let mut node: HashMap<u64, Address> = HashMap::from([(0, vec![])]);
    let mut expansions: HashMap<u64, u32> = HashMap::new();
    let mut drawn = HashMap::new();
    let mut order = Vec::new();
    for record in &trace.trials {
        let k = expansions.entry(record.parent).or_insert(0);
        let mut address = node[&record.parent].clone();
        address.push(*k);
        *k += 1;
        let seen = match record.outcome {
            TrialOutcome::Survived { child, score } => {
                node.insert(child, address.clone());
                Seen::Survived(score)
            }
            TrialOutcome::Pruned { clause } => Seen::Pruned(clause),
            TrialOutcome::Failed => Seen::Failed,
        };
        drawn.insert(address.clone(), (record.input.clone(), seen));
        order.push(address);
    }
    ByAddress { drawn, order }
}

pub(super) fn traced(target_depth: u32, depth_max: u32, seed: u64, commit: Commit, bnb: bool) -> Config {
    Config {
        common: Settings {
            target_depth,
            seed,
            trace: true,
            budget: Budget {
                max_trials: Some(20_000),
                ..Budget::default()
            },
        },
        own: BestFirstSettings {
            depth_max,
            commit,
            branch_and_bound: bnb,
            ..BestFirstSettings::default()
        },
    }
}

/// Compares two plans of one problem position by position: every expansion both made drew the
/// same input and had the same outcome. Returns the expansions in common and how many of them
/// came at a different trial index in the two plans (a stream shared by the whole search would
/// have dealt those different inputs).
pub(super) fn compare(a: &PlanResult, b: &PlanResult) -> (usize, usize) {
    let (a, b) = (
        by_address(a.trace.as_ref().unwrap()),
        by_address(b.trace.as_ref().unwrap()),
    );
    let index = |x: &ByAddress| -> HashMap<Address, usize> {
        x.order
            .iter()
            .enumerate()
            .map(|(i, a)| (a.clone(), i))
            .collect()
    };
    let (at_a, at_b) = (index(&a), index(&b));
    let (mut common, mut moved) = (0, 0);
    for (address, drawn) in &a.drawn {
        if let Some(other) = b.drawn.get(address) {
            assert_eq!(drawn, other, "expansion {address:?}");
            common += 1;
            moved += (at_a[address] != at_b[address]) as usize;
        }
    }
    (common, moved)
}

/// Branch and bound changes the whole-window search's order a lot (it sets aside most of the
/// window): the positions both searches reach come at other trial indices, and draw the same.
#[test]
fn a_tree_position_draws_the_same_primitives_with_branch_and_bound_on_or_off() {
    let (mut common, mut moved, mut cuts) = (0, 0, 0);
    for seed in 0..4 {
        let run = |bnb| {
            plan(
                Pits::new(ControlSpace::Discrete { count: 5 }),
                traced(8, 2, seed, Commit::Best, bnb),
            )
        };
        let (with, without) = (run(true), run(false));
        let (c, m) = compare(&with, &without);
        common += c;
        moved += m;
        cuts += with.stats.bound_cuts;
    }
    assert!(cuts > 100, "branch and bound set {cuts} nodes aside");
    assert!(moved > 300, "{moved} of {common} common expansions moved");
}

/// Another v_retry reorders the continuous search (nodes are retried sooner or later); the
/// positions both reach draw the same targets.
#[test]
fn a_tree_position_draws_the_same_targets_whatever_the_retry_penalty() {
    let space = ControlSpace::Continuous {
        lo: vec![0.0],
        hi: vec![1.0],
    };
    let (mut common, mut moved) = (0, 0);
    for seed in 0..30 {
        let run = |v_retry| {
            let mut config = traced(40, 4, seed, Commit::First, true);
            config.own.v_retry = v_retry;
            plan(Pits::new(space.clone()), config)
        };
        let (c, m) = compare(&run(-4.0), &run(-0.5));
        common += c;
        moved += m;
    }
    assert!(moved > 50, "{moved} of {common} common expansions moved");
}

/// Every trial's input is the uniform box's draw from the stream of its address: expansion k
/// of the node at address a draws from a generator seeded with key(a . k).
#[test]
fn every_trial_draws_from_the_stream_of_its_address() {
    let space = ControlSpace::Continuous {
        lo: vec![-2.5, 0.0],
        hi: vec![2.5, 1.0],
    };
    let r = plan(
        Pits::new(space.clone()),
        traced(150, 4, 11, Commit::First, true),
    );
    let uniform = UniformBox::new(&space).unwrap();
    let mut key: HashMap<u64, NodeKey> = HashMap::from([(0, NodeKey::root(11))]);
    let mut expansions: HashMap<u64, u32> = HashMap::new();
    let trials = &r.trace.as_ref().unwrap().trials;
    assert!(trials.len() > 100);
    for record in trials {
        let k = expansions.entry(record.parent).or_insert(0);
        let node = key[&record.parent];
        let view = NodeView {
            key: node,
            depth: record.parent_depth,
            expansions: *k,
            value: 0.0,
            input: None,
        };
        let drawn = Sampler::draw(&uniform, &mut (), &view, &mut node.child(*k).rng());
        assert_eq!(
            drawn.as_ref(),
            Some(&record.input),
            "trial {}",
            record.trial
        );
        if let TrialOutcome::Survived { child, .. } = record.outcome {
            key.insert(child, node.child(*k));
        }
        *k += 1;
    }
}

/// Pins the stream derivation: a change to the key mixing or the generator changes every plan.
#[test]
fn golden_node_keys_and_streams() {
    use rand::RngExt;
    let root = NodeKey::root(42);
    let u: f64 = root.child(0).rng().random();
    assert_eq!(root.0, 0xbdd7_3226_2feb_6e95);
    assert_eq!(root.child(0).0, 0x6310_bf04_d820_7f46);
    assert_eq!(root.child(0).child(1).0, 0x551f_a157_c7e9_d792);
    assert_eq!(u, 0.24001107379499353);
}

/// Seeds do not share subtrees: the keys of the first expansions of the start and of the chains
/// of first children below them are all distinct across seeds (the earlier mixing gave
/// expansion `seed` of every seed's start the same key, and its first children that key again).
#[test]
fn no_two_seeds_share_a_node_key() {
    let mut seen = std::collections::HashMap::new();
    for seed in 0..64u64 {
        let root = NodeKey::root(seed);
        assert!(seen.insert(root.0, (seed, u32::MAX, 0)).is_none());
        for k in 0..64u32 {
            let mut key = root.child(k);
            for depth in 1..=20 {
                if let Some(other) = seen.insert(key.0, (seed, k, depth)) {
                    panic!("seed {seed}, expansion {k}, depth {depth} has the key of {other:?}");
                }
                key = key.child(0);
            }
        }
    }
}
