//! The variables a task's expressions can read, and filling their values from a state.
//!
//! For every named point p: `p.x p.y p.vx p.vy` (m, m/s); the whole figure's centre of mass:
//! `com.x com.y com.vx com.vy`; `L`, the angular momentum about the centre of mass
//! (counter-clockwise, kg m^2/s); `KE` and `PE`, kinetic and gravitational potential energy
//! (J); each generalized coordinate by name (`x`, `y`, `theta` and the joint names, m or rad)
//! and its rate with `.v` (`theta.v`, `waist.v`); each joint's commanded servo target with
//! `.target`; how far each joint is past its limits with `.beyond` (rad, 0 within them or for a
//! joint without limits); `depth` (stages from the start) and `t` (s).
//!
//! The terrain: `p.ground`, the height of the terrain below point p (m), `p.clearance =
//! p.y - p.ground`, negative exactly when p is in contact (the contact rule is y < height(x)),
//! and `p.slope`, the angle of the ground below p from +x (rad; 0 on the level extensions; at a
//! wall's x, the slope of the segment right of the wall; each segment's slope computed once when
//! the terrain is built); on a profile both read NaN when p's x is NaN; likewise `com.ground`,
//! `com.clearance` and `com.slope`; `terrain.start` and `terrain.end`, the x of the
//! terrain's first and last vertex (m).
//!
//! The stage: `stage.t`, the time since the stage began (s); `stage.last`, a boolean true at the
//! stage's last step; `p.dx p.dy` and `com.dx com.dy`, how far a point or the centre of mass has
//! moved since the stage began (m). In the goal and the bound, which read a node's state alone,
//! these are 0 and false.
//!
//! The servos (effort and smoothness), read only inside a stage; in the start's checks, the
//! goal and the bound, which read a node's state alone, all of them are 0, as `stage.t` is:
//! - `j.torque`, joint j's servo torque applied over the step that led to this state (N m):
//!   what the integrator used, after saturation at the joint's `torque_limit`, with the implicit
//!   damping at the step's end rate (`dynamics::servo::applied_servo_torque`); the joint-limit
//!   spring is not part of it;
//! - `j.power = j.torque * j.v` (W, j.v the rate at the step's end) and `stage.power`, their
//!   sum over the joints;
//! - `stage.work`, the servos' positive work since the stage began (J): every step adds
//!   `dt * sum_j max(0, tau_j phidot_j)` (rectangle rule on the step's torque and end rate; for
//!   semi-implicit Euler `dt phidot_j` is the step's change of angle, so this is the work along
//!   the angles the step moved); power a servo absorbs (braking) is not credited;
//! - `stage.effort`, `dt * sum_j (tau_j / torque_limit_j)^2` summed the same way (s), over the
//!   joints that have a torque limit (others add nothing): 1 per second of one servo saturated;
//! - `j.dtarget`, the target j holds at this step minus the target in force where the stage
//!   began (rad): the parent stage's last target, at the first stage the start's (its joint
//!   angle). Constant over a one-phase stage (continuous inputs); a primitive's later phases
//!   read their own targets against the same stage start.
//!
//! `remaining` is the number of stages a bound looks ahead (see `search`
//! and the task's `[search] bound`); it is 0 in every other expression.

use super::expr::{Schema, Ty, VarId};
use crate::contact::{Below, Terrain};
use crate::dynamics::{Kinematics, State};
use crate::model::Figure;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    PointX(usize),
    PointY(usize),
    PointVx(usize),
    PointVy(usize),
    PointGround(usize),
    PointClearance(usize),
    PointSlope(usize),
    PointDx(usize),
    PointDy(usize),
    ComX,
    ComY,
    ComVx,
    ComVy,
    ComGround,
    ComClearance,
    ComSlope,
    ComDx,
    ComDy,
    StageT,
    StageLast,
    TerrainStart,
    TerrainEnd,
    Remaining,
    L,
    Ke,
    Pe,
    Coord(usize),
    Rate(usize),
    Target(usize),
    Beyond(usize),
    Depth,
    Time,
    Torque(usize),
    Power(usize),
    Dtarget(usize),
    StagePower,
    StageWork,
    StageEffort,
    /// whether any contact point of an imported figure's geom (`Vars::geoms`) is in contact
    GeomContact(usize),
    /// a MuJoCo name of an imported figure: `offset + scale * source` (`Vars::aliases`)
    Alias(usize),
}

impl Source {
    /// Whether the source reads a point's velocity (the links' frames and velocities, no
    /// centre of mass).
    fn point_velocity(self) -> bool {
        matches!(self, Source::PointVx(_) | Source::PointVy(_))
    }

