//! Tests of the variants of the paper's draw (`local`, `poses`, `adaptive`): each is
//! deterministic for a seed and draws the same at a tree position whatever the order of the
//! search, stays in the box, and has its own shape (near the stage's targets, on segments
//! between poses, following the best children).

use serde_json::json;

use super::stream_tests::{compare, traced, Pits};
use super::*;

fn square() -> ControlSpace {
    ControlSpace::Continuous {
        lo: vec![0.0, -1.0],
        hi: vec![1.0, 1.0],
    }
}

fn build(name: &str, settings: serde_json::Value) -> Box<dyn AnySampler> {
    Registry::<()>::new()
        .sampler(Some(&Choice::with_settings(name, settings)))
        .unwrap()
        .build(&square())
        .unwrap()
        .sampler
}

/// The three samplers with settings that make them differ from the uniform draw.
fn variants() -> Vec<(&'static str, serde_json::Value)> {
    vec![
        ("local", json!({ "start": [0.5, 0.0] })),
        (
            "poses",
            json!({ "poses": { "a": [0.0, -1.0], "b": [1.0, 0.5], "c": [0.3, 1.0] } }),
        ),
        ("adaptive", json!({ "start": [0.5, 0.0], "batch": 2 })),
    ]
}

fn view<'a>(key: NodeKey, expansions: u32, input: Option<&'a Input>) -> NodeView<'a> {
    NodeView {
        key,
        depth: 1,
        expansions,
        value: 0.0,
        input,
    }
}

fn targets(input: &Input) -> &[f64] {
    match input {
        Input::Targets(t) => t,
        Input::Primitive(_) => panic!("targets"),
    }
}

/// `n` draws of one node (expansions 0.., each from its own stream), the outcome of each
/// observed with `score` (None: pruned).
fn draws(
    sampler: &dyn AnySampler,
    input: Option<&Input>,
    n: u32,
    score: impl Fn(&[f64]) -> Option<f64>,
) -> Vec<Vec<f64>> {
    let key = NodeKey::root(7).child(3);
    let mut memo = NodeMemo::default();
    (0..n)
        .map(|k| {
            let v = view(key, k, input);
            let drawn = sampler
                .draw(&mut memo, &v, &mut key.child(k).rng())
                .unwrap();
            let outcome = match score(targets(&drawn)) {
                Some(score) => TrialOutcome::Survived { child: 1, score },
                None => TrialOutcome::Pruned { clause: 0 },
            };
            sampler.observe(&mut memo, &v, &drawn, &outcome);
            targets(&drawn).to_vec()
        })
        .collect()
}

fn plan_with_sampler(
    name: &str,
    settings: &serde_json::Value,
    v_retry: f64,
    seed: u64,
) -> PlanResult {
    let spec = Registry::<stream_tests::Spot>::new()
        .sampler(Some(&Choice::with_settings(name, settings.clone())))
        .unwrap();
    let mut config = traced(40, 4, seed, Commit::First, true);
    config.own.v_retry = v_retry;
    BestFirstPlanner::new(config.common, config.own)
        .with_sampler(spec)
        .plan(&mut Pits::new(square()), &mut Control::new())
        .unwrap()
}

#[test]
fn each_variant_is_deterministic_for_a_seed_and_records_its_settings() {
    for (name, settings) in variants() {
        let a = plan_with_sampler(name, &settings, -4.0, 3);
        let b = plan_with_sampler(name, &settings, -4.0, 3);
        let c = plan_with_sampler(name, &settings, -4.0, 4);
        assert_eq!(a.inputs, b.inputs, "{name}");
        assert_ne!(a.inputs, c.inputs, "{name}");
        let sampler = a.planner.sampler.unwrap();
        assert_eq!(sampler.name, name);
        assert!(sampler.settings.is_object(), "{name}");
    }
}

/// Another v_retry reorders the search; every position both plans reach drew the same input
/// with the same outcome (adaptive's memo changes only with its own node's expansions).
#[test]
fn each_variant_draws_the_same_at_a_tree_position_whatever_the_order() {
    for (name, settings) in variants() {
        let (mut common, mut moved) = (0, 0);
        for seed in 0..16 {
            let (c, m) = compare(
                &plan_with_sampler(name, &settings, -4.0, seed),
                &plan_with_sampler(name, &settings, -0.5, seed),
            );
            common += c;
            moved += m;
        }
        assert!(
            moved > 5,
            "{name}: {moved} of {common} common expansions moved"
        );
    }
}

