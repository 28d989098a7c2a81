//! The best-first search controller of the paper's Figure 5, as a stepping planner.

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::tree::{Node, Slot, Tree};
use super::{
    Commit, CommitRecord, Control, Limit, ControlSpace, Expansion, Infeasibility, Input, PlanResult,
    Problem, Progress, SearchError, Settings, Stats, Status, Trace, TrialOutcome, TrialRecord,
};

/// A node of the live tree, for inspection.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeInfo {
    pub id: u64,
    pub parent: Option<u64>,
    /// Stages from the start.
    pub depth: u32,
    /// v_eval, including the retry term.
    pub score: f64,
    /// Expansions of this node, survived or not.
    pub n_children: u32,
    /// Every primitive tried (discrete control spaces): the node has left the heap.
    pub exhausted: bool,
    /// Set aside by branch and bound (out of the heap until revived).
    pub set_aside: bool,
    /// The input that produced it from its parent; `None` for the root.
    pub input: Option<Input>,
}

/// The paper's planner. `new` evaluates the start; each `step` runs one trial; `run` loops
/// until the plan ends.
pub struct BestFirst<P: Problem> {
    problem: P,
    settings: Settings,
    space: ControlSpace,
    rng: ChaCha8Rng,
    /// `None` only when the start was rejected.
    tree: Option<Tree<P::State>>,
    committed: Vec<Input>,
    /// The node that completed the plan.
    end: Option<Slot>,
    status: Option<Status>,
    infeasible: Option<Infeasibility>,
    stats: Stats,
    trace: Option<Trace>,
    started: Instant,
    /// Branch and bound's reference: the highest score without the retry term of a live node
    /// (the paper's "current maximum distance"; see the module documentation for the rule).
    best_value: f64,
    /// The whole-window search ([`Commit::Best`]): the best leaf of the window so far.
    leader: Option<Slot>,
}

impl<P: Problem> BestFirst<P> {
    /// Checks the settings and the control space and evaluates the start state.
    pub fn new(mut problem: P, settings: Settings) -> Result<Self, SearchError> {
        validate_settings(&settings)?;
        let space = problem.control_space().clone();
        validate_space(&space)?;
        if settings.commit == Commit::Best && matches!(space, ControlSpace::Continuous { .. }) {
            return Err(SearchError::Settings(
                "commit = best searches the whole window and needs a discrete control space \
                 (primitives): a node of a continuous space never runs out of inputs"
                    .into(),
            ));
        }
        let started = Instant::now();
        let stats = Stats {
            pruned_by_clause: vec![0; problem.clause_names().len()],
            ..Stats::default()
        };
        let start = problem.start();
        let mut search = BestFirst {
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            trace: settings.trace.then(Trace::default),
            problem,
            settings,
            space,
            tree: None,
            committed: Vec::new(),
            end: None,
            status: None,
            infeasible: None,
            stats,
            started,
            best_value: f64::NEG_INFINITY,
            leader: None,
        };
        search.stats.steps += start.steps();
        match start {
            Expansion::Survived { state, score, .. } if score.is_finite() => {
                let goal = search.problem.is_goal(&state, 0);
                let mut tree = Tree::new(state, score);
                let root = tree.root();
                search.best_value = score;
                if let Some(trace) = search.trace.as_mut() {
                    trace.start_score = Some(score);
                }
                search.stats.live_nodes = 1;
                search.stats.peak_live_nodes = 1;
                if search.settings.target_depth == 0 || goal {
                    search.stats.goal_reached = goal;
                    search.end = Some(root);
                    search.tree = Some(tree);
                    let capped = search.problem.has_goal() && !goal;
                    search.finish(if capped {
                        Status::BudgetExhausted
                    } else {
                        Status::Complete
                    });
                } else if matches!(search.space, ControlSpace::Discrete { count: 0 }) {
                    tree.node_mut(root).exhausted = true;
                    search.tree = Some(tree);
                    search.infeasible = Some(Infeasibility::Exhausted);
                    search.finish(Status::Infeasible);
                } else {
                    tree.push(root);
                    search.tree = Some(tree);
                }
            }
            Expansion::Pruned { clause, .. } => {
                search.infeasible = Some(Infeasibility::StartPruned { clause });
                search.finish(Status::Infeasible);
            }
            Expansion::Survived { .. } | Expansion::Failed { .. } => {
                search.infeasible = Some(Infeasibility::StartFailed);
                search.finish(Status::Infeasible);
            }
        }
        Ok(search)
    }

