//! Tests of the two additions to the paper's search: a goal that ends the plan, and branch and
//! bound (the rule is in the module documentation of `search`). Branch and bound must save
//! trials and never turn a plan that completes without it into one that does not.

use super::test_util::{open, plan as plan_config, Config};
use super::*;

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn unit(key: u64) -> f64 {
    (key >> 11) as f64 / (1u64 << 53) as f64
}

#[derive(Clone, Debug, PartialEq)]
struct Hop {
    x: f64,
    key: u64,
}

/// A one-dimensional Luxo: primitive k jumps `LENGTHS[k]` times a state-dependent factor in
/// [0.8, 1.2); a landing inside a pit is a fall (clause 0). The score is the distance, the goal
/// is `x >= end`, and the bound is the distance plus the longest jump for every remaining stage.
struct Hops {
    space: ControlSpace,
    lengths: [f64; 5],
    pits: Vec<(f64, f64)>,
    end: f64,
    bound: bool,
    goal: bool,
}

const LENGTHS: [f64; 5] = [0.1, 0.2, 0.35, 0.5, 0.75];

impl Hops {
    fn new(pits: Vec<(f64, f64)>, end: f64) -> Self {
        Hops {
            space: ControlSpace::Discrete { count: 5 },
            lengths: LENGTHS,
            pits,
            end,
            bound: true,
            goal: true,
        }
    }
}

impl Problem for Hops {
    type State = Hop;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn clause_names(&self) -> Vec<String> {
        vec!["pit".into()]
    }
    fn start(&mut self) -> Expansion<Hop> {
        Expansion::Survived {
            state: Hop { x: 0.0, key: 1 },
            score: 0.0,
            steps: 0,
        }
    }
    fn expand(&mut self, parent: &Hop, input: &Input, _depth: u32) -> Expansion<Hop> {
        let Input::Primitive(k) = *input else {
            panic!("discrete")
        };
        let key = splitmix(parent.key ^ splitmix(k as u64 + 1));
        let x = parent.x + self.lengths[k] * (0.8 + 0.4 * unit(key));
        if self.pits.iter().any(|&(a, b)| x > a && x < b) {
            return Expansion::Pruned {
                clause: 0,
                steps: 1,
            };
        }
        Expansion::Survived {
            state: Hop { x, key },
            score: x,
            steps: 1,
        }
    }
    fn has_goal(&self) -> bool {
        self.goal
    }
    fn is_goal(&mut self, state: &Hop, _depth: u32) -> bool {
        self.goal && state.x >= self.end
    }
    fn bound(&mut self, state: &Hop, _depth: u32, remaining: u32) -> Option<f64> {
        let longest = self.lengths.iter().fold(0.0, |a: f64, &b| a.max(b)) * 1.2;
        self.bound.then_some(state.x + remaining as f64 * longest)
    }
}

fn settings(seed: u64, bnb: bool) -> Config {
    Config {
        common: Settings {
            target_depth: 1000,
            seed,
            budget: Budget {
                max_trials: Some(20_000),
                ..Budget::default()
            },
            ..Settings::default()
        },
        own: BestFirstSettings {
            depth_max: 4,
            branch_and_bound: bnb,
            ..BestFirstSettings::default()
        },
    }
}

fn plan(problem: &mut Hops, seed: u64, bnb: bool) -> PlanResult {
    plan_config(problem, settings(seed, bnb))
}

/// Settings for the scripted trees: `v_retry`, `depth_max`, `target_depth`, the commitment.
fn scripted(v_retry: f64, depth_max: u32, target_depth: u32, commit: Commit) -> Config {
    Config {
        common: Settings {
            target_depth,
            ..Settings::default()
        },
        own: BestFirstSettings {
            v_retry,
            depth_max,
            commit,
            ..BestFirstSettings::default()
        },
    }
}

/// The position reached by a path, re-simulated; panics if a stage falls.
fn replay(problem: &mut Hops, inputs: &[Input]) -> f64 {
    let Expansion::Survived { mut state, .. } = problem.start() else {
        panic!("start")
    };
    for (i, input) in inputs.iter().enumerate() {
        match problem.expand(&state, input, i as u32 + 1) {
            Expansion::Survived { state: s, .. } => state = s,
            _ => panic!("stage {} falls", i + 1),
        }
    }
    state.x
}

