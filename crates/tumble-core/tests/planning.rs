//! Planning tasks: the search over simulated stages, end to end in the core.

use tumble_core::builtin;
use tumble_core::search::{Control, Expansion, Input, Problem, Status};
use tumble_core::task::{parse_task, plan, replay, ExprEvaluator, PlanOptions, Task, TaskProblem};

fn task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Default::default()).unwrap()
}

fn opts(seconds: f64, seed: u64) -> PlanOptions {
    PlanOptions { seconds, seed, trials: Some(500_000), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None }
}

/// The pinned acrobot released horizontal: its head swings down through the bottom of the
/// swing (below y = -1.9, near t = 0.7 s) in the middle of a 1 s stage and is back above it
/// (about -0.93) at the end.
fn swing_task(prune: &str) -> Task {
    let src = format!(
        r#"
name = "swing"
figure = "acrobot-pinned"
score = "depth"
[servo]
kp = 200.0
kd = 20.0
[start]
q = [0.0, 0.0]
[search]
stage = 1.0
[inputs]
waist = [0.0, 0.0]
[prune]
{prune}
"#
    );
    parse_task(&src, "swing.toml", &Default::default()).unwrap()
}

/// A stage that crosses a prune region in its middle and leaves it by its end is pruned.
#[test]
fn a_stage_that_enters_and_leaves_a_prune_region_mid_stage_is_pruned() {
    // Without the clause: the stage survives, and its end state is outside the region ...
    let free = swing_task("never = \"head.y < -100\"");
    let mut p = TaskProblem::new(&free, ExprEvaluator::new(&free)).unwrap();
    let Expansion::Survived { state: s0, .. } = p.start() else { panic!("start") };
    let Expansion::Survived { state: end, .. } = p.expand(&s0, &Input::Targets(vec![0.0]), 1) else {
        panic!("the free swing must survive")
    };
    // ... but the head passed through it mid-stage (checked with a replay of every step).
    let r = replay(&free, ExprEvaluator::new(&free), &[Input::Targets(vec![0.0])]).unwrap();
    let lowest = r.q.chunks(2).map(|q| q[0].sin() + (q[0] + q[1]).sin()).fold(f64::INFINITY, f64::min);
    let head_end = end.q[0].sin() + (end.q[0] + end.q[1]).sin();
    assert!(lowest < -1.9 && head_end > -1.9, "lowest head {lowest}, at the end {head_end}");
    // With the clause, the same stage is pruned by it.
    let pruned = swing_task("head_low = \"head.y < -1.9\"");
    let mut p = TaskProblem::new(&pruned, ExprEvaluator::new(&pruned)).unwrap();
    let Expansion::Survived { state: s0, .. } = p.start() else { panic!("start") };
    match p.expand(&s0, &Input::Targets(vec![0.0]), 1) {
        Expansion::Pruned { clause, steps } => {
            assert_eq!(clause, 0);
            assert!(steps > 500 && steps < 1000, "pruned at step {steps}, inside the stage");
        }
        other => panic!("expected pruned, got {other:?}"),
    }
}

/// A complete plan's inputs replay unpruned to the requested duration, the same seed gives the
/// same plan, another seed another one.
#[test]
fn a_flip_plan_is_reproducible_and_replays_without_violation() {
    let t = task("flip");
    let a = plan(&t, ExprEvaluator::new(&t), &opts(6.0, 7), &mut Control::new()).unwrap();
    assert_eq!(a.status, Status::Complete);
    assert_eq!(a.inputs.len(), 30);
    assert!(a.stats.committed > 0, "a 30-stage plan with depth_max 20 commits");
    let b = plan(&t, ExprEvaluator::new(&t), &opts(6.0, 7), &mut Control::new()).unwrap();
    assert_eq!(a.inputs, b.inputs);
    assert_eq!(a.stats.trials, b.stats.trials);
    assert_eq!(a.stats.trial_depths, b.stats.trial_depths);
    let c = plan(&t, ExprEvaluator::new(&t), &opts(6.0, 8), &mut Control::new()).unwrap();
    assert_ne!(a.inputs, c.inputs);
    let r = replay(&t, ExprEvaluator::new(&t), &a.inputs).unwrap();
    assert_eq!(r.violation, None);
    assert_eq!(r.fault, None);
    assert_eq!(r.t.len(), 6001);
    // every input lies in the task's range
    for i in &a.inputs {
        let Input::Targets(v) = i else { panic!() };
        assert!(v[0] >= -2.5 && v[0] < 2.5);
    }
}

