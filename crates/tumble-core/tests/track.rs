//! Closed loop: the world, its disturbances, and replanning from the world's state.

use tumble_core::builtin;
use tumble_core::search::{Control, Status};
use tumble_core::task::{parse_task, plan, plan_from, replay, ExprEvaluator, PlanOptions, Resolver, Task};
use tumble_core::engine::{Engine, NativeEngine};
use tumble_core::task::Resume;
use tumble_core::track::{run_world, track, Disturbances, Ending, Push, TrackOptions, World, WorldEngine};

fn task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Resolver::default()).unwrap()
}

fn opts(seconds: f64, seed: u64, trials: u64) -> PlanOptions {
    PlanOptions { seconds, seed, trials: Some(trials), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None }
}

fn no_disturbance(seconds: f64, seed: u64) -> TrackOptions {
    let mut o = TrackOptions::new(seconds, seed);
    o.replan_trials = Some(2000);
    o
}

/// Undisturbed, the world is the model: closed loop follows the nominal plan exactly (each
/// replan is warm-started with the rest of the last plan and keeps to it), and both complete.
#[test]
fn undisturbed_closed_loop_follows_the_nominal_plan() {
    for name in ["flip", "hop"] {
        let t = task(name);
        let r = track(&t, &no_disturbance(6.0, 3), None, None, &mut || {}).unwrap();
        let nominal = r.nominal.as_ref().unwrap();
        assert_eq!(nominal.status, Status::Complete, "{name}");
        assert_eq!(r.closed.ending, Ending::Complete, "{name}");
        assert_eq!(r.open.as_ref().unwrap().ending, Ending::Complete, "{name}");
        assert_eq!(r.closed.replay.inputs, nominal.inputs, "{name}: closed loop left the nominal plan");
        assert_eq!(r.closed.replay.q, r.open.as_ref().unwrap().replay.q, "{name}");
    }
}

/// A replan from a state of a planned motion, at its depth, finds a path of the horizon; its
/// score counts the absolute depth.
#[test]
fn a_replan_resumes_from_a_mid_motion_state() {
    let t = task("flip");
    let nominal = plan(&t, ExprEvaluator::new(&t), &opts(10.0, 1, 500_000), &mut Control::new()).unwrap();
    let r = replay(&t, ExprEvaluator::new(&t), &nominal.inputs).unwrap();
    for k in [1usize, 5, 20] {
        let from = Resume { state: r.stage_states[k].clone(), depth: k as u32, warm: vec![] };
        let p = plan_from(&t, ExprEvaluator::new(&t), &opts(2.0, 7, 20_000), &mut Control::new(), NativeEngine::new(&t).unwrap(), Some(from)).unwrap();
        assert_eq!(p.status, Status::Complete, "from stage {k}");
        assert_eq!(p.inputs.len(), 10);
    }
    // warm-started with the nominal plan's rest, the replan keeps to it and spends a trial per stage
    let k = 4;
    let warm: Vec<_> = nominal.inputs[k..k + 10].to_vec();
    let from = Resume { state: r.stage_states[k].clone(), depth: k as u32, warm: warm.clone() };
    let p = plan_from(&t, ExprEvaluator::new(&t), &opts(2.0, 7, 20_000), &mut Control::new(), NativeEngine::new(&t).unwrap(), Some(from)).unwrap();
    assert_eq!(p.inputs, warm);
    assert_eq!(p.stats.trials, 10);
}

/// A push is an impulse through the centre of mass: in flight it changes the centre of mass's
/// horizontal velocity by impulse / mass, and nothing else about the motion relative to it.
#[test]
fn a_push_changes_the_centre_of_mass_velocity_by_impulse_over_mass() {
    let src = builtin::task("flip").unwrap().replace("[start]\nq = [0.0, 0.0, \"pi / 2\", 0.0]", "[start]\nq = [0.0, 50.0, \"pi / 2\", 0.3]");
    let t = parse_task(&src, "high.toml", &Resolver::default()).unwrap();
    let mass: f64 = t.figure.links.iter().map(|l| l.mass).sum();
    let push = |impulse: f64| {
        let world = World { pushes: vec![Push { t: 0.1, impulse, seconds: 0.05 }], ..World::default() };
        let mut e = WorldEngine::new(&t, &world).unwrap();
        let mut s = e.start(&t.q0, &t.qd0).unwrap();
        let hold = t.hold_targets();
        e.begin_stage(&s);
        for _ in 0..300 {
            e.step(&mut s, &hold).unwrap();
        }
        let mut sim = t.simulator().unwrap();
        let k = sim.measure(&s.q, &s.qd).clone();
        (k.total_com(&t.figure).1, s)
    };
    let (v0, s0) = push(0.0);
    let (v1, s1) = push(15.0);
    let (v2, _) = push(-15.0);
    assert!((v1[0] - v0[0] - 15.0 / mass).abs() < 1e-9, "{} vs {}", v1[0] - v0[0], 15.0 / mass);
    assert!((v2[0] - v0[0] + 15.0 / mass).abs() < 1e-9);
    assert!((v1[1] - v0[1]).abs() < 1e-9);
    // the joint moves as without the push (a uniform field does not bend the figure)
    assert!((s1.q[3] - s0.q[3]).abs() < 1e-9);
}

