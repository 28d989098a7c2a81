//! Engines and the one stage runner: how a task's stage is simulated, checked and scored,
//! whatever simulates it.
//!
//! An [`Engine`] starts a state, steps it holding servo targets, and observes it: it fills the
//! task variables an expression needs (points, centre of mass, momentum, energies, contacts,
//! terrain values, ...) into a value slice indexed by the task's variable ids. The native engine
//! (`native.rs`: tumble's own dynamics and penalty contact) is the first; another engine (MuJoCo)
//! is another file implementing the same trait.
//!
//! [`run_stage`] is the only loop that runs a stage: the search's expansions, the replay of a
//! plan, and closed loop all call it, so a plan and its replay cannot diverge. A stage is its
//! phases (targets held for a number of steps); after every step the prune clauses are checked
//! (a fall mid-stage is a fall); at the end the engine's energy guard is checked and the state
//! scored.

mod foreign;
mod native;

pub use foreign::{ForeignEngine, Obs, StageBackend};
pub use native::NativeEngine;

use crate::dynamics::Fault;
use crate::task::expr::VarId;
use crate::task::{Evaluator, Feedback, Needs, Vars};

/// Where a state is, for the variables that depend on it (`depth`, `stage.t`, `stage.last`,
/// `remaining`, the stage's displacements).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moment {
    /// stages from the start
    pub depth: u32,
    /// inside a stage (its start is the engine's `begin_stage` state)
    pub in_stage: bool,
    /// the stage's last step
    pub last: bool,
    /// the bound's look-ahead in stages (0 outside the bound)
    pub remaining: f64,
}

impl Moment {
    /// A state outside any stage (the start, a goal or bound check).
    pub fn at(depth: u32) -> Moment {
        Moment { depth, in_stage: false, last: false, remaining: 0.0 }
    }
}

/// What simulates a task: start, step, observe. An engine may move to another thread (the
/// parallel search expands stages of one plan on several).
pub trait Engine: Send {
    /// The whole state a node holds and a stage starts from.
    type State: Clone + Send + Sync;

    /// The state at step 0 from coordinates and velocities.
    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<Self::State, crate::error::TumbleError>;

    /// One time step holding `targets` (one per joint). On a fault the state is part-way and
    /// must be discarded.
    fn step(&mut self, s: &mut Self::State, targets: &[f64]) -> Result<(), Fault>;

    /// Note the start of a stage at `s` (what stage-relative variables measure from, and where
    /// the energy guard starts).
    fn begin_stage(&mut self, s: &Self::State);

    /// Before a stage from `start` of `phases` (targets, steps) is stepped: an engine that
    /// simulates a whole stage in one call (MuJoCo's `rollout`) runs it here, and its `step`
    /// then walks through the result. A fault here fails the stage before its first step.
    /// Default: nothing.
    fn prepare(&mut self, _start: &Self::State, _phases: &[(Vec<f64>, usize)]) -> Result<(), Fault> {
        Ok(())
    }

    /// Whether the engine can compute every variable in `needs`, or the first it cannot, named
    /// (a plan or replay refuses to start then). Default: all.
    fn supports(&self, _needs: &Needs) -> Result<(), String> {
        Ok(())
    }

    /// Which contact points touch the ground at `s` (the figure's contact-point order), for a
    /// replay's record. Default: the state's contact anchors that are active.
    fn in_contact(&mut self, s: &crate::dynamics::State) -> Vec<bool> {
        s.anchors.iter().map(|a| a.active).collect()
    }

    /// One step holding `applied` in a stage whose own targets are `nominal` (a task's
    /// `[feedback]` moved them): the state keeps `nominal` as the targets in force, so that a
    /// ramping task's next stage starts from the stage's targets. Default: `step` holding
    /// `applied`.
    fn step_holding(&mut self, s: &mut Self::State, applied: &[f64], _nominal: &[f64]) -> Result<(), Fault> {
        self.step(s, applied)
    }

    /// Whether the engine can run a task's `[feedback]`: it must take each step's targets as
    /// the step comes (an engine that simulates the whole stage in `prepare`, from the stage's
    /// own targets, cannot). Default: yes.
    fn takes_feedback(&self) -> bool {
        true
    }

    /// The stage's energy check at its end state `s`: a fault when the stage gained more
    /// energy than its actuators supplied (a blow-up under the speed limit).
    fn end_stage(&mut self, s: &Self::State) -> Result<(), Fault>;