    /// Whether the source reads the links' positions only (no velocities, no centre of mass).
    fn positions_only(self) -> bool {
        matches!(
            self,
            Source::GeomContact(_)
                | Source::PointX(_)
                | Source::PointY(_)
                | Source::PointGround(_)
                | Source::PointClearance(_)
                | Source::PointSlope(_)
                | Source::PointDx(_)
                | Source::PointDy(_)
        )
    }

    fn needs_kinematics(self) -> bool {
        !matches!(
            self,
            Source::Coord(_)
                | Source::Rate(_)
                | Source::Target(_)
                | Source::Beyond(_)
                | Source::Depth
                | Source::Time
                | Source::TerrainStart
                | Source::TerrainEnd
                | Source::Remaining
                | Source::StageT
                | Source::StageLast
                | Source::Torque(_)
                | Source::Power(_)
                | Source::Dtarget(_)
                | Source::StagePower
                | Source::StageWork
                | Source::StageEffort
        )
    }

    /// Whether the source reads the servos' torques over the stage (`StageServos`).
    fn reads_servos(self) -> bool {
        matches!(self, Source::Torque(_) | Source::Power(_) | Source::StagePower | Source::StageWork | Source::StageEffort)
    }
}

/// Where a state stands in the search, for the variables that are not the state's own.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    pub terrain: &'a Terrain,
    /// gravity, m/s^2 (for PE)
    pub gravity: f64,
    /// time step, s
    pub dt: f64,
    /// stages from the start
    pub depth: u32,
    /// the bound's look-ahead in stages; 0 outside the bound
    pub remaining: f64,
    /// the stage so far, if the state is inside one
    pub stage: Option<&'a StageStart>,
    /// the state is the stage's last step
    pub last: bool,
    /// the servos over the stage so far, if the state is inside one and the engine keeps them
    pub servos: Option<&'a StageServos>,
}

/// The servos over a stage so far, kept by an engine for a task that reads them (see the
/// module header for the variables' definitions).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageServos {
    /// the targets in force where the stage began, one per joint, rad
    pub start_targets: Vec<f64>,
    /// the servo torques the last step applied, one per joint, N m
    pub torque: Vec<f64>,
    /// the joint rates at the last step's end, rad/s
    pub rate: Vec<f64>,
    /// positive work since the stage began, J
    pub work: f64,
    /// `sum dt (tau / torque_limit)^2` since the stage began, s
    pub effort: f64,
}

impl StageServos {
    /// Begin a stage whose parent's targets are `targets` (one per joint).
    pub fn begin(&mut self, targets: &[f64]) {
        let nj = targets.len();
        self.start_targets.clear();
        self.start_targets.extend_from_slice(targets);
        self.torque.clear();
        self.torque.resize(nj, 0.0);
        self.rate.clear();
        self.rate.resize(nj, 0.0);
        self.work = 0.0;
        self.effort = 0.0;
    }

    /// Add a step of `dt` seconds whose torques and end rates are in `torque` and `rate`;
    /// `limits` are the joints' torque limits.
    pub fn add_step(&mut self, limits: impl Iterator<Item = Option<f64>>, dt: f64) {
        let mut positive = 0.0;
        let mut effort = 0.0;
        for ((&tau, &rate), limit) in self.torque.iter().zip(&self.rate).zip(limits) {
            positive += (tau * rate).max(0.0);
            if let Some(lim) = limit {
                let u = tau / lim;
                effort += u * u;
            }
        }
        self.work += dt * positive;
        self.effort += dt * effort;
    }

    /// The servos' power at the last step, W.
    pub fn power(&self) -> f64 {
        self.torque.iter().zip(&self.rate).map(|(t, r)| t * r).sum()
    }
}

/// A stage's starting point: its time, and where the named points and the centre of mass were.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageStart {
    /// the step the stage begins at
    pub step: u64,
    /// one per named point, world frame, m
    pub points: Vec<[f64; 2]>,
    pub com: [f64; 2],
}

impl StageStart {
    /// The start of a stage that begins in `state`; `kin` is scratch.
    pub fn of(fig: &Figure, kin: &mut Kinematics, state: &State) -> StageStart {
        let mut st = StageStart::default();
        st.set(fig, kin, state);
        st
    }

    /// Make this the start of a stage that begins in `state`, reusing the storage.
    pub fn set(&mut self, fig: &Figure, kin: &mut Kinematics, state: &State) {
        kin.update(fig, &state.q, &state.qd);
        self.step = state.step;
        self.points.clear();
        self.points.extend(fig.points.iter().map(|p| kin.point(p.link, p.at_local)));
        self.com = kin.total_com(fig).0;
    }
}