    /// Runs one trial; returns the status once the plan has ended (and on every later call).
    /// The trial and time budgets are checked here, before the trial.
    pub fn step(&mut self) -> Option<Status> {
        if self.status.is_some() {
            return self.status;
        }
        let budget = &self.settings.budget;
        let out_of_trials = budget
            .max_trials
            .is_some_and(|max| self.stats.trials >= max);
        let out_of_time = budget
            .max_seconds
            .is_some_and(|max| self.started.elapsed().as_secs_f64() >= max);
        let out_of_nodes = budget.max_live_nodes.is_some_and(|max| {
            self.tree.as_ref().is_some_and(|t| t.live() as u64 >= max)
        });
        let limit = if out_of_trials {
            Some(Limit::Trials)
        } else if out_of_time {
            Some(Limit::Seconds)
        } else if out_of_nodes {
            Some(Limit::LiveNodes)
        } else {
            None
        };
        if limit.is_some() {
            self.stats.limit = limit;
            return self.finish(Status::BudgetExhausted);
        }
        match self.settings.commit {
            Commit::First => self.step_first(),
            Commit::Best => self.step_best(),
        }
    }

    /// The depth at which the window ends: `depth_max + 1` below the root, or the target.
    fn horizon(&self) -> u32 {
        let tree = self.tree.as_ref().expect("a running plan has a tree");
        (tree.node(tree.root()).depth)
            .saturating_add(self.settings.depth_max)
            .saturating_add(1)
            .min(self.settings.target_depth)
    }

    /// One trial of Figure 5, committing as soon as a node passes the window.
    fn step_first(&mut self) -> Option<Status> {
        let bnb = self.settings.branch_and_bound;
        let horizon = self.horizon();

        // 1. best_node = choose_node(tree): the highest score, ties to the newer node. Branch
        //    and bound sets aside a chosen node that cannot reach the best score found within
        //    the window, and revives the set-aside nodes when nothing else is left.
        let best = loop {
            if let Some(slot) = self.pop_undominated(self.best_value, horizon) {
                break slot;
            }
            let tree = self.tree.as_mut().expect("a running plan has a tree");
            let revived = revive(&mut self.problem, tree, &mut self.best_value, horizon);
            assert!(
                revived > 0,
                "a running plan has an expandable or set-aside node"
            );
            self.stats.bound_revived += revived;
        };
        // 2.-6.: draw, simulate, evaluate, prune or insert, charge the retry
        let child = self.trial(best);
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        if !tree.node(best).exhausted {
            tree.push(best);
        } else if bnb && child.is_none() && tree.settle_dead(best) >= self.best_value {
            // The best score was in a branch that just died: it no longer bounds anything.
            self.best_value = tree.best_open_value();
            self.stats.bound_revived += recheck(&mut self.problem, tree, self.best_value, horizon);
        }

        let mut ending = None;
        if let Some(child) = child {
            let depth = tree.node(child).depth;
            self.best_value = self.best_value.max(tree.node(child).value);
            self.admit(child, self.best_value, horizon);

            // 7. if (depth(tree) > depth_max): commit the root's child on the path to new_node.
            //    Only a new node can deepen the tree, so checking it is checking the tree.
            let root_depth = self.tree.as_ref().map_or(0, |t| t.node(t.root()).depth);
            if depth - root_depth > self.settings.depth_max {
                self.commit_towards(child);
                if bnb {
                    // the best node may have been in a discarded subtree; the horizon moved on
                    let horizon = self.horizon();
                    let tree = self.tree.as_mut().expect("a running plan has a tree");
                    self.best_value = tree.best_open_value();
                    self.stats.bound_revived +=
                        recheck(&mut self.problem, tree, self.best_value, horizon);
                }
            }
            // The plan is complete once a feasible path reaches the requested number of stages
            // or a goal.
            let tree = self.tree.as_ref().expect("a running plan has a tree");
            let goal = self.problem.is_goal(&tree.node(child).state, depth);
            if goal || depth >= self.settings.target_depth {
                ending = Some(self.end_at(child, goal));
            }
        }
        let tree = self.tree.as_ref().expect("a running plan has a tree");
        if ending.is_none() && tree.heap_len() == 0 && tree.shelf_len() == 0 {
            self.infeasible = Some(Infeasibility::Exhausted);
            ending = Some(Status::Infeasible);
        }
        self.stats.live_nodes = tree.live() as u64;
        match ending {
            Some(status) => self.finish(status),
            None => None,
        }
    }

