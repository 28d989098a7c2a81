//! The best-first search's frontier: the max-heap of nodes to expand (Figure 5's
//! `choose_node`), the nodes branch and bound has set aside, and the bound's reference value.
//!
//! Branch and bound (rule in `search/mod.rs`): with V the reference and H the horizon (the
//! window's last depth), a node at depth d is dominated when
//!
//! ```text
//! value(node) < V   and   bound(state, d, H - d) < V
//! ```
//!
//! A dominated node is set aside (on the shelf, out of the heap, kept in the tree) when it is
//! admitted and whenever its turn comes; it returns to the heap when V falls below its bound
//! (`recheck`), when nothing else is left (`revive`), or when the window moves on (`reset` after
//! a commitment of Figure 5's search, `new_window` in the whole-window search).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::tree::{Slot, Tree};
use super::Problem;

/// Heap entry: max score first; equal scores go to the larger id (the newer node).
#[derive(Clone, Copy, Debug)]
struct Entry {
    score: f64,
    id: u64,
    slot: Slot,
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.score
            .total_cmp(&other.score)
            .then(self.id.cmp(&other.id))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

/// The heap holds exactly the live, unexhausted, unshelved nodes not being expanded: a node is
/// popped to be expanded and pushed back with its new score, and the discarded nodes' entries
/// are dropped at every commitment, so it never holds stale entries.
pub(crate) struct Frontier {
    heap: BinaryHeap<Entry>,
    /// Nodes set aside by branch and bound; their `shelved` flag is set.
    shelf: Vec<Slot>,
    /// Branch and bound is on.
    bound: bool,
    /// V, the reference a node's bound must reach.
    reference: f64,
    /// H, the depth the bound looks ahead to.
    horizon: u32,
    /// Times a node was set aside.
    pub cuts: u64,
    /// Times a set-aside node returned to the heap.
    pub revived: u64,
}

impl Frontier {
    pub fn new(bound: bool, horizon: u32) -> Self {
        Frontier {
            heap: BinaryHeap::new(),
            shelf: Vec::new(),
            bound,
            reference: f64::NEG_INFINITY,
            horizon,
            cuts: 0,
            revived: 0,
        }
    }

    /// Nothing in the heap and nothing set aside.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty() && self.shelf.is_empty()
    }

    pub fn heap_is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    pub fn set_reference(&mut self, v: f64) {
        self.reference = v;
    }

    /// V = max(V, v): a new node's value (Figure 5's search).
    pub fn raise(&mut self, v: f64) {
        self.reference = self.reference.max(v);
    }

    pub fn set_horizon(&mut self, horizon: u32) {
        self.horizon = horizon;
    }

    /// The node `pop_best` would return.
    pub fn peek(&self) -> Option<Slot> {
        self.heap.peek().map(|e| e.slot)
    }

    /// Puts a node (back) in the heap with its current score.
    pub fn push<S>(&mut self, tree: &Tree<S>, slot: Slot) {
        let node = tree.node(slot);
        debug_assert!(!node.exhausted && !node.shelved);
        self.heap.push(Entry {
            score: node.score,
            id: node.id,
            slot,
        });
    }

    /// A new node: into the heap, or on the shelf when it is dominated.
    pub fn admit<P: Problem + ?Sized>(
        &mut self,
        tree: &mut Tree<P::State>,
        problem: &mut P,
        slot: Slot,
    ) {
        if self.dominated(tree, problem, slot) {
            self.shelve(tree, slot);
        } else {
            self.push(tree, slot);
        }
    }

    /// Pops the highest-scoring node that is not dominated, setting aside those that are;
    /// `None` when the heap is empty.
    pub fn pop_undominated<P: Problem + ?Sized>(
        &mut self,
        tree: &mut Tree<P::State>,
        problem: &mut P,
    ) -> Option<Slot> {
        while let Some(Entry { slot, .. }) = self.heap.pop() {
            if self.dominated(tree, problem, slot) {
                self.shelve(tree, slot);
            } else {
                return Some(slot);
            }
        }
        None
    }