/// The schema of a figure's variables and how to compute each.
#[derive(Debug, Clone)]
pub struct Vars {
    pub schema: Schema,
    sources: Vec<Source>,
    /// an imported figure's MuJoCo names: (source, scale, offset)
    aliases: Vec<(Source, f64, f64)>,
    /// an imported figure's geoms: their contact points
    geoms: Vec<Vec<usize>>,
    /// per named point: its link and its position on the link
    points: Vec<(usize, [f64; 2])>,
    /// the id of `remaining`, unless a figure's name took it
    remaining: Option<VarId>,
}

/// No variable (an unused slot of `Read::Point`).
const NONE: u32 = u32::MAX;

/// `out[id] = v`, unless `id` is `NONE`.
#[inline(always)]
fn put(out: &mut [f64], id: u32, v: f64) {
    if let Some(o) = out.get_mut(id as usize) {
        *o = v;
    }
}

/// How `fill` computes the variables a `Needs` reads: a named point's position-level variables
/// together (its position once, the terrain below it once), every other variable alone.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Read {
    /// point `p` on `link` at `local`: the ids of its x, y, ground, clearance and slope (NONE
    /// for those not read)
    Point { p: usize, link: usize, local: [f64; 2], x: u32, y: u32, ground: u32, clearance: u32, slope: u32 },
    /// the variable of this id, by its source
    Other(usize),
}

/// Which variables to compute, precomputed from the expressions that will read them.
#[derive(Debug, Clone, Default)]
pub struct Needs {
    ids: Vec<usize>,
    /// how to compute them: the points of which only the height is read (the commonest prune
    /// clause's variable, `head.y < 0.4`: link, position on it, the variable), the points'
    /// velocities read (`foot.vx`: link, position on it, axis 0 x or 1 y, the variable), and
    /// the rest
    heights: Vec<(usize, [f64; 2], usize)>,
    speeds: Vec<(usize, [f64; 2], usize, usize)>,
    reads: Vec<Read>,
    /// some variable reads the links' positions
    kinematics: bool,
    /// some variable reads points' velocities (and none the centre of mass, momentum or energy)
    velocities: bool,
    /// some variable reads the centre of mass, momentum or energy
    motion: bool,
    /// some variable reads the servos' torques over the stage (`StageServos`)
    servos: bool,
    /// some variable reads `j.dtarget` (the stage's start targets)
    dtarget: bool,
    /// some variable reads a coordinate, a rate or a joint's excess over its limits
    coordinates: bool,
}

impl Needs {
    pub fn all(vars: &Vars) -> Needs {
        vars.needs((0..vars.sources.len()).map(VarId))
    }

    /// The ids of the variables read, ascending.
    pub fn ids(&self) -> &[usize] {
        &self.ids
    }

    /// No variable is read.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Some variable reads the state's coordinates or rates (a coordinate, its rate, a joint's
    /// excess over its limits).
    pub fn coordinates(&self) -> bool {
        self.coordinates
    }

    /// Some variable reads the centre of mass, the momentum or an energy.
    pub fn motion(&self) -> bool {
        self.motion
    }

    /// Some variable reads a point's velocity (and none the centre of mass, momentum or energy).
    pub fn velocities(&self) -> bool {
        self.velocities
    }

    /// Some variable reads the servos' torques: an engine must keep `StageServos` every step.
    pub fn servos(&self) -> bool {
        self.servos
    }

    /// Some variable reads `j.dtarget`: states must carry the targets they were reached with.
    pub fn dtarget(&self) -> bool {
        self.dtarget
    }

    /// Whether `Vars::fill_measured` reads only points' heights and velocities (and so needs
    /// no [`Context`]).
    #[inline(always)]
    pub fn points_only(&self) -> bool {
        self.reads.is_empty()
    }

    /// What either of two needs reads (for `Engine::track`; each variable is then computed on
    /// its own, not a point's together as `Vars::needs` arranges them).
    pub fn union(&self, other: &Needs) -> Needs {
        let mut ids: Vec<usize> = self.ids.iter().chain(&other.ids).copied().collect();
        ids.sort_unstable();
        ids.dedup();
        Needs {
            heights: Vec::new(),
            speeds: Vec::new(),
            reads: ids.iter().map(|&i| Read::Other(i)).collect(),
            ids,
            kinematics: self.kinematics || other.kinematics,
            velocities: self.velocities || other.velocities,
            motion: self.motion || other.motion,
            servos: self.servos || other.servos,
            dtarget: self.dtarget || other.dtarget,
            coordinates: self.coordinates || other.coordinates,
        }
    }
}

