//! Fuzzing entry points, one per loader: each takes arbitrary bytes, runs the loader and, on
//! what loads, a little of what follows (simulation steps, terrain queries, expression
//! evaluation with hostile values), and returns normally on any input. Used by the cargo-fuzz
//! targets in `crates/tumble-core/fuzz/` and by `tests/fuzz_loaders.rs`.
//!
//! Nothing here touches the file system: a task's figure and terrain are always built-ins.

use std::sync::OnceLock;

use crate::builtin;
use crate::contact::Terrain;
use crate::dynamics::{Kinematics, Params, Simulator, State};
use crate::model::{parse_figure, Figure};
use crate::search::Input;
use crate::task::{self, Context, Control, ExprEvaluator, Needs, Resolver, StageStart, Task, Vars};

/// Simulation steps run on a loaded figure, terrain or task, so that a case stays fast.
const STEPS: usize = 40;

/// A task's plan is replayed (two stages) when its stages are at most this many steps.
const REPLAY_STEPS: usize = 500;

/// Values that break careless arithmetic.
const HOSTILE: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1e308,
    -1e308,
    f64::MIN_POSITIVE,
    5e-324,
    -1.0,
    1.0,
    1e-300,
    std::f64::consts::PI,
];

fn text(data: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(data)
}

/// A figure file: parse it; if it loads, read every task variable of a few states and step it
/// on flat ground and on a rugged profile with hostile servo targets.
pub fn figure(data: &[u8]) {
    let src = text(data);
    let Ok(fig) = parse_figure(&src, "fuzz.toml") else { return };
    let rugged = Terrain::parse(builtin::terrain("steps").expect("built-in steps"), "steps").expect("built-in steps parses");
    for terrain in [Terrain::flat(0.0), rugged] {
        exercise_figure(&fig, terrain, Params::default(), (None, None), None);
    }
}

/// A terrain file: parse it; if it loads, query it at hostile points and drop the acrobot on it.
pub fn terrain(data: &[u8]) {
    let src = text(data);
    let Ok(t) = Terrain::parse(&src, "fuzz.toml") else { return };
    query_terrain(&t);
    exercise_figure(acrobot(), t, Params::default(), (Some(200.0), Some(20.0)), None);
}

/// A task file (its figure and terrain are the built-ins it names, else the acrobot and flat
/// ground): parse it; if it loads, simulate a few steps, evaluate its expressions on those
/// states and on hostile values, parse inputs for it and replay a short plan.
pub fn task(data: &[u8]) {
    let src = text(data);
    let resolver = builtin_resolver(&src);
    let Ok(task) = task::parse_task(&src, "fuzz.toml", &resolver) else { return };
    exercise_task(&task, data);
}

/// A plan's inputs as JSON, for a continuous task (flip) or a discrete one (luxo), picked by
/// the first byte; what parses is replayed for a stage or two.
pub fn inputs(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else { return };
    let task = if pick % 2 == 0 { flip() } else { luxo() };
    let json = text(rest);
    if let Ok(inputs) = task::parse_inputs(task, &json, "fuzz.json") {
        let short: Vec<Input> = inputs.into_iter().take(2).collect();
        let _ = task::replay(task, ExprEvaluator::new(task), &short);
    }
}

fn acrobot() -> &'static Figure {
    static F: OnceLock<Figure> = OnceLock::new();
    F.get_or_init(|| parse_figure(builtin::figure("acrobot").expect("built-in acrobot"), "acrobot").expect("acrobot parses"))
}

fn builtin_task(name: &str) -> Task {
    task::parse_task(builtin::task(name).expect("a built-in task"), name, &Resolver::default()).expect("built-in task parses")
}

fn flip() -> &'static Task {
    static T: OnceLock<Task> = OnceLock::new();
    T.get_or_init(|| builtin_task("flip"))
}

fn luxo() -> &'static Task {
    static T: OnceLock<Task> = OnceLock::new();
    T.get_or_init(|| builtin_task("luxo"))
}

/// Sources for the figure and terrain a task names: the built-in of that name, else the
/// acrobot and flat ground (never a file).
fn builtin_resolver(src: &str) -> Resolver {
    let table: Option<toml::Table> = toml::from_str(src).ok();
    let named = |key: &str| table.as_ref().and_then(|t| t.get(key)).and_then(|v| v.as_str()).map(str::to_string);
    let figure = named("figure").and_then(|n| builtin::figure(&n).map(|s| (n, s))).unwrap_or(("acrobot".into(), builtin::figure("acrobot").expect("acrobot")));
    let terrain = named("terrain").and_then(|n| builtin::terrain(&n).map(|s| (n, s))).unwrap_or(("flat".into(), builtin::terrain("flat").expect("flat")));
    Resolver {
        base_dir: None,
        figure: Some((format!("<builtin figure {}>", figure.0), figure.1.to_string())),
        terrain: Some((format!("<builtin terrain {}>", terrain.0), terrain.1.to_string())),
        engine: None,
    }
}

