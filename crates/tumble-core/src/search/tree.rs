//! The search tree: nodes in an arena with a free list, child lists, a max-heap of expandable
//! nodes, the nodes branch and bound has set aside, and commitment (re-rooting with the other
//! subtrees discarded).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::Input;

/// Index of a node in the arena.
pub(crate) type Slot = u32;

pub(crate) struct Node<S> {
    /// Unique over the whole plan, in creation order; the start is 0.
    pub id: u64,
    pub state: S,
    /// Stages from the start.
    pub depth: u32,
    /// v_eval, including the retry term.
    pub score: f64,
    /// f(x) + g(depth) as the problem scored it: the score without the retry term.
    pub value: f64,
    /// Set aside by branch and bound: out of the heap, in the shelf, until revived.
    pub shelved: bool,
    /// Expansions of this node, survived or not.
    pub n_children: u32,
    pub parent: Option<Slot>,
    /// The input that produced this node from its parent; `None` for the root.
    pub input: Option<Input>,
    /// Surviving children still in the tree.
    pub children: Vec<Slot>,
    /// Discrete control spaces: primitives not yet tried; filled on the first expansion.
    pub untried: Option<Vec<usize>>,
    /// Every primitive tried: the node has left the heap for good.
    pub exhausted: bool,
    /// Exhausted, and every child in the tree dead too: nothing below it can ever be expanded.
    pub dead: bool,
}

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

/// The heap holds exactly the live, unexhausted, unshelved nodes not currently being expanded
/// (a node whose turn comes and that branch and bound sets aside moves to the shelf): a node is
/// popped to be expanded and pushed back with its new score, and the heap is rebuilt on every
/// commitment, so it never holds stale entries.
pub(crate) struct Tree<S> {
    slots: Vec<Option<Node<S>>>,
    free: Vec<Slot>,
    live: usize,
    root: Slot,
    next_id: u64,
    heap: BinaryHeap<Entry>,
    /// Nodes set aside by branch and bound; their `shelved` flag is set.
    shelf: Vec<Slot>,
}

impl<S> Tree<S> {
    /// A tree of one node, the start, at depth 0 with id 0 (not yet in the heap).
    pub fn new(state: S, score: f64) -> Self {
        let mut tree = Tree {
            slots: Vec::new(),
            free: Vec::new(),
            live: 0,
            root: 0,
            next_id: 0,
            heap: BinaryHeap::new(),
            shelf: Vec::new(),
        };
        tree.root = tree.alloc(state, 0, score, None, None);
        tree
    }

    fn alloc(
        &mut self,
        state: S,
        depth: u32,
        score: f64,
        parent: Option<Slot>,
        input: Option<Input>,
    ) -> Slot {
        let node = Node {
            id: self.next_id,
            state,
            depth,
            score,
            value: score,
            shelved: false,
            n_children: 0,
            parent,
            input,
            children: Vec::new(),
            untried: None,
            exhausted: false,
            dead: false,
        };
        self.next_id += 1;
        self.live += 1;
        match self.free.pop() {
            Some(slot) => {
                self.slots[slot as usize] = Some(node);
                slot
            }
            None => {
                self.slots.push(Some(node));
                (self.slots.len() - 1) as Slot
            }
        }
    }

    /// Adds a surviving child of `parent` (not yet in the heap).
    pub fn insert(&mut self, parent: Slot, state: S, score: f64, input: Input) -> Slot {
        let depth = self.node(parent).depth + 1;
        let slot = self.alloc(state, depth, score, Some(parent), Some(input));
        self.node_mut(parent).children.push(slot);
        slot
    }

    pub fn node(&self, slot: Slot) -> &Node<S> {
        self.slots[slot as usize].as_ref().expect("live slot")
    }

    pub fn node_mut(&mut self, slot: Slot) -> &mut Node<S> {
        self.slots[slot as usize].as_mut().expect("live slot")
    }

    pub fn root(&self) -> Slot {
        self.root
    }

    pub fn live(&self) -> usize {
        self.live
    }

    pub fn heap_len(&self) -> usize {
        self.heap.len()
    }

    pub fn shelf_len(&self) -> usize {
        self.shelf.len()
    }

    /// Marks `slot` dead if it is exhausted and all its children are dead, and so on up the
    /// tree; returns the highest value among the nodes that died (-inf if none did).
    pub fn settle_dead(&mut self, slot: Slot) -> f64 {
        let mut died = f64::NEG_INFINITY;
        let mut at = Some(slot);
        while let Some(s) = at {
            let n = self.node(s);
            if n.dead || !n.exhausted || !n.children.iter().all(|&c| self.node(c).dead) {
                break;
            }
            died = died.max(n.value);
            at = n.parent;
            self.node_mut(s).dead = true;
        }
        died
    }