/// Pits of width 0.25 to 0.55 every 1 to 2 m, from a seed.
fn course(seed: u64) -> (Vec<(f64, f64)>, f64) {
    let mut key = splitmix(seed + 1000);
    let mut pits = Vec::new();
    let mut x = 0.6;
    while x < 8.0 {
        key = splitmix(key);
        let width = 0.25 + 0.3 * unit(key);
        key = splitmix(key);
        pits.push((x, x + width));
        x += width + 0.6 + 1.2 * unit(key);
    }
    (pits, 8.0)
}

#[test]
fn a_goal_ends_the_plan_complete_at_the_first_node_that_reaches_it() {
    let mut problem = Hops::new(vec![], 3.0);
    let r = plan(&mut problem, 1, true);
    assert_eq!(r.status, Status::Complete);
    assert!(r.stats.goal_reached);
    assert!((r.inputs.len() as u32) < 1000);
    let x = replay(&mut problem, &r.inputs);
    assert!(x >= 3.0);
    // the path stops at the goal: one stage less is short of it
    let before = replay(&mut problem, &r.inputs[..r.inputs.len() - 1]);
    assert!(before < 3.0, "{before}");
}

#[test]
fn a_start_that_is_a_goal_is_complete_with_no_stages() {
    let mut problem = Hops::new(vec![], -1.0);
    let r = plan(&mut problem, 1, true);
    assert_eq!(r.status, Status::Complete);
    assert!(r.stats.goal_reached && r.inputs.is_empty() && r.stats.trials == 0);
}

#[test]
fn with_a_goal_the_target_depth_is_a_cap() {
    let mut problem = Hops::new(vec![], 100.0);
    let mut s = settings(1, true);
    s.common.target_depth = 12;
    let r = plan_config(&mut problem, s);
    assert_eq!(r.status, Status::BudgetExhausted);
    assert!(!r.stats.goal_reached);
    assert_eq!(r.inputs.len(), 12);
}

#[test]
fn without_a_goal_the_target_depth_ends_the_plan() {
    let mut problem = Hops::new(vec![], 3.0);
    problem.goal = false;
    let mut s = settings(1, true);
    s.common.target_depth = 12;
    let r = plan_config(&mut problem, s);
    assert_eq!(r.status, Status::Complete);
    assert!(!r.stats.goal_reached);
    assert_eq!(r.inputs.len(), 12);
}

/// Branch and bound on 60 plans (12 courses of pits, 5 seeds): every course crossed without it
/// is crossed with it, it sets nodes aside, and it costs no more trials. It does not save many
/// either: best-first search by distance seldom reaches a node whose deficit exceeds the longest
/// jump times its remaining stages before the window moves on (docs/luxo.md), and set-aside
/// nodes return when it does. The totals differ by the search's changed order, not by much.
#[test]
fn branch_and_bound_never_loses_a_crossing() {
    let (mut plain, mut bnb, mut cuts, mut revived) = (0u64, 0u64, 0u64, 0u64);
    let mut crossed = 0;
    for c in 0..12 {
        let (pits, end) = course(c);
        for seed in 0..5 {
            let mut problem = Hops::new(pits.clone(), end);
            let without = plan(&mut problem, seed, false);
            let with = plan(&mut problem, seed, true);
            assert_eq!(without.stats.bound_cuts, 0);
            if without.status == Status::Complete {
                crossed += 1;
                assert_eq!(with.status, Status::Complete, "course {c} seed {seed}");
            }
            if with.status == Status::Complete {
                assert!(replay(&mut problem, &with.inputs) >= end);
            }
            plain += without.stats.trials;
            bnb += with.stats.trials;
            cuts += with.stats.bound_cuts;
            revived += with.stats.bound_revived;
        }
    }
    assert!(
        crossed >= 50,
        "{crossed} of 60 crossed without branch and bound"
    );
    assert!(cuts > 0 && revived > 0, "cuts {cuts}, revived {revived}");
    assert!(
        bnb <= plain,
        "trials with branch and bound {bnb}, without {plain}"
    );
}