    /// One trial of the whole-window search ([`Commit::Best`]): nodes above the horizon are
    /// expanded until done; a child at the horizon is a leaf, held out of the heap until the
    /// window moves on. Branch and bound's reference is the best leaf's score: a node whose
    /// bound for the stages left to the horizon is below it cannot beat it and is set aside
    /// for this window. When the heap is empty the window ends (`end_window`). A stage that
    /// reaches a goal ends the plan at once.
    fn step_best(&mut self) -> Option<Status> {
        let horizon = self.horizon();
        let tree = self.tree.as_ref().expect("a running plan has a tree");
        let incumbent = self
            .leader
            .map_or(f64::NEG_INFINITY, |s| tree.node(s).value);
        let Some(best) = self.pop_undominated(incumbent, horizon) else {
            return self.end_window();
        };
        let child = self.trial(best);
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        if !tree.node(best).exhausted {
            tree.push(best);
        }
        if let Some(child) = child {
            let (depth, value) = (tree.node(child).depth, tree.node(child).value);
            if depth >= horizon {
                // equal scores go to the smaller sequence of primitives: the leader does not
                // depend on the order the window was searched in
                let leads = match self.leader {
                    None => true,
                    Some(l) => {
                        value > incumbent
                            || (value == incumbent && tree.primitives(child) < tree.primitives(l))
                    }
                };
                if leads {
                    self.leader = Some(child);
                }
            } else {
                self.admit(child, incumbent, horizon);
            }
            // a goal ends the plan as soon as a stage reaches it, as in Figure 5's search
            let tree = self.tree.as_ref().expect("a running plan has a tree");
            if self.problem.is_goal(&tree.node(child).state, depth) {
                self.stats.live_nodes = tree.live() as u64;
                let status = self.end_at(child, true);
                return self.finish(status);
            }
        }
        let tree = self.tree.as_ref().expect("a running plan has a tree");
        self.stats.live_nodes = tree.live() as u64;
        if tree.heap_len() == 0 {
            return self.end_window();
        }
        None
    }

    /// Pops the highest-scoring node that branch and bound, against `reference`, does not set
    /// aside (setting aside those it does); `None` when the heap is empty.
    fn pop_undominated(&mut self, reference: f64, horizon: u32) -> Option<Slot> {
        let bnb = self.settings.branch_and_bound;
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        while let Some(slot) = tree.pop_best() {
            if bnb && dominated(&mut self.problem, tree, reference, horizon, slot) {
                tree.shelve(slot);
                self.stats.bound_cuts += 1;
            } else {
                return Some(slot);
            }
        }
        None
    }

    /// Puts a new node in the heap, or sets it aside when branch and bound, against
    /// `reference`, rules it out.
    fn admit(&mut self, slot: Slot, reference: f64, horizon: u32) {
        let bnb = self.settings.branch_and_bound;
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        if bnb && dominated(&mut self.problem, tree, reference, horizon, slot) {
            tree.shelve(slot);
            self.stats.bound_cuts += 1;
        } else {
            tree.push(slot);
        }
    }