    /// Fill `out[id]` for every variable id in `needs`, for state `s` at `moment` holding
    /// `targets`.
    fn observe(&mut self, s: &Self::State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]);

    /// Measure `s` for `needs` (the native engine: its link frames, velocities and centres of
    /// mass, as far as they are read), for `observe_measured` to read, once, whatever it is
    /// asked for after. Engines that keep nothing do nothing.
    fn measure(&mut self, _s: &Self::State, _needs: &Needs) {}

    /// `observe` of the state the last `measure` was of, `s` still, for needs within the
    /// measured ones: an engine that keeps what it measured fills the variables from it.
    fn observe_measured(&mut self, s: &Self::State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        self.observe(s, needs, moment, targets, out)
    }

    /// Keep, from now on, what the variables in `needs` read beyond the state (the servos'
    /// torques and sums over a stage, the targets a state was reached with), and the applied
    /// servo torques when `torques`. Kept or not, the states are the same. Default: nothing.
    fn track(&mut self, _needs: &Needs, _torques: bool) {}

    /// The servo targets in force at `s` (one per joint: those its last step held, or the
    /// start's), if the engine keeps them; a task whose stages ramp (`[search] ramp`) needs
    /// them. Default: none.
    fn targets_in_force<'a>(&'a self, _s: &'a Self::State) -> Option<&'a [f64]> {
        None
    }

    /// A state as numbers for a planner that measures distances between states (SST): the
    /// coordinates and velocities for every engine here. Default: nothing.
    fn features(&self, _s: &Self::State, _out: &mut Vec<f64>) {}

    /// An independent engine for the same task, for expanding stages on another thread (the
    /// parallel search); `None` when it cannot be copied (then stages run one at a time).
    fn fork(&self) -> Option<Self>
    where
        Self: Sized,
    {
        None
    }

    /// The servo torques the last step applied (one per joint, N m), if the engine keeps them.
    fn servo_torques(&self) -> Option<&[f64]> {
        None
    }

    /// Whether the engine can observe a state for `needs` after the step from it, from what
    /// that step computed anyway (`step_deferred`, then `observe_before`), readying it to when
    /// so. Default: no.
    fn defers(&mut self, _needs: &Needs) -> bool {
        false
    }

    /// `step`, keeping what it measured of the state it started from for `observe_before`
    /// (only called when `defers`). Default: `step`.
    fn step_deferred(&mut self, s: &mut Self::State, targets: &[f64]) -> Result<(), Fault> {
        self.step(s, targets)
    }

    /// Fill `out` as `observe` would have for the state the last `step_deferred` started from,
    /// at `moment` holding `targets` (only called when `defers`). Default: nothing.
    fn observe_before(&mut self, _needs: &Needs, _moment: Moment, _targets: &[f64], _out: &mut [f64]) {}

    /// `n` deferred steps of one phase of a stage (`run_stage`'s loop): each `step_deferred`
    /// under `targets`, then, unless it was the stage's first, the check of the state it
    /// started from (`observe_before` for `eval`'s prune needs into `vals`, then `eval`'s prune
    /// clauses; see [`PhaseCheck`]). Ends at the first clause that holds or the first failed
    /// step. Default: exactly that; an engine may take the same steps and checks with less
    /// set-up around each.
    fn steps_deferred<V: Evaluator + ?Sized>(&mut self, s: &mut Self::State, targets: &[f64], n: usize, check: PhaseCheck<'_>, eval: &mut V, vals: &mut [f64]) -> PhaseEnd
    where
        Self: Sized,
    {
        deferred_steps(self, s, targets, n, check, eval, vals)
    }
}

/// How [`Engine::steps_deferred`] checks a phase's states.
#[derive(Clone, Copy, Debug)]
pub struct PhaseCheck<'a> {
    /// the phase's first step is not the stage's: the state it starts from is checked too
    pub checked: bool,
    /// the targets the phase's first state was reached with (the last phase's)
    pub held: &'a [f64],
    /// where the checked states stand (in the stage, never its last)
    pub moment: Moment,
}

/// How the deferred steps of a phase ended ([`Engine::steps_deferred`]).
#[derive(Clone, Debug, PartialEq)]
pub enum PhaseEnd {
    /// every step taken, no clause held
    Done,
    /// `clause` held at the state `taken` steps into the phase
    Pruned { clause: usize, taken: usize },
    /// the `taken`-th step of the phase failed (no clause held before it)
    Failed { fault: Fault, taken: usize },
}

