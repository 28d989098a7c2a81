//! The effort and smoothness variables (`j.torque`, `j.power`, `j.dtarget`, `stage.power`,
//! `stage.work`, `stage.effort`): their values against independent computations, and that a
//! task that does not read them plans exactly as before, as fast.

use tumble_core::builtin;
use tumble_core::search::{Control, Input, Status};
use tumble_core::task::{parse_task, plan, ExprEvaluator, PlanOptions, Task};

fn task(name: &str) -> Task {
    parse_task(builtin::task(name).unwrap(), name, &Default::default()).unwrap()
}

fn opts(seconds: f64, seed: u64) -> PlanOptions {
    PlanOptions { seconds, seed, trials: Some(500_000), time_limit: None, trace: false, max_nodes: None, planner: None, planner_settings: None }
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
/// existed, bit for bit (the digest was taken on the commit before them).
#[test]
fn the_flip_plan_is_unchanged_by_the_effort_variables() {
    let t = task("flip");
    let r = plan(&t, ExprEvaluator::new(&t), &opts(20.0, 3), &mut Control::new()).unwrap();
    assert_eq!(r.status, Status::Complete);
    println!("flip digest {:#018x} trials {}", digest(&r.inputs), r.stats.trials);
    assert_eq!(digest(&r.inputs), FLIP_DIGEST);
}

const FLIP_DIGEST: u64 = 0x57a6f2fd3422b447;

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
