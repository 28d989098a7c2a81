//! Tests that pin the search's behaviour: the paper's Figure 6, commitment, pruning, discrete
//! spaces, determinism, bounded memory, budgets, interrupts and infeasibility.

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::test_util::{open, plan, plan_with, Config};
use super::*;

fn continuous(n: usize) -> ControlSpace {
    ControlSpace::Continuous {
        lo: vec![0.0; n],
        hi: vec![1.0; n],
    }
}

fn settings(target_depth: u32, depth_max: u32, seed: u64) -> Config {
    Config {
        common: Settings {
            target_depth,
            seed,
            ..Settings::default()
        },
        own: BestFirstSettings {
            depth_max,
            ..BestFirstSettings::default()
        },
    }
}

fn target(input: &Input) -> f64 {
    match input {
        Input::Targets(t) => t[0],
        Input::Primitive(k) => *k as f64,
    }
}

/// Returns scripted scores in creation order; its state is the node's creation index.
struct Scripted {
    space: ControlSpace,
    start: f64,
    scores: Vec<f64>,
    made: u64,
    expanded: Vec<u64>,
}

impl Scripted {
    fn new(start: f64, scores: &[f64]) -> Self {
        Scripted {
            space: continuous(1),
            start,
            scores: scores.to_vec(),
            made: 0,
            expanded: vec![],
        }
    }
}

impl Problem for Scripted {
    type State = u64;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn start(&mut self) -> Expansion<u64> {
        Expansion::Survived {
            state: 0,
            score: self.start,
            steps: 0,
        }
    }
    fn expand(&mut self, parent: &u64, _input: &Input, _depth: u32) -> Expansion<u64> {
        self.expanded.push(*parent);
        self.made += 1;
        let score = self.scores[(self.made - 1) as usize];
        Expansion::Survived {
            state: self.made,
            score,
            steps: 1,
        }
    }
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[derive(Clone, Debug, PartialEq)]
struct ToyState {
    depth: u32,
    key: u64,
}

/// A deterministic toy: the state hashes the path's inputs; a stage is pruned (clause 1) with
/// probability `prune` and scores depth plus `noise` times a hash-derived value in [0, 1).
struct Toy {
    space: ControlSpace,
    prune: f64,
    noise: f64,
    sleep: Option<Duration>,
}

impl Toy {
    fn new(space: ControlSpace, prune: f64, noise: f64) -> Self {
        Toy {
            space,
            prune,
            noise,
            sleep: None,
        }
    }

