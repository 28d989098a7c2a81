//! The native engine: tumble's own planar dynamics and penalty contact (`dynamics/`,
//! `contact/`), observed through the task's variables (`task/vars.rs`).

use std::ops::ControlFlow;

use super::{deferred_steps, in_force, Engine, Moment, PhaseCheck, PhaseEnd};
use crate::dynamics::{Detail, EnergyGuard, Fault, Kinematics, ServoWork, Simulator, State};
use crate::contact::Below;
use crate::error::TumbleError;
use crate::task::{Context, Evaluator, Needs, StageServos, StageStart, Task, Vars};

/// A task's figure on its terrain, simulated by tumble's own engine.
pub struct NativeEngine<'t> {
    task: &'t Task,
    sim: Simulator,
    /// kinematics for the observations, apart from the stepping's own
    kin: Kinematics,
    /// per named point, the last x an observation looked the terrain's height up at, and the
    /// height (the step from the observed state reads them for its contact test)
    ground: Vec<Below>,
    /// the state a deferred step started from (its step, time and, if `keep_coordinates`, its
    /// coordinates and rates)
    before: State,
    /// the deferred observations read coordinates or rates
    keep_coordinates: bool,
    /// how much of the kinematics the deferred observations read
    detail: Detail,
    /// the current stage's start
    stage: StageStart,
    guard: EnergyGuard,
    /// servo torques and joint angles before a step and their work over it, for the guard
    /// (scratch)
    work: ServoWork,
    /// joint rates before a step (scratch, kept only with `servos`)
    rate: Vec<f64>,
    /// keep the applied servo torques and the stage's sums (`j.torque`, `stage.work`, ...)
    track_servos: bool,
    /// the stage's sums are read (not only the torques, for a replay)
    track_sums: bool,
    /// keep the targets in each state (`j.dtarget`, a ramping task's stages)
    track_targets: bool,
    servos: StageServos,
    /// the start's targets: its joint angles
    hold: Vec<f64>,
}

impl<'t> NativeEngine<'t> {
    /// The engine of a task: its figure, terrain, integration settings and gains.
    pub fn new(task: &'t Task) -> Result<Self, TumbleError> {
        let sim = task.simulator()?;
        let nj = task.figure.joints.len();
        Ok(NativeEngine {
            task,
            kin: Kinematics::new(&task.figure),
            ground: vec![Below::default(); task.figure.points.len()],
            before: State { step: 0, t: 0.0, q: Vec::new(), qd: Vec::new(), anchors: Vec::new(), targets: Vec::new(), ext: Vec::new() },
            keep_coordinates: true,
            detail: Detail::Motion,
            stage: StageStart::default(),
            guard: EnergyGuard::default(),
            work: ServoWork { torque: vec![0.0; nj], angle: vec![0.0; nj], work: 0.0 },
            rate: vec![0.0; nj],
            track_servos: false,
            track_sums: false,
            track_targets: task.ramps(),
            servos: StageServos { torque: vec![0.0; nj], rate: vec![0.0; nj], start_targets: task.hold_targets(), ..Default::default() },
            hold: task.hold_targets(),
            sim,
        })
    }

