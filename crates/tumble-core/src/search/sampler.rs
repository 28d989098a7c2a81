//! Figure 5's step 2, `rand_input = generate_input()`, as a plug-in: a sampler draws a node's
//! next input from that expansion's own random stream, and keeps what it needs per node.
//!
//! Streams. Every expansion has an address in the tree: the expansion numbers from the start
//! (expansion k of the start is (k), expansion j of the child it made is (k, j), ...; pruned
//! expansions count). Its key is
//!
//! ```text
//! key(start)  = splitmix64(seed)
//! key(a . k)  = splitmix64(splitmix64(key(a)) ^ k)
//! ```
//!
//! (The parent's key is mixed before the expansion number joins it. An earlier form,
//! `splitmix64(key(a) ^ splitmix64(k))`, collapsed: expansion `seed` of the start had the key
//! `splitmix64(0)` whatever the seed, and so did the first child of a node with that key, so
//! every seed shared one subtree of identical draws.)
//!
//! The draw of expansion a . k uses a generator seeded with key(a . k) alone, and the child it
//! makes, if it survives, keeps that key as its own. A sampler's per-node memo changes only
//! with its own node's draws. So a tree position draws the same inputs whatever order the
//! search expands the tree in (branch and bound on or off, another commitment rule, several
//! threads): nothing is dealt from a stream the whole search shares.
//!
//! Per-node state. A [`Sampler`] names the type it keeps per node ([`Sampler::NodeMemo`]); the
//! tree stores it in the node, type-erased ([`NodeMemo`]), created from `Default` the first
//! time the sampler touches the node, and dropped with the node. A sampler sees its node's
//! earlier children through [`Sampler::observe`], called after every expansion with the input
//! and the outcome (the child's score, or the prune clause), including those that left no node.

use std::any::Any;

use rand::SeedableRng;
use serde_json::Value;

use super::{Input, TrialOutcome};

/// The generator of one expansion's stream: xoshiro256++ (a named algorithm, so its output is
/// fixed across rand versions), seeded from the expansion's key through splitmix64.
pub type NodeRng = rand::rngs::Xoshiro256PlusPlus;

/// A node's (or an expansion's) address in the tree, hashed: see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NodeKey(pub u64);

impl NodeKey {
    /// The start's key for a plan's seed.
    pub fn root(seed: u64) -> Self {
        NodeKey(splitmix64(seed))
    }

    /// The key of expansion `k` (from 0) of this node, and of the child it makes.
    pub fn child(self, k: u32) -> Self {
        NodeKey(splitmix64(splitmix64(self.0) ^ u64::from(k)))
    }

    /// The generator of this key's stream.
    pub fn rng(self) -> NodeRng {
        NodeRng::seed_from_u64(self.0)
    }
}

/// splitmix64's output function (Steele, Lea and Flood 2014): a bijection of u64 with good
/// avalanche, after adding the golden-ratio increment.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// What a sampler may read about the node it draws for.
#[derive(Clone, Copy, Debug)]
pub struct NodeView<'a> {
    /// The node's key (its address in the tree).
    pub key: NodeKey,
    /// Stages from the start.
    pub depth: u32,
    /// Expansions of the node so far: the number of the one being drawn.
    pub expansions: u32,
    /// f(x) + g(depth): the node's score without the retry term.
    pub value: f64,
    /// The input that made the node from its parent; `None` for the start.
    pub input: Option<&'a Input>,
}

/// A way to draw inputs (the control space it draws from is given when it is built).
pub trait Sampler {
    /// What the sampler keeps for each node; a node starts with the default, which should be
    /// cheap (it is made for every node the sampler is asked about).
    type NodeMemo: Default + Send + 'static;

    /// The sampler's settings, defaults filled in, for the plan's record.
    fn settings(&self) -> Value {
        Value::Object(Default::default())
    }

    /// The input of expansion `node.expansions` of the node, drawn from `rng`, that
    /// expansion's own stream; `None` when the node has no input left to try.
    fn draw(
        &self,
        memo: &mut Self::NodeMemo,
        node: &NodeView<'_>,
        rng: &mut NodeRng,
    ) -> Option<Input>;

    /// Whether the node has no input left, so that it leaves the heap at once; asked of a new
    /// node and after every expansion. Default: never (`draw` may still return `None`).
    fn exhausted(&self, _memo: &Self::NodeMemo, _node: &NodeView<'_>) -> bool {
        false
    }

    /// The outcome of the expansion just drawn from the node. Default: nothing kept.
    fn observe(
        &self,
        _memo: &mut Self::NodeMemo,
        _node: &NodeView<'_>,
        _input: &Input,
        _outcome: &TrialOutcome,
    ) {
    }
}

/// A node's sampler state, whatever the sampler: empty until the sampler first touches it.
#[derive(Default)]
pub struct NodeMemo(Option<Box<dyn Any + Send>>);

impl NodeMemo {
    fn get_mut<M: Default + Send + 'static>(&mut self) -> &mut M {
        let memo = self.0.get_or_insert_with(|| Box::new(M::default()));
        if !memo.is::<M>() {
            // one sampler serves a whole plan, so this never happens; start afresh if it does
            *memo = Box::new(M::default());
        }
        memo.downcast_mut::<M>()
            .unwrap_or_else(|| unreachable!("the memo was just made an M"))
    }

    /// The memo as the sampler's own type, once the sampler has touched the node.
    pub fn get<M: 'static>(&self) -> Option<&M> {
        self.0.as_ref().and_then(|m| m.downcast_ref::<M>())
    }
}

/// A sampler behind a pointer, its memos type-erased: what planners hold. Every [`Sampler`]
/// that is `Send + Sync` is one.
pub trait AnySampler: Send + Sync {
    fn settings(&self) -> Value;
    fn draw(&self, memo: &mut NodeMemo, node: &NodeView<'_>, rng: &mut NodeRng) -> Option<Input>;
    fn exhausted(&self, memo: &NodeMemo, node: &NodeView<'_>) -> bool;
    fn observe(
        &self,
        memo: &mut NodeMemo,
        node: &NodeView<'_>,
        input: &Input,
        outcome: &TrialOutcome,
    );
}

impl<T: Sampler + Send + Sync> AnySampler for T {
    fn settings(&self) -> Value {
        Sampler::settings(self)
    }

    fn draw(&self, memo: &mut NodeMemo, node: &NodeView<'_>, rng: &mut NodeRng) -> Option<Input> {
        Sampler::draw(self, memo.get_mut::<T::NodeMemo>(), node, rng)
    }

    fn exhausted(&self, memo: &NodeMemo, node: &NodeView<'_>) -> bool {
        match memo.get::<T::NodeMemo>() {
            Some(m) => Sampler::exhausted(self, m, node),
            None => Sampler::exhausted(self, &T::NodeMemo::default(), node),
        }
    }

    fn observe(
        &self,
        memo: &mut NodeMemo,
        node: &NodeView<'_>,
        input: &Input,
        outcome: &TrialOutcome,
    ) {
        Sampler::observe(self, memo.get_mut::<T::NodeMemo>(), node, input, outcome)
    }
}
