//! The best-first search controller of the paper's Figure 5, as a stepping planner: `step` runs
//! one trial, steps 1 to 7; the frontier chooses, the sampler draws, the tree keeps.

use std::time::Instant;

use super::frontier::Frontier;
use super::registry::{ChosenSampler, SamplerSpec};
use super::sampler::NodeKey;
use super::tree::{Slot, Tree};
use super::{
    BestFirstSettings, Choice, Commit, CommitRecord, Control, ControlSpace, Expansion,
    Infeasibility, Input, PlanResult, PlannerRecord, Problem, Progress, SearchError, Settings,
    Stats, Status, Trace, TrialOutcome, TrialRecord,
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
    /// The sampler has no input left for it: the node has left the heap.
    pub exhausted: bool,
    /// Set aside by branch and bound (out of the heap until revived).
    pub set_aside: bool,
    /// The input that produced it from its parent; `None` for the start.
    pub input: Option<Input>,
}

/// What evaluating the start gave: a search to step or run, or a plan already over because the
/// start was rejected (infeasible; no tree).
pub enum Opened<P: Problem> {
    Search(BestFirst<P>),
    Rejected(PlanResult),
}

impl<P: Problem> Opened<P> {
    /// The search, if the start was accepted.
    pub fn search(self) -> Option<BestFirst<P>> {
        match self {
            Opened::Search(search) => Some(search),
            Opened::Rejected(_) => None,
        }
    }
}

/// The paper's planner on an accepted start. Each `step` runs one trial; `run` loops until the
/// plan ends.
pub struct BestFirst<P: Problem> {
    problem: P,
    settings: Settings,
    own: BestFirstSettings,
    sampler: ChosenSampler,
    tree: Tree<P::State>,
    frontier: Frontier,
    committed: Vec<Input>,
    /// The node that completed the plan.
    end: Option<Slot>,
    status: Option<Status>,
    infeasible: Option<Infeasibility>,
    stats: Stats,
    trace: Option<Trace>,
    started: Instant,
    /// The most steps one stage has taken: the step budget stops before a stage that could
    /// exceed it.
    largest_stage: u64,
    /// The whole-window search ([`Commit::Best`]): the best leaf of the window so far.
    leader: Option<Slot>,
}

impl<P: Problem> BestFirst<P> {
    /// Checks the settings, builds the control space's default sampler and evaluates the start.
    pub fn open(
        problem: P,
        settings: Settings,
        own: BestFirstSettings,
    ) -> Result<Opened<P>, SearchError> {
        Self::open_with_sampler(problem, settings, own, &SamplerSpec::default())
    }

    /// The same with a chosen sampler.
    pub fn open_with_sampler(
        mut problem: P,
        settings: Settings,
        own: BestFirstSettings,
        sampler: &SamplerSpec,
    ) -> Result<Opened<P>, SearchError> {
        settings.validate()?;
        own.validate()?;
        let space = problem.control_space();
        space.validate()?;
        if own.commit == Commit::Best && matches!(space, ControlSpace::Continuous { .. }) {
            return Err(SearchError::Settings(
                "commit = best searches the whole window and needs a discrete control space \
                 (primitives): a node of a continuous space never runs out of inputs"
                    .into(),
            ));
        }
        let sampler = sampler.build(space)?;
        let started = Instant::now();
        let mut stats = Stats::new(problem.clause_names().len());
        let mut trace = settings.trace.then(Trace::default);

        let start = problem.start().checked();
        stats.steps += start.steps();
        let (state, score) = match start {
            Expansion::Survived { state, score, .. } => (state, score),
            rejected => {
                let reason = match rejected {
                    Expansion::Pruned { clause, .. } => Infeasibility::StartPruned { clause },
                    _ => Infeasibility::StartFailed,
                };
                stats.wall_seconds = started.elapsed().as_secs_f64();
                return Ok(Opened::Rejected(PlanResult {
                    status: Status::Infeasible,
                    infeasible: Some(reason),
                    inputs: Vec::new(),
                    stats,
                    trace,
                    planner: record(&settings, &own, &sampler),
                }));
            }
        };
        if let Some(trace) = trace.as_mut() {
            trace.start_score = Some(score);
        }
        stats.live_nodes = 1;
        stats.peak_live_nodes = 1;
        let goal = problem.is_goal(&state, 0);
        let horizon = (own.depth_max.saturating_add(1)).min(settings.target_depth);
        let mut search = BestFirst {
            tree: Tree::new(state, score, NodeKey::root(settings.seed)),
            frontier: Frontier::new(own.branch_and_bound, horizon),
            problem,
            settings,
            own,
            sampler,
            committed: Vec::new(),
            end: None,
            status: None,
            infeasible: None,
            stats,
            trace,
            started,
            largest_stage: 0,
            leader: None,
        };
        search.begin(goal);
        Ok(Opened::Search(search))
    }