#[test]
fn a_problem_without_a_bound_is_searched_as_before() {
    let (pits, end) = course(3);
    let mut a = Hops::new(pits.clone(), end);
    a.bound = false;
    let mut s = settings(7, true);
    s.common.trace = true;
    let with_flag = plan_config(&mut a, s.clone());
    s.own.branch_and_bound = false;
    let without_flag = plan_config(&mut a, s);
    assert_eq!(with_flag.trace, without_flag.trace);
    assert_eq!(with_flag.stats.bound_cuts, 0);
}

/// Scripted values on a two-primitive tree, to pin the rule: node values come from `values` in
/// creation order, the bound is the value plus `slack` per remaining stage.
struct Scripted {
    space: ControlSpace,
    values: Vec<f64>,
    made: usize,
    slack: f64,
}

impl Problem for Scripted {
    type State = f64;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn start(&mut self) -> Expansion<f64> {
        Expansion::Survived {
            state: 0.0,
            score: 0.0,
            steps: 0,
        }
    }
    fn expand(&mut self, _parent: &f64, _input: &Input, _depth: u32) -> Expansion<f64> {
        self.made += 1;
        match self.values.get(self.made - 1) {
            Some(&v) if v.is_finite() => Expansion::Survived {
                state: v,
                score: v,
                steps: 1,
            },
            _ => Expansion::Pruned {
                clause: 0,
                steps: 1,
            },
        }
    }
    fn bound(&mut self, state: &f64, _depth: u32, remaining: u32) -> Option<f64> {
        Some(state + self.slack * remaining as f64)
    }
}

#[test]
fn a_node_that_cannot_reach_the_best_score_is_set_aside_and_revived_when_nothing_else_is_left() {
    // v_retry 0, horizon 3 (the target depth), slack 1 per stage. The start (0) gets child A
    // (2); A's child C (0.5) cannot reach 2 by the horizon (0.5 + 1 * 1 < 2) and is set aside
    // when created. A's second child and the start's second child fall: the heap is empty, but
    // A is not dead (C is alive below it). C returns, and its child completes the plan.
    let mut problem = Scripted {
        space: ControlSpace::Discrete { count: 2 },
        values: vec![2.0, 0.5, f64::NAN, f64::NAN, 1.0],
        made: 0,
        slack: 1.0,
    };
    let mut search = open(&mut problem, scripted(0.0, 10, 3, Commit::First));
    for _ in 0..4 {
        assert_eq!(search.step(), None);
    }
    let nodes = search.nodes();
    assert_eq!(nodes.len(), 3);
    assert!(nodes[2].set_aside && !nodes[1].set_aside && nodes[1].exhausted);
    assert_eq!(search.stats().bound_cuts, 1);
    assert_eq!(
        search.status(),
        None,
        "a set-aside node keeps the plan alive"
    );
    assert_eq!(search.step(), Some(Status::Complete));
    assert_eq!(search.stats().bound_revived, 1);
    assert_eq!(search.stats().trials, 5);
    assert_eq!(search.path().len(), 3);
    assert_eq!(search.path()[1], nodes[2].input.clone().unwrap());
}

#[test]
fn a_chosen_node_is_set_aside_and_returns_when_the_best_branch_dies() {
    // Three primitives, v_retry -10, horizon 4, slack 0.5. The start (0) gets A (1), A gets C
    // (3); two of C's children fall, so C's score drops below A's and the start's. When their
    // turn comes A (1 + 0.5 * 3 < 3) and the start (0 + 0.5 * 4 < 3) are set aside without a
    // trial, and C's third child D (3.5) is expanded instead. D's three children fall: D and C
    // are dead, the best open score is A's (1), and both set-aside nodes return.
    let mut problem = Scripted {
        space: ControlSpace::Discrete { count: 3 },
        values: vec![
            1.0,
            3.0,
            f64::NAN,
            f64::NAN,
            3.5,
            f64::NAN,
            f64::NAN,
            f64::NAN,
        ],
        made: 0,
        slack: 0.5,
    };
    let mut search = open(&mut problem, scripted(-10.0, 10, 4, Commit::First));
    for _ in 0..4 {
        assert_eq!(search.step(), None);
    }
    assert_eq!(search.stats().bound_cuts, 0);
    assert_eq!(search.step(), None);
    assert_eq!(search.stats().trials, 5);
    assert_eq!(
        search.stats().bound_cuts,
        2,
        "A and the start, when their turn came"
    );
    let nodes = search.nodes();
    assert!(nodes[0].set_aside && nodes[1].set_aside);
    assert_eq!(
        nodes.last().unwrap().parent,
        Some(nodes[2].id),
        "D is C's child"
    );
    for _ in 0..3 {
        assert_eq!(search.step(), None);
    }
    assert_eq!(search.stats().bound_revived, 2);
    assert!(search.nodes().iter().all(|n| !n.set_aside));
    assert_eq!(search.next_node(), Some(nodes[1].id), "A is next");
}