#[test]
fn every_draw_is_inside_the_range() {
    let edge = Input::Targets(vec![1.0, -1.0]);
    let outside = Input::Targets(vec![0.99, 0.99]);
    for (name, settings) in variants() {
        let sampler = build(name, settings);
        for input in [None, Some(&edge), Some(&outside)] {
            for x in draws(&*sampler, input, 500, |x| Some(-x[0])) {
                assert!(
                    (0.0..=1.0).contains(&x[0]) && (-1.0..=1.0).contains(&x[1]),
                    "{name}: {x:?}"
                );
            }
        }
    }
}

#[test]
fn local_draws_concentrate_near_the_stage_targets() {
    let sampler = build("local", json!({ "start": [0.5, 0.0], "spread": [0.15, 0.3] }));
    let parent = Input::Targets(vec![0.3, 0.4]);
    assert_eq!(sampler.settings()["spread"], json!([0.15, 0.3]));
    for (input, centre) in [(Some(&parent), [0.3, 0.4]), (None, [0.5, 0.0])] {
        let xs = draws(&*sampler, input, 4000, |_| Some(0.0));
        for i in 0..2 {
            let mean = xs.iter().map(|x| x[i]).sum::<f64>() / xs.len() as f64;
            assert!(
                (mean - centre[i]).abs() < 0.02,
                "component {i}: mean {mean} vs {}",
                centre[i]
            );
            let sd = [0.15, 0.3][i];
            let near = xs
                .iter()
                .filter(|x| (x[i] - centre[i]).abs() < 2.0 * sd)
                .count();
            assert!(
                near as f64 > 0.93 * xs.len() as f64,
                "{near} of {} within 2 sd",
                xs.len()
            );
        }
    }
    // a given spread, one number for both
    let narrow = build("local", json!({ "spread": 0.01 }));
    for x in draws(&*narrow, Some(&parent), 200, |_| None) {
        assert!(
            (x[0] - 0.3).abs() < 0.06 && (x[1] - 0.4).abs() < 0.06,
            "{x:?}"
        );
    }
}

#[test]
fn poses_draws_lie_on_segments_between_two_poses() {
    let poses = [[0.0, -1.0], [1.0, 0.5], [0.3, 1.0]];
    let sampler = build("poses", variants()[1].1.clone());
    let xs = draws(&*sampler, None, 2000, |_| Some(0.0));
    let mut exact = 0;
    for x in &xs {
        let on = poses
            .iter()
            .flat_map(|a| poses.iter().map(move |b| (a, b)))
            .any(|(a, b)| {
                let d = [b[0] - a[0], b[1] - a[1]];
                let len2 = d[0] * d[0] + d[1] * d[1];
                let w = if len2 == 0.0 {
                    0.0
                } else {
                    ((x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1]) / len2
                };
                (0.0..=1.0).contains(&w)
                    && (a[0] + w * d[0] - x[0]).hypot(a[1] + w * d[1] - x[1]) < 1e-12
            });
        assert!(on, "{x:?} is on no segment");
        exact += poses.iter().any(|p| p[0] == x[0] && p[1] == x[1]) as usize;
    }
    // a == b in a third of the draws gives the pose itself
    assert!(
        (500..850).contains(&exact),
        "{exact} of 2000 draws are poses"
    );
}

#[test]
fn poses_are_refused_outside_the_range_or_fewer_than_two() {
    let registry = Registry::<()>::new();
    let err = |settings| {
        registry
            .sampler(Some(&Choice::with_settings("poses", settings)))
            .unwrap()
            .build(&square())
            .err()
            .unwrap()
            .to_string()
    };
    assert!(err(json!({ "poses": { "a": [0.0, 0.0] } })).contains("at least two"));
    let e = err(json!({ "poses": { "a": [0.0, 0.0], "b": [1.5, 0.0] } }));
    assert!(e.contains("\"b\"") && e.contains("outside"), "{e}");
    assert!(err(json!({ "poses": { "a": [0.0], "b": [1.0] } })).contains("1 targets"));
    assert!(err(json!({ "pose": {} })).contains("unknown field"));
}

