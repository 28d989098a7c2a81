//! The stage runner is the one loop: the search's expansions and the replay of a plan run the
//! same code, so a replayed stage ends with the score the search gave it, bit for bit; and an
//! engine written outside the core plans through the same seam.

mod engines;

use engines::kinematic::Kinematic;
use tumble_core::builtin;
use tumble_core::search::{BestFirst, BestFirstSettings, Control, Input, Settings, TrialOutcome};
use tumble_core::task::{parse_task, plan, replay, ExprEvaluator, PlanOptions, Resolver, TaskProblem};

fn task(name: &str) -> tumble_core::task::Task {
    parse_task(builtin::task(name).unwrap(), name, &Resolver::default()).unwrap()
}

/// Every stage of a planned path, replayed, ends with the very score the search recorded for
/// that node (a second copy of the stage loop could drift from the first; one cannot).
#[test]
fn replayed_stages_score_what_the_search_scored() {
    for name in ["flip", "hop", "luxo-gaps"] {
        let t = task(name);
        let opts = PlanOptions { seconds: 4.0, seed: 3, trials: Some(200_000), time_limit: None, max_steps: None, trace: true, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
        let r = plan(&t, ExprEvaluator::new(&t), &opts, &mut Control::new()).unwrap();
        let trace = r.trace.as_ref().unwrap();
        let rep = replay(&t, ExprEvaluator::new(&t), &r.inputs).unwrap();
        assert!(rep.fault.is_none() && rep.violation.is_none(), "{name}");
        assert_eq!(rep.stage_scores.len(), r.inputs.len());
        // walk the path through the trace: each stage's child and the score it was given
        let mut node = 0u64;
        for (i, input) in r.inputs.iter().enumerate() {
            let (child, score) = trace
                .trials
                .iter()
                .find_map(|tr| match &tr.outcome {
                    TrialOutcome::Survived { child, score } if tr.parent == node && &tr.input == input => Some((*child, *score)),
                    _ => None,
                })
                .unwrap_or_else(|| panic!("{name}: stage {i} of the path is not in the trace"));
            assert_eq!(rep.stage_scores[i].to_bits(), score.to_bits(), "{name}: stage {i}");
            node = child;
        }
    }
}

/// A toy engine (tests/engines/kinematic.rs) plugs into the search through `TaskProblem`
/// without a change to `search/` or `task/`: the paper's search plans the flip task on it.
#[test]
fn a_toy_engine_plans_through_the_same_seam() {
    let t = task("flip");
    let problem = TaskProblem::with_engine(&t, ExprEvaluator::new(&t), Kinematic::new(&t));
    let settings = Settings { target_depth: 5, seed: 1, ..Settings::default() };
    let mut search = BestFirst::open(problem, settings, BestFirstSettings::default()).unwrap().search().expect("the start is accepted");
    search.run(&mut Control::new());
    let result = search.result();
    assert_eq!(result.inputs.len(), 5, "{:?}", result.status);
    assert!(result.inputs.iter().all(|i| matches!(i, Input::Targets(v) if v.len() == 1)));
    // every simulated step the search counted was the toy engine's
    assert!(result.stats.steps > 0);
    assert_eq!(search.problem().engine().steps, result.stats.steps);
}

/// `Simulator::rollout` (a row of targets per step, no clauses, the Python `rollout`) steps
/// with the same kernel as the stage runner: rolling a replay's targets from the task's start
/// gives the replay's states and contact flags bit for bit.
#[test]
fn a_rollout_of_a_plans_targets_is_its_replay() {
    for name in ["flip", "hop", "luxo-gaps", "gymnast-back-tuck"] {
        let t = task(name);
        let opts = PlanOptions { seconds: 2.0, seed: 2, trials: Some(20_000), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
        let r = plan(&t, ExprEvaluator::new(&t), &opts, &mut Control::new()).unwrap();
        assert!(!r.inputs.is_empty(), "{name}");
        let rep = replay(&t, ExprEvaluator::new(&t), &r.inputs).unwrap();
        assert!(rep.fault.is_none(), "{name}");
        let mut sim = t.simulator().unwrap();
        let mut s = sim.state(&t.q0, &t.qd0).unwrap();
        let nj = t.figure.joints.len();
        let steps = rep.t.len() - 1;
        let ro = sim.rollout(&mut s, &rep.targets[..steps * nj]);
        assert!(ro.fault.is_none(), "{name}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ro.q), bits(&rep.q), "{name}: q");
        assert_eq!(bits(&ro.qd), bits(&rep.qd), "{name}: qd");
        assert_eq!(ro.contact, rep.contact, "{name}: contact");
    }
}

/// The search checks a stage's states after the step from each (`Engine::defers`), a recorded
/// run after each step: both end every stage the same way (the same clause at the same step,
/// or the same fault, or the same state and score), on random stages from random states.
#[test]
fn a_check_after_the_next_step_ends_a_stage_as_the_check_after_each_step() {
    use rand::{RngExt, SeedableRng};
    use tumble_core::engine::{run_stage, Engine, NativeEngine, Quiet, Scratch, StageEnd, StageObserver};
    use tumble_core::task::Evaluator;
    /// records nothing, but says it records: the stage runner checks after each step
    struct Loud;
    impl StageObserver<tumble_core::dynamics::State> for Loud {}
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut ends = [0usize; 3];
    // positions (flip, also with RK4, the Luxo courses, the cartwheel), a velocity (hop's
    // foot.vx) and the centre of mass and momentum (the back tuck)
    let rk4 = format!("{}\n[sim]\nintegrator = \"rk4\"\n", builtin::task("flip").unwrap());
    for name in ["flip", "flip-rk4", "hop", "luxo-gaps", "luxo-steps", "cartwheel", "gymnast-back-tuck"] {
        let t = if name == "flip-rk4" { parse_task(&rk4, name, &Resolver::default()).unwrap() } else { task(name) };
        let mut eval = ExprEvaluator::new(&t);
        let needs = eval.score_needs().union(eval.prune_needs());
        let mut engine = NativeEngine::new(&t).unwrap();
        engine.track(&needs, false);
        let mut scratch = Scratch::new(t.vars.len());
        let nj = t.figure.joints.len();
        let mut s = engine.start(&t.q0, &t.qd0).unwrap();
        for k in 0..300 {
            // one to three phases of random targets near the joints' ranges
            let phases: Vec<(Vec<f64>, usize)> = (0..rng.random_range(1..4))
                .map(|_| ((0..nj).map(|_| 5.0 * (rng.random::<f64>() - 0.5)).collect(), rng.random_range(0..150)))
                .collect();
            let quiet = run_stage(&mut engine, &mut eval, None, &s, &phases, k + 1, true, &mut scratch, &mut Quiet);
            let loud = run_stage(&mut engine, &mut eval, None, &s, &phases, k + 1, true, &mut scratch, &mut Loud);
            assert_eq!(quiet, loud, "{name}, stage {k}");
            match quiet {
                StageEnd::Survived { state, .. } => {
                    ends[0] += 1;
                    s = state;
                }
                StageEnd::Pruned { .. } => ends[1] += 1,
                StageEnd::Failed { .. } => ends[2] += 1,
            }
            if k % 20 == 19 {
                s = engine.start(&t.q0, &t.qd0).unwrap();
            }
        }
    }
    // the stages ended every way
    assert!(ends[0] > 100 && ends[1] > 100, "{ends:?}");
}

/// What a deferred observation reads from the step (`observe_before`) is, variable by variable
/// and bit for bit, what observing the state before the step reads: every variable that does
/// not need the servos' torques, and the points' heights and velocities alone (the
/// observation's own path for clauses like `head.y < 0.4` and `foot.vx < -0.1`), at random
/// states of every kind of figure and terrain.
#[test]
fn an_observation_after_the_step_reads_what_one_before_it_reads() {
    use rand::{RngExt, SeedableRng};
    use tumble_core::engine::{Engine, Moment, NativeEngine};
    use tumble_core::task::expr::VarId;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let servo = [".torque", ".power", "stage.power", "stage.work", "stage.effort"];
    let tasks = ["flip", "luxo-gaps", "luxo-slopes", "gymnast-back-tuck", "gymnast-kip-up"];
    for (name, heights) in tasks.iter().flat_map(|&n| [(n, false), (n, true)]) {
        let t = task(name);
        let names = t.vars.names();
        let points: Vec<String> = t.figure.points.iter().flat_map(|p| ["y", "vx", "vy"].map(|a| format!("{}.{a}", p.name))).collect();
        let read = |i: &usize| if heights { points.contains(&names[*i]) } else { !servo.iter().any(|s| names[*i].ends_with(s)) };
        let ids: Vec<usize> = (0..names.len()).filter(read).collect();
        assert!(!heights || ids.len() == points.len(), "{name}");
        let needs = t.vars.needs(ids.iter().copied().map(VarId));
        // the heights and velocities alone must also be what the general path gives, each
        // variable on its own (a union's reads)
        let full = needs.union(&Default::default());
        let mut reference = vec![0.0; t.vars.len()];
        let mut engine = NativeEngine::new(&t).unwrap();
        engine.track(&needs, false);
        let nj = t.figure.joints.len();
        let (mut before, mut after) = (vec![0.0; t.vars.len()], vec![0.0; t.vars.len()]);
        let mut s = engine.start(&t.q0, &t.qd0).unwrap();
        let mut compared = 0;
        for k in 0..3000 {
            if k % 100 == 0 {
                s = engine.start(&t.q0, &t.qd0).unwrap();
            }
            if k % 25 == 0 {
                engine.begin_stage(&s);
            }
            let targets: Vec<f64> = (0..nj).map(|_| 5.0 * (rng.random::<f64>() - 0.5)).collect();
            let moment = Moment { depth: 2, in_stage: true, last: false, remaining: 0.0 };
            engine.observe(&s, &needs, moment, &targets, &mut before);
            if heights {
                engine.observe(&s, &full, moment, &targets, &mut reference);
                for &i in &ids {
                    assert_eq!(before[i].to_bits(), reference[i].to_bits(), "{name}: {} at step {k}", names[i]);
                }
            }
            assert!(engine.defers(&needs), "{name}");
            if engine.step_deferred(&mut s, &targets).is_err() {
                s = engine.start(&t.q0, &t.qd0).unwrap();
                continue;
            }
            engine.observe_before(&needs, moment, &targets, &mut after);
            for (i, n) in names.iter().enumerate() {
                assert_eq!(before[i].to_bits(), after[i].to_bits(), "{name}: {n} at step {k}");
            }
            compared += 1;
        }
        assert!(compared > 2000, "{name}: {compared}");
    }
}

/// With feedback, a stage measures each state once, after the step to it, for the prune
/// clauses and the next step's feedback together (`Scratch::for_stages`); measuring it once
/// for each (`Scratch::new`) ends every stage the same way, to the bit, on random stages of
/// the gymnast's tasks that hold their joints by feedback.
#[test]
fn one_measurement_for_the_clauses_and_the_feedback_ends_a_stage_as_two() {
    use rand::{RngExt, SeedableRng};
    use tumble_core::engine::{run_stage, Engine, NativeEngine, Quiet, Scratch, StageEnd};
    use tumble_core::task::Evaluator;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(29);
    let mut ends = [0usize; 3];
    // and a feedback that reads the targets at every step (`j.target`, `j.dtarget`), which the
    // one observation after a step cannot have read for the next step's targets
    let kip = builtin::task("gymnast-kip-up").unwrap();
    let (head, rest) = kip.split_at(kip.find("\n[feedback]").unwrap() + 1);
    let tail = &rest[rest.find("\n[prune]").unwrap() + 1..];
    let reads = format!("{head}[feedback]\nhip = \"0.3 * (hip.target - hip)\"\nknee = \"0.5 * knee.dtarget + 0.1 * com.vx\"\n\n{tail}");
    for name in ["gymnast-back-tuck", "gymnast-back-handspring", "gymnast-kip-up", "gymnast-flips", "reads-targets"] {
        let t = if name == "reads-targets" { parse_task(&reads, name, &Resolver::default()).unwrap() } else { task(name) };
        let fb = t.feedback.as_ref().unwrap_or_else(|| panic!("{name} holds its joints by feedback"));
        let mut eval = ExprEvaluator::new(&t);
        let needs = eval.score_needs().union(eval.prune_needs()).union(&fb.needs);
        let mut engine = NativeEngine::new(&t).unwrap();
        engine.track(&needs, false);
        let mut twice = Scratch::new(t.vars.len());
        let mut once = Scratch::for_stages(&t.vars, Some(fb), eval.prune_needs());
        let nj = t.figure.joints.len();
        let mut s = engine.start(&t.q0, &t.qd0).unwrap();
        for k in 0..150 {
            // a few held phases, or a ramp's many short ones
            let ramp = rng.random::<bool>();
            let phases: Vec<(Vec<f64>, usize)> = (0..if ramp { rng.random_range(20..60) } else { rng.random_range(1..4) })
                .map(|_| ((0..nj).map(|_| 3.0 * (rng.random::<f64>() - 0.5)).collect(), rng.random_range(if ramp { 1..4 } else { 0..120 })))
                .collect();
            for stop in [true, false] {
                let a = run_stage(&mut engine, &mut eval, Some(fb), &s, &phases, k + 1, stop, &mut twice, &mut Quiet);
                let b = run_stage(&mut engine, &mut eval, Some(fb), &s, &phases, k + 1, stop, &mut once, &mut Quiet);
                assert_eq!(a, b, "{name}, stage {k}, stopping at a prune: {stop}");
                if !stop {
                    continue;
                }
                match a {
                    StageEnd::Survived { state, .. } => {
                        ends[0] += 1;
                        s = state;
                    }
                    StageEnd::Pruned { .. } => ends[1] += 1,
                    StageEnd::Failed { .. } => ends[2] += 1,
                }
            }
            if k % 15 == 14 {
                s = engine.start(&t.q0, &t.qd0).unwrap();
            }
        }
    }
    assert!(ends[0] > 50 && ends[1] > 50, "{ends:?}");
}