    /// The start ends the plan at once when it is at the target depth or a goal, or when the
    /// sampler has nothing to draw; otherwise it is the first node to expand.
    fn begin(&mut self, goal: bool) {
        let root = self.tree.root();
        if self.settings.target_depth == 0 || goal {
            let status = self.end_at(root, goal);
            self.finish(status);
        } else if self.sampler_exhausted(root) {
            self.tree.node_mut(root).exhausted = true;
            self.infeasible = Some(Infeasibility::Exhausted);
            self.finish(Status::Infeasible);
        } else {
            if self.own.commit == Commit::First {
                self.frontier.raise(self.tree.root_node().value);
            }
            let path = self.follow_warm_start();
            if self.status.is_some() {
                return;
            }
            for slot in std::iter::once(root).chain(path) {
                let node = self.tree.node(slot);
                if node.exhausted {
                    continue;
                }
                if slot == root {
                    self.frontier.push(&self.tree, root);
                } else {
                    self.place(slot);
                }
            }
        }
    }

    /// The problem's suggested path ([`Problem::warm_start`]: closed loop's last plan), expanded
    /// from the root stage by stage before the first choice, each stage a trial counted and
    /// charged v_retry like any other, until a stage is pruned, the path ends or the plan does.
    /// Its nodes join the frontier afterwards (the caller places them), so the search goes on
    /// from the whole path as if it had drawn it. At most the window (depth_max + 1 stages: a
    /// path that reaches the target there ends the plan before any commitment) and the trial
    /// budget are followed. Returns the path's nodes.
    fn follow_warm_start(&mut self) -> Vec<Slot> {
        let mut path = self.problem.warm_start();
        let most = self.own.depth_max.saturating_add(1).min(self.settings.target_depth) as usize;
        let budget = self.settings.budget.max_trials.map_or(usize::MAX, |t| t as usize);
        path.truncate(most.min(budget));
        let mut at = self.tree.root();
        let mut nodes = Vec::new();
        for input in path {
            let expansion = self.simulate(at, &input);
            let child = self.insert_unplaced(at, input, expansion);
            let node = self.tree.node_mut(at);
            node.score += self.own.v_retry;
            node.n_children += 1;
            if self.sampler_exhausted(at) {
                self.tree.node_mut(at).exhausted = true;
            }
            let Some(child) = child else { break };
            nodes.push(child);
            if let Some(status) = self.reached_end(child) {
                self.finish(status);
                break;
            }
            at = child;
        }
        nodes
    }

    /// Runs one trial; returns the status once the plan has ended (and on every later call).
    /// The budget is checked here, before the trial.
    pub fn step(&mut self) -> Option<Status> {
        if self.status.is_some() {
            return self.status;
        }
        let live = self.tree.live() as u64;
        if let Some(limit) = self
            .settings
            .budget
            .spent_at(
                self.stats.trials,
                self.stats.steps,
                self.largest_stage,
                self.started,
                live,
            )
        {
            self.stats.limit = Some(limit);
            return self.finish(Status::BudgetExhausted);
        }
        let status = self.trial();
        self.stats.live_nodes = self.tree.live() as u64;
        self.stats.bound_cuts = self.frontier.cuts;
        self.stats.bound_revived = self.frontier.revived;
        match status {
            Some(status) => self.finish(status),
            None => None,
        }
    }

    /// One pass of Figure 5 (or, with `batch` above 1, one batch of the parallel search); the
    /// status if the plan ended.
    fn trial(&mut self) -> Option<Status> {
        if self.own.batch > 1 {
            return self.batch_trial();
        }
        // 1. best_node = choose_node(tree): the highest score, ties to the newer node
        // 2. rand_input = generate_input(): the sampler's draw from best_node's own stream
        let Some((best, input)) = self.choose_and_draw() else {
            return self.run_dry();
        };
        // 3. new_node = simulate(state(best_node), rand_input)
        let expansion = self.simulate(best, &input);
        // 4. new_node.score = evaluate(state(new_node), depth(new_node)): the problem's
        //    f(x) + g(depth); a new node has no children, so it is the whole of v_eval
        // 5. if (test_prune(new_node)) delete(new_node) else insert(new_node, tree)
        let child = self.insert(best, input, expansion);
        // 6. best_node.score = best_node.score + v_retry, whether or not the child survived
        self.charge_retry(best, child);
        if let Some(child) = child {
            // 7. if (depth(tree) > depth_max): commit the root's child on the path to new_node
            if self.past_window(child) {
                self.commit_towards(child);
            }
            // the plan ends as soon as a stage reaches the target depth or a goal
            if let Some(status) = self.reached_end(child) {
                return Some(status);
            }
        }
        if self.nothing_to_choose() {
            return self.run_dry();
        }
        None
    }