// The whole-window search (`Commit::Best`).

fn best_settings(seed: u64, bnb: bool, depth_max: u32, target_depth: u32) -> Config {
    let mut config = settings(seed, bnb);
    config.common.target_depth = target_depth;
    config.own.commit = Commit::Best;
    config.own.depth_max = depth_max;
    config
}

/// The best position after `stages` more stages from `state` over every primitive sequence,
/// and the first primitive of a sequence that reaches it (brute force).
fn best_sequence(problem: &mut Hops, state: &Hop, stages: u32) -> Option<(f64, usize)> {
    if stages == 0 {
        return Some((state.x, usize::MAX));
    }
    let mut best: Option<(f64, usize)> = None;
    for k in 0..5 {
        if let Expansion::Survived { state: s, .. } = problem.expand(state, &Input::Primitive(k), 0)
        {
            if let Some((x, _)) = best_sequence(problem, &s, stages - 1) {
                if best.is_none_or(|(b, _)| x > b) {
                    best = Some((x, k));
                }
            }
        }
    }
    best
}

#[test]
fn the_whole_window_search_tries_every_sequence_and_commits_towards_the_farthest() {
    // No pits: the first window (horizon 3 stages) expands the start and every node at depths
    // 1 and 2, 5 + 25 + 125 trials, then commits the first stage of the farthest 3-stage path.
    let mut problem = Hops::new(vec![], 100.0);
    problem.goal = false;
    let mut search = open(&mut problem, best_settings(3, false, 2, 10));
    for _ in 0..154 {
        assert_eq!(search.step(), None);
        assert!(search.committed().is_empty());
    }
    assert_eq!(search.step(), None);
    assert_eq!(search.stats().trials, 155);
    assert_eq!(search.committed().len(), 1);
    drop(search);
    let Expansion::Survived { state, .. } = problem.start() else {
        panic!("start")
    };
    let (_, first) = best_sequence(&mut problem, &state, 3).unwrap();
    let mut search = open(&mut problem, best_settings(3, false, 2, 10));
    for _ in 0..155 {
        search.step();
    }
    assert_eq!(search.committed(), &[Input::Primitive(first)]);
    // the next window expands only the kept leaves (the new depth)
    let kept_leaves = 25;
    for _ in 0..kept_leaves * 5 - 1 {
        assert_eq!(search.step(), None);
        assert_eq!(search.committed().len(), 1);
    }
    assert_eq!(search.step(), None);
    assert_eq!(search.committed().len(), 2);
}

#[test]
fn the_whole_window_search_ends_at_the_target_depth_on_the_best_leaf() {
    let mut problem = Hops::new(vec![], 100.0);
    problem.goal = false;
    let r = plan_config(&mut problem, best_settings(1, false, 2, 3));
    assert_eq!(r.status, Status::Complete);
    assert_eq!(r.inputs.len(), 3);
    let Expansion::Survived { state, .. } = problem.start() else {
        panic!("start")
    };
    let (best, _) = best_sequence(&mut problem, &state, 3).unwrap();
    assert_eq!(replay(&mut problem, &r.inputs), best);
}