/// `hold`: a node's first expansion keeps the targets that made it, its later ones are blends
/// (the start, which no input made, draws a blend first too); without it, the plain blend, bit
/// for bit; a hold that is not true or false is refused.
#[test]
fn poses_hold_keeps_the_nodes_own_targets_first() {
    let table = variants()[1].1["poses"].clone();
    let held = build("poses", json!({ "poses": table.clone(), "hold": true }));
    let own = Input::Targets(vec![0.77, 0.11]);
    let xs = draws(&*held, Some(&own), 200, |_| Some(0.0));
    assert_eq!(xs[0], vec![0.77, 0.11]);
    assert!(xs[1..].iter().all(|x| x.as_slice() != [0.77, 0.11]));
    let plain = build("poses", json!({ "poses": table.clone() }));
    assert_eq!(xs[1..], draws(&*plain, Some(&own), 200, |_| Some(0.0))[1..]);
    assert_ne!(draws(&*held, None, 1, |_| Some(0.0))[0], vec![0.77, 0.11]);
    assert_eq!(draws(&*held, None, 20, |_| Some(0.0)), draws(&*plain, None, 20, |_| Some(0.0)));

    let off = build("poses", json!({ "poses": table.clone(), "hold": false }));
    assert_eq!(draws(&*plain, Some(&own), 50, |_| Some(0.0)), draws(&*off, Some(&own), 50, |_| Some(0.0)));
    assert_eq!(off.settings()["hold"], json!(false));
    let e = Registry::<()>::new()
        .sampler(Some(&Choice::with_settings("poses", json!({ "poses": table, "hold": 0.5 }))))
        .unwrap()
        .build(&square())
        .err()
        .map(|e| e.to_string());
    assert!(e.as_deref().is_some_and(|e| e.contains("expected a boolean")), "{e:?}");
}

/// The default spread of `local` and `adaptive` is half of each range over the square root of
/// the number of inputs: one servo steps by half its range, and the length of a step over all
/// the components is the same share of the box for any number of them.
#[test]
fn the_default_spread_scales_with_the_number_of_inputs() {
    for name in ["local", "adaptive"] {
        let s = build(name, json!({}));
        let want = [0.5 / 2f64.sqrt(), 2.0 * 0.5 / 2f64.sqrt()];
        let got: Vec<f64> = serde_json::from_value(s.settings()["spread"].clone()).unwrap();
        assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-12), "{name}: {got:?}");
    }
    assert_eq!(super::default_spread(&[-2.5], &[2.5]), vec![2.5]);
    let five = super::default_spread(&[0.0; 5], &[1.0; 5]);
    assert!(five.iter().all(|x| (x - 0.5 / 5f64.sqrt()).abs() < 1e-12), "{five:?}");
    let step = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((step(&five) - step(&[0.5])).abs() < 1e-12);
}

/// A toy problem: the score is minus the distance to (0.9, 0.6), and inputs with x < 0.2 are
/// pruned. The node's mean starts at (0.5, 0.0) and moves to the goal; its spread narrows.
#[test]
fn adaptive_mean_moves_toward_the_best_scoring_children() {
    let sampler = build("adaptive", json!({ "start": [0.5, 0.0], "spread": [0.15, 0.3] }));
    let goal = [0.9, 0.6];
    let score = |x: &[f64]| (x[0] >= 0.2).then(|| -(x[0] - goal[0]).hypot(x[1] - goal[1]));
    let key = NodeKey::root(1);
    let mut memo = NodeMemo::default();
    for k in 0..60 {
        let v = view(key, k, None);
        let drawn = sampler
            .draw(&mut memo, &v, &mut key.child(k).rng())
            .unwrap();
        let outcome = match score(targets(&drawn)) {
            Some(score) => TrialOutcome::Survived { child: 1, score },
            None => TrialOutcome::Pruned { clause: 0 },
        };
        sampler.observe(&mut memo, &v, &drawn, &outcome);
    }
    let memo = memo.get::<AdaptiveMemo>().expect("an adaptive memo");
    let dist = (memo.mean[0] - goal[0]).hypot(memo.mean[1] - goal[1]);
    let dist0 = (0.5 - goal[0]).hypot(0.0 - goal[1]);
    assert!(
        dist < 0.3 * dist0,
        "mean {:?} is {dist} from the goal, {dist0} at first",
        memo.mean
    );
    assert!(
        memo.spread.iter().zip([0.15, 0.3]).all(|(s, s0)| *s < s0),
        "{:?}",
        memo.spread
    );
    assert!(
        memo.spread
            .iter()
            .zip([0.02, 0.04])
            .all(|(s, floor)| *s >= floor),
        "{:?}",
        memo.spread
    );

    // with batch 4, the first four draws share the initial distribution: a different
    // outcome of the first cannot change the next three
    let same = draws(&*sampler, None, 4, |_| Some(0.0));
    let other = draws(&*sampler, None, 4, |x| Some(x[0]));
    assert_eq!(same, other);
}