    /// The parallel search's pass: steps 1 and 2 for up to `batch` nodes, each the best left
    /// once the ones before it are chosen (a node is chosen at most once a batch), each input
    /// from its node's own stream; step 3 for all of them at once (on `threads` copies of the
    /// problem); then steps 4 to 7 for each in the order chosen, as if they had been simulated
    /// one after another. A stage whose node a commitment earlier in the batch discarded is
    /// counted as a trial and dropped. The plan is a function of the seed and the batch, never
    /// of the threads. The batch shrinks to the trial and step budgets left, so neither is
    /// exceeded.
    fn batch_trial(&mut self) -> Option<Status> {
        let mut room = self.own.batch as u64;
        if let Some(max) = self.settings.budget.max_trials {
            room = room.min(max.saturating_sub(self.stats.trials));
        }
        if let Some(max) = self.settings.budget.max_steps {
            let stage = self.largest_stage.max(1);
            room = room.min(max.saturating_sub(self.stats.steps) / stage);
        }
        let mut jobs: Vec<(Slot, u64, Input)> = Vec::with_capacity(room as usize);
        while (jobs.len() as u64) < room.max(1) {
            match self.choose_and_draw() {
                Some((slot, input)) => jobs.push((slot, self.tree.node(slot).id, input)),
                None => break,
            }
        }
        if jobs.is_empty() {
            return self.run_dry();
        }
        let clock = Instant::now();
        let expansions = self.simulate_batch(&jobs);
        self.stats.expand_seconds += clock.elapsed().as_secs_f64();
        let mut ended = None;
        for ((slot, id, input), expansion) in jobs.into_iter().zip(expansions) {
            let depth = self.tree.contains(slot).then(|| self.tree.node(slot)).filter(|n| n.id == id).map(|n| n.depth + 1);
            self.count_trial(depth.unwrap_or(0), &expansion);
            if depth.is_none() || ended.is_some() {
                continue;
            }
            let child = self.insert(slot, input, expansion);
            self.charge_retry(slot, child);
            if let Some(child) = child {
                if self.past_window(child) {
                    self.commit_towards(child);
                }
                if let Some(status) = self.reached_end(child) {
                    ended = Some(status);
                }
            }
        }
        if ended.is_some() {
            return ended;
        }
        if self.nothing_to_choose() {
            return self.run_dry();
        }
        None
    }

    /// Step 3 for a batch: every job's stage, in the jobs' order, by the problem on up to
    /// `threads` threads ([`Problem::expand_batch`]).
    fn simulate_batch(&mut self, jobs: &[(Slot, u64, Input)]) -> Vec<Expansion<P::State>> {
        let threads = (self.own.threads.max(1) as usize).min(jobs.len());
        let tree = &self.tree;
        let work: Vec<(&P::State, &Input, u32)> = jobs
            .iter()
            .map(|(slot, _, input)| {
                let node = tree.node(*slot);
                (&node.state, input, node.depth + 1)
            })
            .collect();
        self.problem.expand_batch(&work, threads).into_iter().map(Expansion::checked).collect()
    }

    /// Steps 1 and 2: the best node branch and bound does not set aside, and its next input. A
    /// node whose sampler finds nothing left leaves the heap and the choice is made again.
    fn choose_and_draw(&mut self) -> Option<(Slot, Input)> {
        loop {
            let best = self.choose_node()?;
            match self.generate_input(best) {
                Some(input) => return Some((best, input)),
                None => self.exhaust(best, None),
            }
        }
    }

    /// Step 1. In Figure 5's search, set-aside nodes return when nothing else is left; in the
    /// whole-window search an empty heap means the window is searched.
    fn choose_node(&mut self) -> Option<Slot> {
        loop {
            if let Some(best) = self
                .frontier
                .pop_undominated(&mut self.tree, &mut self.problem)
            {
                return Some(best);
            }
            if self.own.commit == Commit::Best
                || !self.frontier.revive(&mut self.tree, &mut self.problem)
            {
                return None;
            }
        }
    }

