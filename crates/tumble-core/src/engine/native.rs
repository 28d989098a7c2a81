//! The native engine: tumble's own planar dynamics and penalty contact (`dynamics/`,
//! `contact/`), observed through the task's variables (`task/vars.rs`).

use super::{Engine, Moment};
use crate::dynamics::{EnergyGuard, Fault, Kinematics, Params, Simulator, State};
use crate::error::TumbleError;
use crate::task::{Context, Needs, StageStart, Task};

/// A task's figure on its terrain, simulated by tumble's own engine.
pub struct NativeEngine<'t> {
    task: &'t Task,
    sim: Simulator,
    /// kinematics for the observations, apart from the stepping's own
    kin: Kinematics,
    /// the current stage's start
    stage: StageStart,
    guard: EnergyGuard,
    /// servo torques and joint angles before a step, for the guard's work (scratch)
    torque: Vec<f64>,
    angle: Vec<f64>,
}

impl<'t> NativeEngine<'t> {
    /// The engine of a task: its figure, terrain, integration settings and gains.
    pub fn new(task: &'t Task) -> Result<Self, TumbleError> {
        let mut sim = Simulator::new(task.figure.clone(), task.terrain.clone(), Params { ..task.params })?;
        sim.set_gains(task.kp, task.kd);
        let nj = task.figure.joints.len();
        Ok(NativeEngine {
            task,
            kin: Kinematics::new(&task.figure),
            stage: StageStart::default(),
            guard: EnergyGuard::default(),
            torque: vec![0.0; nj],
            angle: vec![0.0; nj],
            sim,
        })
    }

    pub fn simulator(&mut self) -> &mut Simulator {
        &mut self.sim
    }
}

impl Engine for NativeEngine<'_> {
    type State = State;

    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        self.sim.state(q, qd)
    }

    #[inline]
    fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        self.sim.servo_torques(s, targets, &mut self.torque, &mut self.angle);
        self.sim.step(s, targets)?;
        self.guard.add_work(self.sim.servo_work(s, &self.torque, &self.angle));
        Ok(())
    }

    fn begin_stage(&mut self, s: &State) {
        self.stage.set(&self.task.figure, &mut self.kin, s);
        let (energy, kinetic) = self.sim.energy_and_kinetic(s);
        self.guard = EnergyGuard::new(energy, kinetic);
    }

    fn end_stage(&mut self, s: &State) -> Result<(), Fault> {
        self.guard.check(self.sim.energy(s))
    }

    #[inline]
    fn observe(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        let ctx = Context {
            terrain: self.sim.terrain(),
            gravity: self.sim.params().gravity,
            dt: self.sim.params().dt,
            depth: moment.depth,
            remaining: moment.remaining,
            stage: moment.in_stage.then_some(&self.stage),
            last: moment.last,
        };
        self.task.vars.fill(needs, &self.task.figure, &ctx, &mut self.kin, s, targets, out);
    }
}
