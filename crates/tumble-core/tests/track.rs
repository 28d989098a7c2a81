//! Closed loop: the world, its disturbances, and replanning from the world's state.

use tumble_core::builtin;
use tumble_core::search::{Control, Status};
use tumble_core::task::{parse_task, plan, plan_from, replay, ExprEvaluator, PlanOptions, Resolver, Task};
use tumble_core::engine::NativeEngine;

fn task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Resolver::default()).unwrap()
}

fn opts(seconds: f64, seed: u64, trials: u64) -> PlanOptions {
    PlanOptions { seconds, seed, trials: Some(trials), time_limit: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None }
}

#[test]
fn debug_replan() {
    let t = task("flip");
    let nominal = plan(&t, ExprEvaluator::new(&t), &opts(10.0, 1, 500_000), &mut Control::new()).unwrap();
    assert_eq!(nominal.status, Status::Complete);
    let r = replay(&t, ExprEvaluator::new(&t), &nominal.inputs).unwrap();
    for k in [1usize, 2, 5] {
        let s = r.stage_states[k].clone();
        let p = plan_from(&t, ExprEvaluator::new(&t), &opts(4.2, 7, 2000), &mut Control::new(), NativeEngine::new(&t).unwrap(), Some(tumble_core::task::Resume { state: s, depth: k as u32, warm: vec![] })).unwrap();
        eprintln!("k {k}: {:?} trials {} inputs {}", p.status, p.stats.trials, p.inputs.len());
    }
}

#[test]
fn debug_closed() {
    use tumble_core::track::{track, TrackOptions};
    let t = task("flip");
    let mut o = TrackOptions::new(3.0, 1);
    o.open_loop = false;
    let r = track(&t, &o, None, None, &mut || {}).unwrap();
    eprintln!("{:?} {:?} {:?}", r.closed.ending, r.closed.seconds, r.replan_trials);
    let rp = replay(&t, ExprEvaluator::new(&t), &r.closed.replay.inputs).unwrap();
    eprintln!("replay violation {:?}, world violation {:?}", rp.violation, r.closed.replay.violation);
    for k in 0..r.closed.replay.stage_states.len() {
        eprintln!("{k} world {:?}\n   replay {:?}", r.closed.replay.stage_states[k].q, rp.stage_states[k].q);
    }
}

#[test]
#[ignore]
fn debug_sweep() {
    use tumble_core::track::{track, TrackOptions};
    let name = std::env::var("TASK").unwrap_or("flip".into());
    let t = task(&name);
    let push: f64 = std::env::var("PUSH").map(|s| s.parse().unwrap()).unwrap_or(15.0);
    let me: f64 = std::env::var("ME").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let tn: f64 = std::env::var("TN").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let secs: f64 = std::env::var("SECS").map(|s| s.parse().unwrap()).unwrap_or(30.0);
    let trials: u64 = std::env::var("TRIALS").map(|s| s.parse().unwrap()).unwrap_or(2000);
    let horizon: Option<u32> = std::env::var("H").ok().map(|s| s.parse().unwrap());
    let (mut c, mut ol) = (0, 0);
    for seed in 1..=10 {
        let mut o = TrackOptions::new(secs, seed);
        o.disturbances.push = push;
        o.disturbances.mass_error = me;
        o.disturbances.terrain_noise = tn;
        o.replan_trials = Some(trials);
        o.horizon = horizon;
        let t0 = std::time::Instant::now();
        let r = track(&t, &o, None, None, &mut || {}).unwrap();
        let open = r.open.as_ref().unwrap();
        c += (r.closed.ending == tumble_core::track::Ending::Complete) as u32;
        ol += (open.ending == tumble_core::track::Ending::Complete) as u32;
        let mx = r.choose_seconds.iter().cloned().fold(0.0, f64::max);
        let near: Vec<String> = r.world.pushes.iter().filter(|p| p.t <= r.closed.seconds && p.t > r.closed.seconds - 1.0).map(|p| format!("{:.2}({:+})", p.t, p.impulse)).collect();
        let nst = r.replan_trials.len();
        eprintln!("   pushes before fall {:?}; last replan trials {:?}", near, &r.replan_trials[nst.saturating_sub(6)..]);
        eprintln!("seed {seed}: closed {:?} {:.2} open {:?} {:.2} pushes {} wall {:.1}s max replan {:.0} ms", r.closed.ending, r.closed.seconds, open.ending, open.seconds, r.world.pushes.len(), t0.elapsed().as_secs_f64(), mx * 1e3);
    }
    eprintln!("closed {c}/10 open {ol}/10");
}

#[test]
#[ignore]
fn debug_hop() {
    use tumble_core::search::{Expansion, Problem};
    use tumble_core::task::TaskProblem;
    use tumble_core::track::{track, TrackOptions};
    let t = task("hop");
    let mut o = TrackOptions::new(30.0, 1);
    o.open_loop = false;
    let r = track(&t, &o, None, None, &mut || {}).unwrap();
    eprintln!("{:?} {:?} {:?}", r.closed.ending, r.closed.seconds, r.replan_trials);
    let w = &r.closed.replay;
    for k in 0..w.inputs.len() {
        let mut p = TaskProblem::new(&t, ExprEvaluator::new(&t)).unwrap().starting_at(w.stage_states[k].clone(), k as u32);
        let e = p.expand(&w.stage_states[k], &w.inputs[k], 1);
        match e {
            Expansion::Survived { state, .. } => {
                let same = w.stage_states.get(k + 1).map(|s| s.q == state.q && s.qd == state.qd && s.anchors == state.anchors);
                eprintln!("{k}: model survived; world next same: {same:?}");
            }
            other => eprintln!("{k}: model {:?}", match other { Expansion::Pruned { clause, steps } => format!("pruned {clause} at {steps}"), _ => "failed".into() }),
        }
    }
}
