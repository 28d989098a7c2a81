//! A toy engine for the engine seam's test: a figure that follows its servo targets
//! kinematically (each joint moves a tenth of the way to its target per step, the root stays
//! put), observed through the task's own variables. Nothing in `search/` or `task/` knows it.

use tumble_core::dynamics::{Fault, Kinematics, State};
use tumble_core::engine::{Engine, Moment};
use tumble_core::error::TumbleError;
use tumble_core::task::{Context, Needs, StageStart, Task};

pub struct Kinematic<'t> {
    pub task: &'t Task,
    pub dt: f64,
    kin: Kinematics,
    stage: StageStart,
    /// steps taken by this engine, for the test to see it ran
    pub steps: u64,
}

impl<'t> Kinematic<'t> {
    pub fn new(task: &'t Task) -> Self {
        Kinematic { task, dt: task.params.dt, kin: Kinematics::new(&task.figure), stage: StageStart::default(), steps: 0 }
    }
}

impl Engine for Kinematic<'_> {
    type State = State;

    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        Ok(State { step: 0, t: 0.0, q: q.to_vec(), qd: qd.to_vec(), anchors: vec![], targets: vec![], ext: vec![] })
    }

    fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        for (j, joint) in self.task.figure.joints.iter().enumerate() {
            let c = joint.coord;
            let dq = 0.1 * (targets[j] - s.q[c]);
            s.q[c] += dq;
            s.qd[c] = dq / self.dt;
        }
        s.step += 1;
        s.t = s.step as f64 * self.dt;
        self.steps += 1;
        Ok(())
    }

    fn begin_stage(&mut self, s: &State) {
        self.stage.set(&self.task.figure, &mut self.kin, s);
    }

    fn end_stage(&mut self, _s: &State) -> Result<(), Fault> {
        Ok(())
    }

    fn observe(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        let ctx = Context {
            terrain: &self.task.terrain,
            gravity: 9.81,
            dt: self.dt,
            depth: moment.depth,
            remaining: moment.remaining,
            stage: moment.in_stage.then_some(&self.stage),
            last: moment.last,
            servos: None,
        };
        self.task.vars.fill(needs, &self.task.figure, &ctx, &mut self.kin, s, targets, out);
    }
}
