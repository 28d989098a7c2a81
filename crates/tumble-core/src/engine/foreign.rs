//! A foreign engine: a task's stages simulated by another simulator (MuJoCo, through the
//! Python binding's `mujoco.rollout`), one call per stage, behind [`StageBackend`].
//!
//! The backend rolls a whole stage out at once (`Engine::prepare`); `step` then walks through
//! the states it returned, so that the prune clauses are still checked at every step, here, as
//! with the native engine. Each state carries the backend's whole physics state and the
//! observation of it (`State::ext`): a row `[qpos | qvel | sensors]` whose columns the task's
//! variables read through an [`Obs`] per variable, chosen by whoever built the backend (it
//! knows the sensors it added). The state's `q` and `qd` are the figure's coordinates, mapped
//! from qpos and qvel by the imported figure's `[mjcf]` table, so that motions, analysis and
//! pictures work unchanged; its contact anchors say which contact points' geoms touch.

use serde::Deserialize;

use super::{in_force, Engine, Moment};
use crate::contact::Anchor;
use crate::dynamics::{Fault, State};
use crate::error::TumbleError;
use crate::model::MjcfJoint;
use crate::task::{Needs, Task};

/// What simulates a foreign engine's stages.
pub trait StageBackend: Send {
    /// The simulator's whole state at (qpos, qvel), and the observation of it.
    fn start(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String>;

    /// Roll `steps` steps out from `state`, holding the rows of `ctrl` (steps x controls):
    /// each state after a step into `states` (steps x state size) and its observation into
    /// `obs` (steps x observation size), both cleared first.
    fn rollout(&mut self, state: &[f64], ctrl: &[f64], steps: usize, states: &mut Vec<f64>, obs: &mut Vec<f64>) -> Result<(), String>;
}

/// Where a task variable's value comes from on a foreign engine.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Obs {
    /// a column of the observation row
    Col(usize),
    /// a column, less its value where the stage began (0 outside a stage)
    Delta(usize),
    /// 1 when the column is positive (a geom's contact count), else 0
    Positive(usize),
    /// the column's excess over `[lo, hi]` (a joint past its limits), else 0
    Beyond { col: usize, lo: f64, hi: f64 },
    /// the servo target in force of the figure's joint n, as the model's qpos
    Target(usize),
    /// the target in force of joint n less the one where the stage began, in the model's sense
    Dtarget(usize),
    Depth,
    Time,
    StageT,
    StageLast,
    Remaining,
}

/// An engine whose stages a [`StageBackend`] simulates.
pub struct ForeignEngine<'t, B: StageBackend> {
    task: &'t Task,
    backend: B,
    /// per task variable id, its source (None: not available on this engine)
    sources: Vec<Option<Obs>>,
    /// sizes of the backend's state and observation rows
    nstate: usize,
    nobs: usize,
    /// per control of the backend, the figure's joint whose target it is
    controls: Vec<usize>,
    /// per figure coordinate, the model joint that gives it (qpos and qvel index: the model's
    /// joints are one-coordinate joints in order)
    coords: Vec<(usize, MjcfJoint)>,
    /// per joint of the figure, the model joint of its coordinate
    joints: Vec<MjcfJoint>,
    /// per contact point of the figure, the observation column of its geom's contact count
    contacts: Vec<Option<usize>>,
    /// the prepared stage: its states and observations, and the next row
    states: Vec<f64>,
    obs: Vec<f64>,
    next: usize,
    /// where the current stage began: its step, observation and targets
    stage_step: u64,
    stage_obs: Vec<f64>,
    stage_targets: Vec<f64>,
    ctrl: Vec<f64>,
    hold: Vec<f64>,
}

