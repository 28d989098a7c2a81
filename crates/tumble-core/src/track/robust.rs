//! Robust replans: a stage enters the replan's tree only if it survives in the model and in
//! every scenario of the disturbances closed loop was told the size of (not their draws): the
//! masses all heavier and all lighter by the mass error, a push of the push's size either way at
//! the stage's start. Each scenario starts the stage from the same state as the model (the tree
//! holds the model's states), so it checks the stage, one at a time, against what the world
//! may do to it: scenario-based robust MPC, one stage deep.

use super::world::{Disturbances, World, WorldEngine};
use crate::dynamics::State;
use crate::engine::NativeEngine;
use crate::error::TumbleError;
use crate::search::{ControlSpace, Expansion, Input, Problem};
use crate::task::{ExprEvaluator, Task, TaskProblem};

/// The scenarios' tasks and how each is pushed: built once, borrowed by every replan.
pub struct Scenarios {
    tasks: Vec<(Task, Option<f64>)>,
    push_seconds: f64,
}

impl Scenarios {
    /// The scenarios of `d` for `task` (the planner's, whose clauses they judge with): none
    /// when nothing is disturbed.
    pub fn new(task: &Task, d: &Disturbances) -> Result<Self, TumbleError> {
        let mut tasks = Vec::new();
        if d.mass_error > 0.0 {
            // every link heavier, every one lighter, and the links alternately heavier and
            // lighter either way (a chain's worst cases are mixed)
            let n = task.figure.links.len();
            let (hi, lo) = (1.0 + d.mass_error, 1.0 - d.mass_error);
            let alternate = |first: f64, second: f64| (0..n).map(|i| if i % 2 == 0 { first } else { second }).collect::<Vec<f64>>();
            for factors in [vec![hi; n], vec![lo; n], alternate(hi, lo), alternate(lo, hi)] {
                let w = World { mass_factors: factors, ..World::default() };
                tasks.push((w.task(task)?, None));
            }
        }
        if d.push > 0.0 {
            for sign in [1.0, -1.0] {
                tasks.push((task.clone(), Some(sign * d.push)));
            }
        }
        Ok(Scenarios { tasks, push_seconds: d.push_seconds })
    }

    pub fn is_empty(&self) -> bool {
        self.tasks.is_empty()
    }

    /// The problems of the scenarios, from `state` at `depth` as the model's.
    fn problems(&self, state: &State, depth: u32) -> Result<Vec<TaskProblem<'_, ExprEvaluator, WorldEngine<'_>>>, TumbleError> {
        self.tasks
            .iter()
            .map(|(t, push)| {
                let engine = match push {
                    Some(p) => WorldEngine::pushing_each_stage(t, *p, self.push_seconds)?,
                    None => WorldEngine::new(t, &World::default())?,
                };
                Ok(TaskProblem::with_engine(t, ExprEvaluator::new(t), engine).starting_at(state.clone(), depth))
            })
            .collect()
    }
}

/// The model's problem, whose stages must also survive every scenario.
pub struct RobustProblem<'t, 's> {
    model: TaskProblem<'t, ExprEvaluator, NativeEngine<'t>>,
    scenarios: Vec<TaskProblem<'s, ExprEvaluator, WorldEngine<'s>>>,
}

impl<'t, 's> RobustProblem<'t, 's> {
    /// `model` (searched from `state` at `depth`) checked in `scenarios`.
    pub fn new(model: TaskProblem<'t, ExprEvaluator, NativeEngine<'t>>, scenarios: &'s Scenarios, state: &State, depth: u32) -> Result<Self, TumbleError> {
        Ok(RobustProblem { model, scenarios: scenarios.problems(state, depth)? })
    }
}

impl Problem for RobustProblem<'_, '_> {
    type State = State;

    fn control_space(&self) -> &ControlSpace {
        self.model.control_space()
    }

    fn clause_names(&self) -> Vec<String> {
        self.model.clause_names()
    }

    fn start(&mut self) -> Expansion<State> {
        self.model.start()
    }

    fn expand(&mut self, parent: &State, input: &Input, depth: u32) -> Expansion<State> {
        let e = self.model.expand(parent, input, depth);
        let Expansion::Survived { state, score, mut steps } = e else { return e };
        for sc in &mut self.scenarios {
            match sc.expand(parent, input, depth) {
                Expansion::Survived { steps: n, .. } => steps += n,
                Expansion::Pruned { clause, steps: n } => return Expansion::Pruned { clause, steps: steps + n },
                Expansion::Failed { steps: n } => return Expansion::Failed { steps: steps + n },
            }
        }
        Expansion::Survived { state, score, steps }
    }

    fn has_goal(&self) -> bool {
        self.model.has_goal()
    }

    fn is_goal(&mut self, state: &State, depth: u32) -> bool {
        self.model.is_goal(state, depth)
    }

    fn bound(&mut self, state: &State, depth: u32, remaining: u32) -> Option<f64> {
        self.model.bound(state, depth, remaining)
    }

    fn warm_start(&mut self) -> Vec<Input> {
        self.model.warm_start()
    }

    fn features(&mut self, state: &State, out: &mut Vec<f64>) {
        self.model.features(state, out);
    }
}