/// The world's draws: push times at exponential intervals of the mean asked for, signs both
/// ways, mass factors in 1 +- the error, a terrain perturbed by at most the noise and smoothly,
/// its walls kept; each kind from its own stream, all from the seed.
#[test]
fn the_world_is_drawn_from_the_seed() {
    let t = task("luxo-gaps");
    let d = Disturbances { push: 10.0, every: 0.5, mass_error: 0.2, terrain_noise: 0.03, ..Disturbances::default() };
    let w = World::draw(&t, &d, 11, 200.0).unwrap();
    assert_eq!(w, World::draw(&t, &d, 11, 200.0).unwrap());
    assert_ne!(w, World::draw(&t, &d, 12, 200.0).unwrap());
    let n = w.pushes.len() as f64;
    assert!((n / 200.0 - 2.0).abs() < 0.3, "{n} pushes in 200 s at one per 0.5 s");
    assert!(w.pushes.windows(2).all(|p| p[0].t < p[1].t));
    let plus = w.pushes.iter().filter(|p| p.impulse == 10.0).count() as f64;
    assert!(w.pushes.iter().all(|p| p.impulse.abs() == 10.0) && (plus / n - 0.5).abs() < 0.1);
    assert!(w.mass_factors.iter().all(|f| (0.8..=1.2).contains(f)) && w.mass_factors.len() == t.figure.links.len());
    // pushes alone do not re-deal the masses
    let d2 = Disturbances { push: 0.0, ..d.clone() };
    assert_eq!(World::draw(&t, &d2, 11, 200.0).unwrap().mass_factors, w.mass_factors);
    let wt = w.task(&t).unwrap();
    for (a, b) in wt.figure.links.iter().zip(&t.figure.links) {
        assert!(a.mass != b.mass && (a.mass / b.mass - a.inertia / b.inertia).abs() < 1e-12);
    }
    let mut last = wt.terrain.height(-5.0) - t.terrain.height(-5.0);
    let mut x = -5.0;
    while x < 20.0 {
        x += 0.01;
        // off the walls (a pit's edges), the difference is the perturbation
        if [1.5, 1.82, 2.62, 2.94].iter().all(|e: &f64| (x - e).abs() > 0.06) {
            let dh = wt.terrain.height(x) - t.terrain.height(x);
            assert!(dh.abs() <= 0.03 + 1e-12, "{dh} at {x}");
            // the steepest a cosine between knots 0.5 m apart and 0.06 m from each other gets: 0.19
            assert!((dh - last).abs() < 0.01 * 0.06 * std::f64::consts::PI / (2.0 * 0.5) * 1.05, "not smooth at {x}");
            last = dh;
        } else {
            last = wt.terrain.height(x + 0.01) - t.terrain.height(x + 0.01);
        }
    }
    // the pits are still 5 m deep
    assert!(wt.terrain.height(1.66) < -4.9 && wt.terrain.height(2.78) < -4.9);
    // the ground reaches further, but the course ends where the task's does: the goal
    // (`back.x > terrain.end`) is the task's
    let (n0, n1) = (t.terrain.points.len(), wt.terrain.points.len());
    assert!(wt.terrain.points[n1 - 1][0] > t.terrain.points[n0 - 1][0] + 50.0);
    assert_eq!((wt.terrain.start(), wt.terrain.end()), (t.terrain.start(), t.terrain.end()));
    assert_eq!(t.terrain.end(), t.terrain.points[n0 - 1][0]);
}

