//! Reading a task from its TOML file: every expression parsed and type-checked here, once, and
//! every refusal naming the file, the line, the column and what was expected.

use std::path::PathBuf;

use indexmap::IndexMap;
use serde::Deserialize;
use toml::Spanned;

use super::expr::{Compiler, ExprError, Ty};
use super::space::{self, InputJoints, InputValue, PosesFile, SPACE_KEYS};
use super::{Clause, Control, Phase, Primitive, Task, Vars};
use crate::builtin;
use crate::contact::Terrain;
use crate::dynamics::{Integrator, Params};
use crate::error::{show, suggest, ErrorKind, Location, TumbleError, MAX_SOURCE_BYTES};
use crate::model::parse_figure;
use crate::search::{Choice, Commit, ControlSpace};

/// The limits of a task file (and of a plan's inputs), documented in docs/tasks.md. A file
/// beyond one is refused with the limit, before anything is built from it.
pub mod limits {
    /// Smallest and largest simulation time step, s.
    pub const MIN_DT: f64 = 1e-6;
    pub const MAX_DT: f64 = 0.1;
    /// Longest stage (continuous control) or primitive (the sum of its phases), s.
    pub const MAX_STAGE_SECONDS: f64 = 60.0;
    /// Most simulation steps in one stage or primitive.
    pub const MAX_STAGE_STEPS: usize = 1_000_000;
    /// Longest motion a task asks for (`duration`), s.
    pub const MAX_DURATION: f64 = 3600.0;
    /// Most stages in a motion: a task's duration and a plan's inputs.
    pub const MAX_STAGES: usize = 100_000;
    /// Most motion primitives in a task, and phases in one primitive.
    pub const MAX_PRIMITIVES: usize = 10_000;
    pub const MAX_PHASES: usize = 100;
    /// Largest `[search] depth_max`.
    pub const MAX_DEPTH_MAX: u32 = 10_000;
    /// With `commit = "best"` the whole window is searched: at most this many leaves,
    /// primitives ^ (depth_max + 1).
    pub const MAX_WINDOW_LEAVES: f64 = 1e6;
    /// Most `[let]` definitions and `[prune]` clauses in a task, each.
    pub const MAX_LETS: usize = 1_000;
    pub const MAX_CLAUSES: usize = 1_000;
}
use limits::*;

/// The engines a task may name.
pub const ENGINES: &[&str] = &["native", "mujoco"];

/// Where a task's figure and terrain come from: built-in names, files beside the task, or
/// sources given outright (a motion file carries them, so it never depends on files that may
/// change).
#[derive(Debug, Clone, Default)]
pub struct Resolver {
    /// the folder relative paths are read from
    pub base_dir: Option<PathBuf>,
    /// (label, TOML source) used instead of resolving the task's `figure`
    pub figure: Option<(String, String)>,
    /// (label, TOML source) used instead of resolving the task's `terrain`
    pub terrain: Option<(String, String)>,
    /// the engine used instead of the task's own (`engine`): "native" or "mujoco"
    pub engine: Option<String>,
}

impl Resolver {
    fn source(&self, kind: &str, name: &str, given: &Option<(String, String)>) -> Result<(String, String), String> {
        if let Some(g) = given {
            return Ok(g.clone());
        }
        if kind == "figure" && name.starts_with("mjcf:") {
            return Err(format!("figure '{name}' is a MuJoCo model: tumble's Python package imports it (tumble.load_task, with the extra tumble[mujoco])"));
        }
        let builtin = match kind {
            "figure" => builtin::figure(name),
            _ => builtin::terrain(name),
        };
        if let Some(src) = builtin {
            if !name.ends_with(".toml") {
                return Ok((format!("<builtin {kind} {name}>"), src.to_string()));
            }
        }
        let path = match &self.base_dir {
            Some(d) => d.join(name),
            None => PathBuf::from(name),
        };
        read_source(&path).map(|s| (path.display().to_string(), s)).map_err(|e| {
            let names = match kind {
                "figure" => builtin::FIGURES,
                _ => builtin::TERRAINS,
            };
            let hint = suggest(name, names.iter().map(|(n, _)| *n)).map(|n| format!(" (did you mean '{n}'?)")).unwrap_or_default();
            format!("no built-in {kind} '{name}'{hint} and cannot read {}: {e}", path.display())
        })
    }
}

