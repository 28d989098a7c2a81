//! The effort and smoothness variables (`j.torque`, `j.power`, `j.dtarget`, `stage.power`,
//! `stage.work`, `stage.effort`): their values against independent computations, and that a
//! task that does not read them plans exactly as before, as fast.

use tumble_core::builtin;
use tumble_core::search::{Control, Input, Status};
use tumble_core::task::{parse_task, plan, replay, ExprEvaluator, PlanOptions, Task};

fn task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Default::default()).unwrap()
}

fn opts(seconds: f64, seed: u64) -> PlanOptions {
    PlanOptions { seconds, seed, trials: Some(500_000), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None }
}

/// FNV-1a over the bits of a plan's inputs.
fn digest(inputs: &[Input]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for i in inputs {
        let Input::Targets(v) = i else { panic!("flip takes targets") };
        for x in v {
            for b in x.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
            }
        }
    }
    h
}

/// The flip task reads none of the new variables: its plan is the one it was before they
/// existed, bit for bit (the digest was taken on the commit before them, and taken again when
/// the search's stream keys changed: `search/sampler.rs`).
#[test]
fn the_flip_plan_is_unchanged_by_the_effort_variables() {
    let t = task("flip");
    let r = plan(&t, ExprEvaluator::new(&t), &opts(20.0, 3), &mut Control::new()).unwrap();
    assert_eq!(r.status, Status::Complete);
    println!("flip digest {:#018x} trials {}", digest(&r.inputs), r.stats.trials);
    assert_eq!(digest(&r.inputs), FLIP_DIGEST);
}

const FLIP_DIGEST: u64 = 0xa211e59a050931cd;

/// Planning speed of the flip task, simulated steps per second of stage simulation and of
/// wall time (not a test: `cargo test --profile test-opt --test effort speed -- --ignored
/// --nocapture`).
#[test]
#[ignore]
fn speed_of_flip_planning() {
    let t = task("flip");
    let mut rates = Vec::new();
    for seed in 1..=5 {
        let r = plan(&t, ExprEvaluator::new(&t), &opts(120.0, seed), &mut Control::new()).unwrap();
        rates.push((r.stats.steps as f64 / r.stats.wall_seconds, r.stats.steps as f64 / r.stats.expand_seconds));
    }
    rates.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("flip steps/s (wall, expand) per seed sorted: {rates:?}; median wall {:.3e}", rates[2].0);
}

/// The flip task's source with another score (and an optional goal).
fn flip_with(score: &str, goal: Option<&str>) -> Task {
    let src = builtin::task("flip").unwrap().replace("score = \"-10 * abs(cm_offset) + depth\"", &format!("score = \"{score}\""));
    assert!(src.contains(score));
    let src = match goal {
        Some(g) => src.replace("[servo]", &format!("goal = \"{g}\"\n\n[servo]")),
        None => src,
    };
    parse_task(&src, "flip-effort.toml", &Default::default()).unwrap()
}

/// The gymnast standing, its hip driven by the input (the other servos hold the start).
fn gymnast(score: &str) -> Task {
    let src = format!(
        r#"
name = "gymnast-hip"
figure = "gymnast"
score = "{score}"
[start]
q = [0.0, 0.0, 0.0, "pi / 2", 0.0, 0.0, "-pi", 0.0]
[search]
stage = 0.2
[inputs]
hip = [-2.0, 1.0]
"#
    );
    parse_task(&src, "gymnast-hip.toml", &Default::default()).unwrap()
}

fn targets(v: f64) -> Input {
    Input::Targets(vec![v])
}