impl<'t, B: StageBackend> ForeignEngine<'t, B> {
    /// The engine of a task whose figure was imported from the backend's model: `sources` per
    /// task variable, `controls` per backend control (the figure's joint it serves),
    /// `contacts` per contact point of the figure (the observation column of its geom's
    /// contact count), and the backend's state and observation sizes.
    pub fn new(task: &'t Task, backend: B, sources: Vec<Option<Obs>>, controls: Vec<usize>, contacts: Vec<Option<usize>>, nstate: usize, nobs: usize) -> Result<Self, TumbleError> {
        let fig = &task.figure;
        let Some(mj) = &fig.mjcf else {
            return Err(TumbleError::input(format!("figure '{}' was not imported from a MuJoCo model: no [mjcf] table", fig.name)));
        };
        if sources.len() != task.vars.len() {
            return Err(TumbleError::input(format!("{} variable sources for {} variables", sources.len(), task.vars.len())));
        }
        if contacts.len() != fig.contact_points().len() {
            return Err(TumbleError::input(format!("{} contact columns for {} contact points", contacts.len(), fig.contact_points().len())));
        }
        let mut coords: Vec<Option<(usize, MjcfJoint)>> = vec![None; fig.nq()];
        for (i, j) in mj.joints.iter().enumerate() {
            coords[j.coord] = Some((i, j.clone()));
        }
        let Some(coords) = coords.into_iter().collect::<Option<Vec<_>>>() else {
            return Err(TumbleError::input("the [mjcf] table does not give every coordinate of the figure"));
        };
        let base = fig.base_dofs();
        let joints = fig.joints.iter().enumerate().map(|(n, _)| coords[base + n].1.clone()).collect();
        if let Some(&c) = controls.iter().find(|&&c| c >= fig.joints.len()) {
            return Err(TumbleError::input(format!("control of joint {c}: the figure has {} joints", fig.joints.len())));
        }
        let cols = |o: &Obs| match *o {
            Obs::Col(c) | Obs::Delta(c) | Obs::Positive(c) | Obs::Beyond { col: c, .. } => Some(c),
            _ => None,
        };
        if sources.iter().flatten().filter_map(cols).chain(contacts.iter().flatten().copied()).any(|c| c >= nobs) || 2 * fig.nq() > nobs {
            return Err(TumbleError::input("a variable's column is past the observation row"));
        }
        Ok(ForeignEngine {
            task,
            backend,
            sources,
            nstate,
            nobs,
            controls,
            coords,
            joints,
            contacts,
            states: Vec::new(),
            obs: Vec::new(),
            next: 0,
            stage_step: 0,
            stage_obs: Vec::new(),
            stage_targets: Vec::new(),
            ctrl: Vec::new(),
            hold: task.hold_targets(),
        })
    }

    /// Which task variables this engine computes (by id).
    pub fn available(&self) -> Vec<bool> {
        self.sources.iter().map(Option::is_some).collect()
    }

    /// `s` set from a backend state and its observation: the figure's coordinates from qpos
    /// and qvel (the observation's first columns), the contact points from their geoms.
    fn fill(&self, s: &mut State, state: &[f64], obs: &[f64]) {
        let nq = self.coords.len();
        s.q.resize(nq, 0.0);
        s.qd.resize(nq, 0.0);
        for (c, (i, j)) in self.coords.iter().enumerate() {
            s.q[c] = j.coordinate(obs[*i]);
            s.qd[c] = j.sign * obs[nq + *i];
        }
        s.anchors.clear();
        s.anchors.extend(self.contacts.iter().map(|c| Anchor { active: c.is_some_and(|c| obs[c] > 0.0), ..Anchor::default() }));
        s.ext.clear();
        s.ext.extend_from_slice(state);
        s.ext.extend_from_slice(obs);
    }
}

