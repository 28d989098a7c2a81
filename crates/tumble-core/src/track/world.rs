//! The world of closed loop: the task's figure and terrain as they really are, which the
//! planner does not know. What differs is drawn once from the run's seed ([`World::draw`]) and
//! kept ([`World`]), so that a tracked motion's replay simulates the same world again.

use serde::{Deserialize, Serialize};

use crate::contact::Terrain;
use crate::dynamics::{Fault, State};
use crate::engine::{Engine, Moment, NativeEngine};
use crate::error::TumbleError;
use crate::search::splitmix64;
use crate::task::{Needs, Task};

/// What to disturb, and how much: the `tumble track` flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbances {
    /// each push's impulse, N s, horizontal at the centre of mass, of a random sign (0: none)
    pub push: f64,
    /// the mean interval between pushes, s (exponential intervals)
    pub every: f64,
    /// how long each push lasts, s
    pub push_seconds: f64,
    /// every link's mass (and inertia) scaled by a factor drawn uniformly in 1 +- this
    pub mass_error: f64,
    /// the ground's height perturbed by a smooth curve of at most this, m
    pub terrain_noise: f64,
    /// the servo targets arrive this late, s
    pub delay: f64,
}

impl Default for Disturbances {
    fn default() -> Self {
        Disturbances { push: 0.0, every: 2.0, push_seconds: 0.05, mass_error: 0.0, terrain_noise: 0.0, delay: 0.0 }
    }
}

impl Disturbances {
    /// Checks every value: finite, not negative, intervals and durations positive.
    pub fn validate(&self) -> Result<(), TumbleError> {
        let checks = [
            ("push", self.push, false),
            ("every", self.every, true),
            ("push_seconds", self.push_seconds, true),
            ("mass_error", self.mass_error, false),
            ("terrain_noise", self.terrain_noise, false),
            ("delay", self.delay, false),
        ];
        for (name, v, positive) in checks {
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                let need = if positive { "a positive number" } else { "a number at least 0" };
                return Err(TumbleError::input(format!("{name} must be {need}, got {v}")));
            }
        }
        if self.mass_error >= 1.0 {
            return Err(TumbleError::input(format!("mass_error must be below 1 (a mass cannot vanish), got {}", self.mass_error)));
        }
        if self.terrain_noise > 1.0 {
            return Err(TumbleError::input(format!("terrain_noise must be at most 1 m, got {}", self.terrain_noise)));
        }
        Ok(())
    }
}

/// One push: `impulse` N s along +x (negative: along -x) spread evenly over `seconds` from `t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    pub t: f64,
    pub impulse: f64,
    pub seconds: f64,
}

/// The world as drawn: everything a replay needs to simulate it again.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    pub pushes: Vec<Push>,
    /// one per link, in the figure's order (empty: every mass as the figure has it)
    pub mass_factors: Vec<f64>,
    /// the terrain's perturbation: its largest height, m, and the seed of its curve
    pub terrain_noise: f64,
    pub terrain_seed: u64,
    /// s
    pub delay: f64,
}

/// Distance between the knots of the terrain's perturbation, m, and between the vertices it
/// adds to the terrain.
const NOISE_KNOT: f64 = 0.5;
const NOISE_VERTEX: f64 = 0.05;
/// The perturbed stretch around the start, m (the flat terrain is one vertex; beyond the
/// stretch the terrain goes on level from its ends).
const NOISE_BEHIND: f64 = 10.0;
const NOISE_AHEAD: f64 = 100.0;

/// A stream of uniform numbers in [0, 1) from a seed: splitmix64 of a counter.
struct Stream {
    state: u64,
}