/// Every step of a replay on the gymnast: `|j.torque|` stays within the joint's torque limit
/// (up to the documented implicit-damping carry-over of a step that starts unsaturated,
/// `kd |phidot' - phidot|`), and a servo saturated at a step's start applies its bound: the limit,
/// or with `max_speed` the limit lowered by the speed, taken at the step's end rate.
#[test]
fn a_torque_limited_servo_reads_its_limit_when_saturated_and_never_beyond() {
    let t = gymnast("depth");
    let inputs = [targets(-1.8), targets(0.9), targets(-0.5)];
    let r = replay(&t, ExprEvaluator::new(&t), &inputs).unwrap();
    assert_eq!(r.fault, None);
    let (nq, nj) = (t.figure.nq(), t.figure.joints.len());
    let rows = r.t.len();
    assert_eq!(r.torque.len(), rows * nj);
    let (mut saturated, mut over, mut worst) = (0, 0, 0.0f64);
    for k in 0..rows - 1 {
        for (j, joint) in t.figure.joints.iter().enumerate() {
            let s = joint.servo;
            let lim = s.torque_limit.expect("every gymnast servo has a torque limit");
            let (phi, phid, phid_end) = (r.q[k * nq + joint.coord], r.qd[k * nq + joint.coord], r.qd[(k + 1) * nq + joint.coord]);
            let raw = s.kp * (r.targets[k * nj + j] - phi) - s.kd * phid;
            let tau = r.torque[k * nj + j];
            // the bound falls with the speed while the joint turns the way the servo pushes
            let (bound, slope) = match s.max_speed {
                Some(v) if raw * phid > 0.0 => {
                    let b = lim * (1.0 - phid.abs() / v);
                    if b > 0.0 { (b, lim / v) } else { (0.0, 0.0) }
                }
                _ => (lim, 0.0),
            };
            if raw.abs() > bound {
                saturated += 1;
                let applied = bound.copysign(raw) - slope * (phid_end - phid);
                assert!((tau - applied).abs() < 1e-9, "row {k} joint {j}: {tau} against {applied}");
                // the same carry-over as kd's: the falling bound is taken at the step's end rate
                assert!(tau.abs() <= lim + slope * (phid_end - phid).abs() + 1e-9, "row {k} joint {j}: {tau} of {lim}");
            } else {
                assert!(tau.abs() <= lim + s.kd * (phid_end - phid).abs() + 1e-9, "row {k} joint {j}: {tau} of {lim}");
                if tau.abs() > lim {
                    over += 1;
                    worst = worst.max(tau.abs() - lim);
                }
            }
        }
    }
    println!("{saturated} saturated joint-steps, {over} past the limit by at most {worst} N m");
    assert!(saturated > 50, "the hip's 1.8 rad step saturates it ({saturated})");
}

/// `j.torque` read by a score at a stage's end is the replay's torque of its last step, and
/// `stage.work` is the sum over the stage's steps of dt * sum_j max(0, tau_j phidot_j) with the
/// replay's torques and end-of-step rates (bit for bit: the same sums in the same order).
#[test]
fn stage_work_matches_a_sum_over_the_replayed_torques_and_rates() {
    let inputs = [targets(-1.8), targets(0.9), targets(-0.5), targets(0.3)];
    let work = gymnast("stage.work");
    let rw = replay(&work, ExprEvaluator::new(&work), &inputs).unwrap();
    let hip = gymnast("hip.torque");
    let rh = replay(&hip, ExprEvaluator::new(&hip), &inputs).unwrap();
    let power = gymnast("stage.power");
    let rp = replay(&power, ExprEvaluator::new(&power), &inputs).unwrap();
    // the states do not depend on what is read
    assert_eq!(rw.q, rh.q);
    assert_eq!(rw.torque, rh.torque);
    let (nq, nj, dt) = (work.figure.nq(), work.figure.joints.len(), work.params.dt);
    let hip_j = work.figure.joints.iter().position(|j| j.name == "hip").unwrap();
    let mut ends = rw.stage_starts[1..].to_vec();
    ends.push(rw.t.len() - 1);
    for (i, (&from, &to)) in rw.stage_starts.iter().zip(&ends).enumerate() {
        let mut w = 0.0;
        let mut last_power = 0.0;
        for k in from..to {
            let mut positive = 0.0;
            last_power = 0.0;
            for (j, joint) in work.figure.joints.iter().enumerate() {
                let p = rw.torque[k * nj + j] * rw.qd[(k + 1) * nq + joint.coord];
                positive += p.max(0.0);
                last_power += p;
            }
            w += dt * positive;
        }
        assert_eq!(rw.stage_scores[i], w, "stage {i}");
        assert!(w > 0.0);
        assert_eq!(rh.stage_scores[i], rw.torque[(to - 1) * nj + hip_j], "stage {i}");
        assert!((rp.stage_scores[i] - last_power).abs() <= 1e-9 * last_power.abs().max(1.0), "stage {i}");
    }
}

