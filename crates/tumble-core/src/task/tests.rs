//! Tests of the task layer's goal, bound and terrain variables, and of Luxo's jumps as search
//! stages (Huang & van de Panne 1996, Section 5).

use super::*;
use crate::builtin;
use crate::search::{Expansion, Input, Problem};

fn builtin_task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Resolver::default()).unwrap()
}

/// `name`'s source with `from` replaced by `to`, parsed.
fn edited(name: &str, from: &str, to: &str) -> Result<Task, crate::error::TumbleError> {
    let src = builtin::task(name).unwrap();
    assert!(src.contains(from), "{from}");
    parse_task(&src.replace(from, to), "edited.toml", &Resolver::default())
}

#[test]
fn luxo_tasks_read_their_goal_and_bound() {
    for (name, _) in builtin::TASKS.iter().filter(|(n, _)| n.starts_with("luxo")) {
        let t = builtin_task(name);
        assert!(t.goal.is_some() && t.bound.is_some(), "{name}");
        assert_eq!(t.depth_max, 4);
        assert_eq!(t.primitive_names(), ["hop", "skip", "jump", "stride", "leap"]);
    }
    // the acrobot tasks have neither
    let flip = builtin_task("flip");
    assert!(flip.goal.is_none() && flip.bound.is_none());
}

#[test]
fn commit_reads_first_or_best_and_best_needs_primitives() {
    assert_eq!(builtin_task("luxo-gap").commit, crate::search::Commit::Best);
    assert_eq!(builtin_task("flip").commit, crate::search::Commit::First);
    let e = edited("luxo-gap", "commit = \"best\"", "commit = \"last\"").unwrap_err();
    assert!(e.message.starts_with("search.commit must be") && e.message.contains("\"last\""), "{e}");
    let line = builtin::task("luxo-gap").unwrap().lines().position(|l| l.starts_with("commit =")).unwrap() + 1;
    assert_eq!(e.location.unwrap().line as usize, line);
    let e = edited("flip", "[search]\n", "[search]\ncommit = \"best\"\n").unwrap_err();
    assert!(e.message.contains("[[primitive]]"), "{e}");
}

#[test]
fn remaining_belongs_to_the_bound_alone() {
    let e = edited("luxo-gap", "score = \"base_x\"", "score = \"base_x + remaining\"").unwrap_err();
    assert!(e.message.contains("'remaining'") && e.message.starts_with("score"), "{e}");
    let line = builtin::task("luxo-gap").unwrap().lines().position(|l| l.starts_with("score =")).unwrap() + 1;
    assert_eq!(e.location.unwrap().line as usize, line);
    let e = edited("luxo-gap", "pit = \"max(back.y, front.y) < -0.4\"", "pit = \"remaining > 1\"").unwrap_err();
    assert!(e.message.starts_with("prune.pit"), "{e}");
    let e = edited("luxo-gap", "goal = \"", "goal = \"remaining > 0 or ").unwrap_err();
    assert!(e.message.starts_with("goal"), "{e}");
    // types: a goal is a boolean, a bound a number
    let e = edited("luxo-gap", "goal = \"back.x > terrain.end and landed\"", "goal = \"back.x\"").unwrap_err();
    assert!(e.message.starts_with("goal") && e.message.contains("boolean"), "{e}");
    let e = edited("luxo-gap", "bound = \"base_x + 1.0 * remaining\"", "bound = \"remaining > 1\"").unwrap_err();
    assert!(e.message.starts_with("search.bound") && e.message.contains("number"), "{e}");
}

#[test]
fn each_phase_of_a_primitive_holds_its_targets_for_exactly_0_13_s() {
    let t = builtin_task("luxo");
    let Control::Discrete { primitives } = &t.control else {
        panic!("discrete")
    };
    assert_eq!(primitives.len(), 5);
    for p in primitives {
        assert_eq!(p.phases.len(), 3);
        for ph in &p.phases {
            assert_eq!((ph.steps, ph.duration), (130, 0.13));
        }
    }
    assert!((t.stage - 0.39).abs() < 1e-12);
    // replayed, the commanded targets change exactly at 130-step boundaries
    let inputs = [Input::Primitive(4), Input::Primitive(0)];
    let r = replay(&t, ExprEvaluator::new(&t), &inputs).unwrap();
    assert_eq!(r.stage_starts, [0, 390]);
    let nj = t.figure.joints.len();
    for (stage, input) in inputs.iter().enumerate() {
        let Input::Primitive(k) = *input else { unreachable!() };
        for (i, ph) in primitives[k].phases.iter().enumerate() {
            for row in 0..130 {
                let at = (stage * 390 + i * 130 + row) * nj;
                assert_eq!(&r.targets[at..at + nj], &ph.targets[..], "stage {stage} phase {i} row {row}");
            }
        }
    }
    // 780 steps of 1 ms
    assert!((r.t[780] - 0.78).abs() < 1e-9);
}