    fn unit(key: u64) -> f64 {
        (key >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Problem for Toy {
    type State = ToyState;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn clause_names(&self) -> Vec<String> {
        vec!["never".into(), "random".into()]
    }
    fn start(&mut self) -> Expansion<ToyState> {
        Expansion::Survived {
            state: ToyState { depth: 0, key: 7 },
            score: 0.0,
            steps: 0,
        }
    }
    fn expand(&mut self, parent: &ToyState, input: &Input, depth: u32) -> Expansion<ToyState> {
        assert_eq!(depth, parent.depth + 1);
        if let Some(d) = self.sleep {
            std::thread::sleep(d);
        }
        let bits = match input {
            Input::Targets(t) => t.iter().fold(0u64, |h, x| splitmix(h ^ x.to_bits())),
            Input::Primitive(k) => splitmix(*k as u64 + 1),
        };
        let key = splitmix(parent.key ^ bits);
        if Toy::unit(splitmix(key)) < self.prune {
            return Expansion::Pruned {
                clause: 1,
                steps: 200,
            };
        }
        let score = depth as f64 + self.noise * Toy::unit(key);
        Expansion::Survived {
            state: ToyState { depth, key },
            score,
            steps: 200,
        }
    }
}

/// Replays `inputs` from the start; panics if a stage does not survive.
fn replay<P: Problem>(problem: &mut P, inputs: &[Input]) -> P::State {
    let Expansion::Survived { mut state, .. } = problem.start() else {
        panic!("start rejected")
    };
    for (i, input) in inputs.iter().enumerate() {
        match problem.expand(&state, input, i as u32 + 1) {
            Expansion::Survived { state: next, .. } => state = next,
            _ => panic!("stage {} of the path did not survive", i + 1),
        }
    }
    state
}

fn without_times(mut stats: Stats) -> Stats {
    stats.wall_seconds = 0.0;
    stats.expand_seconds = 0.0;
    stats
}

#[test]
fn figure_6_scores_and_expansion_order() {
    let mut problem = Scripted::new(10.0, &[9.0, 12.0, 5.0, 4.0, 8.0, 7.0, 13.0]);
    let mut search = open(&mut problem, settings(100, 1000, 0));
    let rows: [&[f64]; 8] = [
        &[10.0],
        &[6.0, 9.0],
        &[6.0, 5.0, 12.0],
        &[6.0, 5.0, 8.0, 5.0],
        &[6.0, 5.0, 4.0, 5.0, 4.0],
        &[2.0, 5.0, 4.0, 5.0, 4.0, 8.0],
        &[2.0, 5.0, 4.0, 5.0, 4.0, 4.0, 7.0],
        &[2.0, 5.0, 4.0, 5.0, 4.0, 4.0, 3.0, 13.0],
    ];
    let highlighted = [0, 1, 2, 2, 0, 5, 6, 7];
    for (k, row) in rows.iter().enumerate() {
        let expected: Vec<(u64, f64)> = row
            .iter()
            .enumerate()
            .map(|(i, &s)| (i as u64, s))
            .collect();
        assert_eq!(search.scores(), expected, "row {}", k + 1);
        assert_eq!(
            search.next_node(),
            Some(highlighted[k]),
            "highlight of row {}",
            k + 1
        );
        if k + 1 < rows.len() {
            assert_eq!(search.step(), None);
        }
    }
    // Figure 4's tree.
    let nodes = search.nodes();
    let parents: Vec<Option<u64>> = nodes.iter().map(|n| n.parent).collect();
    assert_eq!(
        parents,
        [
            None,
            Some(0),
            Some(1),
            Some(2),
            Some(2),
            Some(0),
            Some(5),
            Some(6)
        ]
    );
    let depths: Vec<u32> = nodes.iter().map(|n| n.depth).collect();
    assert_eq!(depths, [0, 1, 2, 3, 3, 1, 2, 3]);
    let n_children: Vec<u32> = nodes.iter().map(|n| n.n_children).collect();
    assert_eq!(n_children, [2, 1, 2, 0, 0, 1, 1, 0]);
    drop(search);
    assert_eq!(problem.expanded, [0, 1, 2, 2, 0, 5, 6]);
}

#[test]
fn equal_scores_go_to_the_newer_node() {
    // Start 10; its child scores 6 and the start drops to 10 - 4 = 6: the child (id 1) wins.
    let mut problem = Scripted::new(10.0, &[6.0, 0.0]);
    let mut search = open(&mut problem, settings(100, 1000, 0));
    search.step();
    assert_eq!(search.scores(), [(0, 6.0), (1, 6.0)]);
    assert_eq!(search.next_node(), Some(1));
    search.step();
    drop(search);
    assert_eq!(problem.expanded, [0, 1]);
}

#[test]
fn commitment_rerooting_discards_other_subtrees() {
    let depth_max = 5;
    let mut problem = Toy::new(continuous(1), 0.0, 20.0);
    let mut s = settings(40, depth_max, 3);
    s.common.trace = true;
    let mut search = open(&mut problem, s);
    let mut discarded_some = false;
    let mut first_commit_seen = false;
    while search.status().is_none() {
        let before: HashSet<u64> = search.nodes().iter().map(|n| n.id).collect();
        let committed_before = search.stats().committed;
        let max_depth_before = search.stats().max_depth;
        search.step();
        let stats = search.stats();
        if stats.committed == committed_before {
            continue;
        }
        assert_eq!(stats.committed, committed_before + 1);
        if !first_commit_seen {
            first_commit_seen = true;
            assert_eq!(max_depth_before, depth_max);
            assert_eq!(stats.max_depth, depth_max + 1);
        }
        let nodes = search.nodes();
        let after: HashMap<u64, &NodeInfo> = nodes.iter().map(|n| (n.id, n)).collect();
        // One node was added and the old root at least was freed.
        assert!(after.len() <= before.len());
        if after.len() < before.len() {
            discarded_some = true;
        }
        assert_eq!(stats.live_nodes as usize, after.len());
        let root = search.root_id();
        assert_eq!(after[&root].depth, stats.committed);
        assert_eq!(after[&root].parent, None);
        // Every survivor descends from the new root; the discarded are gone from the tree.
        for node in &nodes {
            let mut at = node;
            while let Some(p) = at.parent {
                at = after[&p];
            }
            assert_eq!(at.id, root);
        }
        let trace = search.trace().unwrap();
        assert_eq!(trace.commits.last().unwrap().root, root);
    }
    assert!(
        discarded_some,
        "some commitment should discard a sibling subtree"
    );
    assert_eq!(search.status(), Some(Status::Complete));
    let committed = search.committed().to_vec();
    let path = search.path();
    assert_eq!(path.len(), 40);
    assert_eq!(&path[..committed.len()], &committed[..]);
    assert_eq!(committed.len() as u32, search.stats().committed);
    let root_state = search.root_state().clone();
    let end_state = search.end_state().clone();
    drop(search);
    assert_eq!(replay(&mut problem, &committed), root_state);
    assert_eq!(replay(&mut problem, &path), end_state);
}

#[test]
fn pruned_children_never_enter_the_tree_but_cost_a_retry() {
    let mut problem = Toy::new(continuous(2), 0.5, 1.0);
    let mut s = settings(30, 8, 11);
    s.common.trace = true;
    let mut search = open(&mut problem, s);
    let mut pruned = 0;
    for _ in 0..300 {
        if search.status().is_some() {
            break;
        }
        let before: HashMap<u64, NodeInfo> =
            search.nodes().into_iter().map(|n| (n.id, n)).collect();
        let expanded = search.next_node().unwrap();
        let committed = search.stats().committed;
        search.step();
        let record = search.trace().unwrap().trials.last().unwrap().clone();
        assert_eq!(record.parent, expanded);
        let after: HashMap<u64, NodeInfo> = search.nodes().into_iter().map(|n| (n.id, n)).collect();
        if let TrialOutcome::Pruned { clause } = record.outcome {
            assert_eq!(clause, 1);
            pruned += 1;
            assert_eq!(search.stats().committed, committed);
            assert_eq!(after.len(), before.len());
            for (id, node) in &after {
                let old = &before[id];
                if *id == expanded {
                    assert_eq!(node.score, old.score - 4.0);
                    assert_eq!(node.n_children, old.n_children + 1);
                } else {
                    assert_eq!(node, old);
                }
            }
        } else if let TrialOutcome::Survived { child, .. } = record.outcome {
            assert!(after.contains_key(&child));
            if let Some(parent) = after.get(&expanded) {
                assert_eq!(parent.score, before[&expanded].score - 4.0);
            }
        }
    }
    assert!(pruned > 10);
    let stats = search.stats();
    assert_eq!(stats.pruned_by_clause, vec![0, pruned]);
    assert_eq!(stats.survived + stats.pruned() + stats.failed, stats.trials);
    // Ids are given to survivors only, in creation order.
    let children: Vec<u64> = search
        .trace()
        .unwrap()
        .trials
        .iter()
        .filter_map(|r| match r.outcome {
            TrialOutcome::Survived { child, .. } => Some(child),
            _ => None,
        })
        .collect();
    assert_eq!(children, (1..=stats.survived).collect::<Vec<_>>());
}

#[test]
fn trace_resimulates_every_branch() {
    let mut problem = Toy::new(continuous(1), 0.3, 2.0);
    let mut s = settings(25, 6, 5);
    s.common.trace = true;
    let result = plan(&mut problem, s);
    assert_eq!(result.status, Status::Complete);
    let trace = result.trace.unwrap();
    assert_eq!(trace.trials.len() as u64, result.stats.trials);
    assert_eq!(trace.start_score, Some(0.0));
    assert!(!trace.commits.is_empty());
    let mut paths: HashMap<u64, Vec<Input>> = HashMap::from([(0, vec![])]);
    for record in &trace.trials {
        let mut path = paths[&record.parent].clone();
        assert_eq!(path.len() as u32, record.parent_depth);
        let parent = replay(&mut problem, &path);
        let outcome = problem.expand(&parent, &record.input, record.parent_depth + 1);
        path.push(record.input.clone());
        match (&record.outcome, outcome) {
            (TrialOutcome::Survived { child, score }, Expansion::Survived { score: s, .. }) => {
                assert_eq!(*score, s);
                paths.insert(*child, path);
            }
            (TrialOutcome::Pruned { clause }, Expansion::Pruned { clause: c, .. }) => {
                assert_eq!(*clause, c)
            }
            (recorded, _) => panic!("trial {} does not replay: {recorded:?}", record.trial),
        }
    }
    assert_eq!(result.stats.trial_depths.len() as u64, result.stats.trials);
    let depths: Vec<u32> = trace.trials.iter().map(|r| r.parent_depth + 1).collect();
    assert_eq!(depths, result.stats.trial_depths);
    // the histogram motion files keep in place of the per-trial list counts the same trials
    let mut hist = vec![0u64; *depths.iter().max().unwrap() as usize + 1];
    depths.iter().for_each(|&d| hist[d as usize] += 1);
    assert_eq!(hist, result.stats.depth_histogram);
}

#[test]
fn same_seed_same_plan_other_seed_other_plan() {
    let run = |seed| {
        let s = settings(60, 10, seed);
        plan(Toy::new(continuous(2), 0.4, 2.0), s)
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert_eq!(a.status, Status::Complete);
    assert_eq!(a.inputs, b.inputs);
    assert_eq!(without_times(a.stats.clone()), without_times(b.stats));
    assert_ne!(a.inputs, c.inputs);
    assert_ne!(a.stats.trial_depths, c.stats.trial_depths);
}

#[test]
fn continuous_inputs_lie_in_their_ranges() {
    let space = ControlSpace::Continuous {
        lo: vec![-2.5, 1.0, 3.0],
        hi: vec![2.5, 1.5, 3.0],
    };
    let mut s = settings(20, 5, 9);
    s.common.trace = true;
    let result = plan(Toy::new(space, 0.3, 1.0), s);
    let trace = result.trace.unwrap();
    assert!(trace.trials.len() > 20);
    for record in &trace.trials {
        let Input::Targets(t) = &record.input else {
            panic!("continuous input expected")
        };
        assert_eq!(t.len(), 3);
        assert!((-2.5..2.5).contains(&t[0]));
        assert!((1.0..1.5).contains(&t[1]));
        assert_eq!(t[2], 3.0);
    }
}

#[test]
fn discrete_draws_without_replacement_and_exhausted_nodes_leave_the_heap() {
    /// Always survives; prefers shallow nodes, so the root is expanded until exhausted.
    struct Shallow(ControlSpace);
    impl Problem for Shallow {
        type State = u32;
        fn control_space(&self) -> &ControlSpace {
            &self.0
        }
        fn start(&mut self) -> Expansion<u32> {
            Expansion::Survived {
                state: 0,
                score: 0.0,
                steps: 0,
            }
        }
        fn expand(&mut self, _: &u32, _: &Input, depth: u32) -> Expansion<u32> {
            Expansion::Survived {
                state: depth,
                score: -100.0 * depth as f64,
                steps: 1,
            }
        }
    }
    let mut search = open(
        Shallow(ControlSpace::Discrete { count: 5 }),
        settings(3, 20, 4),
    );
    for _ in 0..5 {
        assert_eq!(search.next_node(), Some(0));
        search.step();
    }
    let nodes = search.nodes();
    assert!(nodes[0].exhausted);
    assert_eq!(nodes[0].n_children, 5);
    assert_ne!(search.next_node(), Some(0));
    let mut drawn: Vec<Input> = nodes[1..]
        .iter()
        .map(|n| n.input.clone().unwrap())
        .collect();
    drawn.sort_by_key(target_key);
    assert_eq!(drawn, (0..5).map(Input::Primitive).collect::<Vec<_>>());

    // The exhausted root stays in the tree under its descendants until the plan completes.
    let mut control = Control::new();
    assert_eq!(search.run(&mut control), Status::Complete);
    let nodes = search.nodes();
    assert_eq!(nodes[0].id, 0);
    let mut by_parent: HashMap<u64, Vec<usize>> = HashMap::new();
    for n in &nodes[1..] {
        let Some(Input::Primitive(k)) = n.input else {
            panic!("primitive expected")
        };
        by_parent.entry(n.parent.unwrap()).or_default().push(k);
    }
    for (parent, mut ks) in by_parent {
        let count = ks.len();
        ks.sort_unstable();
        ks.dedup();
        assert_eq!(ks.len(), count, "node {parent} drew a primitive twice");
    }
    assert_eq!(search.path().len(), 3);
}

fn target_key(input: &Input) -> u64 {
    target(input) as u64
}

/// Prunes every stage (clause 0), or only stages deeper than `deepest`.
struct Pruning {
    space: ControlSpace,
    deepest: u32,
}

impl Problem for Pruning {
    type State = u32;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn clause_names(&self) -> Vec<String> {
        vec!["fall".into()]
    }
    fn start(&mut self) -> Expansion<u32> {
        Expansion::Survived {
            state: 0,
            score: 1.0,
            steps: 0,
        }
    }
    fn expand(&mut self, _: &u32, _: &Input, depth: u32) -> Expansion<u32> {
        if depth > self.deepest {
            Expansion::Pruned {
                clause: 0,
                steps: 10,
            }
        } else {
            Expansion::Survived {
                state: depth,
                score: depth as f64,
                steps: 10,
            }
        }
    }
}

#[test]
fn all_pruned_discrete_is_infeasible() {
    let problem = Pruning {
        space: ControlSpace::Discrete { count: 3 },
        deepest: 0,
    };
    let mut s = settings(10, 20, 0);
    s.common.budget.max_trials = Some(1000);
    let result = plan(problem, s);
    assert_eq!(result.status, Status::Infeasible);
    assert_eq!(result.infeasible, Some(Infeasibility::Exhausted));
    assert_eq!(result.stats.trials, 3);
    assert_eq!(result.stats.pruned_by_clause, [3]);
    assert_eq!(result.stats.steps, 30);
    assert!(result.inputs.is_empty());
}

#[test]
fn dead_end_discrete_is_infeasible_with_the_deepest_partial_path() {
    let problem = Pruning {
        space: ControlSpace::Discrete { count: 2 },
        deepest: 2,
    };
    let result = plan(problem, settings(10, 20, 0));
    assert_eq!(result.status, Status::Infeasible);
    // 2 + 4 survivors, then 8 pruned tries from the 4 nodes at depth 2.
    assert_eq!(result.stats.trials, 2 + 4 + 8);
    assert_eq!(result.stats.survived, 6);
    assert_eq!(result.stats.live_nodes, 7);
    assert_eq!(result.inputs.len(), 2);
}

#[test]
fn all_pruned_continuous_exhausts_the_trial_budget() {
    let problem = Pruning {
        space: continuous(1),
        deepest: 0,
    };
    let mut s = settings(10, 20, 0);
    s.common.budget.max_trials = Some(100);
    let mut search = open(problem, s);
    assert_eq!(search.run(&mut Control::new()), Status::BudgetExhausted);
    assert_eq!(search.scores(), [(0, 1.0 - 4.0 * 100.0)]);
    let result = search.into_result();
    assert_eq!(result.stats.trials, 100);
    assert_eq!(result.stats.pruned_by_clause, [100]);
    assert_eq!(result.stats.trial_depths, vec![1; 100]);
    assert!(result.inputs.is_empty());
}

#[test]
fn peak_live_nodes_do_not_grow_with_plan_length() {
    let peak = |target_depth, depth_max, seed| {
        let result = plan(
            Toy::new(continuous(1), 0.5, 2.0),
            settings(target_depth, depth_max, seed),
        );
        assert_eq!(result.status, Status::Complete);
        assert!(result.stats.live_nodes <= result.stats.peak_live_nodes);
        result.stats.peak_live_nodes
    };
    // The peak of a long plan is the maximum of a longer stationary run, so it may creep up a
    // little; summed over seeds it stays within 1.5x of a plan a sixth as long.
    let seeds = 0..8;
    let short: u64 = seeds.clone().map(|seed| peak(50, 10, seed)).sum();
    let long: u64 = seeds.clone().map(|seed| peak(300, 10, seed)).sum();
    assert!(
        long as f64 <= 1.5 * short as f64,
        "peaks summed: {long} for 300 stages vs {short} for 50"
    );
    // Without commitment the tree keeps every survivor.
    let uncommitted: u64 = seeds.map(|seed| peak(300, 1000, seed)).sum();
    assert!(
        uncommitted > 5 * long,
        "uncommitted {uncommitted} vs committed {long}"
    );
}

/// Counts its states alive, to check discarded subtrees are freed.
struct Counted {
    inner: Toy,
    alive: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

struct Tracked(ToyState, std::sync::Arc<std::sync::atomic::AtomicUsize>);

impl Tracked {
    fn new(state: ToyState, alive: &std::sync::Arc<std::sync::atomic::AtomicUsize>) -> Self {
        alive.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Tracked(state, alive.clone())
    }
}

impl Drop for Tracked {
    fn drop(&mut self) {
        self.1.fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
    }
}

impl Problem for Counted {
    type State = Tracked;
    fn control_space(&self) -> &ControlSpace {
        self.inner.control_space()
    }
    fn start(&mut self) -> Expansion<Tracked> {
        match self.inner.start() {
            Expansion::Survived {
                state,
                score,
                steps,
            } => Expansion::Survived {
                state: Tracked::new(state, &self.alive),
                score,
                steps,
            },
            _ => unreachable!(),
        }
    }
    fn expand(&mut self, parent: &Tracked, input: &Input, depth: u32) -> Expansion<Tracked> {
        match self.inner.expand(&parent.0, input, depth) {
            Expansion::Survived {
                state,
                score,
                steps,
            } => Expansion::Survived {
                state: Tracked::new(state, &self.alive),
                score,
                steps,
            },
            Expansion::Pruned { clause, steps } => Expansion::Pruned { clause, steps },
            Expansion::Failed { steps } => Expansion::Failed { steps },
        }
    }
}

#[test]
fn discarded_states_are_dropped() {
    let alive = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let problem = Counted {
        inner: Toy::new(continuous(1), 0.3, 20.0),
        alive: alive.clone(),
    };
    let mut search = open(problem, settings(60, 5, 1));
    let mut peak = 0;
    while search.step().is_none() {
        assert_eq!(alive.load(std::sync::atomic::Ordering::Relaxed), search.live_nodes());
        peak = peak.max(alive.load(std::sync::atomic::Ordering::Relaxed));
    }
    assert_eq!(alive.load(std::sync::atomic::Ordering::Relaxed), search.live_nodes());
    assert!(search.stats().committed > 40);
    // The peak counts the new node before its commitment frees the others.
    assert!(peak as u64 <= search.stats().peak_live_nodes);
    assert!(search.stats().peak_live_nodes <= peak as u64 + 1);
    drop(search);
    assert_eq!(alive.load(std::sync::atomic::Ordering::Relaxed), 0);
}

#[test]
fn complete_plan_replays_unpruned_to_the_target() {
    let mut problem = Toy::new(continuous(1), 0.4, 2.0);
    let result = plan(&mut problem, settings(45, 20, 8));
    assert_eq!(result.status, Status::Complete);
    assert_eq!(result.inputs.len(), 45);
    assert_eq!(result.stats.committed, 45 - 20);
    assert_eq!(result.stats.max_depth, 45);
    assert_eq!(replay(&mut problem, &result.inputs).depth, 45);
    assert_eq!(result.stats.steps, 200 * result.stats.trials);
    assert!(result.stats.expand_seconds <= result.stats.wall_seconds);
}

#[test]
fn target_depth_zero_is_complete_at_the_start() {
    let result = plan(Toy::new(continuous(1), 0.0, 0.0), settings(0, 20, 0));
    assert_eq!(result.status, Status::Complete);
    assert!(result.inputs.is_empty());
    assert_eq!(result.stats.trials, 0);
}

#[test]
fn trial_budget_ends_with_the_partial_path() {
    let mut problem = Toy::new(continuous(1), 0.3, 1.0);
    let mut s = settings(1000, 20, 2);
    s.common.budget.max_trials = Some(50);
    let mut search = open(&mut problem, s);
    assert_eq!(search.run(&mut Control::new()), Status::BudgetExhausted);
    let deepest = search.nodes().iter().map(|n| n.depth).max().unwrap();
    let result = search.into_result();
    assert_eq!(result.stats.trials, 50);
    assert_eq!(result.inputs.len() as u32, deepest);
    assert_eq!(result.stats.max_depth, deepest);
    assert_eq!(replay(&mut problem, &result.inputs).depth, deepest);
}

#[test]
fn time_budget_ends_the_plan() {
    let mut problem = Toy::new(continuous(1), 0.3, 1.0);
    problem.sleep = Some(Duration::from_millis(2));
    let mut s = settings(100_000, 20, 2);
    s.common.budget.max_seconds = Some(0.05);
    let result = plan(problem, s);
    assert_eq!(result.status, Status::BudgetExhausted);
    assert!(result.stats.wall_seconds >= 0.05);
    assert!(result.stats.trials >= 1 && result.stats.trials <= 26);
    assert!(result.stats.expand_seconds > 0.0);
}

#[test]
fn interrupt_flag_set_before_run() {
    let flag = Arc::new(AtomicBool::new(true));
    let mut calls = 0;
    let mut callback = |_: &Progress| {
        calls += 1;
        true
    };
    let mut control = Control::new()
        .with_interrupt(flag)
        .with_progress(&mut callback);
    let result = plan_with(
        Toy::new(continuous(1), 0.0, 1.0),
        settings(10, 20, 0),
        &mut control,
    );
    drop(control);
    assert_eq!(result.status, Status::Interrupted);
    assert_eq!(result.stats.trials, 0);
    assert!(result.inputs.is_empty());
    assert_eq!(calls, 1, "the callback is called once at the end");
}

#[test]
fn progress_callback_returning_false_interrupts() {
    let mut problem = Toy::new(continuous(1), 0.3, 1.0);
    let mut seen = Vec::new();
    let mut callback = |p: &Progress| {
        seen.push(p.clone());
        seen.len() < 10
    };
    let mut control = Control::new()
        .with_progress(&mut callback)
        .with_progress_interval(Duration::ZERO);
    let result = plan_with(&mut problem, settings(500, 20, 6), &mut control);
    drop(control);
    assert_eq!(result.status, Status::Interrupted);
    assert_eq!(result.stats.trials, 10);
    assert_eq!(seen.len(), 11);
    assert_eq!(seen[3].trials, 4);
    assert_eq!(seen[10].target_depth, 500);
    assert_eq!(seen[10].best_depth, result.stats.max_depth);
    assert_eq!(seen[10].live_nodes, result.stats.live_nodes);
    assert!(!result.inputs.is_empty());
    assert_eq!(result.inputs.len() as u32, result.stats.max_depth);
    replay(&mut problem, &result.inputs);
}

#[test]
fn interrupt_flag_raised_mid_plan() {
    let flag = Arc::new(AtomicBool::new(false));
    let raise = flag.clone();
    let mut callback = |p: &Progress| {
        if p.trials == 25 {
            raise.store(true, Ordering::Relaxed);
        }
        true
    };
    let mut control = Control::new()
        .with_interrupt(flag)
        .with_progress(&mut callback)
        .with_progress_interval(Duration::ZERO);
    let result = plan_with(
        Toy::new(continuous(1), 0.3, 1.0),
        settings(500, 20, 6),
        &mut control,
    );
    assert_eq!(result.status, Status::Interrupted);
    assert_eq!(result.stats.trials, 25);
}

/// A start state rejected by the problem.
struct BadStart(Expansion<()>, ControlSpace);

impl Problem for BadStart {
    type State = ();
    fn control_space(&self) -> &ControlSpace {
        &self.1
    }
    fn start(&mut self) -> Expansion<()> {
        self.0.clone()
    }
    fn expand(&mut self, _: &(), _: &Input, _: u32) -> Expansion<()> {
        panic!("an infeasible start is never expanded")
    }
}

/// A rejected start ends the plan before a tree exists: infeasible, with the reason, no trial
/// and no node, and the progress callback called once at the end.
#[test]
fn a_rejected_start_is_infeasible_before_any_search() {
    for (start, reason) in [
        (
            Expansion::Pruned {
                clause: 2,
                steps: 0,
            },
            Infeasibility::StartPruned { clause: 2 },
        ),
        (Expansion::Failed { steps: 0 }, Infeasibility::StartFailed),
        (
            Expansion::Survived {
                state: (),
                score: f64::NAN,
                steps: 0,
            },
            Infeasibility::StartFailed,
        ),
    ] {
        let problem = BadStart(start.clone(), ControlSpace::Discrete { count: 2 });
        let config = settings(10, 20, 0);
        let opened = BestFirst::open(problem, config.common.clone(), config.own.clone()).unwrap();
        let Opened::Rejected(result) = opened else {
            panic!("a rejected start opens no search")
        };
        assert_eq!(result.status, Status::Infeasible);
        assert_eq!(result.infeasible, Some(reason.clone()));
        let mut calls = 0;
        let mut callback = |_: &Progress| {
            calls += 1;
            true
        };
        let mut control = Control::new().with_progress(&mut callback);
        let planned = plan_with(
            BadStart(start, ControlSpace::Discrete { count: 2 }),
            config,
            &mut control,
        );
        drop(control);
        assert_eq!(calls, 1);
        for result in [result, planned] {
            assert_eq!(result.status, Status::Infeasible);
            assert_eq!(result.infeasible, Some(reason.clone()));
            assert_eq!(result.stats.trials, 0);
            assert_eq!(result.stats.live_nodes, 0);
            assert!(result.inputs.is_empty());
            assert_eq!(result.planner.name, "best_first");
        }
    }
}

#[test]
fn numerical_failures_are_counted_and_dropped() {
    struct Flaky(ControlSpace);
    impl Problem for Flaky {
        type State = u32;
        fn control_space(&self) -> &ControlSpace {
            &self.0
        }
        fn start(&mut self) -> Expansion<u32> {
            Expansion::Survived {
                state: 0,
                score: 0.0,
                steps: 0,
            }
        }
        fn expand(&mut self, _: &u32, input: &Input, depth: u32) -> Expansion<u32> {
            match input {
                Input::Primitive(0) => Expansion::Failed { steps: 3 },
                Input::Primitive(1) => Expansion::Survived {
                    state: depth,
                    score: f64::NAN,
                    steps: 3,
                },
                _ => Expansion::Survived {
                    state: depth,
                    score: depth as f64,
                    steps: 3,
                },
            }
        }
    }
    let result = plan(
        Flaky(ControlSpace::Discrete { count: 3 }),
        settings(4, 20, 1),
    );
    assert_eq!(result.status, Status::Complete);
    assert_eq!(result.inputs, vec![Input::Primitive(2); 4]);
    assert_eq!(result.stats.failed, result.stats.trials - 4);
    assert!(result.stats.failed > 0);
}

#[test]
fn invalid_control_spaces_and_settings_are_errors() {
    let bad = [
        ControlSpace::Continuous {
            lo: vec![0.0, 1.0],
            hi: vec![1.0],
        },
        ControlSpace::Continuous {
            lo: vec![1.0],
            hi: vec![0.0],
        },
        ControlSpace::Continuous {
            lo: vec![f64::NAN],
            hi: vec![0.0],
        },
    ];
    let fresh = Config::default;
    for space in bad {
        let err = BestFirst::open(Toy::new(space, 0.0, 0.0), fresh().common, fresh().own).err();
        assert!(matches!(err, Some(SearchError::ControlSpace(_))));
    }
    let own = BestFirstSettings {
        v_retry: f64::NAN,
        ..BestFirstSettings::default()
    };
    let err = BestFirst::open(Toy::new(continuous(1), 0.0, 0.0), fresh().common, own).err();
    assert!(matches!(err, Some(SearchError::Settings(_))));
    let common = Settings {
        budget: Budget {
            max_seconds: Some(-1.0),
            ..Budget::default()
        },
        ..Settings::default()
    };
    let err = BestFirst::open(Toy::new(continuous(1), 0.0, 0.0), common, fresh().own).err();
    assert!(matches!(err, Some(SearchError::Settings(m)) if m.contains("max_seconds")));
}

#[test]
fn results_round_trip_through_json() {
    let mut s = settings(12, 4, 3);
    s.common.trace = true;
    let result = plan(Toy::new(continuous(2), 0.3, 1.0), s);
    let json = serde_json::to_string(&result).unwrap();
    assert!(json.contains("\"status\":\"complete\""));
    let back: PlanResult = serde_json::from_str(&json).unwrap();
    assert_eq!(back.status, result.status);
    assert_eq!(back.inputs.len(), result.inputs.len());
    assert_eq!(back.stats.trial_depths, result.stats.trial_depths);
    assert_eq!(
        back.trace.unwrap().trials.len(),
        result.trace.unwrap().trials.len()
    );
    let settings: Settings = toml::from_str("seed = 3\n[budget]\nmax_trials = 5").unwrap();
    assert_eq!(settings.seed, 3);
    assert_eq!(settings.target_depth, 50);
    assert_eq!(settings.budget.max_trials, Some(5));
    let own: BestFirstSettings = toml::from_str("v_retry = -2.0").unwrap();
    assert_eq!(own.v_retry, -2.0);
    assert_eq!(own.depth_max, 20);
    // the planner's record keeps both, and reads back
    assert_eq!(back.planner, result.planner);
    assert_eq!(back.planner.name, "best_first");
    assert_eq!(back.planner.settings["depth_max"], 4);
    assert_eq!(back.planner.common.target_depth, 12);
}

/// Pins the per-node streams, the generator and the draw formulas: a change to any changes every
/// plan.
#[test]
fn golden_inputs_for_a_seed() {
    let mut s = settings(30, 8, 42);
    s.common.trace = true;
    let space = ControlSpace::Continuous {
        lo: vec![-2.5],
        hi: vec![2.5],
    };
    let result = plan(Toy::new(space, 0.4, 2.0), s);
    let trace = result.trace.unwrap();
    let first: Vec<f64> = trace.trials[..3].iter().map(|r| target(&r.input)).collect();
    let digest = trace
        .trials
        .iter()
        .fold(0u64, |h, r| splitmix(h ^ target(&r.input).to_bits()));
    // the first is the start's expansion 0: -2.5 + 5 u, u the first draw of key(42) . 0's
    // stream (0.24001107379499353, pinned in stream_tests.rs)
    assert_eq!(
        first,
        [-1.2999446310250322, -1.6869984125565574, -2.0176399805397423]
    );
    assert_eq!(digest, 0xe1d9_9feb_d90f_294f);
    assert_eq!(result.stats.trials, 87);
    let mut s = settings(30, 8, 42);
    s.common.trace = true;
    let discrete = plan(Toy::new(ControlSpace::Discrete { count: 7 }, 0.4, 2.0), s);
    let primitives: Vec<usize> = discrete.trace.unwrap().trials[..8]
        .iter()
        .map(|r| target(&r.input) as usize)
        .collect();
    assert_eq!(primitives, [1, 5, 5, 0, 6, 1, 3, 0]);
    assert_eq!(discrete.stats.trials, 77);
}

#[test]
fn a_sampler_for_the_other_kind_of_space_is_an_error_that_names_it() {
    let registry = Registry::<ToyState>::new();
    let common = Settings::default();
    for (space, sampler) in [
        (continuous(1), "primitives"),
        (ControlSpace::Discrete { count: 3 }, "uniform"),
    ] {
        let mut planner = registry
            .planner(
                &Choice::new("best_first"),
                Some(&Choice::new(sampler)),
                &common,
            )
            .unwrap();
        let err = planner
            .plan(&mut Toy::new(space, 0.0, 0.0), &mut Control::new())
            .unwrap_err();
        assert!(err.to_string().contains(sampler), "{err}");
    }
}