    /// The highest value of a live node that is not dead (-inf if every node is).
    pub fn best_open_value(&self) -> f64 {
        self.iter()
            .filter(|(_, n)| !n.dead)
            .map(|(_, n)| n.value)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Sets a node aside (out of the heap; it must not be in it).
    pub fn shelve(&mut self, slot: Slot) {
        let node = self.node_mut(slot);
        debug_assert!(!node.shelved && !node.exhausted);
        node.shelved = true;
        self.shelf.push(slot);
    }

    /// Empties the shelf: the set-aside nodes, their flags cleared, for the caller to push back
    /// or shelve again.
    pub fn take_shelf(&mut self) -> Vec<Slot> {
        let shelf = std::mem::take(&mut self.shelf);
        for &slot in &shelf {
            self.node_mut(slot).shelved = false;
        }
        shelf
    }

    /// Live nodes, in arena order.
    pub fn iter(&self) -> impl Iterator<Item = (Slot, &Node<S>)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, n)| n.as_ref().map(|n| (i as Slot, n)))
    }

    pub fn push(&mut self, slot: Slot) {
        let node = self.node(slot);
        debug_assert!(!node.exhausted);
        self.heap.push(Entry {
            score: node.score,
            id: node.id,
            slot,
        });
    }

    /// Removes and returns the node with the highest score (ties: the larger id).
    pub fn pop_best(&mut self) -> Option<Slot> {
        self.heap.pop().map(|e| e.slot)
    }

    /// The node `pop_best` would return.
    pub fn peek_best(&self) -> Option<Slot> {
        self.heap.peek().map(|e| e.slot)
    }

    /// Makes the root's child on the path to `towards` the root, frees the old root and every
    /// other subtree, rebuilds the heap, and returns the new root's input (the committed stage).
    pub fn commit_towards(&mut self, towards: Slot) -> Input {
        let old_root = self.root;
        let mut next = towards;
        while let Some(parent) = self.node(next).parent {
            if parent == old_root {
                break;
            }
            next = parent;
        }
        assert_ne!(next, old_root, "commitment needs a node below the root");

        let children = std::mem::take(&mut self.node_mut(old_root).children);
        for child in children.into_iter().filter(|&c| c != next) {
            self.free_subtree(child);
        }
        self.free_node(old_root);

        let root = self.node_mut(next);
        root.parent = None;
        let input = root.input.take().expect("a non-root node has an input");
        self.root = next;
        self.rebuild_heap();
        input
    }

    fn free_node(&mut self, slot: Slot) -> Node<S> {
        let node = self.slots[slot as usize].take().expect("live slot");
        self.free.push(slot);
        self.live -= 1;
        node
    }

    fn free_subtree(&mut self, top: Slot) {
        let mut stack = vec![top];
        while let Some(slot) = stack.pop() {
            let node = self.free_node(slot);
            stack.extend(node.children);
        }
    }

    fn rebuild_heap(&mut self) {
        // Shelved nodes of the discarded subtrees are gone; their slots are empty until the
        // next allocation, which comes after this.
        let slots = &self.slots;
        self.shelf.retain(|&s| slots[s as usize].is_some());
        let mut entries = std::mem::take(&mut self.heap).into_vec();
        entries.clear();
        entries.extend(
            self.iter()
                .filter(|(_, n)| !n.exhausted && !n.shelved)
                .map(|(slot, n)| Entry {
                    score: n.score,
                    id: n.id,
                    slot,
                }),
        );
        self.heap = BinaryHeap::from(entries);
    }

    /// Whether `slot` holds a live node.
    pub fn contains(&self, slot: Slot) -> bool {
        self.slots.get(slot as usize).is_some_and(|n| n.is_some())
    }

    /// The primitives from the root (exclusive) down to `slot` (`usize::MAX` for an input that
    /// is not a primitive): a key that orders paths independently of the search's order.
    pub fn primitives(&self, slot: Slot) -> Vec<usize> {
        self.path_inputs(slot)
            .into_iter()
            .map(|i| match i {
                Input::Primitive(k) => k,
                Input::Targets(_) => usize::MAX,
            })
            .collect()
    }

    /// Inputs from the root (exclusive) down to `slot`.
    pub fn path_inputs(&self, slot: Slot) -> Vec<Input> {
        let mut inputs = Vec::new();
        let mut at = slot;
        while let Some(parent) = self.node(at).parent {
            inputs.push(
                self.node(at)
                    .input
                    .clone()
                    .expect("a non-root node has an input"),
            );
            at = parent;
        }
        inputs.reverse();
        inputs
    }

    /// The deepest live node; ties: the higher score, then the larger id.
    pub fn deepest(&self) -> Slot {
        self.iter()
            .max_by(|(_, a), (_, b)| {
                a.depth
                    .cmp(&b.depth)
                    .then(a.score.total_cmp(&b.score))
                    .then(a.id.cmp(&b.id))
            })
            .map(|(slot, _)| slot)
            .expect("the root is always live")
    }
}