    pub fn simulator(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    /// One step holding `targets`; `deferred`: the step writes what it measured of `s` into
    /// `kin` and `ground` for `observe_before`, else it reads the last observation's.
    #[inline(always)]
    fn advance(&mut self, s: &mut State, targets: &[f64], deferred: bool) -> Result<(), Fault> {
        // the guard's servo torques, angles and work: a deferred step (always the kernel's)
        // writes them from its own force evaluation, the same values as `servo_torques` and
        // `servo_work`
        let published = deferred && self.sim.fixed_size();
        if !published {
            self.sim.servo_torques(s, targets, &mut self.work.torque, &mut self.work.angle);
        }
        if self.track_servos {
            for (r, j) in self.rate.iter_mut().zip(&self.task.figure.joints) {
                *r = s.qd[j.coord];
            }
        }
        if deferred {
            let (q, qd) = if self.keep_coordinates { (&mut self.before.q[..], &mut self.before.qd[..]) } else { (&mut [][..], &mut [][..]) };
            self.sim.step_observing(s, targets, &mut self.kin, &mut self.ground, q, qd, self.detail, &mut self.work)?;
        } else {
            // the observation of `s` (after the last step) measured its link frames and the
            // terrain's height below its points: the step reuses them
            self.sim.step_measured(s, targets, Some(&self.kin), Some(&self.ground))?;
        }
        if !published {
            self.work.work = self.sim.servo_work(s, &self.work.torque, &self.work.angle);
        }
        self.guard.add_work(self.work.work);
        if self.track_servos {
            self.observe_servos(s, targets);
        }
        if self.track_targets {
            s.targets.clear();
            s.targets.extend_from_slice(targets);
        }
        Ok(())
    }

    /// The torques the step just taken (to `s`) applied, its end rates, and the stage's sums.
    #[inline]
    fn observe_servos(&mut self, s: &State, targets: &[f64]) {
        let sv = &mut self.servos;
        self.sim.applied_servo_torques(targets, &self.work.angle, &self.rate, s, &mut sv.torque);
        for (r, j) in sv.rate.iter_mut().zip(&self.task.figure.joints) {
            *r = s.qd[j.coord];
        }
        if self.track_sums {
            sv.add_step(self.sim.servos().iter().map(|v| v.torque_limit), self.sim.params().dt);
        }
    }
}

impl Engine for NativeEngine<'_> {
    type State = State;

    fn features(&self, s: &State, out: &mut Vec<f64>) {
        out.extend_from_slice(&s.q);
        out.extend_from_slice(&s.qd);
    }