impl Stream {
    fn new(seed: u64, salt: u64) -> Self {
        Stream { state: splitmix64(seed ^ splitmix64(salt)) }
    }
    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        (splitmix64(self.state) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl World {
    /// Draw a world for a run of `seconds` from `seed`: push times (exponential intervals of
    /// mean `every`) and signs, mass factors, the terrain curve's seed. Each kind of
    /// disturbance has its own stream, so that adding one does not re-deal the others.
    pub fn draw(task: &Task, d: &Disturbances, seed: u64, seconds: f64) -> Result<World, TumbleError> {
        d.validate()?;
        let mut pushes = Vec::new();
        if d.push > 0.0 {
            let mut rng = Stream::new(seed, 1);
            let mut t = 0.0;
            loop {
                t += -d.every * (1.0 - rng.uniform()).ln();
                if t >= seconds {
                    break;
                }
                let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                pushes.push(Push { t, impulse: sign * d.push, seconds: d.push_seconds });
            }
        }
        let mut rng = Stream::new(seed, 2);
        let mass_factors = if d.mass_error > 0.0 {
            task.figure.links.iter().map(|_| 1.0 + d.mass_error * (2.0 * rng.uniform() - 1.0)).collect()
        } else {
            Vec::new()
        };
        Ok(World { pushes, mass_factors, terrain_noise: d.terrain_noise, terrain_seed: splitmix64(seed ^ 3), delay: d.delay })
    }

    /// The task as the world is: masses and inertias scaled, the terrain perturbed.
    pub fn task(&self, task: &Task) -> Result<Task, TumbleError> {
        let mut w = task.clone();
        if !self.mass_factors.is_empty() {
            if self.mass_factors.len() != w.figure.links.len() {
                return Err(TumbleError::input(format!(
                    "the world has {} mass factors for a figure of {} links",
                    self.mass_factors.len(),
                    w.figure.links.len()
                )));
            }
            for (l, &f) in w.figure.links.iter_mut().zip(&self.mass_factors) {
                if !(f.is_finite() && f > 0.0) {
                    return Err(TumbleError::input(format!("mass factor of link '{}' must be positive, got {f}", l.name)));
                }
                l.mass *= f;
                l.inertia *= f;
            }
        }
        if self.terrain_noise > 0.0 {
            w.terrain = self.perturbed(&task.terrain, task.q0.first().copied().unwrap_or(0.0))?;
        }
        Ok(w)
    }

    /// The perturbation's height at x: knots every NOISE_KNOT m with heights uniform in
    /// [-noise, noise], joined by cosine interpolation (smooth, never beyond the knots).
    fn noise(&self, x: f64) -> f64 {
        let k = (x / NOISE_KNOT).floor();
        let knot = |i: f64| {
            let mut s = Stream::new(self.terrain_seed, i as i64 as u64);
            self.terrain_noise * (2.0 * s.uniform() - 1.0)
        };
        let (a, b) = (knot(k), knot(k + 1.0));
        let w = 0.5 - 0.5 * (std::f64::consts::PI * (x / NOISE_KNOT - k)).cos();
        a + w * (b - a)
    }

    /// `terrain` with the perturbation added to its heights: its vertices, and vertices every
    /// NOISE_VERTEX m between them over the stretch around `x0` (a wall stays a wall).
    fn perturbed(&self, terrain: &Terrain, x0: f64) -> Result<Terrain, TumbleError> {
        let (lo, hi) = (x0 - NOISE_BEHIND, x0 + NOISE_AHEAD);
        let mut t = heights_added(terrain, lo, hi, |x| self.noise(x), "perturbed")?;
        t.description = format!("{}, its heights perturbed by up to {} m", terrain.name, self.terrain_noise);
        Ok(t)
    }
}

/// `terrain` with `add(x)` added to its heights: to its vertices, and to vertices every
/// NOISE_VERTEX m between them over [lo, hi] (or the terrain's vertices' span, if wider); a
/// wall stays a wall, and the course still starts and ends where `terrain`'s does (its goal
/// reads them), though the ground reaches further.
fn heights_added(terrain: &Terrain, lo: f64, hi: f64, add: impl Fn(f64) -> f64, what: &str) -> Result<Terrain, TumbleError> {
    let pts = &terrain.points;
    let lo = lo.min(pts[0][0]);
    let hi = hi.max(pts[pts.len() - 1][0]);
    let n = ((hi - lo) / NOISE_VERTEX).ceil() as usize;
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(n + pts.len() + 1);
    let mut k = 0;
    // the terrain's vertices in order, with grid points between them
    for i in 0..=n {
        let x = lo + i as f64 * NOISE_VERTEX;
        while k < pts.len() && pts[k][0] <= x + 1e-9 {
            out.push(pts[k]);
            k += 1;
        }
        if out.last().is_none_or(|p| x > p[0] + 1e-9) {
            out.push([x, terrain.height(x)]);
        }
    }
    out.extend_from_slice(&pts[k..]);
    for p in &mut out {
        p[1] += add(p[0]);
    }
    Ok(Terrain::from_points(&format!("{} ({what})", terrain.name), out, terrain.ground)?.with_span(terrain.start(), terrain.end()))
}

/// The world's engine: the native engine on the world's task, with the pushes applied as a
/// field every link's mass feels while they last, and the servo targets held back by the
/// delay. The energy guard does not judge a stage a push acted on (the push's work is not the
/// servos').
pub struct WorldEngine<'t> {
    inner: NativeEngine<'t>,
    /// (first step, steps after the last, acceleration m/s^2) of each push
    pushes: Vec<(u64, u64, f64)>,
    /// the targets commanded and not yet arrived, oldest first (the delay's steps of them)
    late: std::collections::VecDeque<Vec<f64>>,
    delay_steps: usize,
    pushed: bool,
    /// a push of this acceleration over this many steps from the start of every stage (a
    /// robust replan's scenario), m/s^2
    stage_push: Option<(f64, u64)>,
}

impl<'t> WorldEngine<'t> {
    /// The engine of `world_task` (from [`World::task`]) under `world`'s pushes and delay.
    pub fn new(world_task: &'t Task, world: &World) -> Result<Self, TumbleError> {
        let dt = world_task.params.dt;
        let pushes = world
            .pushes
            .iter()
            .map(|p| {
                let first = (p.t / dt).round() as u64;
                let (n, a) = push_steps(world_task, p.impulse, p.seconds);
                (first, first + n, a)
            })
            .collect();
        let delay_steps = (world.delay / dt).round() as usize;
        let hold = world_task.hold_targets();
        Ok(WorldEngine {
            inner: NativeEngine::new(world_task)?,
            pushes,
            late: std::iter::repeat_n(hold, delay_steps).collect(),
            delay_steps,
            pushed: false,
            stage_push: None,
        })
    }