impl<B: StageBackend> Engine for ForeignEngine<'_, B> {
    type State = State;

    fn features(&self, s: &State, out: &mut Vec<f64>) {
        out.extend_from_slice(&s.q);
        out.extend_from_slice(&s.qd);
    }

    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        let n = self.coords.len();
        if q.len() != n || qd.len() != n {
            return Err(TumbleError::input(format!("q and qd must have {n} entries")));
        }
        // the model's joints in its order: qpos from the figure's coordinates
        let mut qpos = vec![0.0; n];
        let mut qvel = vec![0.0; n];
        for (c, (i, j)) in self.coords.iter().enumerate() {
            qpos[*i] = j.qpos(q[c]);
            qvel[*i] = j.sign * qd[c];
        }
        let (state, obs) = self.backend.start(&qpos, &qvel).map_err(TumbleError::input)?;
        if state.len() != self.nstate || obs.len() != self.nobs {
            return Err(TumbleError::input("the backend's start has the wrong size"));
        }
        let mut s = State { step: 0, t: 0.0, q: Vec::new(), qd: Vec::new(), anchors: Vec::new(), targets: self.hold.clone(), ext: Vec::new() };
        self.fill(&mut s, &state, &obs);
        Ok(s)
    }

    /// The whole stage runs in `prepare`, from the stage's targets alone.
    fn takes_feedback(&self) -> bool {
        false
    }

    fn prepare(&mut self, start: &State, phases: &[(Vec<f64>, usize)]) -> Result<(), Fault> {
        let steps: usize = phases.iter().map(|(_, n)| n).sum();
        self.ctrl.clear();
        for (targets, n) in phases {
            for _ in 0..*n {
                for &j in &self.controls {
                    self.ctrl.push(self.joints[j].qpos(targets[j]));
                }
            }
        }
        let state = &start.ext[..self.nstate.min(start.ext.len())];
        self.next = 0;
        let r = self.backend.rollout(state, &self.ctrl, steps, &mut self.states, &mut self.obs);
        match r {
            Ok(()) if self.states.len() == steps * self.nstate && self.obs.len() == steps * self.nobs => Ok(()),
            _ => Err(Fault::NonFinite),
        }
    }

    fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        let k = self.next;
        if (k + 1) * self.nstate > self.states.len() {
            return Err(Fault::NonFinite);
        }
        self.next += 1;
        let state = &self.states[k * self.nstate..(k + 1) * self.nstate];
        let obs = &self.obs[k * self.nobs..(k + 1) * self.nobs];
        if !state.iter().chain(obs).all(|x| x.is_finite()) {
            return Err(Fault::NonFinite);
        }
        self.fill(s, state, obs);
        s.step += 1;
        s.t = s.step as f64 * self.task.params.dt;
        s.targets.clear();
        s.targets.extend_from_slice(targets);
        Ok(())
    }

    fn begin_stage(&mut self, s: &State) {
        self.stage_step = s.step;
        let (_, obs) = s.ext.split_at(self.nstate);
        self.stage_obs.clear();
        self.stage_obs.extend_from_slice(obs);
        self.stage_targets.clear();
        self.stage_targets.extend_from_slice(in_force(s, &self.hold));
    }

    fn end_stage(&mut self, _s: &State) -> Result<(), Fault> {
        Ok(())
    }

    fn observe(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        let obs = &s.ext[self.nstate.min(s.ext.len())..];
        let dt = self.task.params.dt;
        for &id in needs.ids() {
            let Some(src) = self.sources[id] else {
                out[id] = f64::NAN;
                continue;
            };
            out[id] = match src {
                Obs::Col(c) => obs[c],
                Obs::Delta(c) => {
                    if moment.in_stage {
                        obs[c] - self.stage_obs[c]
                    } else {
                        0.0
                    }
                }
                Obs::Positive(c) => (obs[c] > 0.0) as u8 as f64,
                Obs::Beyond { col, lo, hi } => (lo - obs[col]).max(obs[col] - hi).max(0.0),
                Obs::Target(n) => self.joints[n].qpos(targets[n]),
                Obs::Dtarget(n) => {
                    if moment.in_stage {
                        self.joints[n].sign * (targets[n] - self.stage_targets[n])
                    } else {
                        0.0
                    }
                }
                Obs::Depth => moment.depth as f64,
                Obs::Time => s.t,
                Obs::StageT => {
                    if moment.in_stage {
                        s.step.saturating_sub(self.stage_step) as f64 * dt
                    } else {
                        0.0
                    }
                }
                Obs::StageLast => (moment.last && moment.in_stage) as u8 as f64,
                Obs::Remaining => moment.remaining,
            };
        }
    }

    fn targets_in_force<'a>(&'a self, s: &'a State) -> Option<&'a [f64]> {
        Some(in_force(s, &self.hold))
    }

    fn supports(&self, needs: &Needs) -> Result<(), String> {
        match needs.ids().iter().find(|&&id| self.sources[id].is_none()) {
            None => Ok(()),
            Some(&id) => Err(self.task.vars.names()[id].clone()),
        }
    }
}