impl Vars {
    pub fn new(fig: &Figure) -> Vars {
        let mut schema = Schema::new();
        let mut sources = Vec::new();
        // A name the schema refuses (a figure built by hand with a reserved or repeated name;
        // figure files refuse those) is left out rather than panicking.
        let mut add = |name: String, s: Source, ty: Ty| {
            if schema.try_add(&name, ty).is_ok() {
                sources.push(s);
            }
        };
        // An imported figure's MuJoCo names first: where a name is both MuJoCo's and the
        // figure's (a joint of the same name), it means MuJoCo's quantity, in MuJoCo's units
        // and axes (z up), so that one task reads the same on either engine.
        let mut aliases = Vec::new();
        let mut geoms = Vec::new();
        if let Some(m) = &fig.mjcf {
            let mut alias = |name: String, s: Source, scale: f64, offset: f64, ty: Ty| {
                add(name, Source::Alias(aliases.len()), ty);
                aliases.push((s, scale, offset));
            };
            for (name, p) in &m.points {
                let p = *p;
                for (suffix, s) in [
                    ("x", Source::PointX(p)),
                    ("z", Source::PointY(p)),
                    ("vx", Source::PointVx(p)),
                    ("vz", Source::PointVy(p)),
                    ("dx", Source::PointDx(p)),
                    ("dz", Source::PointDy(p)),
                    ("ground", Source::PointGround(p)),
                    ("clearance", Source::PointClearance(p)),
                ] {
                    alias(format!("{name}.{suffix}"), s, 1.0, 0.0, Ty::Num);
                }
            }
            for (suffix, s) in [("z", Source::ComY), ("vz", Source::ComVy), ("dz", Source::ComDy)] {
                alias(format!("com.{suffix}"), s, 1.0, 0.0, Ty::Num);
            }
            // MuJoCo's angular momentum about +y; the figure's L turns about -y
            alias("L.y".into(), Source::L, -1.0, 0.0, Ty::Num);
            let base = fig.base_dofs();
            for j in &m.joints {
                let (c, k) = (j.coord, j.sign);
                let at = j.qpos0 - k * j.offset;
                alias(j.name.clone(), Source::Coord(c), k, at, Ty::Num);
                alias(format!("{}.v", j.name), Source::Rate(c), k, 0.0, Ty::Num);
                if c >= base {
                    let n = c - base;
                    alias(format!("{}.target", j.name), Source::Target(n), k, at, Ty::Num);
                    alias(format!("{}.dtarget", j.name), Source::Dtarget(n), k, 0.0, Ty::Num);
                    alias(format!("{}.torque", j.name), Source::Torque(n), k, 0.0, Ty::Num);
                    alias(format!("{}.power", j.name), Source::Power(n), 1.0, 0.0, Ty::Num);
                    alias(format!("{}.beyond", j.name), Source::Beyond(n), 1.0, 0.0, Ty::Num);
                }
            }
            for (name, pts) in &m.geoms {
                add(format!("{name}.contact"), Source::GeomContact(geoms.len()), Ty::Bool);
                geoms.push(pts.clone());
            }
        }
        for (i, p) in fig.points.iter().enumerate() {
            add(format!("{}.x", p.name), Source::PointX(i), Ty::Num);
            add(format!("{}.y", p.name), Source::PointY(i), Ty::Num);
            add(format!("{}.vx", p.name), Source::PointVx(i), Ty::Num);
            add(format!("{}.vy", p.name), Source::PointVy(i), Ty::Num);
            add(format!("{}.ground", p.name), Source::PointGround(i), Ty::Num);
            add(format!("{}.clearance", p.name), Source::PointClearance(i), Ty::Num);
            add(format!("{}.slope", p.name), Source::PointSlope(i), Ty::Num);
            add(format!("{}.dx", p.name), Source::PointDx(i), Ty::Num);
            add(format!("{}.dy", p.name), Source::PointDy(i), Ty::Num);
        }
        add("com.x".into(), Source::ComX, Ty::Num);
        add("com.y".into(), Source::ComY, Ty::Num);
        add("com.vx".into(), Source::ComVx, Ty::Num);
        add("com.vy".into(), Source::ComVy, Ty::Num);
        add("com.ground".into(), Source::ComGround, Ty::Num);
        add("com.clearance".into(), Source::ComClearance, Ty::Num);
        add("com.slope".into(), Source::ComSlope, Ty::Num);
        add("com.dx".into(), Source::ComDx, Ty::Num);
        add("com.dy".into(), Source::ComDy, Ty::Num);
        add("terrain.start".into(), Source::TerrainStart, Ty::Num);
        add("terrain.end".into(), Source::TerrainEnd, Ty::Num);
        add("L".into(), Source::L, Ty::Num);
        add("KE".into(), Source::Ke, Ty::Num);
        add("PE".into(), Source::Pe, Ty::Num);
        for (i, name) in fig.coord_names().into_iter().enumerate() {
            add(name.clone(), Source::Coord(i), Ty::Num);
            add(format!("{name}.v"), Source::Rate(i), Ty::Num);
        }
        for (j, joint) in fig.joints.iter().enumerate() {
            add(format!("{}.target", joint.name), Source::Target(j), Ty::Num);
            add(format!("{}.beyond", joint.name), Source::Beyond(j), Ty::Num);
            add(format!("{}.dtarget", joint.name), Source::Dtarget(j), Ty::Num);
            add(format!("{}.torque", joint.name), Source::Torque(j), Ty::Num);
            add(format!("{}.power", joint.name), Source::Power(j), Ty::Num);
        }
        add("depth".into(), Source::Depth, Ty::Num);
        add("t".into(), Source::Time, Ty::Num);
        add("stage.t".into(), Source::StageT, Ty::Num);
        add("stage.last".into(), Source::StageLast, Ty::Bool);
        add("stage.power".into(), Source::StagePower, Ty::Num);
        add("stage.work".into(), Source::StageWork, Ty::Num);
        add("stage.effort".into(), Source::StageEffort, Ty::Num);
        // `remaining` is not reserved in figure files: a joint of that name keeps it.
        let remaining = schema.try_add("remaining", Ty::Num).ok();
        if remaining.is_some() {
            sources.push(Source::Remaining);
        }
        let points = fig.points.iter().map(|p| (p.link, p.at_local)).collect();
        Vars { schema, sources, aliases, geoms, points, remaining }
    }