    /// Step 2: the sampler's input for the node's next expansion, from that expansion's stream.
    fn generate_input(&mut self, slot: Slot) -> Option<Input> {
        let mut memo = std::mem::take(&mut self.tree.node_mut(slot).memo);
        let node = self.tree.node(slot);
        let mut rng = node.key.child(node.n_children).rng();
        let view = node.view(self.committed_input(slot));
        let input = self.sampler.sampler.draw(&mut memo, &view, &mut rng);
        self.tree.node_mut(slot).memo = memo;
        input
    }

    /// Step 3: one stage from the node's state, timed; counted in the statistics.
    fn simulate(&mut self, slot: Slot, input: &Input) -> Expansion<P::State> {
        let node = self.tree.node(slot);
        let depth = node.depth + 1;
        let clock = Instant::now();
        let expansion = self.problem.expand(&node.state, input, depth).checked();
        self.stats.expand_seconds += clock.elapsed().as_secs_f64();
        self.count_trial(depth, &expansion);
        expansion
    }

    /// A simulated stage counted: the statistics, and the longest stage the step budget
    /// judges by.
    fn count_trial(&mut self, depth: u32, expansion: &Expansion<P::State>) {
        self.stats.count_trial(depth, expansion);
        self.largest_stage = self.largest_stage.max(expansion.steps());
    }

    /// Steps 4 and 5: the sampler observes the outcome and the trace records the trial; a
    /// surviving stage enters the tree and the frontier, a pruned or failed one is dropped.
    /// Returns the child if it entered the tree.
    fn insert(&mut self, best: Slot, input: Input, expansion: Expansion<P::State>) -> Option<Slot> {
        let child = self.insert_unplaced(best, input, expansion)?;
        self.place(child);
        Some(child)
    }

    /// `insert` without placing the child in the frontier.
    fn insert_unplaced(&mut self, best: Slot, input: Input, expansion: Expansion<P::State>) -> Option<Slot> {
        let outcome = match expansion {
            Expansion::Survived { score, .. } => TrialOutcome::Survived {
                child: self.tree.next_id(),
                score,
            },
            Expansion::Pruned { clause, .. } => TrialOutcome::Pruned { clause },
            Expansion::Failed { .. } => TrialOutcome::Failed,
        };
        self.observe(best, &input, &outcome);
        if let Some(trace) = self.trace.as_mut() {
            let node = self.tree.node(best);
            trace.trials.push(TrialRecord {
                trial: self.stats.trials - 1,
                parent: node.id,
                parent_depth: node.depth,
                input: input.clone(),
                outcome,
            });
        }
        let Expansion::Survived { state, score, .. } = expansion else {
            return None;
        };
        self.check_bound(best, score);
        let child = self.tree.insert(best, state, score, input);
        let live = self.tree.live() as u64;
        self.stats.peak_live_nodes = self.stats.peak_live_nodes.max(live);
        Some(child)
    }

    /// Hands the node's sampler the outcome of the expansion just simulated.
    fn observe(&mut self, best: Slot, input: &Input, outcome: &TrialOutcome) {
        let mut memo = std::mem::take(&mut self.tree.node_mut(best).memo);
        let view = self.tree.node(best).view(self.committed_input(best));
        self.sampler
            .sampler
            .observe(&mut memo, &view, input, outcome);
        self.tree.node_mut(best).memo = memo;
    }

    /// The input that made the root, which the plan holds since its commitment.
    fn committed_input(&self, slot: Slot) -> Option<&Input> {
        (slot == self.tree.root())
            .then(|| self.committed.last())
            .flatten()
    }

    /// Where a new node goes. Figure 5's search: it raises V to its value and enters the heap
    /// (or the shelf, when dominated). The whole-window search: a node at the horizon is a
    /// leaf, which leads the window if it beats the leader (ties: the smaller sequence of
    /// primitives, so the leader does not depend on the order of the search); any other node
    /// enters the heap or the shelf against the leader's value.
    fn place(&mut self, child: Slot) {
        let node = self.tree.node(child);
        let (depth, value) = (node.depth, node.value);
        match self.own.commit {
            Commit::First => self.frontier.raise(value),
            Commit::Best if depth >= self.horizon() => {
                let leads = match self.leader {
                    None => true,
                    Some(l) => {
                        let lead = self.tree.node(l).value;
                        value > lead
                            || (value == lead
                                && self.tree.primitives(child) < self.tree.primitives(l))
                    }
                };
                if leads {
                    self.leader = Some(child);
                    self.frontier.set_reference(value);
                }
                return;
            }
            Commit::Best => {}
        }
        if self.sampler_exhausted(child) {
            self.exhaust(child, None);
        } else {
            self.frontier
                .admit(&mut self.tree, &mut self.problem, child);
        }
    }