    /// The engine of `world_task` with a push of `impulse` N s over `seconds` at the start of
    /// every stage, and no other disturbance: a scenario a robust replan checks its stages in.
    pub fn pushing_each_stage(world_task: &'t Task, impulse: f64, seconds: f64) -> Result<Self, TumbleError> {
        let mut e = WorldEngine::new(world_task, &World::default())?;
        let (n, a) = push_steps(world_task, impulse, seconds);
        e.stage_push = Some((a, n));
        Ok(e)
    }
}

impl WorldEngine<'_> {
    /// The field of the pushes acting on the step from `s`.
    fn push_at(&mut self, s: &State) {
        let a: f64 = self.pushes.iter().filter(|&&(from, to, _)| s.step >= from && s.step < to).map(|p| p.2).sum();
        self.pushed |= a != 0.0;
        self.inner.simulator().set_field_x(a);
    }

    /// With a `--delay`, the targets that arrive at this step in place of `targets` (sent now);
    /// None without one.
    fn arrived(&mut self, targets: &[f64]) -> Option<Vec<f64>> {
        if self.delay_steps == 0 {
            return None;
        }
        self.late.push_back(targets.to_vec());
        Some(self.late.pop_front().unwrap_or_else(|| targets.to_vec()))
    }
}

/// A push of `impulse` N s over `seconds` on `task`'s figure: the whole steps it lasts (at least
/// one) and the field's acceleration over them, m/s^2, so that the impulse is exact.
fn push_steps(task: &Task, impulse: f64, seconds: f64) -> (u64, f64) {
    let dt = task.params.dt;
    let mass: f64 = task.figure.links.iter().map(|l| l.mass).sum();
    let n = ((seconds / dt).round() as u64).max(1);
    (n, impulse / (n as f64 * dt) / mass)
}

impl Engine for WorldEngine<'_> {
    type State = State;

    fn features(&self, s: &State, out: &mut Vec<f64>) {
        out.extend_from_slice(&s.q);
        out.extend_from_slice(&s.qd);
    }

    fn start(&mut self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        self.inner.start(q, qd)
    }

    fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        self.push_at(s);
        match self.arrived(targets) {
            None => self.inner.step(s, targets),
            Some(late) => self.inner.step(s, &late),
        }
    }

    /// The step under the world's pushes, with the targets `applied` arriving `--delay` late
    /// (the stage's own, `nominal`, kept in the state at once).
    fn step_holding(&mut self, s: &mut State, applied: &[f64], nominal: &[f64]) -> Result<(), Fault> {
        self.push_at(s);
        match self.arrived(applied) {
            None => self.inner.step_holding(s, applied, nominal),
            Some(late) => self.inner.step_holding(s, &late, nominal),
        }
    }

    fn begin_stage(&mut self, s: &State) {
        self.pushed = false;
        if let Some((a, n)) = self.stage_push {
            self.pushes = vec![(s.step, s.step + n, a)];
        }
        self.inner.begin_stage(s);
    }

    fn supports(&self, needs: &Needs) -> Result<(), String> {
        self.inner.supports(needs)
    }

    fn in_contact(&mut self, s: &State) -> Vec<bool> {
        self.inner.in_contact(s)
    }

    fn end_stage(&mut self, s: &State) -> Result<(), Fault> {
        if self.pushed {
            return Ok(());
        }
        self.inner.end_stage(s)
    }

    fn observe(&mut self, s: &State, needs: &Needs, moment: Moment, targets: &[f64], out: &mut [f64]) {
        self.inner.observe(s, needs, moment, targets, out)
    }

    fn track(&mut self, needs: &Needs, torques: bool) {
        self.inner.track(needs, torques)
    }

    fn targets_in_force<'a>(&'a self, s: &'a State) -> Option<&'a [f64]> {
        self.inner.targets_in_force(s)
    }

    fn servo_torques(&self) -> Option<&[f64]> {
        self.inner.servo_torques()
    }
}