    fn fork(&self) -> Option<Self> {
        NativeEngine::new(self.task).ok()
    }

    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        self.sim.state(q, qd)
    }

    #[inline]
    fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        self.advance(s, targets, false)
    }

    fn step_holding(&mut self, s: &mut State, applied: &[f64], nominal: &[f64]) -> Result<(), Fault> {
        self.advance(s, applied, false)?;
        if self.track_targets {
            s.targets.clear();
            s.targets.extend_from_slice(nominal);
        }
        Ok(())
    }

    fn defers(&mut self, needs: &Needs) -> bool {
        // the step measures the links' frames, velocities and centres of mass and the terrain
        // below the contact points; the servos' torques over the step it has not applied yet
        self.keep_coordinates = needs.coordinates();
        self.detail = if needs.motion() {
            Detail::Motion
        } else if needs.velocities() {
            Detail::Velocities
        } else {
            Detail::Positions
        };
        // with nothing to observe, deferring still pays on a profile (the step's terrain lookups
        // start where the last step's ended) and not on level ground (nothing to look up)
        let worth = !needs.is_empty() || self.sim.terrain().level().is_none();
        self.sim.fixed_size() && !needs.servos() && worth
    }

    #[inline]
    fn step_deferred(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        self.before.step = s.step;
        self.before.t = s.t;
        if self.keep_coordinates && self.before.q.len() != s.q.len() {
            // sized once; the step copies the coordinates and rates it starts from
            self.before.q.resize(s.q.len(), 0.0);
            self.before.qd.resize(s.qd.len(), 0.0);
        }
        self.advance(s, targets, true)
    }

    /// With the clauses reading points' heights and velocities alone (and no servo sums or
    /// coordinates kept), the phase's steps run in one call of the kernel, which builds its
    /// context once and checks the clauses between the steps; else one step at a time. The
    /// same steps, checks and results either way.
    fn steps_deferred<V: Evaluator + ?Sized>(&mut self, s: &mut State, targets: &[f64], n: usize, check: PhaseCheck<'_>, eval: &mut V, vals: &mut [f64]) -> PhaseEnd {
        if self.track_servos || self.keep_coordinates || !eval.prune_needs().points_only() {
            return deferred_steps(self, s, targets, n, check, eval, vals);
        }
        let NativeEngine { sim, kin, ground, detail, guard, work, track_targets, .. } = self;
        if *track_targets && n > 0 {
            // what every step of the phase would write (a state whose step fails is discarded)
            s.targets.clear();
            s.targets.extend_from_slice(targets);
        }
        let mut end = PhaseEnd::Done;
        let ran = sim.steps_observing(s, targets, n, kin, ground, *detail, work, |k, res, kin, work| {
            if res.is_ok() {
                guard.add_work(work.work);
            }
            if check.checked || k > 0 {
                Vars::fill_points(eval.prune_needs(), kin, vals);
                if let Some(clause) = eval.prune(vals) {
                    end = PhaseEnd::Pruned { clause, taken: k };
                    return ControlFlow::Break(());
                }
            }
            if let Err(fault) = res {
                end = PhaseEnd::Failed { fault, taken: k + 1 };
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        if ran.is_none() {
            // not a kernel's figure: one step at a time
            return deferred_steps(self, s, targets, n, check, eval, vals);
        }
        end
    }

    #[inline(always)]
    fn observe_before(&mut self, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        if needs.points_only() {
            // the clauses read points' heights and velocities alone (flip's `head.y < 0.4`,
            // hop's `foot.vx < -0.1`): no context
            Vars::fill_points(needs, &self.kin, out);
            return;
        }
        let ctx = context(&self.sim, &self.stage, &self.servos, moment);
        // the step from `before` wrote its link frames into `kin` and the terrain's heights
        // below its contact points into `ground`
        self.task.vars.fill_measured(needs, &self.task.figure, &ctx, &self.kin, Some(&mut self.ground), &self.before, targets, out);
    }

    fn track(&mut self, needs: &Needs, torques: bool) {
        self.track_servos = needs.servos() || torques;
        self.track_sums = needs.servos();
        self.track_targets = needs.dtarget() || self.task.ramps();
    }

    fn targets_in_force<'a>(&'a self, s: &'a State) -> Option<&'a [f64]> {
        self.track_targets.then(|| in_force(s, &self.hold))
    }

    fn servo_torques(&self) -> Option<&[f64]> {
        self.track_servos.then_some(&self.servos.torque[..])
    }

    fn in_contact(&mut self, s: &State) -> Vec<bool> {
        self.sim.in_contact(s)
    }

    fn begin_stage(&mut self, s: &State) {
        if self.track_servos || self.track_targets {
            let parent = in_force(s, &self.hold);
            self.servos.begin(parent);
        }
        self.stage.set(&self.task.figure, &mut self.kin, s);
        let (energy, kinetic) = self.sim.energy_and_kinetic(s);
        self.guard = EnergyGuard::new(energy, kinetic);
    }

    fn end_stage(&mut self, s: &State) -> Result<(), Fault> {
        self.guard.check(self.sim.energy(s))
    }

    #[inline]
    fn observe(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        self.measure(s, needs);
        self.observe_measured(s, needs, moment, targets, out);
    }

    #[inline]
    fn measure(&mut self, s: &State, needs: &Needs) {
        Vars::measure(needs, &self.task.figure, &mut self.kin, s);
    }

    #[inline]
    fn observe_measured(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        // `kin` holds what `measure` measured of `s`
        let ctx = context(&self.sim, &self.stage, &self.servos, moment);
        self.task.vars.fill_measured(needs, &self.task.figure, &ctx, &self.kin, Some(&mut self.ground), s, targets, out);
    }
}

/// Where an observed state stands, for the variables that are not the state's own.
fn context<'a>(sim: &'a Simulator, stage: &'a StageStart, servos: &'a StageServos, moment: Moment) -> Context<'a> {
    Context {
        terrain: sim.terrain(),
        gravity: sim.params().gravity,
        dt: sim.params().dt,
        depth: moment.depth,
        remaining: moment.remaining,
        stage: moment.in_stage.then_some(stage),
        last: moment.last,
        servos: moment.in_stage.then_some(servos),
    }
}
