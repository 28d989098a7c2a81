//! Plan a built-in task from the command line: `cargo run --release --example plan_task flip 10 1`.
mod support;

fn main() {
    let (task, seconds, seed, _) = support::task_from_args();
    let r = support::plan_task(&task, seconds, seed, 200_000);
    let s = &r.stats;
    println!(
        "{}: {:?} stages {} trials {} pruned {:?} failed {} peak {} steps {} wall {:.3}s expand {:.3}s",
        task.name, r.status, r.inputs.len(), s.trials, s.pruned_by_clause, s.failed, s.peak_live_nodes, s.steps, s.wall_seconds, s.expand_seconds
    );
}