    /// When the heap is empty (Figure 5's search): V becomes the best value on the shelf, and
    /// the node holding it and every node it does not dominate return to the heap. Whether any
    /// came back (at least one does when any were set aside).
    pub fn revive<P: Problem + ?Sized>(
        &mut self,
        tree: &mut Tree<P::State>,
        problem: &mut P,
    ) -> bool {
        if self.shelf.is_empty() {
            return false;
        }
        self.reference = self
            .shelf
            .iter()
            .map(|&s| tree.node(s).value)
            .fold(f64::NEG_INFINITY, f64::max);
        self.recheck(tree, problem);
        true
    }

    /// After `slot` ran out of inputs (Figure 5's search): if its branch died and held V, V
    /// falls to the best value of a node that is not dead and the shelf is rechecked.
    pub fn branch_ended<P: Problem + ?Sized>(
        &mut self,
        tree: &mut Tree<P::State>,
        problem: &mut P,
        slot: Slot,
    ) {
        if self.bound && tree.settle_dead(slot) >= self.reference {
            self.reset(tree, problem);
        }
    }

    /// V becomes the best value of a node that is not dead, and the shelf is rechecked: after
    /// a commitment discarded subtrees (Figure 5's search).
    pub fn reset<P: Problem + ?Sized>(&mut self, tree: &mut Tree<P::State>, problem: &mut P) {
        if self.bound {
            self.reference = tree.best_open_value();
            self.recheck(tree, problem);
        }
    }

    /// After a commitment of Figure 5's search: the heap and the shelf keep the kept
    /// subtree's nodes. Every expandable node of it is in the heap already (the expanded node
    /// and the new child were placed before the commitment), so dropping the discarded entries
    /// is enough.
    pub fn discard<S>(&mut self, tree: &Tree<S>) {
        // Nodes of the discarded subtrees are gone; their slots stay empty until the next
        // allocation, which comes after this.
        self.heap.retain(|e| tree.contains(e.slot));
        self.shelf.retain(|&s| tree.contains(s));
    }

    /// A new window of the whole-window search: every expandable node of the kept subtree
    /// enters the heap, the old window's leaves and set-aside nodes included.
    pub fn new_window<S>(&mut self, tree: &mut Tree<S>) {
        for slot in std::mem::take(&mut self.shelf) {
            if tree.contains(slot) {
                tree.node_mut(slot).shelved = false;
                self.revived += 1;
            }
        }
        let mut entries = std::mem::take(&mut self.heap).into_vec();
        entries.clear();
        entries.extend(
            tree.iter()
                .filter(|(_, n)| !n.exhausted)
                .map(|(slot, n)| Entry {
                    score: n.score,
                    id: n.id,
                    slot,
                }),
        );
        self.heap = BinaryHeap::from(entries);
        self.reference = f64::NEG_INFINITY;
    }

    /// Returns to the heap the set-aside nodes V no longer dominates.
    fn recheck<P: Problem + ?Sized>(&mut self, tree: &mut Tree<P::State>, problem: &mut P) {
        for slot in std::mem::take(&mut self.shelf) {
            tree.node_mut(slot).shelved = false;
            if self.dominated(tree, problem, slot) {
                tree.node_mut(slot).shelved = true;
                self.shelf.push(slot);
            } else {
                self.push(tree, slot);
                self.revived += 1;
            }
        }
    }

    fn shelve<S>(&mut self, tree: &mut Tree<S>, slot: Slot) {
        let node = tree.node_mut(slot);
        debug_assert!(!node.shelved && !node.exhausted);
        node.shelved = true;
        self.shelf.push(slot);
        self.cuts += 1;
    }

    /// Whether the node cannot reach V by the horizon. A node whose own value is V is never
    /// dominated; neither is one without a bound or with a NaN bound, nor any node when branch
    /// and bound is off.
    fn dominated<P: Problem + ?Sized>(
        &self,
        tree: &Tree<P::State>,
        problem: &mut P,
        slot: Slot,
    ) -> bool {
        if !self.bound {
            return false;
        }
        let node = tree.node(slot);
        if node.value >= self.reference {
            return false;
        }
        let remaining = self.horizon.saturating_sub(node.depth);
        matches!(problem.bound(&node.state, node.depth, remaining), Some(b) if b < self.reference)
    }
}
