//! What a task's prune clauses cost per step: plan a built-in task, then run the plan's stages
//! with and without the clauses. `cargo run --release --example clause_cost flip 10 1 5`.
mod support;

use tumble_core::task::clause_cost;

fn main() {
    let (task, seconds, seed, rest) = support::task_from_args();
    let repeat: usize = rest.first().and_then(|s| s.parse().ok()).unwrap_or(5);
    let r = support::plan_task(&task, seconds, seed, 500_000);
    let c = clause_cost(&task, &r.inputs, repeat).unwrap();
    println!(
        "{}: {} stages, {} steps: {:.2} M steps/s with clauses, {:.2} M without: {:.0}%",
        task.name,
        r.inputs.len(),
        c.steps,
        c.with_clauses / 1e6,
        c.without_clauses / 1e6,
        100.0 * c.ratio()
    );
}