    /// The whole window is searched ([`Commit::Best`]). With a leaf at the horizon: the plan
    /// ends there if the horizon is the target depth; otherwise the root's child on the path to
    /// the best leaf is committed, and every node of the kept subtree that is not done (the old
    /// leaves, the set-aside nodes) returns to the heap for the next window. With none, no path
    /// crosses the window: the plan is infeasible.
    fn end_window(&mut self) -> Option<Status> {
        let Some(leaf) = self.leader.take() else {
            self.infeasible = Some(Infeasibility::Exhausted);
            return self.finish(Status::Infeasible);
        };
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        if tree.node(leaf).depth >= self.settings.target_depth {
            let status = self.end_at(leaf, false);
            return self.finish(status);
        }
        // the set-aside nodes of the kept subtree return with the new window
        let shelved = tree.take_shelf();
        self.commit_towards(leaf);
        let tree = self.tree.as_ref().expect("a running plan has a tree");
        let slots = shelved.iter().filter(|&&s| tree.contains(s)).count();
        self.stats.bound_revived += slots as u64;
        self.stats.live_nodes = tree.live() as u64;
        None
    }

    /// Commits the root's child on the path to `towards` (Figure 5's step 7).
    fn commit_towards(&mut self, towards: Slot) {
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        self.committed.push(tree.commit_towards(towards));
        self.stats.committed += 1;
        if let Some(trace) = self.trace.as_mut() {
            let root = tree.node(tree.root());
            trace.commits.push(CommitRecord {
                trial: self.stats.trials.saturating_sub(1),
                root: root.id,
                root_depth: root.depth,
            });
        }
    }

    /// Marks the plan's end at `slot`, reached as a goal or at the target depth; returns the
    /// status (for a problem with a goal, the target depth without it is a cap).
    fn end_at(&mut self, slot: Slot, goal: bool) -> Status {
        self.stats.goal_reached = goal;
        self.end = Some(slot);
        if self.problem.has_goal() && !goal {
            Status::BudgetExhausted
        } else {
            Status::Complete
        }
    }

