//! Many copies of a task stepped one stage at a time from outside (reinforcement learning's
//! environments, `tumble.gym`): the search's own stage ([`TaskProblem::expand`]), so an
//! environment's stage and a planned one are the same simulation.

use crate::dynamics::{Kinematics, State};
use crate::engine::NativeEngine;
use crate::error::TumbleError;
use crate::search::{Expansion, Input, Problem};
use crate::task::{ExprEvaluator, Task, TaskProblem};

/// How one environment's stage ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// the change of the task's score over the stage (0 when it was pruned or failed)
    pub reward: f64,
    /// a prune clause held (its index), or the simulation failed (None with `terminated`)
    pub terminated: bool,
    pub clause: Option<usize>,
    /// the duration is reached
    pub truncated: bool,
}

/// `n` copies of a task, each at its own state and depth.
pub struct Envs<'t> {
    task: &'t Task,
    problem: TaskProblem<'t, ExprEvaluator, NativeEngine<'t>>,
    kin: Kinematics,
    states: Vec<State>,
    depth: Vec<u32>,
    score: Vec<f64>,
    start: (State, f64),
    stages: u32,
}

impl<'t> Envs<'t> {
    /// `n` copies of `task` at its start, each episode `seconds` long.
    pub fn new(task: &'t Task, n: usize, seconds: f64) -> Result<Self, TumbleError> {
        if task.engine != "native" {
            return Err(TumbleError::input(format!("task '{}': environments run on the native engine, not {}", task.name, task.engine)));
        }
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(TumbleError::input(format!("an episode's seconds must be positive, got {seconds}")));
        }
        let mut problem = TaskProblem::new(task, ExprEvaluator::new(task))?;
        let start = match problem.start() {
            Expansion::Survived { state, score, .. } => (state, score),
            _ => return Err(TumbleError::input(format!("task '{}': its start is pruned or fails", task.name))),
        };
        Ok(Envs {
            task,
            problem,
            kin: Kinematics::new(&task.figure),
            states: vec![start.0.clone(); n],
            depth: vec![0; n],
            score: vec![start.1; n],
            start,
            stages: task.stages_for(seconds),
        })
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Values per observation: q, qd, then (x, y) of every named point.
    pub fn obs_len(&self) -> usize {
        2 * self.task.figure.nq() + 2 * self.task.figure.points.len()
    }

    /// The observation's names, in order.
    pub fn obs_names(&self) -> Vec<String> {
        let f = &self.task.figure;
        let coords = f.coord_names();
        let mut out: Vec<String> = coords.iter().cloned().collect();
        out.extend(coords.iter().map(|c| format!("{c}.v")));
        for p in &f.points {
            out.push(format!("{}.x", p.name));
            out.push(format!("{}.y", p.name));
        }
        out
    }

    /// Environment `i`'s observation into `out` (`obs_len` values).
    pub fn observe(&mut self, i: usize, out: &mut [f64]) {
        let s = &self.states[i];
        let f = &self.task.figure;
        let n = s.q.len();
        out[..n].copy_from_slice(&s.q);
        out[n..2 * n].copy_from_slice(&s.qd);
        self.kin.update_positions(f, &s.q);
        for (k, p) in f.points.iter().enumerate() {
            let x = self.kin.point(p.link, p.at_local);
            out[2 * n + 2 * k] = x[0];
            out[2 * n + 2 * k + 1] = x[1];
        }
    }

    /// Environment `i` back at the task's start.
    pub fn reset(&mut self, i: usize) {
        self.states[i] = self.start.0.clone();
        self.depth[i] = 0;
        self.score[i] = self.start.1;
    }

    pub fn state(&self, i: usize) -> &State {
        &self.states[i]
    }

    pub fn depth(&self, i: usize) -> u32 {
        self.depth[i]
    }

    /// One stage of environment `i` holding `input`. After a terminated or truncated stage the
    /// environment stays where it ended until it is reset.
    pub fn step(&mut self, i: usize, input: &Input) -> StepOutcome {
        let depth = self.depth[i] + 1;
        match self.problem.expand(&self.states[i], input, depth).checked() {
            Expansion::Survived { state, score, .. } => {
                let reward = score - self.score[i];
                self.states[i] = state;
                self.score[i] = score;
                self.depth[i] = depth;
                StepOutcome { reward, terminated: false, clause: None, truncated: depth >= self.stages }
            }
            Expansion::Pruned { clause, .. } => StepOutcome { reward: 0.0, terminated: true, clause: Some(clause), truncated: false },
            Expansion::Failed { .. } => StepOutcome { reward: 0.0, terminated: true, clause: None, truncated: false },
        }
    }
}