/// The delay holds the targets back: with a delay of d, the first d seconds run on the start's
/// targets, then the world runs as without it, d later.
#[test]
fn the_delay_holds_the_targets_back() {
    let t = task("flip");
    let run = |delay: f64, steps: usize| {
        let world = World { delay, ..World::default() };
        let mut e = WorldEngine::new(&t, &world).unwrap();
        let mut s = e.start(&t.q0, &t.qd0).unwrap();
        e.begin_stage(&s);
        let targets = vec![1.5];
        for _ in 0..steps {
            e.step(&mut s, &targets).unwrap();
        }
        s
    };
    let held = {
        let world = World::default();
        let mut e = WorldEngine::new(&t, &world).unwrap();
        let mut s = e.start(&t.q0, &t.qd0).unwrap();
        e.begin_stage(&s);
        for _ in 0..50 {
            e.step(&mut s, &t.hold_targets()).unwrap();
        }
        s
    };
    assert_eq!(run(0.05, 50).q, held.q);
    assert_ne!(run(0.0, 50).q, held.q);
}

/// Closed loop under pushes outlasts open loop, and a tracked run is a pure function of its
/// options (trial budgets).
#[test]
fn closed_loop_outlasts_open_loop_under_pushes() {
    let t = task("flip");
    let (mut closed, mut open) = (0, 0);
    for seed in 1..=3 {
        let mut o = no_disturbance(10.0, seed);
        o.disturbances.push = 3.0;
        let r = track(&t, &o, None, None, &mut || {}).unwrap();
        assert!(!r.world.pushes.is_empty());
        closed += (r.closed.ending == Ending::Complete) as u32;
        open += (r.open.as_ref().unwrap().ending == Ending::Complete) as u32;
        assert!(r.closed.seconds >= r.open.as_ref().unwrap().seconds);
        if seed == 1 {
            let again = track(&t, &o, None, None, &mut || {}).unwrap();
            assert_eq!(again.closed.replay.q, r.closed.replay.q);
            assert_eq!(again.closed.replay.inputs, r.closed.replay.inputs);
            // the world's run again from its inputs: the same, step for step
            let inputs = r.closed.replay.inputs.clone();
            let w = run_world(&t, &r.world, 10.0, &mut |k, _| inputs.get(k).cloned(), None).unwrap();
            assert_eq!(w.replay.q, r.closed.replay.q);
            assert_eq!(w.ending, r.closed.ending);
        }
    }
    assert_eq!((closed, open), (3, 0));
}

/// A policy is any function of the state; closed loop runs it without search.
#[test]
fn a_policy_drives_the_world() {
    let t = task("flip");
    let mut calls = 0;
    let mut hold = |_k: usize, _s: &tumble_core::dynamics::State| {
        calls += 1;
        Some(tumble_core::search::Input::Targets(vec![0.0]))
    };
    let mut o = no_disturbance(2.0, 1);
    o.open_loop = false;
    let r = track(&t, &o, Some(&mut hold), None, &mut || {}).unwrap();
    assert!(r.replan_trials.is_empty() && r.open.is_none());
    assert_eq!(r.closed.replay.inputs.len(), calls);
    assert!(matches!(r.closed.ending, Ending::Complete | Ending::Pruned(_)));
}

/// `[track.prune]` gives the planner's clauses in closed loop; a name not in `[prune]` is an
/// error naming it.
#[test]
fn track_prune_replaces_clauses_by_name() {
    let src = format!("{}\n[track.prune]\nhead_low = \"head.y < 0.6\"\n", builtin::task("flip").unwrap());
    let t = parse_task(&src, "f.toml", &Resolver::default()).unwrap();
    let tp = t.track_prune.as_ref().unwrap();
    assert_eq!(tp.len(), 2);
    assert_eq!(tp[1].name, "head_low");
    assert!(task("flip").track_prune.is_none());
    let bad = format!("{}\n[track.prune]\nhead_lo = \"head.y < 0.6\"\n", builtin::task("flip").unwrap());
    let e = parse_task(&bad, "f.toml", &Resolver::default()).unwrap_err().to_string();
    assert!(e.contains("track.prune.head_lo") && e.contains("head_low"), "{e}");
}

/// On ground perturbed far below its own scale, closed loop crosses luxo-gaps and ends at the
/// task's goal, before the duration: the world's ground reaches 100 m past the course, and the
/// goal still reads the course's end (it used to read the ground's, and the run went on to the
/// duration, "incomplete", 10 m past the pits).
#[test]
fn closed_loop_crosses_on_ground_barely_perturbed() {
    let t = task("luxo-gaps");
    let mut o = TrackOptions::new(30.0, 1);
    o.disturbances.terrain_noise = 1e-12;
    o.open_loop = false;
    let r = track(&t, &o, None, None, &mut || {}).unwrap();
    assert_eq!(r.closed.ending, tumble_core::track::Ending::Complete, "{:?}", r.closed);
    assert!(r.closed.goal && r.closed.seconds < 10.0, "{:?} at {} s", r.closed.ending, r.closed.seconds);
}