    /// Steps 2 to 6 of Figure 5 on the chosen node: draw an input, simulate the stage, score
    /// it, prune it or insert the child (not yet in the heap), and charge the chosen node the
    /// retry term, whether or not the child survived. Returns the child if it entered the tree.
    fn trial(&mut self, best: Slot) -> Option<Slot> {
        let v_retry = self.settings.v_retry;
        let tree = self.tree.as_mut().expect("a running plan has a tree");
        // 2. rand_input = generate_input()
        let input = draw_input(&mut self.rng, &self.space, tree.node_mut(best));
        // 3. new_node = simulate(state(best_node), rand_input)
        let parent_id = tree.node(best).id;
        let parent_depth = tree.node(best).depth;
        let depth = parent_depth + 1;
        let clock = Instant::now();
        let expansion = self.problem.expand(&tree.node(best).state, &input, depth);
        self.stats.expand_seconds += clock.elapsed().as_secs_f64();

        let trial = self.stats.trials;
        self.stats.trials += 1;
        self.stats.trial_depths.push(depth);
        let d = depth as usize;
        if self.stats.depth_histogram.len() <= d {
            self.stats.depth_histogram.resize(d + 1, 0);
        }
        self.stats.depth_histogram[d] += 1;
        self.stats.steps += expansion.steps();
        let traced_input = self.trace.as_ref().map(|_| input.clone());

        // 4. new_node.score = evaluate(state(new_node), depth(new_node)):
        //      v_eval = f(x) + g(n_depth) + n_children * v_retry, with n_children = 0 for a new
        //      node, so the problem's f(x) + g(depth) is the whole score.
        // 5. if (test_prune(new_node)) delete(new_node) else insert(new_node, tree)
        //    A survived stage with a non-finite score is numerical trouble, not a node.
        let (child, outcome) = match expansion {
            Expansion::Survived { state, score, .. } if score.is_finite() => {
                if self.settings.branch_and_bound {
                    let parent = &tree.node(best).state;
                    // a one-stage check on the stages tried, with room for round-off: a count
                    // above zero shows the bound is not conservative; zero does not prove it is
                    let beaten = |b: f64| score > b + 1e-9 * b.abs().max(1.0);
                    if matches!(self.problem.bound(parent, parent_depth, 1), Some(b) if beaten(b)) {
                        self.stats.bound_exceeded += 1;
                    }
                }
                let child = tree.insert(best, state, score, input);
                let id = tree.node(child).id;
                self.stats.survived += 1;
                self.stats.max_depth = self.stats.max_depth.max(depth);
                self.stats.peak_live_nodes = self.stats.peak_live_nodes.max(tree.live() as u64);
                (Some(child), TrialOutcome::Survived { child: id, score })
            }
            Expansion::Survived { .. } | Expansion::Failed { .. } => {
                self.stats.failed += 1;
                (None, TrialOutcome::Failed)
            }
            Expansion::Pruned { clause, .. } => {
                if self.stats.pruned_by_clause.len() <= clause {
                    self.stats.pruned_by_clause.resize(clause + 1, 0);
                }
                self.stats.pruned_by_clause[clause] += 1;
                (None, TrialOutcome::Pruned { clause })
            }
        };

        // 6. best_node.score = best_node.score + v_retry, whether or not the child survived:
        //    the n_children * v_retry term, one expansion at a time.
        let node = tree.node_mut(best);
        node.score += v_retry;
        node.n_children += 1;

        if let (Some(trace), Some(input)) = (self.trace.as_mut(), traced_input) {
            trace.trials.push(TrialRecord {
                trial,
                parent: parent_id,
                parent_depth,
                input,
                outcome,
            });
        }
        child
    }

    /// Runs trials until the plan ends; checks the interrupt flag before every trial and calls
    /// the progress callback about every `control.progress_interval` and once at the end.
    pub fn run(&mut self, control: &mut Control<'_>) -> Status {
        let mut last_report = Instant::now();
        let status = loop {
            if let Some(status) = self.status {
                break status;
            }
            if control.interrupted() {
                self.finish(Status::Interrupted);
                continue;
            }
            if self.step().is_some() {
                continue;
            }
            if let Some(callback) = control.progress.as_mut() {
                if last_report.elapsed() >= control.progress_interval {
                    last_report = Instant::now();
                    if !callback(&self.progress()) {
                        self.finish(Status::Interrupted);
                    }
                }
            }
        };
        if let Some(callback) = control.progress.as_mut() {
            callback(&self.progress());
        }
        status
    }

    fn finish(&mut self, status: Status) -> Option<Status> {
        self.status = Some(status);
        self.stats.wall_seconds = self.started.elapsed().as_secs_f64();
        self.stats.live_nodes = self.tree.as_ref().map_or(0, |t| t.live() as u64);
        self.status
    }

    /// How the plan ended; `None` while it runs.
    pub fn status(&self) -> Option<Status> {
        self.status
    }

    pub fn infeasibility(&self) -> Option<&Infeasibility> {
        self.infeasible.as_ref()
    }