    /// The id of `remaining`, the bound's look-ahead in stages (None if a figure name took it).
    pub fn remaining(&self) -> Option<VarId> {
        self.remaining
    }

    pub fn len(&self) -> usize {
        self.sources.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    pub fn names(&self) -> Vec<String> {
        self.schema.names().map(str::to_string).collect()
    }

    pub fn needs(&self, ids: impl IntoIterator<Item = VarId>) -> Needs {
        let mut v: Vec<usize> = ids.into_iter().map(|i| i.0).collect();
        v.sort_unstable();
        v.dedup();
        let src = |i: usize| self.source(i);
        let kinematics = v.iter().any(|&i| src(i).needs_kinematics());
        let motion = v.iter().any(|&i| {
            let s = src(i);
            s.needs_kinematics() && !s.positions_only() && !s.point_velocity()
        });
        let velocities = v.iter().any(|&i| src(i).point_velocity());
        let servos = v.iter().any(|&i| src(i).reads_servos());
        let dtarget = v.iter().any(|&i| matches!(src(i), Source::Dtarget(_)));
        let mut reads: Vec<Read> = Vec::new();
        let mut speeds = Vec::new();
        for &i in &v {
            let (p, slot) = match self.sources[i] {
                Source::PointVx(p) | Source::PointVy(p) => {
                    let axis = matches!(self.sources[i], Source::PointVy(_)) as usize;
                    let (link, local) = self.points[p];
                    speeds.push((link, local, axis, i));
                    continue;
                }
                Source::PointX(p) => (p, 0),
                Source::PointY(p) => (p, 1),
                Source::PointGround(p) => (p, 2),
                Source::PointClearance(p) => (p, 3),
                Source::PointSlope(p) => (p, 4),
                _ => {
                    reads.push(Read::Other(i));
                    continue;
                }
            };
            let at = reads.iter().position(|r| matches!(r, Read::Point { p: q, .. } if *q == p));
            let at = at.unwrap_or_else(|| {
                let (link, local) = self.points[p];
                reads.push(Read::Point { p, link, local, x: NONE, y: NONE, ground: NONE, clearance: NONE, slope: NONE });
                reads.len() - 1
            });
            if let Read::Point { x, y, ground, clearance, slope, .. } = &mut reads[at] {
                *[x, y, ground, clearance, slope][slot] = i as u32;
            }
        }
        let mut heights = Vec::new();
        reads.retain(|r| match *r {
            Read::Point { link, local, x: NONE, y, ground: NONE, clearance: NONE, slope: NONE, .. } => {
                heights.push((link, local, y as usize));
                false
            }
            _ => true,
        });
        let coordinates = v.iter().any(|&i| matches!(src(i), Source::Coord(_) | Source::Rate(_) | Source::Beyond(_)));
        Needs { ids: v, heights, speeds, reads, kinematics, velocities, motion, servos, dtarget, coordinates }
    }

    /// Of the variables in `needs`, those whose value depends on the targets an observation is
    /// given or on whether the stage's last step has come (`j.target`, `j.dtarget`,
    /// `stage.last`): the rest of an observation of a state is the same whatever these are.
    pub fn needs_of_targets(&self, needs: &Needs) -> Needs {
        self.needs(needs.ids.iter().copied().filter(|&i| matches!(self.source(i), Source::Target(_) | Source::Dtarget(_) | Source::StageLast)).map(VarId))
    }

    /// What variable `i` reads: an alias reads its source.
    fn source(&self, i: usize) -> Source {
        match self.sources[i] {
            Source::Alias(k) => self.aliases[k].0,
            s => s,
        }
    }

    /// Write the needed variables of `state` into `out` (indexed by VarId); `kin` is scratch.
    #[allow(clippy::too_many_arguments)]
    pub fn fill(&self, needs: &Needs, fig: &Figure, ctx: &Context<'_>, kin: &mut Kinematics, state: &State, targets: &[f64], out: &mut [f64]) {
        Vars::measure(needs, fig, kin, state);
        self.fill_measured(needs, fig, ctx, kin, None, state, targets, out);
    }

    /// Update `kin` to `state` as far as `needs` reads it (positions, velocities, or centres
    /// of mass too).
    #[inline]
    pub fn measure(needs: &Needs, fig: &Figure, kin: &mut Kinematics, state: &State) {
        if needs.motion {
            kin.update(fig, &state.q, &state.qd);
        } else if needs.velocities {
            kin.update_velocities(fig, &state.q, &state.qd);
        } else if needs.kinematics {
            kin.update_positions(fig, &state.q);
        }
    }

    /// `fill_measured` of the points' heights and velocities alone (all of it when
    /// [`Needs::points_only`]).
    #[inline(always)]
    pub fn fill_points(needs: &Needs, kin: &Kinematics, out: &mut [f64]) {
        // `Kinematics::point`'s y: the origin's plus the rotated offset's, bit for bit
        for &(link, local, y) in &needs.heights {
            let (c, o) = (kin.cs[link], kin.origin[link]);
            out[y] = o[1] + (c[1] * local[0] + c[0] * local[1]);
        }
        for &(link, local, axis, id) in &needs.speeds {
            out[id] = kin.point_vel(link, local)[axis];
        }
    }

    /// `fill` from kinematics already measured at `state` (as far as `needs` reads them).
    /// `ground`, if given (one entry per named point): every terrain height looked up below a
    /// point is written there with the point's x, for the step from `state` to read
    /// (`Simulator::step_measured`).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn fill_measured(
        &self,
        needs: &Needs,
        fig: &Figure,
        ctx: &Context<'_>,
        kin: &Kinematics,
        ground: Option<&mut [Below]>,
        state: &State,
        targets: &[f64],
        out: &mut [f64],
    ) {
        Vars::fill_points(needs, kin, out);
        if !needs.points_only() {
            self.fill_reads(needs, fig, ctx, kin, ground, state, targets, out);
        }
    }