/// Level ground with a 1 cm post whose top is 1 cm above `at`, the point it must be hit at.
fn post_at(at: [f64; 2]) -> (String, String) {
    let (x0, x1, top) = (at[0] - 0.005, at[0] + 0.005, at[1] + 0.01);
    let src = format!("name = \"post\"\npoints = [[0, 0], [{x0}, 0], [{x0}, {top}], [{x1}, {top}], [{x1}, 0], [3, 0]]\n");
    ("post.toml".into(), src)
}

#[test]
fn a_fall_in_the_middle_of_a_jump_prunes_it() {
    // On level ground the leap survives its stage. A thin post placed where the lamp's shade
    // passes 0.2 s in (in the extend phase, just after the base leaves the ground) is hit by the
    // shade and by nothing else: the stage is pruned there, though by the end of the stage the
    // lamp is well clear of the post.
    let flat = builtin_task("luxo");
    let leap = Input::Primitive(4);
    let mut problem = TaskProblem::new(&flat, ExprEvaluator::new(&flat)).unwrap();
    let Expansion::Survived { state: start, .. } = problem.start() else {
        panic!("start")
    };
    let Expansion::Survived { state: end, steps, .. } = problem.expand(&start, &leap, 1) else {
        panic!("the leap falls on level ground")
    };
    assert_eq!(steps, 390);
    let r = replay(&flat, ExprEvaluator::new(&flat), std::slice::from_ref(&leap)).unwrap();
    assert!(r.violation.is_none());
    let mut kin = crate::dynamics::Kinematics::new(&flat.figure);
    let lamp = flat.figure.points.iter().position(|p| p.name == "lamp").unwrap();
    let pt = |kin: &mut crate::dynamics::Kinematics, q: &[f64]| {
        kin.update(&flat.figure, q, &vec![0.0; q.len()]);
        kin.point(flat.figure.points[lamp].link, flat.figure.points[lamp].at_local)
    };
    let nq = flat.figure.nq();
    let mid = pt(&mut kin, &r.q[200 * nq..201 * nq]);
    let last = pt(&mut kin, &end.q);

    let resolver = Resolver { terrain: Some(post_at(mid)), ..Resolver::default() };
    let posted = parse_task(builtin::task("luxo").unwrap(), "luxo", &resolver).unwrap();
    let mut problem = TaskProblem::new(&posted, ExprEvaluator::new(&posted)).unwrap();
    let Expansion::Survived { state: start, .. } = problem.start() else {
        panic!("start")
    };
    match problem.expand(&start, &leap, 1) {
        Expansion::Pruned { clause, steps } => {
            assert_eq!(posted.prune[clause].name, "fall");
            assert!((150..=201).contains(&steps), "pruned after {steps} steps");
        }
        other => panic!("the leap through the post was not pruned: {other:?}"),
    }
    // at the end of the stage the shade would be long past the post and above the ground
    assert!(last[0] > mid[0] + 0.05 && last[1] > 0.3, "{last:?}");
    let rp = replay(&posted, ExprEvaluator::new(&posted), &[leap]).unwrap();
    let (row, clause) = rp.violation.expect("replay sees the fall");
    assert_eq!(posted.prune[clause].name, "fall");
    assert!(row < 390);
}