    /// Step 6: v_eval's n_children * v_retry term, one expansion at a time; the node returns to
    /// the heap with its new score unless its sampler has nothing left.
    fn charge_retry(&mut self, best: Slot, child: Option<Slot>) {
        let node = self.tree.node_mut(best);
        node.score += self.own.v_retry;
        node.n_children += 1;
        if self.sampler_exhausted(best) {
            self.exhaust(best, child);
        } else {
            self.frontier.push(&self.tree, best);
        }
    }

    /// A node leaves the heap for good. In Figure 5's search, a branch that dies with it may
    /// have held branch and bound's V.
    fn exhaust(&mut self, slot: Slot, child: Option<Slot>) {
        self.tree.node_mut(slot).exhausted = true;
        if self.own.commit == Commit::First && child.is_none() {
            self.frontier
                .branch_ended(&mut self.tree, &mut self.problem, slot);
        }
    }

    /// Step 7's test: the tree is deeper than depth_max below its root (Figure 5's search; the
    /// whole-window search commits when its window is searched). Only a new node can deepen
    /// the tree, so testing it is testing the tree.
    fn past_window(&self, child: Slot) -> bool {
        self.own.commit == Commit::First
            && self.tree.node(child).depth - self.tree.root_node().depth > self.own.depth_max
    }

    /// Step 7: the root's child on the path to `towards` becomes the root, its input joins the
    /// plan, every other subtree is discarded, and the window moves on.
    fn commit_towards(&mut self, towards: Slot) {
        self.committed.push(self.tree.commit_towards(towards));
        self.stats.committed += 1;
        let root = self.tree.root_node();
        if let Some(trace) = self.trace.as_mut() {
            trace.commits.push(CommitRecord {
                trial: self.stats.trials.saturating_sub(1),
                root: root.id,
                root_depth: root.depth,
            });
        }
        self.frontier.set_horizon(self.horizon());
        match self.own.commit {
            // the best node may have been in a discarded subtree
            Commit::First => {
                self.frontier.discard(&self.tree);
                self.frontier.reset(&mut self.tree, &mut self.problem);
            }
            // a new window: the set-aside nodes of the kept subtree return, no leaf leads yet
            Commit::Best => self.frontier.new_window(&mut self.tree),
        }
    }

    /// Whether the new node ends the plan: a goal does in both searches; the target depth does
    /// in Figure 5's (the whole-window search ends at the target when its window is searched).
    fn reached_end(&mut self, child: Slot) -> Option<Status> {
        let node = self.tree.node(child);
        let depth = node.depth;
        let goal = self.problem.is_goal(&node.state, depth);
        let at_target = self.own.commit == Commit::First && depth >= self.settings.target_depth;
        (goal || at_target).then(|| self.end_at(child, goal))
    }

    /// Whether the next trial has no node to choose from: in Figure 5's search, the heap and
    /// the shelf are empty; in the whole-window search, the heap is.
    fn nothing_to_choose(&self) -> bool {
        match self.own.commit {
            Commit::First => self.frontier.is_empty(),
            Commit::Best => self.frontier.heap_is_empty(),
        }
    }

    /// No node is left to expand. In Figure 5's search no path can be extended: infeasible. In
    /// the whole-window search the window is searched: with a leaf at the horizon, the plan
    /// ends there if the horizon is the target depth, otherwise the root's child on the path
    /// to the best leaf is committed; with none, no path crosses the window: infeasible.
    fn run_dry(&mut self) -> Option<Status> {
        let leaf = match self.own.commit {
            Commit::First => None,
            Commit::Best => self.leader.take(),
        };
        let Some(leaf) = leaf else {
            self.infeasible = Some(Infeasibility::Exhausted);
            return Some(Status::Infeasible);
        };
        if self.tree.node(leaf).depth >= self.settings.target_depth {
            return Some(self.end_at(leaf, false));
        }
        self.commit_towards(leaf);
        None
    }