    /// `fill_measured`'s reads other than the heights.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn fill_reads(
        &self,
        needs: &Needs,
        fig: &Figure,
        ctx: &Context<'_>,
        kin: &Kinematics,
        mut ground: Option<&mut [Below]>,
        state: &State,
        targets: &[f64],
        out: &mut [f64],
    ) {
        let terrain = ctx.terrain;
        // what the other variables share within one observation
        let mut memo = Memo { com: None, last: (usize::MAX, [0.0; 2]) };
        for read in &needs.reads {
            match *read {
                Read::Point { p, link, local, x, y, ground: gid, clearance, slope } => {
                    let a = kin.point(link, local);
                    put(out, x, a[0]);
                    put(out, y, a[1]);
                    if (gid & clearance & slope) != NONE {
                        let b = below(terrain, &mut ground, p, a[0]);
                        put(out, gid, b.height);
                        put(out, clearance, a[1] - b.height);
                        if slope != NONE {
                            put(out, slope, terrain.slope_below(&b));
                        }
                    }
                }
                // the coordinates here, the rest out of line: the points above and the
                // coordinates are the commonest reads by far, and the many other sources would
                // otherwise set up the whole loop
                Read::Other(i) => {
                    out[i] = match self.sources[i] {
                        Source::Coord(c) => state.q[c],
                        Source::Rate(c) => state.qd[c],
                        s => self.other(s, fig, ctx, kin, &mut ground, state, targets, &mut memo),
                    }
                }
            }
        }
    }

    /// The value of source `s` (one that `Read::Point` does not group).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn other(
        &self,
        s: Source,
        fig: &Figure,
        ctx: &Context<'_>,
        k: &Kinematics,
        ground: &mut Option<&mut [Below]>,
        state: &State,
        targets: &[f64],
        memo: &mut Memo,
    ) -> f64 {
        let terrain = ctx.terrain;
        match s {
            Source::Alias(a) => {
                let (base, scale, offset) = self.aliases[a];
                offset + scale * self.other(base, fig, ctx, k, ground, state, targets, memo)
            }
            Source::Coord(k) => state.q[k],
            Source::Rate(k) => state.qd[k],
            Source::Target(j) => targets[j],
            Source::Beyond(j) => {
                let joint = &fig.joints[j];
                let phi = state.q[joint.coord];
                joint.limits.map_or(0.0, |(lo, hi)| (lo - phi).max(phi - hi).max(0.0))
            }
            Source::Depth => ctx.depth as f64,
            Source::Time => state.t,
            Source::TerrainStart => terrain.start(),
            Source::TerrainEnd => terrain.end(),
            Source::Remaining => ctx.remaining,
            Source::StageT => ctx.stage.map_or(0.0, |st| state.step.saturating_sub(st.step) as f64 * ctx.dt),
            Source::StageLast => (ctx.last && ctx.stage.is_some()) as u8 as f64,
            Source::Torque(j) => ctx.servos.map_or(0.0, |sv| sv.torque[j]),
            Source::Power(j) => ctx.servos.map_or(0.0, |sv| sv.torque[j] * sv.rate[j]),
            Source::StagePower => ctx.servos.map_or(0.0, |sv| sv.power()),
            Source::StageWork => ctx.servos.map_or(0.0, |sv| sv.work),
            Source::StageEffort => ctx.servos.map_or(0.0, |sv| sv.effort),
            Source::Dtarget(j) => ctx.servos.map_or(0.0, |sv| targets[j] - sv.start_targets[j]),
            _ => {
                let last = &mut memo.last;
                let mut at = |p: usize| {
                    if last.0 != p {
                        let pt = &fig.points[p];
                        *last = (p, k.point(pt.link, pt.at_local));
                    }
                    last.1
                };
                match s {
                    Source::PointX(p) => at(p)[0],
                    Source::PointY(p) => at(p)[1],
                    Source::PointVx(p) => k.point_vel(fig.points[p].link, fig.points[p].at_local)[0],
                    Source::PointVy(p) => k.point_vel(fig.points[p].link, fig.points[p].at_local)[1],
                    Source::PointGround(p) => below(terrain, ground, p, at(p)[0]).height,
                    Source::PointClearance(p) => {
                        let a = at(p);
                        a[1] - below(terrain, ground, p, a[0]).height
                    }
                    Source::PointSlope(p) => terrain.slope_below(&below(terrain, ground, p, at(p)[0])),
                    Source::GeomContact(g) => self.geoms[g].iter().any(|&p| {
                        let pt = &fig.points[p];
                        let a = k.point(pt.link, pt.at_local);
                        a[1] < below(terrain, ground, p, a[0]).height
                    }) as u8 as f64,
                    Source::PointDx(p) => ctx.stage.map_or(0.0, |st| at(p)[0] - st.points[p][0]),
                    Source::PointDy(p) => ctx.stage.map_or(0.0, |st| at(p)[1] - st.points[p][1]),
                    Source::ComX
                    | Source::ComY
                    | Source::ComVx
                    | Source::ComVy
                    | Source::ComGround
                    | Source::ComClearance
                    | Source::ComSlope
                    | Source::ComDx
                    | Source::ComDy => {
                        let (c, v) = *memo.com.get_or_insert_with(|| k.total_com(fig));
                        match s {
                            Source::ComX => c[0],
                            Source::ComY => c[1],
                            Source::ComVx => v[0],
                            Source::ComVy => v[1],
                            Source::ComGround => terrain.height(c[0]),
                            Source::ComClearance => c[1] - terrain.height(c[0]),
                            Source::ComSlope => terrain.slope(c[0]),
                            Source::ComDx => ctx.stage.map_or(0.0, |st| c[0] - st.com[0]),
                            _ => ctx.stage.map_or(0.0, |st| c[1] - st.com[1]),
                        }
                    }
                    Source::L => k.angular_momentum(fig),
                    Source::Ke => k.kinetic_energy(fig),
                    Source::Pe => k.potential_energy(fig, ctx.gravity),
                    _ => unreachable!(),
                }
            }
        }
    }
}