/// [`Engine::steps_deferred`]'s default: the steps and checks one at a time.
#[inline]
pub fn deferred_steps<E: Engine, V: Evaluator + ?Sized>(engine: &mut E, s: &mut E::State, targets: &[f64], n: usize, check: PhaseCheck<'_>, eval: &mut V, vals: &mut [f64]) -> PhaseEnd {
    let PhaseCheck { mut checked, held, moment } = check;
    for k in 0..n {
        let res = engine.step_deferred(s, targets);
        if checked {
            engine.observe_before(eval.prune_needs(), moment, if k == 0 { held } else { targets }, vals);
            if let Some(clause) = eval.prune(vals) {
                return PhaseEnd::Pruned { clause, taken: k };
            }
        }
        if let Err(fault) = res {
            return PhaseEnd::Failed { fault, taken: k + 1 };
        }
        checked = true;
    }
    PhaseEnd::Done
}

/// The targets in force at `s`, when states keep them: those its last step held, or at the start
/// (no step yet) `hold`, the start's.
pub(crate) fn in_force<'a>(s: &'a crate::dynamics::State, hold: &'a [f64]) -> &'a [f64] {
    if s.targets.is_empty() {
        hold
    } else {
        &s.targets
    }
}

/// How a stage ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StageEnd<S> {
    /// Every step passed the prune clauses (or, when not stopping at a prune, the stage ran
    /// out): the end state and its score f(x) + g(depth).
    Survived { state: S, score: f64, steps: u64 },
    /// Prune clause `clause` held after step `steps`.
    Pruned { clause: usize, steps: u64 },
    /// Step `steps` was rejected (or the energy guard at the end).
    Failed { fault: Fault, steps: u64 },
}

/// What `run_stage` tells the caller about each step, for recording (replay, closed loop).
pub trait StageObserver<S> {
    /// Records nothing (so a stage may check a state after the step from it: see `run_stage`).
    fn quiet(&self) -> bool {
        false
    }
    /// Before step `k` (1-based within the stage) from `s` holding `targets`.
    fn before_step(&mut self, _s: &S, _targets: &[f64]) {}
    /// After a step that succeeded, or failed (`ok` false: `s` is not valid).
    fn after_step(&mut self, _s: &S, _ok: bool) {}
    /// After a step that succeeded, the servo torques it applied (when the engine keeps them).
    fn servo_torques(&mut self, _torque: &[f64]) {}
    /// The first prune clause that held, after step `steps` (only when not stopping at it).
    fn violation(&mut self, _clause: usize, _steps: u64) {}
}

/// An observer that records nothing: the search's expansions.
pub struct Quiet;

impl<S> StageObserver<S> for Quiet {
    fn quiet(&self) -> bool {
        true
    }
}

/// Scratch values of `run_stage`: one per task variable, and the targets a step holds when
/// feedback moves them.
#[derive(Default)]
pub struct Scratch {
    pub vals: Vec<f64>,
    pub applied: Vec<f64>,
    /// with feedback, what is observed after each step for the clauses and the next step's
    /// feedback together
    after: Option<After>,
}

/// What `Scratch::for_stages` observes after each step.
struct After {
    /// the prune clauses' variables and the feedback's, filled together
    both: Needs,
    /// the feedback's variables that read the targets (filled again with the next step's)
    refill: Needs,
}

impl Scratch {
    /// Scratch for a task with `vars` variables.
    pub fn new(vars: usize) -> Scratch {
        Scratch { vals: vec![0.0; vars], applied: Vec::new(), after: None }
    }

    /// Scratch for stages of a task with variables `vars`, `feedback` and prune clauses that
    /// read `prune`: each state is measured and observed once, after the step to it, for the
    /// clauses and the next step's feedback together, and only the feedback's variables that
    /// read the targets are filled again for the next step (`Scratch::new` observes each state
    /// once for each). The same values either way.
    pub fn for_stages(vars: &Vars, feedback: Option<&Feedback>, prune: &Needs) -> Scratch {
        let after = feedback.map(|fb| After {
            both: vars.needs(fb.needs.ids().iter().chain(prune.ids()).map(|&i| VarId(i))),
            refill: vars.needs_of_targets(&fb.needs),
        });
        Scratch { after, ..Scratch::new(vars.len()) }
    }
}

