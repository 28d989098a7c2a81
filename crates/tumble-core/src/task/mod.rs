//! Tasks: what motion is wanted. A task names a figure and a terrain, servo gains, the control
//! space, the search settings, a start state, a score expression and named prune clauses, and
//! optionally a goal that ends the plan and a bound for branch and bound.
//! Parsed and type-checked once (`file.rs`), then searched (`problem.rs`).

mod clause_cost;
pub mod expr;
mod feedback;
#[cfg(test)]
mod feedback_tests;
mod file;
mod inputs;
mod problem;
mod space;
#[cfg(test)]
mod space_tests;
#[cfg(test)]
mod tests;
mod vars;

pub(crate) use file::Num;
pub use file::{limits, parse_task, Resolver};
pub use feedback::{Feedback, FeedbackTerm};
pub use clause_cost::{bare_rollout, clause_cost, ClauseCost};
pub use inputs::parse_inputs;
pub use problem::{fill_phases, plan, plan_from, plan_on, replay, replay_on, replay_sampled, run_inputs, Evaluator, ExprEvaluator, PlanOptions, Replay, Resume, TaskProblem, plan_problem};
pub use vars::{Context, Needs, StageServos, StageStart, Vars};

use crate::contact::Terrain;
use crate::dynamics::{Params, Simulator};
use crate::model::Figure;
use crate::search::{Choice, Commit, ControlSpace};
use expr::Expr;

/// One phase of a motion primitive: servo targets for every joint, held for `steps` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    pub targets: Vec<f64>,
    /// duration, s
    pub duration: f64,
    pub steps: usize,
}

/// A named motion primitive (a discrete control input): a sequence of phases.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    pub name: String,
    pub phases: Vec<Phase>,
}

/// The control space of a task and how an input becomes servo targets.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// Targets for `joints` (indices into the figure's joints), drawn in `[lo, hi]` by the
    /// task's input space and held for one stage of `steps` steps; the other joints hold their
    /// start angles. With `ramp` > 0 (`[search] ramp`), the targets move in a straight line from
    /// those in force where the stage begins to the drawn ones over the stage's first `ramp`
    /// steps, then hold.
    Continuous { joints: Vec<usize>, lo: Vec<f64>, hi: Vec<f64>, steps: usize, ramp: usize },
    /// Named primitives.
    Discrete { primitives: Vec<Primitive> },
}

/// A named prune clause.
#[derive(Debug, Clone)]
pub struct Clause {
    pub name: String,
    pub expr: Expr,
}

/// A loaded, checked task.
#[derive(Debug, Clone)]
pub struct Task {
    pub name: String,
    pub description: String,
    /// where it was read from (a path or `<builtin task NAME>`)
    pub file: String,
    pub source: String,
    pub figure: Figure,
    pub terrain: Terrain,
    pub params: Params,
    /// servo gain overrides for every joint (kp, kd)
    pub kp: Option<f64>,
    pub kd: Option<f64>,
    pub q0: Vec<f64>,
    pub qd0: Vec<f64>,
    /// stage duration, s (continuous control) or the longest primitive's (discrete)
    pub stage: f64,
    pub depth_max: u32,
    pub v_retry: f64,
    /// the trial budget of a plan that names no budget of its own (`[search] trials`): a task
    /// that may not be solved ends in bounded time by default
    pub trials: Option<u64>,
    /// the motion length planned by default, s
    pub duration: f64,
    pub control: Control,
    pub space: ControlSpace,
    /// The input space: the sampler stages' inputs are drawn with (`[inputs] space`, default
    /// "uniform", the paper's; "primitives" for a discrete task) and its settings from
    /// `[inputs]`, per-joint values as vectors in `[inputs]` order. A plan resolves it with
    /// [`Task::sampler_choice`].
    pub input_space: Choice,
    /// Named key poses (the figure's `[poses]`, then the task's, which replace the figure's of
    /// the same name): one target per input joint, a joint a pose leaves out at its start angle.
    pub poses: Vec<(String, Vec<f64>)>,
    pub score: Expr,
    pub prune: Vec<Clause>,
    /// The clauses closed loop's planner uses (`[track.prune]` replacing clauses of `[prune]`
    /// by name; None without `[track.prune]`): tighter ones leave a margin for the world's
    /// differences.
    pub track_prune: Option<Vec<Clause>>,
    /// A boolean: a stage that ends where it holds completes the plan (`goal` in the file).
    pub goal: Option<Expr>,
    /// A number: an upper bound on the score `remaining` stages below a node, for branch and
    /// bound (`[search] bound` in the file).
    pub bound: Option<Expr>,
    /// When a window ends (`[search] commit`: "first", the paper's Figure 5, or "best").
    pub commit: Commit,
    /// The planner by its registry name (`[search] planner`; default "best_first").
    pub planner: String,
    /// The planner's own settings (`[search.settings]`, a JSON object; empty by default): they
    /// apply when the task's planner plans it.
    pub planner_settings: serde_json::Value,
    /// What simulates it: "native" or "mujoco" (`engine`; an imported figure's default is
    /// "mujoco").
    pub engine: String,
    /// the `let` definitions, in order (name, source)
    pub lets: Vec<(String, String)>,
    /// state feedback on the servo targets inside a stage (`[feedback]`), if any
    pub feedback: Option<Feedback>,
    pub vars: Vars,
}

impl Task {
    /// The figure with the servo gains in force: the task's `[servo]` overrides applied.
    pub fn figure_in_force(&self) -> Figure {
        let mut fig = self.figure.clone();
        for j in &mut fig.joints {
            j.servo.kp = self.kp.unwrap_or(j.servo.kp);
            j.servo.kd = self.kd.unwrap_or(j.servo.kd);
        }
        fig
    }

    /// The task's simulator: its figure on its terrain, with its integration settings and servo
    /// gains.
    pub fn simulator(&self) -> Result<Simulator, crate::error::TumbleError> {
        let mut sim = Simulator::new(self.figure.clone(), self.terrain.clone(), self.params)?;
        sim.set_gains(self.kp, self.kd);
        Ok(sim)
    }

    /// The servo targets that hold the start state's joint angles.
    pub fn hold_targets(&self) -> Vec<f64> {
        self.figure.joint_angles(&self.q0).to_vec()
    }

    /// Whether a stage's targets ramp from those in force where it begins (`[search] ramp`):
    /// then a stage's phases depend on the targets its parent ended with.
    pub fn ramps(&self) -> bool {
        matches!(self.control, Control::Continuous { ramp, .. } if ramp > 0)
    }

    pub fn clause_names(&self) -> Vec<String> {
        self.prune.iter().map(|c| c.name.clone()).collect()
    }

    /// Number of stages that cover `seconds` of motion.
    pub fn stages_for(&self, seconds: f64) -> u32 {
        (seconds / self.stage - 1e-9).ceil().max(0.0) as u32
    }

    /// The primitives' names (discrete control), else empty.
    pub fn primitive_names(&self) -> Vec<String> {
        match &self.control {
            Control::Discrete { primitives } => primitives.iter().map(|p| p.name.clone()).collect(),
            Control::Continuous { .. } => Vec::new(),
        }
    }

    /// Names of the joints the inputs drive (continuous control), else every joint.
    pub fn input_joints(&self) -> Vec<String> {
        match &self.control {
            Control::Continuous { joints, .. } => joints.iter().map(|&j| self.figure.joints[j].name.clone()).collect(),
            Control::Discrete { .. } => self.figure.joints.iter().map(|j| j.name.clone()).collect(),
        }
    }
}