/// What the variables of one observation share: the centre of mass and its velocity, once
/// computed, and the last point's position.
struct Memo {
    com: Option<([f64; 2], [f64; 2])>,
    last: (usize, [f64; 2]),
}

/// The terrain below point `p` at `x`: measured at this x already (by this observation or by the
/// step that measured it), or looked up from where p's last lookup ended.
#[inline(always)]
fn below(terrain: &Terrain, ground: &mut Option<&mut [Below]>, p: usize, x: f64) -> Below {
    match ground.as_deref_mut() {
        Some(g) => {
            let gp = &mut g[p];
            if gp.x.to_bits() != x.to_bits() || x.is_nan() {
                *gp = terrain.height_near(x, gp);
            }
            *gp
        }
        None => terrain.height_near(x, &Below::default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Ground;
    use crate::model::parse_figure;

    fn values(terrain: &Terrain, q: &[f64], names: &[&str]) -> Vec<f64> {
        let fig = parse_figure(crate::builtin::figure("acrobot").unwrap(), "acrobot").unwrap();
        let vars = Vars::new(&fig);
        let ids: Vec<VarId> = names.iter().map(|n| vars.schema.lookup(n).unwrap().0).collect();
        let needs = vars.needs(ids.iter().copied());
        let mut kin = Kinematics::new(&fig);
        let state = State { step: 0, t: 0.0, q: q.to_vec(), qd: vec![0.0; q.len()], anchors: vec![], targets: vec![], ext: vec![] };
        let mut out = vec![f64::NAN; vars.len()];
        let ctx = Context { terrain, gravity: 9.81, dt: 0.001, depth: 3, remaining: 2.0, stage: None, last: false, servos: None };
        vars.fill(&needs, &fig, &ctx, &mut kin, &state, &[0.0], &mut out);
        ids.iter().map(|id| out[id.0]).collect()
    }

    #[test]
    fn ground_clearance_and_slope_read_the_terrain_below_a_point() {
        // a 45-degree ramp from x = 1 to 2, then a pit from 3 to 4
        let t = Terrain::from_points(
            "ramp",
            vec![[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 1.0], [3.0, -5.0], [4.0, -5.0], [4.0, 1.0]],
            Ground::default(),
        )
        .unwrap();
        // acrobot foot at (1.5, 0.2), lying flat along +x: joint at (2.5, 0.2), head at (3.5, 0.2)
        let v = values(
            &t,
            &[1.5, 0.2, 0.0, 0.0],
            &["foot.ground", "foot.clearance", "foot.slope", "joint.slope", "head.ground", "head.clearance", "terrain.start", "terrain.end", "remaining"],
        );
        let expect = [0.5, -0.3, std::f64::consts::FRAC_PI_4, 0.0, -5.0, 5.2, 0.0, 4.0, 2.0];
        for (got, want) in v.iter().zip(expect) {
            assert!((got - want).abs() < 1e-12, "{v:?}");
        }
        // clearance is negative exactly when the point is in contact
        assert!(t.penetration([1.5, 0.2]).is_some());
        let com = values(&t, &[1.5, 0.2, 0.0, 0.0], &["com.x", "com.ground", "com.clearance", "com.slope"]);
        assert!((com[0] - 2.5).abs() < 1e-12 && (com[1] - 1.0).abs() < 1e-12 && (com[2] + 0.8).abs() < 1e-12 && com[3] == 0.0, "{com:?}");
    }

    #[test]
    fn a_hand_built_figure_with_a_clashing_joint_name_does_not_panic() {
        // figure files refuse these names; a figure built in code may still carry one
        let mut fig = parse_figure(crate::builtin::figure("acrobot").unwrap(), "acrobot").unwrap();
        for name in ["KE", "sin", "true", "depth"] {
            fig.joints[0].name = name.to_string();
            let vars = Vars::new(&fig);
            assert!(vars.schema.lookup("foot.slope").is_some());
            assert_eq!(vars.schema.len(), vars.sources.len());
        }
    }

    #[test]
    fn slope_variables_of_a_nan_state_read_nan_not_a_panic() {
        let t = Terrain::from_points("t", vec![[0.0, 0.0], [1.0, 1.0]], Ground::default()).unwrap();
        let v = values(&t, &[f64::NAN, 0.0, 0.0, 0.0], &["foot.slope", "foot.ground", "com.slope", "head.clearance"]);
        assert!(v.iter().all(|x| x.is_nan()), "{v:?}");
    }
}