#[test]
fn a_goal_ends_a_luxo_plan_past_the_end_of_its_course() {
    let t = builtin_task("luxo-steps");
    let opts = PlanOptions { seconds: t.duration, seed: 1, trials: Some(100_000), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
    let r = plan(&t, ExprEvaluator::new(&t), &opts, &mut crate::search::Control::new()).unwrap();
    assert_eq!(r.status, crate::search::Status::Complete);
    assert!(r.stats.goal_reached);
    assert!((r.inputs.len() as u32) < t.stages_for(t.duration));
    let rp = replay(&t, ExprEvaluator::new(&t), &r.inputs).unwrap();
    assert!(rp.violation.is_none() && rp.fault.is_none());
    // the last state is past the course's end: the back end of the base beyond x = 4.2
    let nq = t.figure.nq();
    let q = &rp.q[rp.q.len() - nq..];
    assert!(q[0] > 4.2, "{q:?}");
}

#[test]
fn a_ramping_stage_moves_its_targets_in_a_straight_line_then_holds_them() {
    let t = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = 0.1\n").unwrap();
    let Control::Continuous { steps, ramp, .. } = &t.control else { panic!("continuous") };
    assert_eq!((*steps, *ramp), (200, 100));
    assert!(t.ramps() && !builtin_task("flip").ramps());
    let hold = t.hold_targets();
    let inputs = [Input::Targets(vec![1.5]), Input::Targets(vec![-2.0])];
    let r = replay(&t, ExprEvaluator::new(&t), &inputs).unwrap();
    assert_eq!(r.stage_starts, [0, 200]);
    let nj = t.figure.joints.len();
    assert_eq!(nj, 1);
    // stage 0 from the start's angle to 1.5, stage 1 from 1.5 to -2.0, each over 100 steps
    for (stage, (from, to)) in [(hold[0], 1.5), (1.5, -2.0)].into_iter().enumerate() {
        for row in 0..200 {
            let w = ((row + 1) as f64 / 100.0).min(1.0);
            let want = from + w * (to - from);
            let got = r.targets[stage * 200 + row];
            assert!((got - want).abs() < 1e-12, "stage {stage} row {row}: {got} against {want}");
        }
    }
    // the search's expansions run the same stages: the same end states, bit for bit
    let mut p = TaskProblem::new(&t, ExprEvaluator::new(&t)).unwrap();
    let Expansion::Survived { state: s0, .. } = p.start() else { panic!("start") };
    let Expansion::Survived { state: s1, .. } = p.expand(&s0, &inputs[0], 1) else { panic!("stage 1") };
    let Expansion::Survived { state: s2, .. } = p.expand(&s1, &inputs[1], 2) else { panic!("stage 2") };
    assert_eq!(&r.q[200 * s1.q.len()..201 * s1.q.len()], &s1.q[..]);
    assert_eq!(&r.q[400 * s2.q.len()..401 * s2.q.len()], &s2.q[..]);
    // without the ramp the same inputs give another motion
    let held = builtin_task("flip");
    let h = replay(&held, ExprEvaluator::new(&held), &inputs).unwrap();
    assert_ne!(h.q[400 * s2.q.len()..401 * s2.q.len()], s2.q[..]);
    assert!(h.targets[..200].iter().all(|&x| x == 1.5));
    // a ramp as long as the stage never holds; zero is the paper's held targets
    let whole = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = 0.2\n").unwrap();
    assert!(matches!(whole.control, Control::Continuous { ramp: 200, .. }));
    let zero = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = 0\n").unwrap();
    assert!(!zero.ramps());
}

#[test]
fn a_ramp_must_fit_its_stage_and_belongs_to_continuous_inputs() {
    let e = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = 0.3\n").unwrap_err();
    assert!(e.message.starts_with("search.ramp 0.3 s is longer than the stage"), "{e}");
    let e = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = -0.1\n").unwrap_err();
    assert!(e.message.starts_with("search.ramp"), "{e}");
    let e = edited("flip", "stage = 0.2\n", "stage = 0.2\nramp = 0.0005\n").unwrap_err();
    assert!(e.message.contains("whole number"), "{e}");
    let e = edited("luxo-gap", "[search]\n", "[search]\nramp = 0.1\n").unwrap_err();
    assert!(e.message.starts_with("search.ramp is for continuous inputs"), "{e}");
}

/// The evaluator checks one-comparison clauses (`head.y < 0.4`) one by one without the
/// interpreter's set-up and the others joined into one program: it finds the same first clause
/// as evaluating each in turn, for every comparison, at the clauses' own constants and NaN.
#[test]
fn one_comparison_clauses_prune_as_their_programs_do() {
    use super::Evaluator;
    let mut src = builtin::task("flip").unwrap().to_string();
    src.push_str("head_high = \"head.y >= 1.7\"\nfoot_far = \"foot.x <= -3\"\njoint_far = \"joint.x > 3\"\nboth = \"head.y < 0.5 and joint.y < 0.3\"\nexact = \"foot.y == 0.25\"\n");
    let t = crate::task::parse_task(&src, "clauses.toml", &Default::default()).unwrap();
    assert!(t.prune.iter().filter(|c| c.expr.code_len() == 1).count() >= 5);
    let mut eval = ExprEvaluator::new(&t);
    let mut h: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut vals = vec![0.0; t.vars.len()];
    let mut held = 0;
    for _ in 0..20_000 {
        for v in vals.iter_mut() {
            h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (h >> 11) as f64 / (1u64 << 53) as f64;
            *v = match h % 17 {
                0 => f64::NAN,
                // the clauses' own constants, where `<` and `<=` differ
                1..=3 => [0.4, 0.2, 1.7, -3.0, 3.0, 0.25][(h >> 40) as usize % 6],
                _ => -4.0 + 8.0 * u,
            };
        }
        let want = t.prune.iter().position(|c| c.expr.eval_bool(&vals));
        assert_eq!(eval.prune(&vals), want, "{vals:?}");
        held += want.is_some() as u32;
    }
    assert!(held > 1000 && held < 20_000, "{held}");
}

/// Clauses of comparisons joined by `and` and `or` are checked as flat comparisons, one group
/// per conjunction (hop's `foot.y > 0 and foot.vx < -0.1` is one group of two; sets of single
/// comparisons keep the one-comparison shortcut); a clause with
/// arithmetic or `not` keeps the whole set on the interpreter; and either way a state prunes by
/// the same clause.
#[test]
fn comparison_clauses_are_checked_without_the_interpreter() {
    let flat = |t: &Task| ExprEvaluator::new(t).flat_clauses();
    // flip's clauses are one comparison each: the one-comparison shortcut checks them
    assert_eq!(flat(&builtin_task("flip")), None);
    assert_eq!(flat(&builtin_task("hop")), Some((4, 5)));
    // `a or (b and (c or d))` distributes to three groups
    let t = edited("hop", "backward_in_air = \"foot.y > 0 and foot.vx < -0.1\"", "backward_in_air = \"foot.y > 0.3 or (foot.y > 0 and (foot.vx < -0.1 or 0.5 < foot.vx))\"").unwrap();
    assert_eq!(flat(&t), Some((6, 8)));
    let t = edited("hop", "foot_high = \"foot.y > 0.4\"", "foot_high = \"foot.y - head.y > 0.4\"").unwrap();
    assert_eq!(flat(&t), None);
    let t = edited("hop", "foot_high = \"foot.y > 0.4\"", "foot_high = \"not (foot.y <= 0.4)\"").unwrap();
    assert_eq!(flat(&t), None);
    // the same clause prunes, flat or interpreted, over a grid of foot states
    let hop = builtin_task("hop");
    let arith = edited("hop", "foot_high = \"foot.y > 0.4\"", "foot_high = \"foot.y + 0 * head.y > 0.4\"").unwrap();
    let (mut a, mut b) = (ExprEvaluator::new(&hop), ExprEvaluator::new(&arith));
    assert!(b.flat_clauses().is_none());
    let id = |name: &str| hop.vars.schema.lookup(name).unwrap().0 .0;
    let (fy, fvx, jy, hy) = (id("foot.y"), id("foot.vx"), id("joint.y"), id("head.y"));
    let mut vals = vec![0.0; hop.vars.len()];
    let mut pruned = [0usize; 5];
    for y in [-0.1, 0.0, 0.1, 0.39, 0.4, 0.41, f64::NAN] {
        for vx in [-0.2, -0.1, 0.0, f64::NAN] {
            for (j, h) in [(0.5, 0.9), (0.1, 0.9), (0.5, 0.3)] {
                (vals[fy], vals[fvx], vals[jy], vals[hy]) = (y, vx, j, h);
                let p = a.prune(&vals);
                assert_eq!(p, b.prune(&vals), "foot.y {y} foot.vx {vx} joint.y {j} head.y {h}");
                pruned[p.map_or(4, |c| c)] += 1;
            }
        }
    }
    // every clause held somewhere on the grid, and somewhere none did
    assert!(pruned.iter().all(|&n| n > 0), "{pruned:?}");
}