/// Read a figure or terrain file: a regular file of at most MAX_SOURCE_BYTES (so a name such
/// as /dev/zero or a pipe cannot hang or exhaust memory), as UTF-8.
fn read_source(path: &std::path::Path) -> Result<String, String> {
    use std::io::Read;
    // before opening: opening a FIFO blocks
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_SOURCE_BYTES as u64 {
        return Err(format!("the file is {} bytes; the limit is {MAX_SOURCE_BYTES} bytes (8 MiB)", meta.len()));
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut s = String::new();
    file.take(MAX_SOURCE_BYTES as u64 + 1).read_to_string(&mut s).map_err(|e| e.to_string())?;
    if s.len() > MAX_SOURCE_BYTES {
        return Err(format!("the file is larger than the limit of {MAX_SOURCE_BYTES} bytes (8 MiB)"));
    }
    Ok(s)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    name: String,
    #[serde(default)]
    description: String,
    figure: Spanned<String>,
    terrain: Option<Spanned<String>>,
    /// what simulates it: "native" (tumble's own) or "mujoco" (an imported figure's model)
    engine: Option<Spanned<String>>,
    duration: Option<Spanned<f64>>,
    score: Spanned<String>,
    goal: Option<Spanned<String>>,
    #[serde(default)]
    sim: SimFile,
    servo: Option<ServoFile>,
    start: Option<Spanned<StartFile>>,
    #[serde(default)]
    search: SearchFile,
    inputs: Option<Spanned<IndexMap<String, Spanned<InputValue>>>>,
    #[serde(default)]
    poses: PosesFile,
    #[serde(rename = "primitive", default)]
    primitives: Vec<Spanned<PrimitiveFile>>,
    #[serde(rename = "let", default)]
    lets: IndexMap<String, Spanned<String>>,
    #[serde(default)]
    prune: IndexMap<String, Spanned<String>>,
    /// state feedback added to joints' servo targets at every step (`task/feedback.rs`)
    #[serde(default)]
    feedback: IndexMap<String, Spanned<String>>,
    #[serde(default)]
    track: TrackFile,
}

/// `[track]`: how closed loop plans the task (`tumble track`).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TrackFile {
    /// prune clauses the planner uses instead of those of the same name in `[prune]`: safety
    /// margins, so that a plan does not graze a clause the world, a little different, crosses
    #[serde(default)]
    prune: IndexMap<String, Spanned<String>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SimFile {
    dt: Option<Spanned<f64>>,
    integrator: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    kp: Option<Spanned<f64>>,
    kd: Option<Spanned<f64>>,
}

/// A number, or a string holding a constant expression such as "pi / 2".
#[derive(Clone)]
pub(crate) enum Num {
    Value(f64),
    Expr(String),
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a constant expression such as \"pi / 2\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Num, E> {
                Ok(Num::Expr(v.to_string()))
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Num {
    /// The finite number it gives, or why not (without the position).
    pub(crate) fn value(&self) -> Result<f64, String> {
        match self {
            Num::Value(v) if v.is_finite() => Ok(*v),
            Num::Value(v) => Err(format!("must be finite, got {}", show(*v))),
            Num::Expr(s) if s.len() > 1000 => Err("a constant expression of at most 1000 characters".into()),
            Num::Expr(s) => {
                let c = Compiler::new(&Default::default());
                let e = c.compile(s, Ty::Num).map_err(|e| e.message)?;
                e.constant().filter(|v| v.is_finite()).ok_or_else(|| "expected a constant number such as \"pi / 2\"".to_string())
            }
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    q: Option<Spanned<Vec<Num>>>,
    qd: Option<Spanned<Vec<Num>>>,
    /// an imported figure's start by MuJoCo's joints (the rest at the model's reference pose)
    qpos: Option<Spanned<IndexMap<String, Spanned<Num>>>>,
    qvel: Option<Spanned<IndexMap<String, Spanned<Num>>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SearchFile {
    stage: Option<Spanned<f64>>,
    ramp: Option<Spanned<f64>>,
    depth_max: Option<Spanned<u32>>,
    v_retry: Option<Spanned<f64>>,
    bound: Option<Spanned<String>>,
    commit: Option<Spanned<String>>,
    planner: Option<Spanned<String>>,
    /// the planner's own settings (`[search.settings]`: a baseline's samples, horizon ...)
    settings: Option<Spanned<toml::Table>>,
    trials: Option<Spanned<u64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PrimitiveFile {
    name: Spanned<String>,
    phases: Vec<Spanned<PhaseFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PhaseFile {
    duration: Spanned<f64>,
    targets: IndexMap<String, Spanned<Num>>,
}

pub(super) struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, span: std::ops::Range<usize>, msg: impl Into<String>) -> TumbleError {
        TumbleError::new(ErrorKind::Task, msg).at(Some(self.file), Some(Location::of_offset(self.src, span.start)))
    }

    /// Map an error inside the expression string at `span` to the file's line and column.
    fn expr_err(&self, span: std::ops::Range<usize>, what: &str, e: &ExprError) -> TumbleError {
        let raw = &self.src[span.start..span.end.min(self.src.len())];
        let mut open = if raw.starts_with("\"\"\"") || raw.starts_with("'''") { 3 } else { 1 };
        if open == 3 && raw[3..].starts_with('\n') {
            open += 1;
        }
        let at = (span.start + open + e.offset).min(self.src.len());
        TumbleError::new(ErrorKind::Task, format!("{what}: {}", e.message))
            .at(Some(self.file), Some(Location::of_offset(self.src, at)))
    }

    pub(super) fn num(&self, n: &Num, span: std::ops::Range<usize>, what: &str) -> Result<f64, TumbleError> {
        n.value().map_err(|m| {
            let sep = if matches!(n, Num::Value(_)) { " " } else { ": " };
            self.err(span, format!("{what}{sep}{m}"))
        })
    }

    fn positive(&self, v: &Spanned<f64>, what: &str) -> Result<f64, TumbleError> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("{what} must be positive, got {}", show(x))))
        }
    }

    /// Whole number of steps of `dt` in `seconds`, at most MAX_STAGE_SECONDS and MAX_STAGE_STEPS.
    fn steps(&self, v: &Spanned<f64>, dt: f64, what: &str) -> Result<usize, TumbleError> {
        let s = self.positive(v, what)?;
        if s > MAX_STAGE_SECONDS {
            return Err(self.err(v.span(), format!("{what} {} s is longer than the limit of {MAX_STAGE_SECONDS} s", show(s))));
        }
        let n = (s / dt).round();
        if n > MAX_STAGE_STEPS as f64 {
            return Err(self.err(
                v.span(),
                format!("{what} {} s is {} steps of {} s; the limit is {MAX_STAGE_STEPS} steps", show(s), show(n), show(dt)),
            ));
        }
        if (n * dt - s).abs() > 1e-9 * s.max(1.0) || n < 1.0 {
            return Err(self.err(v.span(), format!("{what} {} s is not a whole number of {} s steps", show(s), show(dt))));
        }
        Ok(n as usize)
    }
}

/// Parse and check a task. `file` names it in errors; `resolver` finds its figure and terrain.
pub fn parse_task(src: &str, file: &str, resolver: &Resolver) -> Result<Task, TumbleError> {
    let ctx = Ctx { file, src };
    TumbleError::check_source_size(ErrorKind::Task, file, src)?;
    let f: TaskFile = toml::from_str(src).map_err(|e| TumbleError::from_toml(ErrorKind::Task, file, src, &e))?;
    // sizes first, before anything is built from them
    if f.primitives.len() > MAX_PRIMITIVES {
        return Err(ctx.err(
            f.primitives[MAX_PRIMITIVES].span(),
            format!("a task has at most {MAX_PRIMITIVES} primitives, got {}", f.primitives.len()),
        ));
    }
    if let Some(p) = f.primitives.iter().find(|p| p.get_ref().phases.len() > MAX_PHASES) {
        let ph = &p.get_ref().phases;
        return Err(ctx.err(
            ph[MAX_PHASES].span(),
            format!("primitive '{}' has {} phases; the limit is {MAX_PHASES}", p.get_ref().name.get_ref(), ph.len()),
        ));
    }
    if f.lets.len() > MAX_LETS {
        let (name, v) = f.lets.get_index(MAX_LETS).expect("more than MAX_LETS");
        return Err(ctx.err(v.span(), format!("let '{name}': a task has at most {MAX_LETS} lets, got {}", f.lets.len())));
    }
    if f.prune.len() > MAX_CLAUSES {
        let (name, v) = f.prune.get_index(MAX_CLAUSES).expect("more than MAX_CLAUSES");
        return Err(ctx.err(v.span(), format!("prune.{name}: a task has at most {MAX_CLAUSES} prune clauses, got {}", f.prune.len())));
    }

    let (flabel, fsrc) = resolver
        .source("figure", f.figure.get_ref(), &resolver.figure)
        .map_err(|m| ctx.err(f.figure.span(), m))?;
    let figure = parse_figure(&fsrc, &flabel)?;
    let terrain = match &f.terrain {
        None if resolver.terrain.is_none() => Terrain::flat(0.0),
        _ => {
            let name = f.terrain.as_ref().map(|t| t.get_ref().as_str()).unwrap_or("flat");
            let span = f.terrain.as_ref().map(|t| t.span()).unwrap_or(0..0);
            let (tlabel, tsrc) = resolver.source("terrain", name, &resolver.terrain).map_err(|m| ctx.err(span, m))?;
            Terrain::parse(&tsrc, &tlabel)?
        }
    };

    // the engine: a task on a MuJoCo model (figure = "mjcf:...") runs on MuJoCo unless it says
    // otherwise; one on a figure file (an import written by `tumble import-mjcf` included) on
    // tumble's own
    let engine = match (&resolver.engine, &f.engine) {
        (Some(e), _) => e.clone(),
        (None, Some(e)) => e.get_ref().clone(),
        (None, None) if f.figure.get_ref().starts_with("mjcf:") => "mujoco".to_string(),
        (None, None) => "native".to_string(),
    };
    let engine_span = f.engine.as_ref().map_or(f.figure.span(), |e| e.span());
    if !ENGINES.contains(&engine.as_str()) {
        return Err(ctx.err(engine_span, format!("engine must be one of {}, got '{engine}'", ENGINES.join(", "))));
    }
    if engine == "mujoco" && !(figure.mjcf.is_some() && f.figure.get_ref().starts_with("mjcf:")) {
        return Err(ctx.err(engine_span, "engine \"mujoco\" needs a MuJoCo model: figure = \"mjcf:MODEL.xml\""));
    }

    // simulation
    let mut params = Params::default();
    if engine == "mujoco" {
        // MuJoCo steps at the model's own time step and with its own integrator
        if let Some(dt) = &f.sim.dt {
            return Err(ctx.err(dt.span(), "sim.dt: the MuJoCo engine steps at the model's own time step"));
        }
        params.dt = figure.mjcf.as_ref().and_then(|m| m.timestep).unwrap_or(0.002);
    }
    if let Some(dt) = &f.sim.dt {
        let v = ctx.positive(dt, "sim.dt")?;
        if !(MIN_DT..=MAX_DT).contains(&v) {
            return Err(ctx.err(dt.span(), format!("sim.dt must be from {} s to {MAX_DT} s, got {}", show(MIN_DT), show(v))));
        }
        params.dt = v;
    }
    if let Some(i) = &f.sim.integrator {
        params.integrator = Integrator::parse(i.get_ref()).map_err(|e| ctx.err(i.span(), format!("sim.integrator: {}", e.message)))?;
    }
    let dt = params.dt;
    let (mut kp, mut kd) = (None, None);
    if let Some(s) = &f.servo {
        if let Some(v) = &s.kp {
            kp = Some(ctx.positive(v, "servo.kp")?);
        }
        if let Some(v) = &s.kd {
            kd = Some(ctx.positive(v, "servo.kd")?);
        }
    }

    // start state
    let nq = figure.nq();
    let names = figure.coord_names();
    let read_vec = |v: &Spanned<Vec<Num>>, what: &str| -> Result<Vec<f64>, TumbleError> {
        if v.get_ref().len() != nq {
            return Err(ctx.err(
                v.span(),
                format!("{what} must have {nq} entries ({}), got {}", names.join(", "), v.get_ref().len()),
            ));
        }
        v.get_ref().iter().enumerate().map(|(i, n)| ctx.num(n, v.span(), &format!("{what}[{i}] ({})", names[i]))).collect()
    };
    let no_start = StartFile { q: None, qd: None, qpos: None, qvel: None };
    let start = f.start.as_ref().map_or(&no_start, |s| s.get_ref());
    let start_span = f.start.as_ref().map_or(0..0, |s| s.span());
    let mut q0 = match (&start.q, &figure.mjcf) {
        (Some(q), _) => read_vec(q, "start.q")?,
        // an imported figure starts at the model's reference pose
        (None, Some(m)) => {
            let mut q = vec![0.0; nq];
            for j in &m.joints {
                q[j.coord] = j.coordinate(j.qpos0);
            }
            q
        }
        (None, None) => return Err(ctx.err(start_span, "a task needs [start] q = [...] (the figure's coordinates)")),
    };
    let mut qd0 = match &start.qd {
        Some(v) => read_vec(v, "start.qd")?,
        None => vec![0.0; nq],
    };
    for (table, what) in [(&start.qpos, "qpos"), (&start.qvel, "qvel")] {
        let Some(table) = table else { continue };
        let Some(m) = &figure.mjcf else {
            return Err(ctx.err(table.span(), format!("start.{what} names MuJoCo joints: only for a figure imported from MuJoCo (mjcf:)")));
        };
        if start.q.is_some() {
            return Err(ctx.err(table.span(), "start: give q or qpos, not both"));
        }
        for (name, v) in table.get_ref() {
            let Some(j) = m.joint(name) else {
                let known: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
                return Err(ctx.err(v.span(), format!("start.{what}.{name}: no joint '{name}' in {} (joints: {})", m.model, known.join(", "))));
            };
            let x = ctx.num(v.get_ref(), v.span(), &format!("start.{what}.{name}"))?;
            if what == "qpos" {
                q0[j.coord] = j.coordinate(x);
            } else {
                qd0[j.coord] = j.sign * x;
            }
        }
    }
    let hold: Vec<f64> = figure.joint_angles(&q0).to_vec();

    // search settings
    let depth_max = match &f.search.depth_max {
        Some(v) if *v.get_ref() > MAX_DEPTH_MAX => {
            return Err(ctx.err(v.span(), format!("search.depth_max must be at most {MAX_DEPTH_MAX}, got {}", v.get_ref())))
        }
        Some(v) => *v.get_ref(),
        None => 20,
    };
    let trials = match &f.search.trials {
        Some(v) if *v.get_ref() == 0 => return Err(ctx.err(v.span(), "search.trials must be at least 1")),
        Some(v) => Some(*v.get_ref()),
        None => None,
    };
    let v_retry = match &f.search.v_retry {
        Some(v) if v.get_ref().is_finite() => *v.get_ref(),
        Some(v) => return Err(ctx.err(v.span(), "search.v_retry must be finite")),
        None => -4.0,
    };

    // control space
    let joint_of = |name: &str, span: std::ops::Range<usize>| -> Result<usize, TumbleError> {
        figure.joint_index(name).ok_or_else(|| {
            let known: Vec<&str> = figure.joints.iter().map(|j| j.name.as_str()).collect();
            ctx.err(span, format!("'{name}' is not a joint of figure '{}' (joints: {})", figure.name, known.join(", ")))
        })
    };
    let mut input_space = Choice::new(crate::search::Primitives::NAME);
    let mut poses = Vec::new();
    let (control, space, stage) = match (&f.inputs, f.primitives.is_empty()) {
        (Some(_), false) => {
            return Err(ctx.err(f.primitives[0].span(), "a task has either [inputs] (continuous) or [[primitive]] (discrete), not both"))
        }
        (None, true) => return Err(ctx.err(0..0, "a task needs [inputs] (continuous) or [[primitive]] (discrete)")),
        (Some(inputs), true) => {
            let stage_v = f.search.stage.clone().unwrap_or_else(|| Spanned::new(0..0, 0.2));
            let steps = ctx.steps(&stage_v, dt, "search.stage")?;
            let (mut joints, mut lo, mut hi, mut mjcf) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for (name, value) in inputs.get_ref() {
                if SPACE_KEYS.contains(&name.as_str()) {
                    continue;
                }
                // an imported figure's inputs are MuJoCo's joints, in MuJoCo's angles
                let mj = figure.mjcf.as_ref().and_then(|m| m.joint(name)).filter(|j| j.coord >= figure.base_dofs());
                let j = mj.map(|j| j.coord - figure.base_dofs()).or_else(|| figure.joint_index(name)).ok_or_else(|| {
                    let known: Vec<&str> = figure.joints.iter().map(|j| j.name.as_str()).collect();
                    let hint = suggest(name, known.iter().chain(SPACE_KEYS).copied())
                        .map(|k| format!("; did you mean '{k}'?"))
                        .unwrap_or_default();
                    ctx.err(
                        value.span(),
                        format!("'{name}' is not a joint of figure '{}' (joints: {}) nor an [inputs] setting ({}){hint}", figure.name, known.join(", "), SPACE_KEYS.join(", ")),
                    )
                })?;
                let InputValue::Range(range) = value.get_ref() else {
                    return Err(ctx.err(value.span(), format!("inputs.{name} must be a range [low, high]")));
                };
                let [a, b] = range.0;
                if !(a.is_finite() && b.is_finite() && a <= b) {
                    return Err(ctx.err(
                        value.span(),
                        format!("inputs.{name} must be [low, high], finite with low <= high, got [{}, {}]", show(a), show(b)),
                    ));
                }
                let (a, b) = match mj {
                    Some(m) => {
                        let (x, y) = (m.coordinate(a), m.coordinate(b));
                        (x.min(y), x.max(y))
                    }
                    None => (a, b),
                };
                joints.push(j);
                lo.push(a);
                hi.push(b);
                mjcf.push(mj.cloned());
            }
            if joints.is_empty() {
                return Err(ctx.err(inputs.span(), "[inputs] must give a range for at least one joint"));
            }
            let names: Vec<&str> = joints.iter().map(|&j| figure.joints[j].name.as_str()).collect();
            let start = joints.iter().zip(lo.iter().zip(&hi)).map(|(&j, (&a, &b))| hold[j].clamp(a, b)).collect();
            let input_joints = InputJoints { names, lo: &lo, hi: &hi, start, mjcf };
            (input_space, poses) = space::read(&ctx, inputs, &input_joints, &figure, &f.poses)?;
            let space = ControlSpace::Continuous { lo: lo.clone(), hi: hi.clone() };
            let ramp = match &f.search.ramp {
                None => 0,
                Some(r) if *r.get_ref() == 0.0 => 0,
                Some(r) => {
                    let n = ctx.steps(r, dt, "search.ramp")?;
                    if n > steps {
                        return Err(ctx.err(r.span(), format!("search.ramp {} s is longer than the stage ({} s)", show(*r.get_ref()), show(steps as f64 * dt))));
                    }
                    n
                }
            };
            (Control::Continuous { joints, lo, hi, steps, ramp }, space, steps as f64 * dt)
        }
        (None, false) => {
            if let Some((name, p)) = f.poses.first() {
                return Err(ctx.err(p.span(), format!("poses.{name}: poses are for continuous [inputs]; this task has [[primitive]]s")));
            }
            if let Some(s) = &f.search.stage {
                return Err(ctx.err(s.span(), "search.stage is for continuous inputs; a primitive's phases set its duration"));
            }
            if let Some(s) = &f.search.ramp {
                return Err(ctx.err(s.span(), "search.ramp is for continuous inputs; a primitive's phases set its targets"));
            }
            let mut prims = Vec::new();
            for sp in &f.primitives {
                let p = sp.get_ref();
                if prims.iter().any(|q: &Primitive| &q.name == p.name.get_ref()) {
                    return Err(ctx.err(p.name.span(), format!("duplicate primitive name '{}'", p.name.get_ref())));
                }
                if p.phases.is_empty() {
                    return Err(ctx.err(sp.span(), format!("primitive '{}' has no phases", p.name.get_ref())));
                }
                let mut phases = Vec::new();
                for ph in &p.phases {
                    let ph_ref = ph.get_ref();
                    let steps = ctx.steps(&ph_ref.duration, dt, "phase duration")?;
                    let mut targets = hold.clone();
                    for (name, v) in &ph_ref.targets {
                        let j = joint_of(name, v.span())?;
                        targets[j] = ctx.num(v.get_ref(), v.span(), &format!("target of '{name}'"))?;
                    }
                    phases.push(Phase { targets, duration: steps as f64 * dt, steps });
                }
                let total: usize = phases.iter().map(|ph| ph.steps).sum();
                if total as f64 * dt > MAX_STAGE_SECONDS || total > MAX_STAGE_STEPS {
                    return Err(ctx.err(
                        sp.span(),
                        format!(
                            "primitive '{}' lasts {} s ({total} steps); the limit is {MAX_STAGE_SECONDS} s and {MAX_STAGE_STEPS} steps",
                            p.name.get_ref(),
                            total as f64 * dt
                        ),
                    ));
                }
                prims.push(Primitive { name: p.name.get_ref().clone(), phases });
            }
            let stage = prims.iter().map(|p| p.phases.iter().map(|ph| ph.duration).sum::<f64>()).fold(0.0, f64::max);
            let space = ControlSpace::Discrete { count: prims.len() };
            (Control::Discrete { primitives: prims }, space, stage)
        }
    };

    let duration = match &f.duration {
        Some(d) => {
            let v = ctx.positive(d, "duration")?;
            if v > MAX_DURATION {
                return Err(ctx.err(d.span(), format!("duration {} s is longer than the limit of {MAX_DURATION} s", show(v))));
            }
            v
        }
        None => 10.0,
    };
    if duration / stage > MAX_STAGES as f64 {
        let span = f.duration.as_ref().map_or(0..0, |d| d.span());
        return Err(ctx.err(
            span,
            format!("duration {} s is {} stages of {} s; the limit is {MAX_STAGES} stages", show(duration), show((duration / stage).ceil()), show(stage)),
        ));
    }

    // expressions
    let vars = Vars::new(&figure);
    let mut compiler = Compiler::new(&vars.schema);
    let mut lets = Vec::new();
    for (name, src_e) in &f.lets {
        compiler.define_let(name, src_e.get_ref()).map_err(|e| {
            if e.offset == 0 && e.message.contains(name.as_str()) {
                ctx.err(src_e.span(), format!("let '{name}': {}", e.message))
            } else {
                ctx.expr_err(src_e.span(), &format!("let '{name}'"), &e)
            }
        })?;
        lets.push((name.clone(), src_e.get_ref().clone()));
    }
    let score = compiler.compile(f.score.get_ref(), Ty::Num).map_err(|e| ctx.expr_err(f.score.span(), "score", &e))?;
    let mut prune = Vec::new();
    for (name, src_e) in &f.prune {
        let expr = compiler.compile(src_e.get_ref(), Ty::Bool).map_err(|e| ctx.expr_err(src_e.span(), &format!("prune.{name}"), &e))?;
        prune.push(Clause { name: name.clone(), expr });
    }
    let mut track_prune = (!f.track.prune.is_empty()).then(|| prune.clone());
    for (name, src_e) in &f.track.prune {
        let Some(k) = f.prune.get_index_of(name) else {
            let hint = crate::error::suggest(name, f.prune.keys().map(|k| k.as_str())).map(|k| format!("; did you mean '{k}'?")).unwrap_or_default();
            return Err(ctx.err(src_e.span(), format!("track.prune.{name}: [prune] has no clause '{name}' to replace{hint}")));
        };
        let expr = compiler.compile(src_e.get_ref(), Ty::Bool).map_err(|e| ctx.expr_err(src_e.span(), &format!("track.prune.{name}"), &e))?;
        if let Some(t) = track_prune.as_mut() {
            t[k] = Clause { name: name.clone(), expr };
        }
    }
    let feedback = read_feedback(&ctx, &f.feedback, &compiler, &vars, &figure, &control, &joint_of)?;
    let goal = match &f.goal {
        Some(g) => Some(compiler.compile(g.get_ref(), Ty::Bool).map_err(|e| ctx.expr_err(g.span(), "goal", &e))?),
        None => None,
    };
    // the planner by its registry name (the built-in ones; a plan may name another)
    let planner = match &f.search.planner {
        None => crate::search::BestFirstPlanner::NAME.to_string(),
        Some(p) => {
            let registry = crate::search::Registry::<crate::dynamics::State>::new();
            let known: Vec<&str> = registry.planner_names().collect();
            if !known.contains(&p.get_ref().as_str()) {
                let hint = crate::error::suggest(p.get_ref(), known.iter().copied())
                    .map(|k| format!("; did you mean '{k}'?"))
                    .unwrap_or_default();
                return Err(ctx.err(p.span(), format!("search.planner: no planner named '{}' (known: {}){hint}", p.get_ref(), known.join(", "))));
            }
            p.get_ref().clone()
        }
    };
    let commit = match &f.search.commit {
        None => Commit::First,
        Some(c) => match c.get_ref().as_str() {
            "first" => Commit::First,
            "best" if matches!(space, ControlSpace::Discrete { .. }) => {
                let count = match space {
                    ControlSpace::Discrete { count } => count,
                    ControlSpace::Continuous { .. } => 0,
                };
                let leaves = (count as f64).powi(depth_max as i32 + 1);
                if leaves > MAX_WINDOW_LEAVES {
                    return Err(ctx.err(
                        c.span(),
                        format!(
                            "search.commit = \"best\" searches every path of the window: {count} primitives and depth_max {depth_max} make {leaves:e} leaves; the limit is {MAX_WINDOW_LEAVES:e}"
                        ),
                    ));
                }
                Commit::Best
            }
            "best" => {
                return Err(ctx.err(c.span(), "search.commit = \"best\" searches the whole window and needs [[primitive]]s: with continuous [inputs] a node never runs out of inputs"))
            }
            other => return Err(ctx.err(c.span(), format!("search.commit must be \"first\" or \"best\", got \"{other}\""))),
        },
    };
    let bound = match &f.search.bound {
        Some(b) => Some(compiler.compile(b.get_ref(), Ty::Num).map_err(|e| ctx.expr_err(b.span(), "search.bound", &e))?),
        None => None,
    };
    // `remaining` only means something in the bound.
    if let Some(rem) = vars.remaining() {
        let mut uses: Vec<(&str, std::ops::Range<usize>, &super::expr::Expr)> = vec![("score", f.score.span(), &score)];
        for (c, (name, src_e)) in prune.iter().zip(&f.prune) {
            uses.push((name.as_str(), src_e.span(), &c.expr));
        }
        if let (Some(g), Some(e)) = (&f.goal, &goal) {
            uses.push(("goal", g.span(), e));
        }
        for (what, span, e) in uses {
            if e.used_vars().contains(&rem) {
                let what = if what == "score" || what == "goal" { what.to_string() } else { format!("prune.{what}") };
                return Err(ctx.err(span, format!("{what}: 'remaining' is the look-ahead of [search] bound and is 0 elsewhere; use it only in the bound")));
            }
        }
    }

    let task = Task {
        name: f.name,
        description: f.description,
        file: file.to_string(),
        source: src.to_string(),
        figure,
        terrain,
        params,
        kp,
        kd,
        q0,
        qd0,
        stage,
        depth_max,
        v_retry,
        trials,
        duration,
        control,
        space,
        score,
        prune,
        track_prune,
        goal,
        bound,
        commit,
        planner,
        planner_settings: match &f.search.settings {
            None => serde_json::Value::Object(Default::default()),
            Some(t) => serde_json::to_value(t.get_ref()).map_err(|e| ctx.err(t.span(), format!("search.settings: {e}")))?,
        },
        engine,
        lets,
        feedback,
        vars,
        input_space,
        poses,
    };
    // the space's settings, resolved and built as a plan will
    let registry = crate::search::Registry::<crate::dynamics::State>::new();
    let space_at = f.inputs.as_ref().map_or(0..0, |i| i.get_ref().get("space").map_or(i.span(), |v| v.span()));
    let choice = task.sampler_choice(None, None).map_err(|m| ctx.err(space_at.clone(), format!("inputs: {m}")))?;
    registry
        .sampler(Some(&choice))
        .and_then(|s| s.build(&task.space))
        .map_err(|e| ctx.err(space_at, format!("inputs: {e}")))?;
    // the planner's own settings, checked as a plan will build the planner
    if let Some(t) = &f.search.settings {
        let own = crate::task::problem::planner_settings_of(&task, None, None).map_err(|m| ctx.err(t.span(), format!("search.settings: {m}")))?;
        let planner = crate::search::Choice::with_settings(task.planner.clone(), own);
        registry
            .planner(&planner, Some(&choice), &crate::search::Settings::default())
            .map_err(|e| ctx.err(t.span(), format!("search.settings: {e}")))?;
    }
    Ok(task)
}

/// `[feedback]`: per joint, a number expression added to its servo target at every step,
/// clipped to the joint's input range (or its limits when it takes no input); for an imported
/// MuJoCo model, in MuJoCo's angle.
fn read_feedback(
    ctx: &Ctx<'_>,
    table: &IndexMap<String, Spanned<String>>,
    compiler: &Compiler,
    vars: &Vars,
    figure: &crate::model::Figure,
    control: &Control,
    joint_of: &dyn Fn(&str, std::ops::Range<usize>) -> Result<usize, TumbleError>,
) -> Result<Option<super::Feedback>, TumbleError> {
    if table.is_empty() {
        return Ok(None);
    }
    let mut terms: Vec<super::FeedbackTerm> = Vec::new();
    for (name, src_e) in table {
        let joint = joint_of(name, src_e.span())?;
        // an imported MuJoCo model's joint: the offset is in MuJoCo's angle, which turns the
        // other way from the figure's coordinate when its sign is -1
        let scale = figure
            .mjcf
            .as_ref()
            .and_then(|m| m.joints.iter().find(|mj| mj.coord == joint + figure.base_dofs()))
            .map_or(1.0, |mj| mj.sign);
        let expr = compiler.compile(src_e.get_ref(), Ty::Num).map_err(|e| ctx.expr_err(src_e.span(), &format!("feedback.{name}"), &e))?;
        let input = match control {
            Control::Continuous { joints, lo, hi, .. } => joints.iter().position(|&j| j == joint).map(|k| (lo[k], hi[k])),
            Control::Discrete { .. } => None,
        };
        let (lo, hi) = input.or(figure.joints[joint].limits).unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        terms.push(super::FeedbackTerm { joint, expr, scale, lo, hi });
    }
    let needs = vars.needs(terms.iter().flat_map(|t| t.expr.used_vars().iter().copied()));
    Ok(Some(super::Feedback::new(terms, needs)))
}