/// `j.dtarget` is the stage's input minus the one before it (at the first stage, minus the
/// start's angle), in a motion planned by a score that reads it.
#[test]
fn dtarget_is_the_difference_of_consecutive_inputs_in_a_planned_motion() {
    let smooth = flip_with("-10 * abs(cm_offset) + depth - 0.5 * abs(waist.dtarget)", None);
    let r = plan(&smooth, ExprEvaluator::new(&smooth), &opts(4.0, 2), &mut Control::new()).unwrap();
    assert_eq!(r.status, Status::Complete);
    let read = flip_with("waist.dtarget", None);
    let rep = replay(&read, ExprEvaluator::new(&read), &r.inputs).unwrap();
    let mut before = 0.0; // the start's waist angle
    for (i, input) in r.inputs.iter().enumerate() {
        let Input::Targets(v) = input else { panic!() };
        assert_eq!(rep.stage_scores[i], v[0] - before, "stage {i}");
        before = v[0];
    }
}

/// A score that charges the servos' work plans another motion than the same score without it
/// (same seed), and a cheaper one.
#[test]
fn a_score_with_stage_work_changes_the_plan() {
    let plain = task("flip");
    let a = plan(&plain, ExprEvaluator::new(&plain), &opts(10.0, 3), &mut Control::new()).unwrap();
    let frugal = flip_with("-10 * abs(cm_offset) + depth - 0.2 * stage.work", None);
    let b = plan(&frugal, ExprEvaluator::new(&frugal), &opts(10.0, 3), &mut Control::new()).unwrap();
    assert_eq!((a.status, b.status), (Status::Complete, Status::Complete));
    assert_ne!(a.inputs, b.inputs);
    let read = flip_with("stage.work", None);
    let wa: f64 = replay(&read, ExprEvaluator::new(&read), &a.inputs).unwrap().stage_scores.iter().sum();
    let wb: f64 = replay(&read, ExprEvaluator::new(&read), &b.inputs).unwrap().stage_scores.iter().sum();
    println!("positive servo work over 10 s: {wa:.1} J without the term, {wb:.1} J with it");
    assert!(wb < wa);
}

/// The goal reads a node's state alone: there every servo variable is 0, as `stage.t` is (a
/// goal that asks for that holds at the start).
#[test]
fn outside_a_stage_the_servo_variables_read_zero() {
    let t = flip_with("depth", Some("stage.work == 0 and stage.power == 0 and stage.effort == 0 and waist.torque == 0 and waist.power == 0 and waist.dtarget == 0 and stage.t == 0"));
    let r = plan(&t, ExprEvaluator::new(&t), &opts(2.0, 1), &mut Control::new()).unwrap();
    assert_eq!(r.status, Status::Complete);
    assert!(r.inputs.is_empty());
}

/// `stage.effort` is dt * sum (tau / limit)^2 over the stage: a servo saturated for the whole
/// stage adds the stage's length, and a stage never exceeds 0.2 s times the joints (plus the
/// carry-over past the limit).
#[test]
fn stage_effort_counts_seconds_of_saturation() {
    let t = gymnast("stage.effort");
    let inputs = [targets(-1.8), targets(-1.8)];
    let r = replay(&t, ExprEvaluator::new(&t), &inputs).unwrap();
    let nj = t.figure.joints.len();
    let mut ends = r.stage_starts[1..].to_vec();
    ends.push(r.t.len() - 1);
    for (i, (&from, &to)) in r.stage_starts.iter().zip(&ends).enumerate() {
        let mut e = 0.0;
        for k in from..to {
            let mut s = 0.0;
            for (j, joint) in t.figure.joints.iter().enumerate() {
                let u = r.torque[k * nj + j] / joint.servo.torque_limit.unwrap();
                s += u * u;
            }
            e += t.params.dt * s;
        }
        assert_eq!(r.stage_scores[i], e);
        assert!(e > 0.0 && e < 0.2 * nj as f64 * 1.1, "stage {i}: {e}");
    }
}