#[test]
#[ignore]
/// A measurement, not a test: closed and open loop over seeds 1-10 (TASK, PUSH, ME, TN, SECS,
/// TRIALS, H, ROBUST, PLANNER from the environment; SEED0 the first of the ten seeds):
/// `TASK=flip PUSH=15 cargo test --profile test-opt -p tumble-core --test track sweep -- --ignored --nocapture`
fn sweep() {
    // a built-in task's name, or a task file
    let name = std::env::var("TASK").unwrap_or("flip".into());
    let t = if name.ends_with(".toml") { parse_task(&std::fs::read_to_string(&name).unwrap(), &name, &Resolver::default()).unwrap() } else { task(&name) };
    let push: f64 = std::env::var("PUSH").map(|s| s.parse().unwrap()).unwrap_or(15.0);
    let me: f64 = std::env::var("ME").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let tn: f64 = std::env::var("TN").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let secs: f64 = std::env::var("SECS").map(|s| s.parse().unwrap()).unwrap_or(30.0);
    let trials: u64 = std::env::var("TRIALS").map(|s| s.parse().unwrap()).unwrap_or(2000);
    let horizon: Option<u32> = std::env::var("H").ok().map(|s| s.parse().unwrap());
    let (mut c, mut ol) = (0, 0);
    let first: u64 = std::env::var("SEED0").map(|s| s.parse().unwrap()).unwrap_or(1);
    for seed in first..first + 10 {
        let mut o = TrackOptions::new(secs, seed);
        o.disturbances.push = push;
        o.disturbances.mass_error = me;
        o.disturbances.terrain_noise = tn;
        o.replan_trials = Some(trials);
        o.horizon = horizon;
        o.robust = std::env::var("ROBUST").map_or(true, |v| v != "0");
        if let Ok(src) = std::env::var("PLANNER") {
            o.planner_task = Some(parse_task(&std::fs::read_to_string(&src).unwrap(), &src, &Resolver::default()).unwrap());
        }
        let t0 = std::time::Instant::now();
        let r = track(&t, &o, None, None, &mut || {}).unwrap();
        let open = r.open.as_ref().unwrap();
        c += (r.closed.ending == tumble_core::track::Ending::Complete) as u32;
        ol += (open.ending == tumble_core::track::Ending::Complete) as u32;
        let mx = r.choose_seconds.iter().cloned().fold(0.0, f64::max);
        let near: Vec<String> = r.world.pushes.iter().filter(|p| p.t <= r.closed.seconds && p.t > r.closed.seconds - 1.0).map(|p| format!("{:.2}({:+})", p.t, p.impulse)).collect();
        let nst = r.replan_trials.len();
        eprintln!("   pushes before fall {:?}; last replan trials {:?} reach {:?}", near, &r.replan_trials[nst.saturating_sub(8)..], &r.replan_reach[nst.saturating_sub(8)..]);
        eprintln!("seed {seed}: closed {:?} {:.2} open {:?} {:.2} pushes {} wall {:.1}s max replan {:.0} ms", r.closed.ending, r.closed.seconds, open.ending, open.seconds, r.world.pushes.len(), t0.elapsed().as_secs_f64(), mx * 1e3);
    }
    eprintln!("closed {c}/10 open {ol}/10");
}

