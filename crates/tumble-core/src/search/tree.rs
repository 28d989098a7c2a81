//! The search tree: nodes in an arena with a free list, child lists, and commitment (re-rooting
//! with the other subtrees discarded). Which nodes are to be expanded is the frontier's.

use super::sampler::{NodeKey, NodeMemo, NodeView};
use super::Input;

/// Index of a node in the arena.
pub(crate) type Slot = u32;

pub(crate) struct Node<S> {
    /// Unique over the whole plan, in creation order; the start is 0.
    pub id: u64,
    /// The node's address in the tree, hashed: the seed of its expansions' random streams.
    pub key: NodeKey,
    pub state: S,
    /// Stages from the start.
    pub depth: u32,
    /// v_eval, including the retry term.
    pub score: f64,
    /// f(x) + g(depth) as the problem scored it: the score without the retry term.
    pub value: f64,
    /// Set aside by branch and bound: out of the heap, on the frontier's shelf, until revived.
    pub shelved: bool,
    /// Expansions of this node, survived or not.
    pub n_children: u32,
    pub parent: Option<Slot>,
    /// The input that produced this node from its parent; `None` for the start, and for a
    /// root after a commitment (the plan holds its input then).
    pub input: Option<Input>,
    /// Surviving children still in the tree.
    pub children: Vec<Slot>,
    /// The sampler's state for this node.
    pub memo: NodeMemo,
    /// The sampler has no input left for it: the node has left the heap for good.
    pub exhausted: bool,
    /// Exhausted, and every child in the tree dead too: nothing below it can ever be expanded.
    pub dead: bool,
}

impl<S> Node<S> {
    /// What the sampler may read about the node; `committed` is the input that made it when
    /// the plan holds it (a root after a commitment).
    pub fn view<'a>(&'a self, committed: Option<&'a Input>) -> NodeView<'a> {
        NodeView {
            key: self.key,
            depth: self.depth,
            expansions: self.n_children,
            value: self.value,
            input: self.input.as_ref().or(committed),
        }
    }
}

pub(crate) struct Tree<S> {
    slots: Vec<Option<Node<S>>>,
    free: Vec<Slot>,
    live: usize,
    root: Slot,
    next_id: u64,
}

impl<S> Tree<S> {
    /// A tree of one node, the start, at depth 0 with id 0.
    pub fn new(state: S, score: f64, key: NodeKey) -> Self {
        let mut tree = Tree {
            slots: Vec::new(),
            free: Vec::new(),
            live: 0,
            root: 0,
            next_id: 0,
        };
        tree.root = tree.alloc(state, 0, score, key, None, None);
        tree
    }

    fn alloc(
        &mut self,
        state: S,
        depth: u32,
        score: f64,
        key: NodeKey,
        parent: Option<Slot>,
        input: Option<Input>,
    ) -> Slot {
        let node = Node {
            id: self.next_id,
            key,
            state,
            depth,
            score,
            value: score,
            shelved: false,
            n_children: 0,
            parent,
            input,
            children: Vec::new(),
            memo: NodeMemo::default(),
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

    /// Adds a surviving child of `parent`, made by its expansion number `parent.n_children`
    /// (so call this before the expansion is counted).
    pub fn insert(&mut self, parent: Slot, state: S, score: f64, input: Input) -> Slot {
        let p = self.node(parent);
        let (depth, key) = (p.depth + 1, p.key.child(p.n_children));
        let slot = self.alloc(state, depth, score, key, Some(parent), Some(input));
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

    /// The root's node.
    pub fn root_node(&self) -> &Node<S> {
        self.node(self.root)
    }

    pub fn live(&self) -> usize {
        self.live
    }

    /// The id the next node will have.
    pub fn next_id(&self) -> u64 {
        self.next_id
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

    /// Live nodes, in arena order.
    pub fn iter(&self) -> impl Iterator<Item = (Slot, &Node<S>)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, n)| n.as_ref().map(|n| (i as Slot, n)))
    }

    /// Makes the root's child on the path to `towards` the root, frees the old root and every
    /// other subtree, and returns the new root's input (the committed stage).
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

        self.root = next;
        let root = self.node_mut(next);
        root.parent = None;
        root.input.take().expect("a non-root node has an input")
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