#[test]
fn adaptive_settings_are_checked() {
    let registry = Registry::<()>::new();
    for settings in [
        json!({ "elite": 0 }),
        json!({ "batch": 0 }),
        json!({ "smoothing": 1.5 }),
        json!({ "min_spread": [0.1] }),
        json!({ "spread": -1.0 }),
        json!({ "elites": 3 }),
    ] {
        let built = registry
            .sampler(Some(&Choice::with_settings("adaptive", settings.clone())))
            .unwrap()
            .build(&square());
        assert!(built.is_err(), "{settings}");
    }
    let s = build("adaptive", json!({})).settings();
    assert_eq!(s["elite"], json!(3));
    assert_eq!(s["batch"], json!(4));
    assert_eq!(s["smoothing"], json!(0.7));
    assert_eq!(s["patience"], json!(2));
    // 0.4 of the default spread, 0.5 (hi - lo) / sqrt(2), on the square's ranges 1 and 2
    let floor: Vec<f64> = serde_json::from_value(s["min_spread"].clone()).unwrap();
    let want = [0.2 / 2f64.sqrt(), 0.4 / 2f64.sqrt()];
    assert!(floor.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12), "{floor:?}");
    // a spread given: the floor is 0.4 of it
    let s = build("adaptive", json!({ "spread": [0.15, 0.3] })).settings();
    let floor: Vec<f64> = serde_json::from_value(s["min_spread"].clone()).unwrap();
    assert!(floor.iter().zip([0.06, 0.12]).all(|(a, b)| (a - b).abs() < 1e-12), "{floor:?}");
}

/// A node whose children stop improving on its best ones starts afresh after `patience` stale
/// batches: its mean back at its stage's targets, its spread the initial one. Without the
/// restart (patience 0) it stays narrowed around its first elites.
#[test]
fn a_stale_adaptive_node_starts_afresh() {
    let run = |patience: u32| {
        let sampler = build(
            "adaptive",
            json!({ "start": [0.5, 0.0], "spread": [0.15, 0.3], "patience": patience, "batch": 4 }),
        );
        let key = NodeKey::root(1);
        let mut memo = NodeMemo::default();
        let mut after = Vec::new();
        for k in 0..16 {
            let v = view(key, k, None);
            let drawn = sampler.draw(&mut memo, &v, &mut key.child(k).rng()).unwrap();
            // the first batch survives with scores near 1; every later child is pruned
            let outcome = if k < 4 {
                TrialOutcome::Survived { child: 1, score: 1.0 - targets(&drawn)[0].abs() }
            } else {
                TrialOutcome::Pruned { clause: 0 }
            };
            sampler.observe(&mut memo, &v, &drawn, &outcome);
            let m = memo.get::<AdaptiveMemo>().unwrap();
            after.push((m.mean.clone(), m.spread.clone()));
        }
        after
    };
    let fresh = run(2);
    let never = run(0);
    // after the first batch both have moved toward the elites and narrowed
    assert_eq!(fresh[3], never[3]);
    assert!(fresh[3].1.iter().zip([0.15, 0.3]).all(|(s, s0)| *s < s0), "{:?}", fresh[3]);
    // the next two batches add no surviving elite: with patience 2 the node restarts at the
    // end of the third batch (draw 12); without it the node stays narrowed around its elites
    assert_eq!(fresh[7], never[7]);
    assert_eq!(fresh[11], (vec![0.5, 0.0], vec![0.15, 0.3]));
    assert_eq!(never[11].1, never[3].1);
    assert_ne!(never[11].0, vec![0.5, 0.0]);
}