/// Run one stage from `start`: `phases` are (targets for every joint, steps), moved at every
/// step by `feedback` (a task's `[feedback]`, observed at the state the step starts from). With
/// `stop_at_prune` (the search) the stage ends at the first step where a prune clause holds;
/// without it (replay) the stage runs on and the observer hears of the first violation.
///
/// When the engine `defers` the prune clauses' needs and nothing is recorded (the search), the
/// state after step k is checked after step k + 1, from what that step measured of it anyway
/// (its link frames, velocities, centres of mass and terrain heights, as far as the clauses
/// read them): the same values, so the same clause holds at the same
/// state and the stage ends with the same result and step count; only a step past a pruned
/// state is simulated and thrown away.
#[allow(clippy::too_many_arguments)]
pub fn run_stage<E: Engine, V: Evaluator + ?Sized, O: StageObserver<E::State>>(
    engine: &mut E,
    eval: &mut V,
    feedback: Option<&Feedback>,
    start: &E::State,
    phases: &[(Vec<f64>, usize)],
    depth: u32,
    stop_at_prune: bool,
    scratch: &mut Scratch,
    observer: &mut O,
) -> StageEnd<E::State> {
    let total: u64 = phases.iter().map(|(_, n)| *n as u64).sum();
    if let Err(fault) = engine.prepare(start, phases) {
        return StageEnd::Failed { fault, steps: 0 };
    }
    engine.begin_stage(start);
    let mut s = start.clone();
    let mut steps = 0u64;
    let mut violated = false;
    // feedback reads each state before the step from it: no deferred checks
    let defer = feedback.is_none() && stop_at_prune && observer.quiet() && engine.defers(eval.prune_needs());
    // the targets the state after the last step was reached with (the deferred check's)
    let mut held: &[f64] = &[];
    // with feedback and `Scratch::for_stages`, each state is measured once, after the step to
    // it, for the clauses and the next step's feedback together (`measured`)
    let after = scratch.after.as_ref().filter(|_| feedback.is_some());
    let mut measured = false;
    for (targets, n) in phases {
        if defer {
            // each state but the stage's first is checked after the step from it, never the
            // stage's last (below)
            let moment = Moment { depth, in_stage: true, last: false, remaining: 0.0 };
            let check = PhaseCheck { checked: steps > 0, held, moment };
            match engine.steps_deferred(&mut s, targets, *n, check, eval, &mut scratch.vals) {
                PhaseEnd::Done => {}
                PhaseEnd::Pruned { clause, taken } => return StageEnd::Pruned { clause, steps: steps + taken as u64 },
                PhaseEnd::Failed { fault, taken } => return StageEnd::Failed { fault, steps: steps + taken as u64 },
            }
            steps += *n as u64;
            if *n > 0 {
                held = targets;
            }
            continue;
        }
        for _ in 0..*n {
            steps += 1;
            let res = match feedback {
                None => {
                    observer.before_step(&s, targets);
                    engine.step(&mut s, targets)
                }
                Some(fb) => {
                    let moment = Moment { depth, in_stage: true, last: false, remaining: 0.0 };
                    if let (true, Some(a)) = (measured, after) {
                        // the last observation filled the feedback's variables of this state;
                        // those that read the targets are filled again with this step's
                        if !a.refill.is_empty() {
                            engine.observe_measured(&s, &a.refill, moment, targets, &mut scratch.vals);
                        }
                    } else {
                        engine.observe(&s, &fb.needs, moment, targets, &mut scratch.vals);
                    }
                    fb.apply(targets, &scratch.vals, &mut scratch.applied);
                    observer.before_step(&s, &scratch.applied);
                    engine.step_holding(&mut s, &scratch.applied, targets)
                }
            };
            measured = false;
            observer.after_step(&s, res.is_ok());
            if let Err(fault) = res {
                return StageEnd::Failed { fault, steps };
            }
            if let Some(torque) = engine.servo_torques() {
                observer.servo_torques(torque);
            }
            if stop_at_prune || !violated {
                let moment = Moment { depth, in_stage: true, last: steps == total, remaining: 0.0 };
                match after {
                    Some(a) => {
                        engine.measure(&s, &a.both);
                        engine.observe_measured(&s, &a.both, moment, targets, &mut scratch.vals);
                        measured = true;
                    }
                    None => engine.observe(&s, eval.prune_needs(), moment, targets, &mut scratch.vals),
                }
                if let Some(clause) = eval.prune(&scratch.vals) {
                    if stop_at_prune {
                        return StageEnd::Pruned { clause, steps };
                    }
                    violated = true;
                    observer.violation(clause, steps);
                }
            }
        }
    }
    if defer && steps > 0 {
        let moment = Moment { depth, in_stage: true, last: true, remaining: 0.0 };
        engine.observe(&s, eval.prune_needs(), moment, held, &mut scratch.vals);
        if let Some(clause) = eval.prune(&scratch.vals) {
            return StageEnd::Pruned { clause, steps };
        }
    }
    if let Err(fault) = engine.end_stage(&s) {
        return StageEnd::Failed { fault, steps };
    }
    let last = phases.last().map(|(t, _)| t.as_slice()).unwrap_or(&[]);
    let moment = Moment { depth, in_stage: true, last: true, remaining: 0.0 };
    engine.observe(&s, eval.score_needs(), moment, last, &mut scratch.vals);
    let score = eval.score(&scratch.vals);
    StageEnd::Survived { state: s, score, steps }
}
