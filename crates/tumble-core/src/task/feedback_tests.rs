//! Tests of `[feedback]`: state feedback on the servo targets inside a stage.

use super::*;
use crate::builtin;
use crate::search::{Control as RunControl, Expansion, Input, Problem};

/// The flip task with `extra` added after its `[inputs]` range (a `[search]` line or a
/// `[feedback]` table), parsed.
fn flip_with(search: &str, feedback: &str) -> Result<Task, crate::error::TumbleError> {
    let src = builtin::task("flip").unwrap();
    let src = src.replace("stage = 0.2\n", &format!("stage = 0.2\n{search}"));
    parse_task(&format!("{src}\n[feedback]\n{feedback}\n"), "feedback.toml", &Resolver::default())
}

fn targets(v: f64) -> Input {
    Input::Targets(vec![v])
}

#[test]
fn feedback_moves_every_steps_target_and_clips_it_to_the_input_range() {
    let t = flip_with("", "waist = \"0.25\"").unwrap();
    let r = replay(&t, ExprEvaluator::new(&t), &[targets(1.0), targets(2.4)]).unwrap();
    // [inputs] waist = [-2.5, 2.5]: 1.0 + 0.25, and 2.4 + 0.25 clipped to 2.5
    assert!(r.targets[..200].iter().all(|&x| x == 1.25), "{:?}", &r.targets[..3]);
    assert!(r.targets[200..400].iter().all(|&x| x == 2.5));
    // the same motion, bit for bit, as the task without feedback given the moved targets
    let plain = parse_task(builtin::task("flip").unwrap(), "flip", &Resolver::default()).unwrap();
    let p = replay(&plain, ExprEvaluator::new(&plain), &[targets(1.25), targets(2.5)]).unwrap();
    assert_eq!(r.q, p.q);
    assert_eq!(r.qd, p.qd);
}

#[test]
fn feedback_reads_the_state_each_step_starts_from() {
    let t = flip_with("", "waist = \"-0.1 * waist.v + 0.05 * com.vx\"").unwrap();
    let r = replay(&t, ExprEvaluator::new(&t), &[targets(1.0), targets(-1.0)]).unwrap();
    let nq = t.figure.nq();
    let waist = t.figure.joints[0].coord;
    let mut sim = t.simulator().unwrap();
    let m = sim.measure_batch(&r.q[..400 * nq], &r.qd[..400 * nq]);
    let mut moved = 0;
    for row in 0..400 {
        let qd = &r.qd[row * nq..(row + 1) * nq];
        let com_vx = m.com[row * 4 + 2];
        let nominal = if row < 200 { 1.0 } else { -1.0 };
        let want = (nominal - 0.1 * qd[waist] + 0.05 * com_vx).clamp(-2.5, 2.5);
        let got = r.targets[row];
        assert!((got - want).abs() < 1e-9, "row {row}: {got} against {want}");
        moved += (got != nominal) as u32;
    }
    assert!(moved > 300, "the feedback moved {moved} of 400 targets");
}

#[test]
fn the_search_runs_feedback_as_the_replay_does_and_ramps_from_the_stages_own_targets() {
    let t = flip_with("ramp = 0.1\n", "waist = \"0.25 - 0.05 * waist.v\"").unwrap();
    let inputs = [targets(1.0), targets(-1.0)];
    let r = replay(&t, ExprEvaluator::new(&t), &inputs).unwrap();
    let mut p = TaskProblem::new(&t, ExprEvaluator::new(&t)).unwrap();
    let Expansion::Survived { state: s0, .. } = p.start() else { panic!("start") };
    let Expansion::Survived { state: s1, .. } = p.expand(&s0, &inputs[0], 1) else { panic!("stage 1") };
    let Expansion::Survived { state: s2, .. } = p.expand(&s1, &inputs[1], 2) else { panic!("stage 2") };
    let nq = s1.q.len();
    assert_eq!(&r.q[200 * nq..201 * nq], &s1.q[..]);
    assert_eq!(&r.q[400 * nq..401 * nq], &s2.q[..]);
    // the state keeps the stage's own target in force, not the one the feedback moved
    assert_eq!(s1.targets, [1.0]);
    // stage 2's ramp starts from 1.0: its first step's nominal target is 1.0 - 2/100
    let nominal = 1.0 + (-1.0 - 1.0) / 100.0;
    let want = (nominal + 0.25 - 0.05 * r.qd[200 * nq + t.figure.joints[0].coord]).clamp(-2.5, 2.5);
    assert!((r.targets[200] - want).abs() < 1e-12, "{} against {want}", r.targets[200]);
}

#[test]
fn a_feedback_gated_off_plans_what_the_task_without_it_plans() {
    let plain = parse_task(builtin::task("flip").unwrap(), "flip", &Resolver::default()).unwrap();
    let gated = flip_with("", "waist = \"if(t < 0, 1, 0)\"").unwrap();
    let opts = PlanOptions { trials: Some(3_000), ..PlanOptions::budgeted(4.0, 3, None, None) };
    let a = plan(&plain, ExprEvaluator::new(&plain), &opts, &mut RunControl::new()).unwrap();
    let b = plan(&gated, ExprEvaluator::new(&gated), &opts, &mut RunControl::new()).unwrap();
    assert_eq!(a.inputs, b.inputs);
    assert_eq!(a.stats.steps, b.stats.steps);
    assert!(!a.inputs.is_empty());
}

#[test]
fn a_feedback_names_a_joint_and_is_a_number() {
    let e = flip_with("", "elbow = \"0.1\"").unwrap_err();
    assert!(e.message.contains("'elbow' is not a joint"), "{e}");
    let e = flip_with("", "waist = \"head.y < 0.4\"").unwrap_err();
    assert!(e.message.starts_with("feedback.waist"), "{e}");
    let e = flip_with("", "waist = \"head.q + 1\"").unwrap_err();
    assert!(e.message.starts_with("feedback.waist"), "{e}");
    assert!(e.location.is_some());
    // without [feedback] a task has none
    let plain = parse_task(builtin::task("flip").unwrap(), "flip", &Resolver::default()).unwrap();
    assert!(plain.feedback.is_none());
}