#[test]
#[ignore]
/// A measurement, not a test: how often a push alone is fatal, before any controller that
/// chooses a stage's input at the stage's boundaries can answer it. For each seed (1-10, or
/// from SEED0), the nominal plan of TASK (default hop) for SECS (30) s is replayed in a world
/// pushed once, by PUSH (15) N s either way over 0.05 s, at a moment every STEP_MS (20) ms along
/// the plan; the push is fatal when a prune clause holds before the first stage boundary after
/// the push ends (the stage's input was chosen before the push and cannot change). With pushes
/// every 2 s on average (Poisson, rate 1/2 per s), a run of SECS s survives the pushes' first
/// moments with probability exp(-SECS / 2 * p), p the fatal share: an upper bound on any
/// stage-boundary controller's success.
/// `TASK=hop PUSH=15 cargo test --profile test-opt -p tumble-core --test track push_fatality -- --ignored --nocapture`
fn push_fatality() {
    let name = std::env::var("TASK").unwrap_or("hop".into());
    let t = task(&name);
    let push: f64 = std::env::var("PUSH").map(|s| s.parse().unwrap()).unwrap_or(15.0);
    let secs: f64 = std::env::var("SECS").map(|s| s.parse().unwrap()).unwrap_or(30.0);
    let step_ms: f64 = std::env::var("STEP_MS").map(|s| s.parse().unwrap()).unwrap_or(20.0);
    let first: u64 = std::env::var("SEED0").map(|s| s.parse().unwrap()).unwrap_or(1);
    let (mut shares, mut clauses) = (Vec::new(), vec![0usize; t.prune.len()]);
    for seed in first..first + 10 {
        let nominal = plan(&t, ExprEvaluator::new(&t), &PlanOptions::budgeted(secs, seed, None, None), &mut Control::new()).unwrap();
        if nominal.status != Status::Complete {
            eprintln!("seed {seed}: the nominal plan is not complete ({:?}), skipped", nominal.status);
            continue;
        }
        let (mut fatal, mut all) = (0usize, 0usize);
        let mut at = 0.0;
        while at + 0.05 < secs - t.stage {
            let boundary = ((at + 0.05) / t.stage - 1e-9).ceil() as usize;
            for sign in [-1.0, 1.0] {
                let world = World { pushes: vec![Push { t: at, impulse: sign * push, seconds: 0.05 }], ..World::default() };
                let run = run_world(&t, &world, secs, &mut |k, _| if k < boundary { nominal.inputs.get(k).cloned() } else { None }, None).unwrap();
                all += 1;
                if let Ending::Pruned(c) = run.ending {
                    fatal += 1;
                    clauses[c] += 1;
                }
            }
            at += step_ms / 1000.0;
        }
        let p = fatal as f64 / all as f64;
        shares.push(p);
        eprintln!("seed {seed}: {fatal} of {all} pushes fatal before the next stage boundary (p = {p:.3}); survival of {secs} s at most {:.3}", (-secs / 2.0 * p).exp());
    }
    let mean = shares.iter().sum::<f64>() / shares.len().max(1) as f64;
    let names: Vec<String> = t.prune.iter().zip(&clauses).map(|(c, n)| format!("{} {n}", c.name)).collect();
    eprintln!("{name}, {push} N s: fatal share {mean:.3} over {} seeds; expected survival of {secs} s at most {:.3}; by clause: {}", shares.len(), shares.iter().map(|p| (-secs / 2.0 * p).exp()).sum::<f64>() / shares.len().max(1) as f64, names.join(", "));
}

/// A robust replan's stage must survive every scenario too: with a clause on the centre of
/// mass's speed, a stage the model keeps is rejected when a push scenario speeds it up, and a
/// small mass error lets it through.
#[test]
fn a_robust_stage_must_survive_the_scenarios() {
    use tumble_core::search::{Expansion, Input, Problem};
    use tumble_core::task::TaskProblem;
    use tumble_core::track::{RobustProblem, Scenarios};
    let src = format!("{}\nshoved = \"abs(com.vx) > 1\"\n", builtin::task("flip").unwrap());
    let t = parse_task(&src, "shoved.toml", &Resolver::default()).unwrap();
    let mut model = TaskProblem::new(&t, ExprEvaluator::new(&t)).unwrap();
    let Expansion::Survived { state: s0, .. } = model.start() else { panic!("the start") };
    let hold = Input::Targets(vec![0.0]);
    assert!(matches!(model.expand(&s0, &hold, 1), Expansion::Survived { .. }));
    assert!(Scenarios::new(&t, &Disturbances::default()).unwrap().is_empty());
    let robust = |d: Disturbances| {
        let sc = Scenarios::new(&t, &d).unwrap();
        let model = TaskProblem::new(&t, ExprEvaluator::new(&t)).unwrap().starting_at(s0.clone(), 0);
        let mut p = RobustProblem::new(model, &sc, &s0, 0).unwrap();
        p.expand(&s0, &hold, 1)
    };
    // 30 N s on the 20 kg acrobot: 1.5 m/s
    assert!(matches!(robust(Disturbances { push: 30.0, ..Disturbances::default() }), Expansion::Pruned { clause: 2, .. }));
    assert!(matches!(robust(Disturbances { mass_error: 0.01, ..Disturbances::default() }), Expansion::Survived { .. }));
}
