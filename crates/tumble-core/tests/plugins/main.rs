//! The plug-in seams, proven from outside the search: a toy planner (`greedy.rs`) and a toy
//! sampler (`local_best.rs`), each one trait and one registry entry, plan a toy problem
//! (`line.rs`) by name through the public API alone, beside the built-in planner and samplers.

mod greedy;
mod line;
mod local_best;

use line::{Line, Spot};
use serde_json::json;
use tumble_core::search::{
    Budget, Choice, Control, Input, Limit, PlanResult, Registry, SearchError, Settings, Status,
    TrialOutcome,
};

fn registry() -> Registry<Spot> {
    let mut registry = Registry::new();
    greedy::register(&mut registry);
    local_best::register(&mut registry);
    registry
}

fn settings(target_depth: u32, seed: u64) -> Settings {
    Settings {
        target_depth,
        seed,
        ..Settings::default()
    }
}

fn plan(
    planner: Choice,
    sampler: Option<Choice>,
    settings: &Settings,
) -> Result<PlanResult, SearchError> {
    plan_on(&mut Line::new(), planner, sampler, settings)
}

fn plan_on(
    line: &mut Line,
    planner: Choice,
    sampler: Option<Choice>,
    settings: &Settings,
) -> Result<PlanResult, SearchError> {
    let mut planner = registry().planner(&planner, sampler.as_ref(), settings)?;
    planner.plan(line, &mut Control::new())
}

#[test]
fn the_registry_lists_the_built_in_and_the_registered_plug_ins() {
    let r = registry();
    assert_eq!(
        r.planner_names().collect::<Vec<_>>(),
        ["best_first", "cem", "greedy", "mppi", "predictive_sampling", "samcon", "sst"]
    );
    assert_eq!(
        r.sampler_names().collect::<Vec<_>>(),
        ["adaptive", "local", "local_best", "poses", "primitives", "uniform"]
    );
}

#[test]
fn a_registered_planner_and_sampler_plan_by_name() {
    let r = plan(
        Choice::with_settings("greedy", json!({"width": 3})),
        Some(Choice::with_settings("local_best", json!({"spread": 0.1}))),
        &settings(30, 1),
    )
    .unwrap();
    assert_eq!(r.status, Status::Complete);
    assert_eq!(r.inputs.len(), 30);
    assert!(
        Line::new().replay(&r.inputs).is_some(),
        "the path replays unpruned"
    );
    // the result records the planner and the sampler with their settings resolved
    assert_eq!(r.planner.name, "greedy");
    assert_eq!(r.planner.settings, json!({"width": 3, "attempts": 100}));
    assert_eq!(r.planner.common.target_depth, 30);
    assert_eq!(
        r.planner.sampler,
        Some(Choice::with_settings("local_best", json!({"spread": 0.1})))
    );
    // common statistics, the planner's own counter, no trace (no tree)
    let s = &r.stats;
    assert_eq!(s.trials, s.survived + s.pruned() + s.failed);
    assert_eq!(s.max_depth, 30);
    assert_eq!(
        s.steps,
        s.trial_depths.len() as u64 * 10 + r.stats.planner_stats["attempts"].as_u64().unwrap()
    );
    assert!(s.planner_stats["attempts"].as_u64().unwrap() >= 1);
    assert!(r.trace.is_none());
}

#[test]
fn a_plug_in_plan_is_a_function_of_the_seed() {
    let run = |seed| {
        plan(
            Choice::new("greedy"),
            Some(Choice::new("local_best")),
            &settings(40, seed),
        )
        .unwrap()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a.inputs, b.inputs);
    assert_eq!(a.stats.trial_depths, b.stats.trial_depths);
    assert_ne!(a.inputs, c.inputs);
}

#[test]
fn a_plug_in_planner_spends_the_shared_budget() {
    let mut s = settings(1000, 1);
    s.budget = Budget {
        max_trials: Some(25),
        ..Budget::default()
    };
    let r = plan(Choice::new("greedy"), None, &s).unwrap();
    assert_eq!(r.status, Status::BudgetExhausted);
    assert_eq!(r.stats.limit, Some(Limit::Trials));
    assert_eq!(r.stats.trials, 25);
    assert!(!r.inputs.is_empty() && Line::new().replay(&r.inputs).is_some());
    // without a sampler named, the continuous space gets the built-in uniform box
    assert_eq!(r.planner.sampler, Some(Choice::new("uniform")));
}

/// The paper's search draws with the registered sampler, which sees each node's earlier
/// children: every odd expansion of a node lies within the spread of its best child so far.
#[test]
fn the_paper_planner_draws_with_a_registered_sampler_that_sees_each_nodes_children() {
    let mut s = settings(60, 2);
    s.trace = true;
    // noisy scores and a small retry penalty: the search comes back to nodes often
    let mut line = Line::new();
    line.noise = 10.0;
    let r = plan_on(
        &mut line,
        Choice::with_settings("best_first", json!({"v_retry": -0.5})),
        Some(Choice::with_settings("local_best", json!({"spread": 0.02}))),
        &s,
    )
    .unwrap();
    assert_eq!(r.status, Status::Complete);
    assert!(Line::new().replay(&r.inputs).is_some());
    assert_eq!(r.planner.name, "best_first");
    assert_eq!(r.planner.sampler.as_ref().unwrap().name, "local_best");
    let target = |i: &Input| match i {
        Input::Targets(t) => t[0],
        Input::Primitive(_) => unreachable!(),
    };
    // per node: its expansions so far and its best child's (target, score)
    let mut seen: std::collections::HashMap<u64, (u32, Option<(f64, f64)>)> = Default::default();
    let mut near = 0;
    for t in &r.trace.unwrap().trials {
        let (k, best) = seen.entry(t.parent).or_default();
        if let (1, Some((b, _))) = (*k % 2, *best) {
            assert!((target(&t.input) - b).abs() <= 0.02, "trial {}", t.trial);
            near += 1;
        }
        if let TrialOutcome::Survived { score, .. } = t.outcome {
            if best.is_none_or(|(_, v)| score > v) {
                *best = Some((target(&t.input), score));
            }
        }
        *k += 1;
    }
    assert!(near > 50, "{near} draws near a best child");
}

#[test]
fn a_misspelt_setting_is_an_error_that_names_it() {
    let s = settings(10, 1);
    let err = |planner: Choice, sampler: Option<Choice>| {
        plan(planner, sampler, &s).unwrap_err().to_string()
    };
    assert!(err(Choice::with_settings("greedy", json!({"widht": 3})), None).contains("widht"));
    assert!(err(
        Choice::with_settings("best_first", json!({"v_retyr": -4.0})),
        None
    )
    .contains("v_retyr"));
    let sampler = Some(Choice::with_settings("local_best", json!({"spred": 0.1})));
    assert!(err(Choice::new("greedy"), sampler).contains("spred"));
    let uniform = Some(Choice::with_settings("uniform", json!({"spread": 0.1})));
    assert!(err(Choice::new("best_first"), uniform).contains("spread"));
    let unknown = err(Choice::new("grredy"), None);
    assert!(
        unknown.contains("grredy") && unknown.contains("best_first, cem, greedy") && unknown.contains("\"greedy\"?"),
        "{unknown}"
    );
    assert!(err(Choice::new("greedy"), Some(Choice::new("gaussian"))).contains("gaussian"));
}
