//! A plan of a built-in task, then its stages again through the simulator alone, each in a
//! function of its own so that valgrind's callgrind can count them apart:
//! `benches/instruction_split.sh` runs this. `cargo run --release --example instruction_split
//! flip 10 1` prints the plan's simulated steps and the rollout's.
use tumble_core::builtin;
use tumble_core::search::{Control, PlanResult};
use tumble_core::task::{bare_rollout, parse_task, plan, ExprEvaluator, PlanOptions, Task};

#[inline(never)]
fn planning(task: &Task, seconds: f64, seed: u64) -> PlanResult {
    let opts = PlanOptions { seconds, seed, trials: Some(200_000), time_limit: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
    plan(task, ExprEvaluator::new(task), &opts, &mut Control::new()).unwrap()
}

#[inline(never)]
fn rollout(task: &Task, r: &PlanResult, repeat: usize) -> u64 {
    (0..repeat).map(|_| bare_rollout(task, &r.inputs).unwrap()).sum()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flip");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let task = parse_task(builtin::task(name).expect("a built-in task"), name, &Default::default()).unwrap();
    let r = planning(&task, seconds, seed);
    let steps = rollout(&task, &r, 10);
    println!("{name}: planning {} trials, {} simulated steps; rollout {} steps", r.stats.trials, r.stats.steps, steps);
}
