//! One built-in task planned by a named planner under a budget of simulated steps, over seeds:
//! the status, the depth reached, the steps and the wall time of each plan. For trying a
//! planner's settings from Rust without the Python package (the arena is `tumble arena`).
//!
//! `cargo run --release -p tumble-core --example plan_with -- TASK PLANNER '{"noise": 0.5}' STEPS SEEDS [SPACE]`
//! (SEEDS as `1-10`).
use std::time::Instant;

use tumble_core::builtin;
use tumble_core::search::Control;
use tumble_core::task::{parse_task, plan, ExprEvaluator, PlanOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flip");
    let planner = args.get(2).cloned().unwrap_or_else(|| "best_first".into());
    let settings: serde_json::Value = serde_json::from_str(args.get(3).map(String::as_str).unwrap_or("{}")).expect("settings: a JSON object");
    let steps: u64 = args.get(4).and_then(|s| s.parse::<f64>().ok()).map_or(1_000_000, |x| x as u64);
    let (lo, hi) = args.get(5).map_or((1, 5), |s| {
        let (a, b) = s.split_once('-').unwrap_or((s, s));
        (a.parse().unwrap(), b.parse().unwrap())
    });
    let space = args.get(6).cloned();
    let task = parse_task(builtin::task(name).expect("a built-in task"), name, &Default::default()).unwrap();
    let mut complete = 0;
    for seed in lo..=hi {
        let opts = PlanOptions {
            max_steps: Some(steps),
            planner: Some(planner.clone()),
            planner_settings: Some(settings.clone()),
            space: space.clone(),
            ..PlanOptions::budgeted(task.duration, seed, None, None)
        };
        let clock = Instant::now();
        let r = plan(&task, ExprEvaluator::new(&task), &opts, &mut Control::new()).unwrap();
        complete += (r.status.as_str() == "complete") as u32;
        println!(
            "{name} {planner} seed {seed}: {} at {:.1} s, {} steps, {:.2} s wall, {:?}",
            r.status,
            r.inputs.len() as f64 * task.stage,
            r.stats.steps,
            clock.elapsed().as_secs_f64(),
            r.stats.planner_stats
        );
    }
    println!("{complete} of {} complete", hi - lo + 1);
}