/// Memory is bounded by the planning window, not the motion: the peak live nodes of 60 s flip
/// plans stay within a small factor of 10 s ones (summed over seeds), far below the number of
/// nodes a search without commitment would hold.
#[test]
fn peak_live_nodes_do_not_grow_with_plan_duration() {
    let t = task("flip");
    let (mut short, mut long, mut survived_long) = (0, 0, 0);
    for seed in 1..=4 {
        short += plan(&t, ExprEvaluator::new(&t), &opts(10.0, seed), &mut Control::new()).unwrap().stats.peak_live_nodes;
        let l = plan(&t, ExprEvaluator::new(&t), &opts(60.0, seed), &mut Control::new()).unwrap();
        assert_eq!(l.status, Status::Complete);
        long += l.stats.peak_live_nodes;
        survived_long += l.stats.survived;
    }
    assert!((long as f64) < 2.5 * short as f64, "peaks: 60 s {long} vs 10 s {short}");
    assert!((long as f64) < 0.25 * survived_long as f64, "peak {long} of {survived_long} nodes made");
}

/// Pruned trials are counted by clause and every trial's depth is recorded (Figure 11).
#[test]
fn statistics_count_trials_by_clause() {
    let t = task("hop");
    let r = plan(&t, ExprEvaluator::new(&t), &opts(4.0, 3), &mut Control::new()).unwrap();
    let s = &r.stats;
    assert_eq!(s.pruned_by_clause.len(), 4);
    assert_eq!(s.trials, s.survived + s.pruned_by_clause.iter().sum::<u64>() + s.failed);
    assert_eq!(s.trial_depths.len() as u64, s.trials);
    assert!(s.trial_depths.iter().all(|&d| d >= 1 && d <= 20));
    assert!(s.steps > 0 && s.expand_seconds <= s.wall_seconds);
}

/// A trial budget ends the plan early with the best partial path, which replays unpruned.
#[test]
fn a_trial_budget_gives_a_partial_plan() {
    let t = task("cartwheel");
    let o = PlanOptions { trials: Some(40), ..opts(20.0, 1) };
    let r = plan(&t, ExprEvaluator::new(&t), &o, &mut Control::new()).unwrap();
    assert_eq!(r.status, Status::BudgetExhausted);
    assert_eq!(r.stats.trials, 40);
    assert!(!r.inputs.is_empty() && r.inputs.len() < 100);
    let rep = replay(&t, ExprEvaluator::new(&t), &r.inputs).unwrap();
    assert_eq!(rep.violation, None);
}

/// Regression: serde_json's default float parser is not exact, so planned inputs read back from
/// JSON could come back one ulp off and replay to a different, pruned motion. With the
/// `float_roundtrip` feature every f64 survives a JSON round trip bit for bit.
#[test]
fn planned_inputs_survive_a_json_round_trip_bit_for_bit() {
    let inputs = vec![Input::Targets(vec![0.43892065104007827]), Input::Targets(vec![-2.4999999999999996, 1e-300])];
    let text = serde_json::to_string(&inputs).unwrap();
    let back: Vec<Input> = serde_json::from_str(&text).unwrap();
    assert_eq!(back, inputs);
    let t = task("flip");
    let r = plan(&t, ExprEvaluator::new(&t), &opts(20.0, 1), &mut Control::new()).unwrap();
    let back: Vec<Input> = serde_json::from_str(&serde_json::to_string(&r.inputs).unwrap()).unwrap();
    assert_eq!(back, r.inputs);
    assert_eq!(replay(&t, ExprEvaluator::new(&t), &back).unwrap().violation, None);
}

/// The parallel search: several best nodes at once. The plan depends on the batch, not on the
/// threads that simulate it, and keeps the budgets exactly.
#[test]
fn a_batch_plans_the_same_on_any_number_of_threads() {
    for name in ["flip", "luxo-gap"] {
        let t = task(name);
        let run = |batch: u32, threads: u32, trials: Option<u64>| {
            let o = PlanOptions {
                trials,
                planner_settings: Some(serde_json::json!({"batch": batch, "threads": threads})),
                ..opts(if name == "flip" { 8.0 } else { t.duration }, 3)
            };
            plan(&t, ExprEvaluator::new(&t), &o, &mut Control::new()).unwrap()
        };
        let one = run(8, 1, Some(40_000));
        let two = run(8, 2, Some(40_000));
        let three = run(8, 3, Some(40_000));
        assert_eq!(one.inputs, two.inputs, "{name}");
        assert_eq!(one.inputs, three.inputs, "{name}");
        assert_eq!(one.stats.trials, two.stats.trials);
        assert_eq!(one.stats.steps, two.stats.steps);
        assert_eq!(one.status, two.status);
        // a batch of one is the paper's sequential search
        let seq = plan(&t, ExprEvaluator::new(&t), &PlanOptions { trials: Some(40_000), ..opts(if name == "flip" { 8.0 } else { t.duration }, 3) }, &mut Control::new()).unwrap();
        let b1 = run(1, 2, Some(40_000));
        assert_eq!(seq.inputs, b1.inputs);
        // the trial budget is kept exactly
        let short = run(8, 2, Some(1003));
        assert_eq!(short.stats.trials, 1003, "{name}");
    }
}