/// The whole-window search with branch and bound on 60 plans (12 courses of pits, 5 seeds, a
/// fixed number of stages): the same plan, stage for stage, for fewer trials. The bound is
/// conservative, so a cut branch could never have held the window's farthest leaf; the plan is
/// the farthest leaf's path, whatever order the nodes were expanded in.
#[test]
fn branch_and_bound_gives_the_whole_window_search_the_same_plan_for_fewer_trials() {
    let (mut plain, mut bnb, mut cuts) = (0u64, 0u64, 0u64);
    for c in 0..12 {
        let (pits, end) = course(c);
        for seed in 0..5 {
            let mut problem = Hops::new(pits.clone(), end);
            problem.goal = false;
            let run =
                |problem: &mut Hops, bnb| plan_config(problem, best_settings(seed, bnb, 3, 12));
            let without = run(&mut problem, false);
            let with = run(&mut problem, true);
            assert_eq!(with.status, without.status, "course {c} seed {seed}");
            assert_eq!(with.inputs, without.inputs, "course {c} seed {seed}");
            assert!(with.stats.trials <= without.stats.trials);
            assert_eq!(with.stats.bound_exceeded, 0);
            plain += without.stats.trials;
            bnb += with.stats.trials;
            cuts += with.stats.bound_cuts;
        }
    }
    assert!(cuts > 0);
    assert!(
        (bnb as f64) < 0.8 * plain as f64,
        "trials with branch and bound {bnb}, without {plain}"
    );
}

/// With a goal: every course crossed without branch and bound is crossed with it, in fewer
/// trials overall.
#[test]
fn branch_and_bound_never_loses_a_crossing_of_the_whole_window_search() {
    let (mut plain, mut bnb, mut crossed) = (0u64, 0u64, 0);
    for c in 0..12 {
        let (pits, end) = course(c);
        for seed in 0..5 {
            let mut problem = Hops::new(pits.clone(), end);
            let run =
                |problem: &mut Hops, bnb| plan_config(problem, best_settings(seed, bnb, 3, 1000));
            let without = run(&mut problem, false);
            let with = run(&mut problem, true);
            if without.status == Status::Complete {
                crossed += 1;
                assert_eq!(with.status, Status::Complete, "course {c} seed {seed}");
                assert!(replay(&mut problem, &with.inputs) >= end);
            }
            plain += without.stats.trials;
            bnb += with.stats.trials;
        }
    }
    assert!(crossed >= 50, "{crossed} of 60 crossed");
    assert!(
        (bnb as f64) < 0.8 * plain as f64,
        "trials with branch and bound {bnb}, without {plain}"
    );
}

#[test]
fn a_goal_ends_the_whole_window_search_at_the_stage_that_reaches_it() {
    let mut problem = Hops::new(vec![], 3.0);
    let r = plan_config(&mut problem, best_settings(1, true, 3, 1000));
    assert_eq!(r.status, Status::Complete);
    assert!(r.stats.goal_reached);
    assert!(replay(&mut problem, &r.inputs) >= 3.0);
    assert!(replay(&mut problem, &r.inputs[..r.inputs.len() - 1]) < 3.0);
}

#[test]
fn a_window_no_path_crosses_is_infeasible() {
    // two primitives; every grandchild of the start falls: nothing reaches the horizon (2)
    let mut problem = Scripted {
        space: ControlSpace::Discrete { count: 2 },
        values: vec![1.0, 2.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN],
        made: 0,
        slack: 1.0,
    };
    let r = plan_config(&mut problem, scripted(-4.0, 1, 10, Commit::Best));
    assert_eq!(r.status, Status::Infeasible);
    assert_eq!(r.infeasible, Some(Infeasibility::Exhausted));
    assert_eq!(r.stats.trials, 6);
}

#[test]
fn the_whole_window_search_needs_a_discrete_control_space() {
    let mut problem = Scripted {
        space: ControlSpace::Continuous {
            lo: vec![0.0],
            hi: vec![1.0],
        },
        values: vec![],
        made: 0,
        slack: 1.0,
    };
    let s = scripted(-4.0, 20, 50, Commit::Best);
    assert!(matches!(
        BestFirst::open(&mut problem, s.common, s.own).map(|_| ()),
        Err(SearchError::Settings(m)) if m.contains("discrete")
    ));
}

