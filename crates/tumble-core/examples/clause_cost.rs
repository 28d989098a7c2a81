//! What a task's prune clauses cost per step: plan a built-in task, then run the plan's stages
//! with and without the clauses. `cargo run --release --example clause_cost flip 10 1 5`.
use tumble_core::builtin;
use tumble_core::search::Control;
use tumble_core::task::{clause_cost, parse_task, plan, ExprEvaluator, PlanOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flip");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let repeat: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(5);
    let task = parse_task(builtin::task(name).expect("a built-in task"), name, &Default::default()).unwrap();
    let opts = PlanOptions { seconds, seed, trials: Some(500_000), time_limit: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
    let r = plan(&task, ExprEvaluator::new(&task), &opts, &mut Control::new()).unwrap();
    let c = clause_cost(&task, &r.inputs, repeat).unwrap();
    println!(
        "{name}: {} stages, {} steps: {:.2} M steps/s with clauses, {:.2} M without: {:.0}%",
        r.inputs.len(),
        c.steps,
        c.with_clauses / 1e6,
        c.without_clauses / 1e6,
        100.0 * c.ratio()
    );
}
