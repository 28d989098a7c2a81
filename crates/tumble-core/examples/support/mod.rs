//! What the examples share: a built-in task and its plan from the command line.
use tumble_core::builtin;
use tumble_core::search::{Control, PlanResult};
use tumble_core::task::{parse_task, plan, ExprEvaluator, PlanOptions, Task};

/// The command line `TASK [SECONDS [SEED [REST...]]]` (defaults flip, 10 s, seed 1): the
/// built-in task, the seconds, the seed and the arguments after them.
pub fn task_from_args() -> (Task, f64, u64, Vec<String>) {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flip");
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let task = parse_task(builtin::task(name).expect("a built-in task"), name, &Default::default()).unwrap();
    (task, seconds, seed, args.into_iter().skip(4).collect())
}

/// The task planned for `seconds` from `seed`, within `trials`.
pub fn plan_task(task: &Task, seconds: f64, seed: u64, trials: u64) -> PlanResult {
    let opts = PlanOptions { seconds, seed, trials: Some(trials), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: None, space_settings: None };
    plan(task, ExprEvaluator::new(task), &opts, &mut Control::new()).unwrap()
}
