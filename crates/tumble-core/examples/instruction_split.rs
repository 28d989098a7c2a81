//! A plan of a built-in task, then its stages again through the simulator alone, each in a
//! function of its own so that valgrind's callgrind can count them apart:
//! `benches/instruction_split.sh` runs this. `cargo run --release --example instruction_split
//! flip 10 1` prints the plan's simulated steps and the rollout's.
mod support;

use tumble_core::search::PlanResult;
use tumble_core::task::{bare_rollout, Task};

#[inline(never)]
fn planning(task: &Task, seconds: f64, seed: u64) -> PlanResult {
    support::plan_task(task, seconds, seed, 200_000)
}

#[inline(never)]
fn rollout(task: &Task, r: &PlanResult, repeat: usize) -> u64 {
    (0..repeat).map(|_| bare_rollout(task, &r.inputs).unwrap()).sum()
}

fn main() {
    let (task, seconds, seed, _) = support::task_from_args();
    let r = planning(&task, seconds, seed);
    let steps = rollout(&task, &r, 10);
    println!("{}: planning {} trials, {} simulated steps; rollout {} steps", task.name, r.stats.trials, r.stats.steps, steps);
}