/// Heights, slopes and penetrations at hostile and ordinary places.
fn query_terrain(t: &Terrain) {
    let (first, last) = (t.points[0][0], t.points[t.points.len() - 1][0]);
    let mut xs: Vec<f64> = HOSTILE.to_vec();
    xs.extend([first, last, (first + last) / 2.0, first - 1.0, last + 1.0, f64::from_bits(first.to_bits() + 1)]);
    xs.extend(t.points.iter().take(16).map(|p| p[0]));
    for &x in &xs {
        let _ = (t.height(x), t.slope(x));
        for &y in HOSTILE.iter().chain(&[t.height(x) - 0.01, t.height(x)]) {
            let _ = t.penetration([x, y]);
        }
    }
}

/// Every task variable of `state` read into `out`, in and out of a stage.
#[allow(clippy::too_many_arguments)]
fn fill_all(vars: &Vars, needs: &Needs, fig: &Figure, terrain: &Terrain, kin: &mut Kinematics, state: &State, stage: &StageStart, targets: &[f64], out: &mut [f64]) {
    for (in_stage, last) in [(false, false), (true, true)] {
        let ctx = Context { terrain, gravity: 9.81, dt: 0.001, depth: 1, remaining: 3.0, stage: in_stage.then_some(stage), last, servos: None };
        vars.fill(needs, fig, &ctx, kin, state, targets, out);
    }
}

/// A few steps of `fig` on `terrain` from its rest pose lifted a little (or from `start`),
/// with hostile targets last; every variable read at each state.
fn exercise_figure(fig: &Figure, terrain: Terrain, params: Params, gains: (Option<f64>, Option<f64>), start: Option<(&[f64], &[f64], &[f64])>) {
    let vars = Vars::new(fig);
    let needs = Needs::all(&vars);
    let mut kin = Kinematics::new(fig);
    let mut out = vec![0.0; vars.len()];
    let Ok(mut sim) = Simulator::new(fig.clone(), terrain.clone(), params) else { return };
    sim.set_gains(gains.0, gains.1);
    let nq = fig.nq();
    let (q0, qd0, hold) = match start {
        Some((q, qd, h)) => (q.to_vec(), qd.to_vec(), h.to_vec()),
        None => {
            let mut q = vec![0.0; nq];
            if fig.base_dofs() == 3 {
                q[1] = 0.05;
            }
            (q, vec![0.0; nq], vec![0.0; fig.joints.len()])
        }
    };
    let Ok(mut s) = sim.state(&q0, &qd0) else { return };
    let stage = StageStart::of(fig, &mut kin, &s);
    fill_all(&vars, &needs, fig, &terrain, &mut kin, &s, &stage, &hold, &mut out);
    for k in 0..STEPS {
        let targets: Vec<f64> = if k < STEPS / 2 { hold.clone() } else { hold.iter().map(|_| HOSTILE[k % HOSTILE.len()]).collect() };
        let ok = sim.step(&mut s, &targets).is_ok();
        fill_all(&vars, &needs, fig, &terrain, &mut kin, &s, &stage, &targets, &mut out);
        if !ok {
            break;
        }
    }
    let _ = sim.in_contact(&s);
}

/// Steps of a loaded task, its expressions on those states and on hostile values, its inputs.
fn exercise_task(task: &Task, data: &[u8]) {
    let hold = task.hold_targets();
    let start = (&task.q0[..], &task.qd0[..], &hold[..]);
    exercise_figure(&task.figure, task.terrain.clone(), task.params, (task.kp, task.kd), Some(start));

    let exprs = std::iter::once(&task.score).chain(task.prune.iter().map(|c| &c.expr)).chain(&task.goal).chain(&task.bound);
    let n = task.vars.len();
    for e in exprs {
        for &v in HOSTILE {
            let _ = e.eval_num(&vec![v; n]);
            let _ = e.eval_bool(&vec![v; n]);
        }
        // a mix of hostile values drawn from the input's bytes, and a slice too short
        let mixed: Vec<f64> = (0..n).map(|i| HOSTILE[data.get(i).copied().unwrap_or(0) as usize % HOSTILE.len()]).collect();
        let _ = e.eval_num(&mixed);
        let _ = e.eval_num(&[]);
    }
    query_terrain(&task.terrain);

    // inputs for this task, then a short replay when its stages are short
    let json = match &task.control {
        Control::Continuous { joints, .. } => {
            let t: Vec<String> = (0..joints.len()).map(|i| format!("{}", [0.5, -1.0, 1e300][i % 3])).collect();
            format!("[{{\"targets\": [{}]}}, {{\"targets\": [{}]}}]", t.join(", "), t.join(", "))
        }
        Control::Discrete { primitives } => format!("[{{\"primitive\": 0}}, {{\"primitive\": {}}}]", primitives.len() - 1),
    };
    let steps = match &task.control {
        Control::Continuous { steps, .. } => *steps,
        Control::Discrete { primitives } => primitives.iter().map(|p| p.phases.iter().map(|ph| ph.steps).sum::<usize>()).max().unwrap_or(0),
    };
    if let Ok(inputs) = task::parse_inputs(task, &json, "fuzz.json") {
        if steps <= REPLAY_STEPS {
            let _ = task::replay(task, ExprEvaluator::new(task), &inputs);
        }
    }
    let _ = task::parse_inputs(task, &text(data), "fuzz.json");
}