    /// Counters so far; `wall_seconds` is set when the plan ends.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    pub fn trace(&self) -> Option<&Trace> {
        self.trace.as_ref()
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    pub fn problem(&self) -> &P {
        &self.problem
    }

    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.problem
    }

    pub fn progress(&self) -> Progress {
        Progress {
            trials: self.stats.trials,
            best_depth: self.stats.max_depth,
            target_depth: self.settings.target_depth,
            committed: self.stats.committed,
            live_nodes: self.stats.live_nodes,
            elapsed_seconds: self.started.elapsed().as_secs_f64(),
        }
    }

    /// Inputs committed so far, from the start.
    pub fn committed(&self) -> &[Input] {
        &self.committed
    }

    /// The node the path ends at: the completing node, else the deepest live node (ties: the
    /// higher score, then the newer id).
    fn end_slot(&self) -> Option<Slot> {
        let tree = self.tree.as_ref()?;
        Some(self.end.unwrap_or_else(|| tree.deepest()))
    }

    /// The path from the start: committed inputs, then the tree path to the complete node or,
    /// while incomplete, to the deepest live node.
    pub fn path(&self) -> Vec<Input> {
        let mut inputs = self.committed.clone();
        if let (Some(tree), Some(end)) = (self.tree.as_ref(), self.end_slot()) {
            inputs.extend(tree.path_inputs(end));
        }
        inputs
    }

    /// The state at the end of `path()`.
    pub fn end_state(&self) -> Option<&P::State> {
        Some(&self.tree.as_ref()?.node(self.end_slot()?).state)
    }

    /// The root's state: the start replayed through `committed()`.
    pub fn root_state(&self) -> Option<&P::State> {
        let tree = self.tree.as_ref()?;
        Some(&tree.node(tree.root()).state)
    }

    pub fn root_id(&self) -> Option<u64> {
        let tree = self.tree.as_ref()?;
        Some(tree.node(tree.root()).id)
    }

    /// Id of the node the next trial expands (the paper's highlighted score).
    pub fn next_node(&self) -> Option<u64> {
        if self.status.is_some() {
            return None;
        }
        let tree = self.tree.as_ref()?;
        tree.peek_best().map(|slot| tree.node(slot).id)
    }

    pub fn live_nodes(&self) -> usize {
        self.tree.as_ref().map_or(0, |t| t.live())
    }

    /// The live tree, ordered by id.
    pub fn nodes(&self) -> Vec<NodeInfo> {
        let Some(tree) = self.tree.as_ref() else {
            return Vec::new();
        };
        let mut nodes: Vec<NodeInfo> = tree
            .iter()
            .map(|(_, n)| NodeInfo {
                id: n.id,
                parent: n.parent.map(|p| tree.node(p).id),
                depth: n.depth,
                score: n.score,
                n_children: n.n_children,
                exhausted: n.exhausted,
                set_aside: n.shelved,
                input: n.input.clone(),
            })
            .collect();
        nodes.sort_by_key(|n| n.id);
        nodes
    }

    /// (id, score) of every live node, ordered by id: a row of the paper's Figure 6.
    pub fn scores(&self) -> Vec<(u64, f64)> {
        self.nodes().into_iter().map(|n| (n.id, n.score)).collect()
    }

    /// The result so far; a plan still running reads as `Interrupted` (its caller stopped it).
    pub fn result(&self) -> PlanResult {
        let mut stats = self.stats.clone();
        if self.status.is_none() {
            stats.wall_seconds = self.started.elapsed().as_secs_f64();
        }
        PlanResult {
            status: self.status.unwrap_or(Status::Interrupted),
            infeasible: self.infeasible.clone(),
            inputs: self.path(),
            stats,
            trace: self.trace.clone(),
        }
    }

    pub fn into_result(self) -> PlanResult {
        self.into_parts().1
    }

    /// The problem back, and the result.
    pub fn into_parts(mut self) -> (P, PlanResult) {
        if self.status.is_none() {
            self.stats.wall_seconds = self.started.elapsed().as_secs_f64();
        }
        let result = PlanResult {
            status: self.status.unwrap_or(Status::Interrupted),
            infeasible: self.infeasible.take(),
            inputs: self.path(),
            stats: std::mem::take(&mut self.stats),
            trace: self.trace.take(),
        };
        (self.problem, result)
    }
}

