//! Plan a built-in task from the command line: `cargo run --release --example plan_task flip 10 1`.
use tumble_core::builtin;
use tumble_core::search::Control;
use tumble_core::task::{parse_task, plan, ExprEvaluator, PlanOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flip");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let task = parse_task(builtin::task(name).expect("a built-in task"), name, &Default::default()).unwrap();
    let opts = PlanOptions { seconds, seed, trials: Some(200_000), time_limit: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
    let r = plan(&task, ExprEvaluator::new(&task), &opts, &mut Control::new()).unwrap();
    let s = &r.stats;
    println!(
        "{name}: {:?} stages {} trials {} pruned {:?} failed {} peak {} steps {} wall {:.3}s expand {:.3}s",
        r.status, r.inputs.len(), s.trials, s.pruned_by_clause, s.failed, s.peak_live_nodes, s.steps, s.wall_seconds, s.expand_seconds
    );
}
