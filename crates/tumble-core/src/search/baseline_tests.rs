//! The arena's baselines on problems whose answers are known: a one-joint reach and a tiny
//! discrete tree with one surviving path; determinism for a seed; the step budget.

use serde_json::json;

use super::*;

/// Every baseline, by registry name, with its default settings.
const BASELINES: [&str; 5] = ["predictive_sampling", "cem", "mppi", "samcon", "sst"];

fn planner(name: &str, settings: Settings, own: serde_json::Value) -> Box<dyn Planner<State>> {
    Registry::<State>::new()
        .planner(&Choice::with_settings(name, own), None, &settings)
        .unwrap()
}

fn settings(target_depth: u32, seed: u64, budget: Budget) -> Settings {
    Settings {
        target_depth,
        seed,
        budget,
        trace: false,
    }
}

fn without_times(mut stats: Stats) -> Stats {
    stats.wall_seconds = 0.0;
    stats.expand_seconds = 0.0;
    stats
}

/// The toys' state: a joint angle, or the primitives taken so far.
#[derive(Clone, Debug, PartialEq)]
enum State {
    Angle(f64),
    Path(Vec<usize>),
}

const STAGE_STEPS: u64 = 10;

/// One joint driven halfway to its target each stage; the goal is the angle within 0.02 of 0.8,
/// the score rewards nearness; an angle below -0.9 is pruned.
struct Reach {
    space: ControlSpace,
    goal: f64,
}

impl Reach {
    fn new(goal: f64) -> Self {
        Reach {
            space: ControlSpace::Continuous {
                lo: vec![-1.0],
                hi: vec![1.0],
            },
            goal,
        }
    }

    fn angle(s: &State) -> f64 {
        match s {
            State::Angle(x) => *x,
            State::Path(_) => f64::NAN,
        }
    }
}

impl Problem for Reach {
    type State = State;

    fn control_space(&self) -> &ControlSpace {
        &self.space
    }

    fn clause_names(&self) -> Vec<String> {
        vec!["low".into()]
    }

    fn start(&mut self) -> Expansion<State> {
        Expansion::Survived {
            state: State::Angle(0.0),
            score: -10.0 * (0.0 - self.goal).abs(),
            steps: 0,
        }
    }

    fn expand(&mut self, parent: &State, input: &Input, _depth: u32) -> Expansion<State> {
        let Input::Targets(u) = input else {
            return Expansion::Failed { steps: 0 };
        };
        let x = Reach::angle(parent) + 0.5 * (u[0] - Reach::angle(parent));
        if x < -0.9 {
            return Expansion::Pruned {
                clause: 0,
                steps: STAGE_STEPS,
            };
        }
        Expansion::Survived {
            state: State::Angle(x),
            score: -10.0 * (x - self.goal).abs(),
            steps: STAGE_STEPS,
        }
    }

    fn has_goal(&self) -> bool {
        true
    }

    fn is_goal(&mut self, state: &State, _depth: u32) -> bool {
        (Reach::angle(state) - self.goal).abs() < 0.02
    }

    fn features(&mut self, state: &State, out: &mut Vec<f64>) {
        out.push(Reach::angle(state));
    }
}

/// Three primitives; only the path [2, 0, 1, 2] survives (every other child is pruned at once)
/// and its end is the goal. The score grows with the depth.
struct Tree;

const ANSWER: [usize; 4] = [2, 0, 1, 2];

impl Problem for Tree {
    type State = State;

    fn control_space(&self) -> &ControlSpace {
        &ControlSpace::Discrete { count: 3 }
    }

    fn clause_names(&self) -> Vec<String> {
        vec!["wrong".into()]
    }

    fn start(&mut self) -> Expansion<State> {
        Expansion::Survived {
            state: State::Path(Vec::new()),
            score: 0.0,
            steps: 0,
        }
    }

    fn expand(&mut self, parent: &State, input: &Input, _depth: u32) -> Expansion<State> {
        let (State::Path(path), Input::Primitive(p)) = (parent, input) else {
            return Expansion::Failed { steps: 0 };
        };
        if ANSWER.get(path.len()) != Some(p) {
            return Expansion::Pruned {
                clause: 0,
                steps: STAGE_STEPS,
            };
        }
        let mut next = path.clone();
        next.push(*p);
        Expansion::Survived {
            score: next.len() as f64,
            state: State::Path(next),
            steps: STAGE_STEPS,
        }
    }

    fn has_goal(&self) -> bool {
        true
    }

    fn is_goal(&mut self, state: &State, _depth: u32) -> bool {
        matches!(state, State::Path(p) if p.len() == ANSWER.len())
    }

    fn features(&mut self, state: &State, out: &mut Vec<f64>) {
        if let State::Path(p) = state {
            out.push(p.len() as f64);
        }
    }
}

fn trials(n: u64) -> Budget {
    Budget {
        max_trials: Some(n),
        ..Budget::default()
    }
}

/// Replays a path from the start: every stage survives.
fn replay(problem: &mut dyn Problem<State = State>, inputs: &[Input]) -> State {
    let Expansion::Survived { mut state, .. } = problem.start() else {
        panic!("the start survives")
    };
    for (d, input) in inputs.iter().enumerate() {
        match problem.expand(&state, input, d as u32 + 1) {
            Expansion::Survived { state: s, .. } => state = s,
            other => panic!("stage {d} of the plan did not survive: {other:?}"),
        }
    }
    state
}