    /// The depth at which the window ends: `depth_max + 1` below the root, or the target.
    fn horizon(&self) -> u32 {
        (self.tree.root_node().depth)
            .saturating_add(self.own.depth_max)
            .saturating_add(1)
            .min(self.settings.target_depth)
    }

    /// Branch and bound's check of the bound on the stages tried: a survived stage whose score
    /// beats its parent's bound for one stage (with room for round-off) shows the bound is not
    /// conservative; none does not prove it is.
    fn check_bound(&mut self, parent: Slot, score: f64) {
        if !self.own.branch_and_bound {
            return;
        }
        let node = self.tree.node(parent);
        let beaten = |b: f64| score > b + 1e-9 * b.abs().max(1.0);
        if matches!(self.problem.bound(&node.state, node.depth, 1), Some(b) if beaten(b)) {
            self.stats.bound_exceeded += 1;
        }
    }

    fn sampler_exhausted(&self, slot: Slot) -> bool {
        let node = self.tree.node(slot);
        let view = node.view(self.committed_input(slot));
        self.sampler.sampler.exhausted(&node.memo, &view)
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

    /// Runs trials until the plan ends; checks the interrupt flag before every trial and calls
    /// the progress callback about every `control.progress_interval` and once at the end.
    pub fn run(&mut self, control: &mut Control<'_>) -> Status {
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
            if !control.tick(|| self.progress()) {
                self.finish(Status::Interrupted);
            }
        };
        control.end(&self.progress());
        status
    }

    fn finish(&mut self, status: Status) -> Option<Status> {
        self.status = Some(status);
        self.stats.wall_seconds = self.started.elapsed().as_secs_f64();
        self.stats.live_nodes = self.tree.live() as u64;
        self.stats.bound_cuts = self.frontier.cuts;
        self.stats.bound_revived = self.frontier.revived;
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

    pub fn own_settings(&self) -> &BestFirstSettings {
        &self.own
    }

    pub fn problem(&self) -> &P {
        &self.problem
    }

    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.problem
    }

    pub fn progress(&self) -> Progress {
        Progress::of(&self.stats, self.settings.target_depth, self.started)
    }

    /// Inputs committed so far, from the start.
    pub fn committed(&self) -> &[Input] {
        &self.committed
    }

    /// The node the path ends at: the completing node, else the deepest live node (ties: the
    /// higher score, then the newer id).
    fn end_slot(&self) -> Slot {
        self.end.unwrap_or_else(|| self.tree.deepest())
    }

    /// The path from the start: committed inputs, then the tree path to the complete node or,
    /// while incomplete, to the deepest live node.
    pub fn path(&self) -> Vec<Input> {
        let mut inputs = self.committed.clone();
        inputs.extend(self.tree.path_inputs(self.end_slot()));
        inputs
    }

    /// The state at the end of `path()`.
    pub fn end_state(&self) -> &P::State {
        &self.tree.node(self.end_slot()).state
    }

    /// The root's state: the start replayed through `committed()`.
    pub fn root_state(&self) -> &P::State {
        &self.tree.root_node().state
    }

    pub fn root_id(&self) -> u64 {
        self.tree.root_node().id
    }

    /// Id of the node the next trial expands (the paper's highlighted score), unless branch and
    /// bound sets it aside when its turn comes.
    pub fn next_node(&self) -> Option<u64> {
        if self.status.is_some() {
            return None;
        }
        self.frontier.peek().map(|slot| self.tree.node(slot).id)
    }

    pub fn live_nodes(&self) -> usize {
        self.tree.live()
    }

    /// The live tree, ordered by id.
    pub fn nodes(&self) -> Vec<NodeInfo> {
        let mut nodes: Vec<NodeInfo> = self
            .tree
            .iter()
            .map(|(_, n)| NodeInfo {
                id: n.id,
                parent: n.parent.map(|p| self.tree.node(p).id),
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
            planner: record(&self.settings, &self.own, &self.sampler),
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
            planner: record(&self.settings, &self.own, &self.sampler),
        };
        (self.problem, result)
    }
}

/// The record of the paper's planner with its settings and sampler.
fn record(settings: &Settings, own: &BestFirstSettings, sampler: &ChosenSampler) -> PlannerRecord {
    PlannerRecord {
        name: super::BestFirstPlanner::NAME.to_string(),
        settings: serde_json::to_value(own).unwrap_or_default(),
        common: settings.clone(),
        sampler: Some(Choice::with_settings(
            sampler.name.clone(),
            sampler.sampler.settings(),
        )),
    }
}