/// Branch and bound: whether the node at `slot` cannot reach `best` by the window's horizon,
/// i.e. its bound for `horizon - depth` more stages is below `best`. A node whose own score is
/// `best` is never dominated; neither is a node without a bound or with a NaN bound.
fn dominated<P: Problem>(
    problem: &mut P,
    tree: &Tree<P::State>,
    best: f64,
    horizon: u32,
    slot: Slot,
) -> bool {
    let node = tree.node(slot);
    if node.value >= best {
        return false;
    }
    let remaining = horizon.saturating_sub(node.depth);
    matches!(problem.bound(&node.state, node.depth, remaining), Some(b) if b < best)
}

/// Branch and bound, after the best score fell: return to the heap the set-aside nodes it no
/// longer dominates. Returns how many came back.
fn recheck<P: Problem>(problem: &mut P, tree: &mut Tree<P::State>, best: f64, horizon: u32) -> u64 {
    let mut revived = 0;
    for slot in tree.take_shelf() {
        if dominated(problem, tree, best, horizon, slot) {
            tree.shelve(slot);
        } else {
            tree.push(slot);
            revived += 1;
        }
    }
    revived
}

/// Branch and bound, when the heap is empty: recompute the best score over the set-aside nodes
/// alone and return to the heap the node that holds it and every node it does not dominate.
/// Returns how many came back (at least one when any were set aside).
fn revive<P: Problem>(
    problem: &mut P,
    tree: &mut Tree<P::State>,
    best: &mut f64,
    horizon: u32,
) -> u64 {
    let shelf = tree.take_shelf();
    if shelf.is_empty() {
        return 0;
    }
    *best = shelf
        .iter()
        .map(|&s| tree.node(s).value)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut revived = 0;
    for slot in shelf {
        if dominated(problem, tree, *best, horizon, slot) {
            tree.shelve(slot);
        } else {
            tree.push(slot);
            revived += 1;
        }
    }
    revived
}

/// Draws an input uniformly from the control space for an expansion of `node`.
/// Continuous: component i is lo_i + (hi_i - lo_i) * u, u uniform in [0, 1), in component order.
/// Discrete: uniform among the primitives not yet tried from this node (without replacement:
/// the simulation is deterministic, so a repeat would only duplicate a child); the last one
/// marks the node exhausted.
fn draw_input<S>(rng: &mut ChaCha8Rng, space: &ControlSpace, node: &mut Node<S>) -> Input {
    match space {
        ControlSpace::Continuous { lo, hi } => Input::Targets(
            lo.iter()
                .zip(hi)
                .map(|(&lo, &hi)| lo + (hi - lo) * rng.random::<f64>())
                .collect(),
        ),
        ControlSpace::Discrete { count } => {
            let untried = node.untried.get_or_insert_with(|| (0..*count).collect());
            let k = rng.random_range(0..untried.len() as u64) as usize;
            let primitive = untried.swap_remove(k);
            if untried.is_empty() {
                node.exhausted = true;
                node.untried = Some(Vec::new());
            }
            Input::Primitive(primitive)
        }
    }
}

fn validate_settings(settings: &Settings) -> Result<(), SearchError> {
    if !settings.v_retry.is_finite() {
        return Err(SearchError::Settings(format!(
            "v_retry must be finite, got {}",
            settings.v_retry
        )));
    }
    if let Some(max) = settings.budget.max_seconds {
        if max.is_nan() || max < 0.0 {
            return Err(SearchError::Settings(format!(
                "budget.max_seconds must be >= 0, got {max}"
            )));
        }
    }
    Ok(())
}

fn validate_space(space: &ControlSpace) -> Result<(), SearchError> {
    if let ControlSpace::Continuous { lo, hi } = space {
        if lo.len() != hi.len() {
            return Err(SearchError::ControlSpace(format!(
                "lo has {} components but hi has {}",
                lo.len(),
                hi.len()
            )));
        }
        for (i, (&lo, &hi)) in lo.iter().zip(hi).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(SearchError::ControlSpace(format!(
                    "component {i}: need finite lo <= hi, got [{lo}, {hi}]"
                )));
            }
        }
    }
    Ok(())
}