#[test]
fn every_baseline_reaches_one_joint_to_its_goal() {
    for name in BASELINES {
        for seed in [1, 2] {
            let mut p = planner(name, settings(1000, seed, trials(200_000)), json!({}));
            let r = p.plan(&mut Reach::new(0.8), &mut Control::new()).unwrap();
            assert_eq!(r.status, Status::Complete, "{name} seed {seed}: {:?}", r.stats);
            assert!(r.stats.goal_reached, "{name}");
            let end = replay(&mut Reach::new(0.8), &r.inputs);
            assert!(Reach::new(0.8).is_goal(&end, 0), "{name}: ends at {end:?}");
            assert_eq!(r.planner.name, name);
        }
    }
}

#[test]
fn every_baseline_finds_the_one_path_of_a_tiny_discrete_tree() {
    for name in BASELINES {
        for seed in [1, 2, 3] {
            let mut p = planner(name, settings(10, seed, trials(500_000)), json!({}));
            let r = p.plan(&mut Tree, &mut Control::new()).unwrap();
            assert_eq!(r.status, Status::Complete, "{name} seed {seed}: {:?}", r.stats);
            let path: Vec<usize> = r
                .inputs
                .iter()
                .map(|i| match i {
                    Input::Primitive(p) => *p,
                    other => panic!("{other:?}"),
                })
                .collect();
            assert_eq!(path, ANSWER, "{name} seed {seed}");
        }
    }
}

#[test]
fn a_baseline_is_a_pure_function_of_its_seed() {
    for name in BASELINES {
        let run = |seed: u64| {
            let mut p = planner(name, settings(60, seed, trials(3_000)), json!({}));
            let r = p.plan(&mut Reach::new(0.95), &mut Control::new()).unwrap();
            (r.inputs, without_times(r.stats))
        };
        assert_eq!(run(4), run(4), "{name}");
        assert_ne!(run(4).0, run(5).0, "{name}: seeds 4 and 5 gave one plan");
    }
}

#[test]
fn no_baseline_spends_more_than_its_step_budget() {
    // a goal that cannot be reached: every planner runs until its steps are spent
    for name in BASELINES.iter().chain(&["best_first"]) {
        for budget in [95u64, 1_000, 12_345] {
            let b = Budget {
                max_steps: Some(budget),
                ..Budget::default()
            };
            let mut p = planner(name, settings(1000, 3, b), json!({}));
            let r = p.plan(&mut Reach::new(5.0), &mut Control::new()).unwrap();
            assert_eq!(r.status, Status::BudgetExhausted, "{name}");
            assert_eq!(r.stats.limit, Some(Limit::Steps), "{name}");
            assert!(r.stats.steps <= budget, "{name}: {} steps of {budget}", r.stats.steps);
            assert!(r.stats.steps + STAGE_STEPS > budget, "{name}: stopped early at {} of {budget}", r.stats.steps);
        }
    }
}

#[test]
fn a_baseline_without_a_budget_stuck_at_the_start_is_infeasible() {
    // every child is pruned at the first stage: a shooting planner or a beam cannot go on,
    // and without a budget it may not start again
    struct Wall;
    impl Problem for Wall {
        type State = State;
        fn control_space(&self) -> &ControlSpace {
            &ControlSpace::Discrete { count: 2 }
        }
        fn start(&mut self) -> Expansion<State> {
            Expansion::Survived {
                state: State::Angle(0.0),
                score: 0.0,
                steps: 0,
            }
        }
        fn expand(&mut self, _: &State, _: &Input, _: u32) -> Expansion<State> {
            Expansion::Pruned { clause: 0, steps: 1 }
        }
    }
    for name in ["predictive_sampling", "cem", "mppi", "samcon"] {
        let mut p = planner(name, settings(5, 0, Budget::default()), json!({}));
        let r = p.plan(&mut Wall, &mut Control::new()).unwrap();
        assert_eq!(r.status, Status::Infeasible, "{name}");
        assert_eq!(r.infeasible, Some(Infeasibility::Stuck { depth: 0 }), "{name}");
    }
}

#[test]
fn settings_are_checked_and_recorded() {
    let s = settings(10, 0, trials(10));
    let registry = Registry::<State>::new();
    for (name, bad) in [
        ("predictive_sampling", json!({"samples": 0})),
        ("cem", json!({"smoothing": 1.0})),
        ("mppi", json!({"lambda": 0.0})),
        ("samcon", json!({"kept": 30, "samples": 10})),
        ("sst", json!({"goal_bias": 2.0})),
        ("cem", json!({"samplez": 3})),
    ] {
        assert!(
            matches!(registry.planner(&Choice::with_settings(name, bad.clone()), None, &s), Err(SearchError::Settings(_))),
            "{name} {bad}"
        );
    }
    let mut p = planner("cem", s, json!({"samples": 40}));
    let r = p.plan(&mut Reach::new(0.8), &mut Control::new()).unwrap();
    // elites default to max(samples / 10, 2)
    assert_eq!(r.planner.settings["elites"], json!(4));
    assert_eq!(r.planner.settings["samples"], json!(40));
    assert_eq!(r.planner.sampler, None);
}

#[test]
fn path_integral_weights_favour_the_best_and_ignore_the_pruned() {
    use super::mppi::path_integral_weights;
    use super::rollouts::Value;
    let v = |survived, score| Value { survived, score };
    let w = path_integral_weights(&[v(3, 1.0), v(3, 0.0), v(2, 9.0)], 0.1);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(w[2], 0.0);
    // normalised costs 0 and 1: weights in the ratio 1 : e^-10
    assert!((w[1] / w[0] - (-10.0f64).exp()).abs() < 1e-12);
}