#[test]
fn a_bound_a_stage_beats_is_counted() {
    // the bound claims at most 0.3 m a stage; the leap goes 0.6 to 0.9 m
    let mut problem = Hops::new(vec![], 100.0);
    problem.goal = false;
    problem.lengths = [0.1, 0.1, 0.1, 0.1, 0.75];
    let honest = plan_config(&mut problem, best_settings(1, true, 2, 6));
    assert_eq!(honest.stats.bound_exceeded, 0);
    struct Tight<'a>(&'a mut Hops);
    impl Problem for Tight<'_> {
        type State = Hop;
        fn control_space(&self) -> &ControlSpace {
            self.0.control_space()
        }
        fn start(&mut self) -> Expansion<Hop> {
            self.0.start()
        }
        fn expand(&mut self, parent: &Hop, input: &Input, depth: u32) -> Expansion<Hop> {
            self.0.expand(parent, input, depth)
        }
        fn bound(&mut self, state: &Hop, _depth: u32, remaining: u32) -> Option<f64> {
            Some(state.x + 0.3 * remaining as f64)
        }
    }
    let r = plan_config(Tight(&mut problem), best_settings(1, true, 2, 6));
    assert!(r.stats.bound_exceeded > 0);
}

/// A line without noise: primitive k moves `lengths[k]`; optionally a goal at a given (x,
/// depth). The bound is exact: the longest length per remaining stage.
struct Line {
    space: ControlSpace,
    lengths: Vec<f64>,
    goal: Option<(f64, u32)>,
}

impl Line {
    fn new(lengths: &[f64], goal: Option<(f64, u32)>) -> Self {
        Line {
            space: ControlSpace::Discrete {
                count: lengths.len(),
            },
            lengths: lengths.to_vec(),
            goal,
        }
    }
}

impl Problem for Line {
    type State = f64;
    fn control_space(&self) -> &ControlSpace {
        &self.space
    }
    fn start(&mut self) -> Expansion<f64> {
        Expansion::Survived {
            state: 0.0,
            score: 0.0,
            steps: 0,
        }
    }
    fn expand(&mut self, parent: &f64, input: &Input, _depth: u32) -> Expansion<f64> {
        let Input::Primitive(k) = *input else {
            panic!("discrete")
        };
        let x = parent + self.lengths[k];
        Expansion::Survived {
            state: x,
            score: x,
            steps: 1,
        }
    }
    fn has_goal(&self) -> bool {
        self.goal.is_some()
    }
    fn is_goal(&mut self, state: &f64, depth: u32) -> bool {
        self.goal == Some((*state, depth))
    }
    fn bound(&mut self, state: &f64, _depth: u32, remaining: u32) -> Option<f64> {
        let longest = self.lengths.iter().fold(0.0, |a: f64, &b| a.max(b));
        Some(state + longest * remaining as f64)
    }
}

#[test]
fn equal_leaves_are_chosen_by_their_primitives_not_by_the_search_order() {
    // two primitives of the same length: every window has tied leaves; with and without
    // branch and bound (which changes the order), the plan is the same
    for seed in 0..20 {
        let run = |bnb| {
            plan_config(
                Line::new(&[3.0, 1.0, 3.0, 0.5], None),
                best_settings(seed, bnb, 2, 8),
            )
        };
        let (with, without) = (run(true), run(false));
        assert_eq!(with.inputs, without.inputs, "seed {seed}");
        // the smaller sequence: primitive 0 wherever 0 and 2 tie
        assert!(with.inputs.iter().all(|i| *i == Input::Primitive(0)));
        assert!(with.stats.bound_cuts > 0);
    }
}

#[test]
fn a_goal_node_that_branch_and_bound_sets_aside_still_ends_the_plan() {
    // primitive 1 gains 1, primitive 0 nothing; the goal is standing still for one stage
    // (x 0 at depth 1). Whenever the start's child by primitive 0 comes after a leaf at x 2, it
    // is set aside (bound 1 < 2) as it is made; being a goal, it ends the plan all the same.
    let mut cut = 0;
    for seed in 0..20 {
        let r = plan_config(
            Line::new(&[0.0, 1.0], Some((0.0, 1))),
            best_settings(seed, true, 1, 10),
        );
        assert_eq!(r.status, Status::Complete, "seed {seed}");
        assert!(r.stats.goal_reached);
        assert_eq!(r.inputs, [Input::Primitive(0)]);
        cut += r.stats.bound_cuts;
    }
    assert!(cut > 0, "some seed set the goal node aside");
}

#[test]
fn set_aside_nodes_return_when_the_window_moves_on() {
    let r = plan_config(Line::new(&[0.1, 1.0], None), best_settings(1, true, 2, 8));
    assert!(r.stats.bound_cuts > 0 && r.stats.bound_revived > 0);
    assert_eq!(r.inputs, vec![Input::Primitive(1); 8]);
}
