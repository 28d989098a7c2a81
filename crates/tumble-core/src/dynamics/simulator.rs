//! The Simulator: one step is servo torques, contact forces, dynamics, integration.

use std::ops::ControlFlow;

use super::equations::{cholesky_solve, mass_matrix_and_bias, Topology};
use super::kernel::{self, Ctx, Plan, Publish};
pub use super::kernel::{Detail, ServoWork};
use super::kinematics::Kinematics;
use super::servo::{limit_torque_damping, servo_torque_damping};
use super::state::{Fault, State};
use crate::contact::{contact_force, Anchor, Below, Terrain};
use crate::error::TumbleError;
use crate::model::{Figure, Servo, V2};

/// Standard gravity, m/s^2 (acting along -y).
pub const GRAVITY: f64 = 9.81;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// semi-implicit (symplectic) Euler: qdot += dt qddot, then q += dt qdot
    Euler,
    /// classic fourth-order Runge-Kutta
    Rk4,
}

impl Integrator {
    pub fn parse(s: &str) -> Result<Integrator, TumbleError> {
        match s {
            "euler" => Ok(Integrator::Euler),
            "rk4" => Ok(Integrator::Rk4),
            _ => Err(TumbleError::input(format!("integrator must be \"euler\" or \"rk4\", got \"{s}\""))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// time step, s
    pub dt: f64,
    pub integrator: Integrator,
    /// gravity magnitude, m/s^2
    pub gravity: f64,
    /// a velocity component above this, in m/s or rad/s, is a runaway and rejects the step
    pub max_speed: f64,
    /// the servos' and limit springs' damping taken at the end of each step (kernel.rs): stable
    /// for light links under strong servos; false gives the explicit step of round 1
    pub implicit: bool,
    /// a horizontal acceleration every link's mass feels, m/s^2 (+x): a push through the
    /// centre of mass, as closed loop's world applies one (`track/`); 0 elsewhere
    pub field_x: f64,
}

impl Params {
    /// The step over which damping is implicit: dt, or 0 for the explicit step.
    #[inline(always)]
    pub fn implicit_step(&self) -> f64 {
        if self.implicit { self.dt } else { 0.0 }
    }
}

impl Default for Params {
    fn default() -> Self {
        Params { dt: 0.001, integrator: Integrator::Euler, gravity: GRAVITY, max_speed: 1e3, implicit: true, field_x: 0.0 }
    }
}

/// States recorded by `Simulator::rollout`: rows 0..=steps (row 0 is the start), row-major.
#[derive(Debug, Clone, Default)]
pub struct Rollout {
    pub t: Vec<f64>,
    /// rows x nq
    pub q: Vec<f64>,
    /// rows x nq
    pub qd: Vec<f64>,
    /// rows x contact points: 1 where the point is below the ground surface
    pub contact: Vec<u8>,
    /// the step at which the rollout stopped, and why, if a step was rejected
    pub fault: Option<(usize, Fault)>,
}

/// Measurements of a batch of states (`Simulator::measure_batch`), row-major.
#[derive(Debug, Clone, Default)]
pub struct Measurements {
    /// rows x named points x (x, y, vx, vy)
    pub points: Vec<f64>,
    /// rows x (x, y, vx, vy)
    pub com: Vec<f64>,
    /// about the centre of mass, counter-clockwise, kg m^2/s
    pub angular_momentum: Vec<f64>,
    pub kinetic: Vec<f64>,
    pub potential: Vec<f64>,
}

/// Scratch space reused by every step, so stepping never allocates.
#[derive(Debug, Clone)]
struct Workspace {
    kin: Kinematics,
    m: Vec<f64>,
    gen: Vec<f64>,
    qdd: [Vec<f64>; 4],
    qd_k: [Vec<f64>; 3],
    q_tmp: Vec<f64>,
    qd_tmp: Vec<f64>,
    /// per coordinate: the damping of the servos and limit springs, N m s/rad
    damping: Vec<f64>,
}

/// The model side of a simulation (what never changes while it runs).
#[derive(Debug, Clone)]
struct Model {
    figure: Figure,
    terrain: Terrain,
    params: Params,
    topo: Topology,
    servos: Vec<Servo>,
    /// (link, local position) of each contact point
    contacts: Vec<(usize, V2)>,
    /// the figure's shape for the fixed-size kernel (None: too large, take the general path)
    plan: Option<Plan>,
}

impl Model {
    fn ctx<'a>(&'a self, plan: &'a Plan) -> Ctx<'a> {
        Ctx {
            plan,
            fig: &self.figure,
            servos: &self.servos,
            terrain: &self.terrain,
            gravity: self.params.gravity,
            field_x: self.params.field_x,
            frames: None,
            ground: None,
        }
    }
}

/// Call `kernel::$f::<N, L, C>($args)` for the figure's size (N coordinates, L links) and
/// shape (C: a serial chain), or evaluate `$general` when the kernel has no such instance.
macro_rules! sized {
    ($plan:expr, $f:ident ( $($a:expr),* $(,)? ), $general:expr) => {
        match ($plan.nq, $plan.nl, $plan.chain()) {
            (3, 1, _) => kernel::$f::<3, 1, true>($($a),*),
            (4, 2, _) => kernel::$f::<4, 2, true>($($a),*),
            (5, 3, true) => kernel::$f::<5, 3, true>($($a),*),
            (5, 3, false) => kernel::$f::<5, 3, false>($($a),*),
            (6, 4, true) => kernel::$f::<6, 4, true>($($a),*),
            (6, 4, false) => kernel::$f::<6, 4, false>($($a),*),
            (7, 5, true) => kernel::$f::<7, 5, true>($($a),*),
            (7, 5, false) => kernel::$f::<7, 5, false>($($a),*),
            (8, 6, true) => kernel::$f::<8, 6, true>($($a),*),
            (8, 6, false) => kernel::$f::<8, 6, false>($($a),*),
            // a free root and six hinges in two branches: Gymnasium's Walker2d and HalfCheetah
            (9, 7, false) => kernel::$f::<9, 7, false>($($a),*),
            (1, 1, _) => kernel::$f::<1, 1, true>($($a),*),
            (2, 2, _) => kernel::$f::<2, 2, true>($($a),*),
            (3, 3, true) => kernel::$f::<3, 3, true>($($a),*),
            (3, 3, false) => kernel::$f::<3, 3, false>($($a),*),
            (4, 4, true) => kernel::$f::<4, 4, true>($($a),*),
            (4, 4, false) => kernel::$f::<4, 4, false>($($a),*),
            (5, 5, true) => kernel::$f::<5, 5, true>($($a),*),
            (5, 5, false) => kernel::$f::<5, 5, false>($($a),*),
            (6, 6, true) => kernel::$f::<6, 6, true>($($a),*),
            (6, 6, false) => kernel::$f::<6, 6, false>($($a),*),
            (7, 7, true) => kernel::$f::<7, 7, true>($($a),*),
            (7, 7, false) => kernel::$f::<7, 7, false>($($a),*),
            (8, 8, true) => kernel::$f::<8, 8, true>($($a),*),
            (8, 8, false) => kernel::$f::<8, 8, false>($($a),*),
            _ => $general,
        }
    };
}

/// Steps a figure on a terrain. Deterministic: the same inputs give bit-identical states.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Model,
    ws: Workspace,
    /// kinematics for measurements, separate from the stepping scratch
    meas: Kinematics,
}

impl Simulator {
    pub fn new(figure: Figure, terrain: Terrain, params: Params) -> Result<Simulator, TumbleError> {
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(TumbleError::input(format!("dt must be a positive number of seconds, got {}", params.dt)));
        }
        if !(params.max_speed > 0.0) {
            return Err(TumbleError::input("max_speed must be positive"));
        }
        let topo = Topology::new(&figure);
        if topo.rot_dofs.iter().any(|d| d.len() + topo.translational > 16) {
            return Err(TumbleError::input("figure chains deeper than 14 joints are not supported"));
        }
        let n = figure.nq();
        let contacts = figure
            .points
            .iter()
            .filter(|p| p.contact)
            .map(|p| (p.link, p.at_local))
            .collect();
        let servos = figure.joints.iter().map(|j| j.servo).collect();
        let ws = Workspace {
            kin: Kinematics::new(&figure),
            m: vec![0.0; n * n],
            gen: vec![0.0; n],
            qdd: std::array::from_fn(|_| vec![0.0; n]),
            qd_k: std::array::from_fn(|_| vec![0.0; n]),
            q_tmp: vec![0.0; n],
            qd_tmp: vec![0.0; n],
            damping: vec![0.0; n],
        };
        let meas = Kinematics::new(&figure);
        let plan = Plan::new(&figure);
        Ok(Simulator { model: Model { figure, terrain, params, topo, servos, contacts, plan }, ws, meas })
    }

    /// Override every servo's gains (None leaves that gain as the figure file has it).
    pub fn set_gains(&mut self, kp: Option<f64>, kd: Option<f64>) {
        for s in &mut self.model.servos {
            if let Some(kp) = kp {
                s.kp = kp;
            }
            if let Some(kd) = kd {
                s.kd = kd;
            }
        }
    }

    pub fn servos(&self) -> &[Servo] {
        &self.model.servos
    }

    pub fn figure(&self) -> &Figure {
        &self.model.figure
    }

    pub fn terrain(&self) -> &Terrain {
        &self.model.terrain
    }

    pub fn params(&self) -> &Params {
        &self.model.params
    }

    /// Set the horizontal field every link's mass feels from the next step on (m/s^2; see
    /// [`Params::field_x`]).
    pub fn set_field_x(&mut self, a: f64) {
        self.model.params.field_x = a;
    }

    pub fn nq(&self) -> usize {
        self.model.figure.nq()
    }

    /// Number of servo targets per step (one per joint).
    pub fn n_targets(&self) -> usize {
        self.model.figure.joints.len()
    }

    pub fn n_contacts(&self) -> usize {
        self.model.contacts.len()
    }

    /// A state at time 0 with no contact anchors; refuses wrong lengths and non-finite values.
    pub fn state(&self, q: &[f64], qd: &[f64]) -> Result<State, TumbleError> {
        let n = self.nq();
        let names = self.model.figure.coord_names().join(", ");
        if q.len() != n || qd.len() != n {
            return Err(TumbleError::input(format!(
                "q and qd must have {n} entries ({names}), got {} and {}",
                q.len(),
                qd.len()
            )));
        }
        if q.iter().chain(qd).any(|x| !x.is_finite()) {
            return Err(TumbleError::input("q and qd must be finite"));
        }
        Ok(State { step: 0, t: 0.0, q: q.to_vec(), qd: qd.to_vec(), anchors: vec![Anchor::default(); self.n_contacts()], targets: Vec::new(), ext: Vec::new() })
    }

    /// Advance `s` by one time step holding the servo targets (one per joint). On a fault the
    /// state is left part-way and must be discarded.
    #[inline]
    pub fn step(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        self.step_measured(s, targets, None, None)
    }

    /// `step`, told of what an observation already measured at some state: its link frames
    /// (`frames`, where a link angle is bit for bit one of `s`, the step takes its sine and
    /// cosine from there) and, per named point, an x and the terrain's height there
    /// (`ground`, where a contact point's x is bit for bit that one, the step takes the height
    /// from there). The same state results, bit for bit, whatever frames they hold and
    /// whatever x, as long as each height is the terrain's at its x (as `Terrain::height_near`
    /// gives them).
    #[inline]
    pub fn step_measured(&mut self, s: &mut State, targets: &[f64], frames: Option<&Kinematics>, ground: Option<&[Below]>) -> Result<(), Fault> {
        if let Some(plan) = &self.model.plan {
            let ground = ground.filter(|g| g.len() == self.model.figure.points.len());
            let cx = Ctx { frames, ground, ..self.model.ctx(plan) };
            let params = &self.model.params;
            return sized!(plan, step_state(&cx, params, s, targets, None), self.step_general(s, targets));
        }
        self.step_general(s, targets)
    }

    /// Whether the fixed-size kernel steps this figure (`step_observing` measures only then).
    pub fn fixed_size(&self) -> bool {
        self.model.plan.is_some()
    }

    /// `step`, writing what it measured of the state it started from: the links' angles,
    /// frames and origins into `kin` (`kin.update_positions(figure, q)`'s values, bit for bit;
    /// with `detail`, also the velocities, or the centres of mass and their velocities, as
    /// `update_velocities` and `update` compute them)
    /// and, on a profile, per named point of contact, its x and the terrain's height there into
    /// `ground` (one entry per named point; the entry is where the lookup starts). So a state
    /// can be observed after the step from it, from what the step computed anyway. Nothing is
    /// written unless `fixed_size()`. The same state results, bit for bit, as from `step`.
    #[inline]
    /// `q` and `qd`, when of the state's length, get the coordinates and rates it starts from;
    /// `servo`, when its torques and angles have the joints' number, each servo's torque and
    /// each joint's angle there and the servos' work over the step (`servo_torques`' and
    /// `servo_work`'s values, bit for bit; written by the kernel only, so `fixed_size()` says
    /// whether they were).
    #[allow(clippy::too_many_arguments)]
    pub fn step_observing(&mut self, s: &mut State, targets: &[f64], kin: &mut Kinematics, ground: &mut [Below], q: &mut [f64], qd: &mut [f64], detail: Detail, servo: &mut ServoWork) -> Result<(), Fault> {
        if let Some(plan) = &self.model.plan {
            if kin.angle.len() == plan.nl && ground.len() == self.model.figure.points.len() {
                let cx = self.model.ctx(plan);
                let params = &self.model.params;
                let publish = Some(&mut Publish { kin, ground, q, qd, detail, servo });
                return sized!(plan, step_state(&cx, params, s, targets, publish), {
                    debug_assert!(false, "a fixed-size figure without a kernel instance: nothing measured");
                    self.step_general(s, targets)
                });
            }
            debug_assert!(false, "step_observing with kinematics or ground of another figure: nothing measured");
        }
        if q.len() == s.q.len() && qd.len() == s.qd.len() {
            q.copy_from_slice(&s.q);
            qd.copy_from_slice(&s.qd);
        }
        self.step_general(s, targets)
    }

    /// `n` steps of `step_observing`, with `after` called after each (given the step's index
    /// from 0, its result, and what the step wrote of the state it started from: `kin` and
    /// `servo`); `after` breaks to stop. The kernel's context is built once for all of them.
    /// `None`, and nothing stepped, unless `fixed_size()` and `kin` and `ground` are of this
    /// figure.
    #[allow(clippy::too_many_arguments)]
    pub fn steps_observing(
        &self,
        s: &mut State,
        targets: &[f64],
        n: usize,
        kin: &mut Kinematics,
        ground: &mut [Below],
        detail: Detail,
        servo: &mut ServoWork,
        mut after: impl FnMut(usize, Result<(), Fault>, &Kinematics, &ServoWork) -> ControlFlow<()>,
    ) -> Option<ControlFlow<()>> {
        let plan = self.model.plan.as_ref()?;
        if kin.angle.len() != plan.nl || ground.len() != self.model.figure.points.len() {
            return None;
        }
        let cx = self.model.ctx(plan);
        let params = &self.model.params;
        let publish = &mut Publish { kin, ground, q: &mut [], qd: &mut [], detail, servo };
        let after = &mut after;
        Some(sized!(plan, step_states(&cx, params, s, targets, n, publish, after), return None))
    }

    /// `step` on the general path (any figure size).
    fn step_general(&mut self, s: &mut State, targets: &[f64]) -> Result<(), Fault> {
        let Simulator { model, ws, .. } = self;
        let dt = model.params.dt;
        let h = model.params.implicit_step();
        let n = s.q.len();
        match model.params.integrator {
            Integrator::Euler => {
                if !accelerations(model, ws, &s.q, &s.qd, targets, &mut s.anchors, true, None, h, 0) {
                    return Err(Fault::NonFinite);
                }
                let qdd = &ws.qdd[0];
                for i in 0..n {
                    s.qd[i] += dt * qdd[i];
                    s.q[i] += dt * s.qd[i];
                }
            }
            Integrator::Rk4 => {
                let half = 0.5 * dt;
                // k1 at the start; it alone updates the anchors, which k2..k4 then read
                if !accelerations(model, ws, &s.q, &s.qd, targets, &mut s.anchors, true, None, h, 0) {
                    return Err(Fault::NonFinite);
                }
                for k in 1..4 {
                    let w = if k == 3 { dt } else { half };
                    for i in 0..n {
                        let qd_prev = if k == 1 { s.qd[i] } else { ws.qd_k[k - 2][i] };
                        ws.q_tmp[i] = s.q[i] + w * qd_prev;
                        ws.qd_tmp[i] = s.qd[i] + w * ws.qdd[k - 1][i];
                        ws.qd_k[k - 1][i] = ws.qd_tmp[i];
                    }
                    if !kernel::finite(&ws.q_tmp) || !kernel::finite(&ws.qd_tmp) {
                        return Err(Fault::NonFinite);
                    }
                    let (q_tmp, qd_tmp) = (std::mem::take(&mut ws.q_tmp), std::mem::take(&mut ws.qd_tmp));
                    let ok = accelerations(model, ws, &q_tmp, &qd_tmp, targets, &mut s.anchors, false, None, h, k);
                    ws.q_tmp = q_tmp;
                    ws.qd_tmp = qd_tmp;
                    if !ok {
                        return Err(Fault::NonFinite);
                    }
                }
                let c = dt / 6.0;
                for i in 0..n {
                    let v = s.qd[i] + 2.0 * ws.qd_k[0][i] + 2.0 * ws.qd_k[1][i] + ws.qd_k[2][i];
                    let a = ws.qdd[0][i] + 2.0 * ws.qdd[1][i] + 2.0 * ws.qdd[2][i] + ws.qdd[3][i];
                    s.q[i] += c * v;
                    s.qd[i] += c * a;
                }
            }
        }
        s.step += 1;
        s.t = s.step as f64 * dt;
        kernel::check(&s.q, &s.qd, model.params.max_speed)
    }

    /// Run one step per row of `targets` (rows x n_targets, row-major) from `s`, recording every
    /// state. Stops early at a fault, which it reports; the rows recorded are all valid.
    pub fn rollout(&mut self, s: &mut State, targets: &[f64]) -> Rollout {
        let n = self.nq();
        let nt = self.n_targets().max(1);
        let nc = self.n_contacts();
        let steps = if self.n_targets() == 0 { targets.len() } else { targets.len() / nt };
        let mut r = Rollout {
            t: Vec::with_capacity(steps + 1),
            q: Vec::with_capacity((steps + 1) * n),
            qd: Vec::with_capacity((steps + 1) * n),
            contact: Vec::with_capacity((steps + 1) * nc),
            fault: None,
        };
        let fault = match &self.model.plan {
            Some(plan) => {
                let cx = self.model.ctx(plan);
                let params = &self.model.params;
                let nt = self.n_targets();
                sized!(plan, rollout(&cx, params, s, targets, nt, steps, &mut r), self.rollout_general(s, targets, steps, &mut r))
            }
            None => self.rollout_general(s, targets, steps, &mut r),
        };
        if fault.is_some() {
            r.fault = fault;
            return r;
        }
        r.t.push(s.t);
        r.q.extend_from_slice(&s.q);
        r.qd.extend_from_slice(&s.qd);
        let flags = self.in_contact(s);
        r.contact.extend(flags.iter().map(|&b| b as u8));
        r
    }

    /// The stepping loop of `rollout` on the general path (any figure size).
    fn rollout_general(&mut self, s: &mut State, targets: &[f64], steps: usize, r: &mut Rollout) -> Option<(usize, Fault)> {
        let nt = self.n_targets();
        for k in 0..steps {
            r.t.push(s.t);
            r.q.extend_from_slice(&s.q);
            r.qd.extend_from_slice(&s.qd);
            let row = &targets[k * nt..(k + 1) * nt];
            let res = self.step_general(s, row);
            // the step's first force evaluation saw the recorded state: its anchors say which
            // points were in the ground there
            r.contact.extend(s.anchors.iter().map(|a| a.active as u8));
            if let Err(f) = res {
                return Some((k, f));
            }
        }
        None
    }

    /// Kinematics of a state, for measurements (points, centre of mass, momentum, energy).
    pub fn measure(&mut self, q: &[f64], qd: &[f64]) -> &Kinematics {
        self.meas.update(&self.model.figure, q, qd);
        &self.meas
    }

    /// Measurements of a batch of states (`q` and `qd` row-major, rows x nq): per row the named
    /// points (x, y, vx, vy), the centre of mass (x, y, vx, vy), the angular momentum about it,
    /// the kinetic and the potential energy.
    pub fn measure_batch(&mut self, q: &[f64], qd: &[f64]) -> Measurements {
        let n = self.nq();
        let rows = if n == 0 { 0 } else { q.len() / n };
        let np = self.model.figure.points.len();
        let mut m = Measurements {
            points: Vec::with_capacity(rows * np * 4),
            com: Vec::with_capacity(rows * 4),
            angular_momentum: Vec::with_capacity(rows),
            kinetic: Vec::with_capacity(rows),
            potential: Vec::with_capacity(rows),
        };
        let g = self.model.params.gravity;
        for r in 0..rows {
            self.meas.update(&self.model.figure, &q[r * n..(r + 1) * n], &qd[r * n..(r + 1) * n]);
            let (fig, k) = (&self.model.figure, &self.meas);
            for p in &fig.points {
                let x = k.point(p.link, p.at_local);
                let v = k.point_vel(p.link, p.at_local);
                m.points.extend_from_slice(&[x[0], x[1], v[0], v[1]]);
            }
            let (c, cv) = k.total_com(fig);
            m.com.extend_from_slice(&[c[0], c[1], cv[0], cv[1]]);
            m.angular_momentum.push(k.angular_momentum(fig));
            m.kinetic.push(k.kinetic_energy(fig));
            m.potential.push(k.potential_energy(fig, g));
        }
        m
    }

    /// The mechanical energy of a state, J: kinetic, gravitational, and what the penalty
    /// springs hold (the ground's normal and tangential springs at the contact points, the
    /// joint-limit springs). Without servo work and numerical error it can only fall.
    pub fn energy(&mut self, s: &State) -> f64 {
        self.energy_and_kinetic(s).0
    }

    /// `energy` and, from the same kinematics, the kinetic energy alone, J.
    pub fn energy_and_kinetic(&mut self, s: &State) -> (f64, f64) {
        self.meas.update(&self.model.figure, &s.q, &s.qd);
        let Simulator { model, meas, .. } = self;
        let fig = &model.figure;
        let g = &model.terrain.ground;
        let kinetic = meas.kinetic_energy(fig);
        let mut e = kinetic + meas.potential_energy(fig, model.params.gravity);
        for (&(link, local), a) in model.contacts.iter().zip(&s.anchors) {
            let p = meas.point(link, local);
            if let Some(pen) = model.terrain.penetration(p) {
                e += 0.5 * g.stiffness * pen.depth * pen.depth;
                if a.active {
                    let d = [p[0] - a.at[0], p[1] - a.at[1]];
                    e += 0.5 * g.tangential_stiffness * (d[0] * d[0] + d[1] * d[1]);
                }
            }
        }
        for j in &fig.joints {
            if let Some((lo, hi)) = j.limits {
                let phi = s.q[j.coord];
                let over = if phi < lo { lo - phi } else if phi > hi { phi - hi } else { 0.0 };
                e += 0.5 * fig.limit_spring.stiffness * over * over;
            }
            let d = s.q[j.coord] - j.spring_angle;
            e += 0.5 * j.stiffness * d * d;
        }
        (e, kinetic)
    }

    /// Each joint's servo torque at `s` holding `targets` (N m), and its angle (rad), into
    /// `torque` and `angle`: with the angles after a step, the servos' work over it is
    /// `sum torque (angle' - angle)`.
    pub fn servo_torques(&self, s: &State, targets: &[f64], torque: &mut [f64], angle: &mut [f64]) {
        let fig = &self.model.figure;
        for (k, (j, servo)) in fig.joints.iter().zip(&self.model.servos).enumerate() {
            let c = j.coord;
            torque[k] = super::servo::servo_torque(servo, targets[k], s.q[c], s.qd[c]);
            angle[k] = s.q[c];
        }
    }

    /// The servo torques a step applied (N m, `servo::applied_servo_torque`) into `torque`,
    /// from each joint's angle and rate before it (`angle`, `rate`) and the state after it.
    /// Exact for semi-implicit Euler; for RK4 it is the torque of the step's first evaluation
    /// with the damping taken at the step's end rate.
    pub fn applied_servo_torques(&self, targets: &[f64], angle: &[f64], rate: &[f64], after: &State, torque: &mut [f64]) {
        let implicit = self.model.params.implicit;
        for (k, (j, servo)) in self.model.figure.joints.iter().zip(&self.model.servos).enumerate() {
            torque[k] = super::servo::applied_servo_torque(servo, targets[k], angle[k], rate[k], after.qd[j.coord], implicit);
        }
    }

    /// The servos' work over a step, J, from `servo_torques` before it and the state after.
    pub fn servo_work(&self, after: &State, torque: &[f64], angle: &[f64]) -> f64 {
        super::servo::servo_work(torque, angle, self.model.figure.joints.iter().map(|j| after.q[j.coord]))
    }

    /// The mass matrix M(q), row-major nq x nq, kg and kg m^2 (no implicit terms).
    pub fn mass_matrix(&mut self, q: &[f64]) -> Vec<f64> {
        let Simulator { model, ws, .. } = self;
        let zero = vec![0.0; q.len()];
        ws.kin.update(&model.figure, q, &zero);
        ws.gen.iter_mut().for_each(|g| *g = 0.0);
        mass_matrix_and_bias(&model.figure, &model.topo, &ws.kin, [model.params.field_x, model.params.gravity], &mut ws.m, &mut ws.gen);
        ws.m.clone()
    }

    /// Which contact points of a state are below the ground surface.
    pub fn in_contact(&mut self, s: &State) -> Vec<bool> {
        self.meas.update(&self.model.figure, &s.q, &s.qd);
        let Simulator { model, meas, .. } = self;
        model
            .contacts
            .iter()
            .map(|&(link, local)| model.terrain.penetration(meas.point(link, local)).is_some())
            .collect()
    }

    /// Generalized accelerations of a state under the servo targets, plus optional extra joint
    /// torques (one per joint, N m). Contact is included; the state's anchors are not changed.
    pub fn accelerations(&mut self, s: &State, targets: &[f64], extra_torque: Option<&[f64]>) -> Result<Vec<f64>, Fault> {
        let mut anchors = s.anchors.clone();
        if let Some(plan) = &self.model.plan {
            let cx = self.model.ctx(plan);
            return sized!(
                plan,
                accelerations_state(&cx, s, &mut anchors, targets, extra_torque),
                self.accelerations_general(s, anchors, targets, extra_torque)
            );
        }
        self.accelerations_general(s, anchors, targets, extra_torque)
    }

    /// `accelerations` on the general path (any figure size).
    fn accelerations_general(&mut self, s: &State, mut anchors: Vec<Anchor>, targets: &[f64], extra_torque: Option<&[f64]>) -> Result<Vec<f64>, Fault> {
        let Simulator { model, ws, .. } = self;
        if !accelerations(model, ws, &s.q, &s.qd, targets, &mut anchors, false, extra_torque, 0.0, 0) {
            return Err(Fault::NonFinite);
        }
        Ok(ws.qdd[0].clone())
    }
}

/// qddot into `ws.qdd[slot]` for (q, qd): servo torques, contact forces, dynamics.
#[inline]
#[allow(clippy::too_many_arguments)]
fn accelerations(
    model: &Model,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    targets: &[f64],
    anchors: &mut [Anchor],
    update_anchors: bool,
    extra_torque: Option<&[f64]>,
    h: f64,
    slot: usize,
) -> bool {
    let fig = &model.figure;
    ws.kin.update(fig, q, qd);
    ws.gen.iter_mut().for_each(|g| *g = 0.0);

    // servo torques and joint limits, on the joints' own coordinates, and their damping
    ws.damping.iter_mut().for_each(|d| *d = 0.0);
    for (j, joint) in fig.joints.iter().enumerate() {
        let (phi, phid) = (q[joint.coord], qd[joint.coord]);
        let (servo, d_servo) = servo_torque_damping(&model.servos[j], targets[j], phi, phid);
        let (limit, d_limit) = limit_torque_damping(joint, &fig.limit_spring, phi, phid);
        let (passive, d_passive) = joint.passive_torque_damping(phi, phid);
        let mut tau = servo + limit + passive;
        if let Some(extra) = extra_torque {
            tau += extra[j];
        }
        ws.gen[joint.coord] += tau;
        ws.damping[joint.coord] += d_servo + d_limit + d_passive;
    }

    // contact forces, mapped through the points' Jacobians
    for (c, &(link, local)) in model.contacts.iter().enumerate() {
        let p = ws.kin.point(link, local);
        let pen = model.terrain.penetration(p);
        if pen.is_none() && !anchors[c].active {
            continue;
        }
        let v = ws.kin.point_vel(link, local);
        let f = contact_force(&model.terrain.ground, pen, p, v, &mut anchors[c], update_anchors);
        if f != [0.0, 0.0] {
            model.topo.add_point_force(&ws.kin, link, p, f, &mut ws.gen);
        }
    }

    // (M + h D) qddot = Q - h(q, qdot): the damping implicit over the step (kernel.rs)
    mass_matrix_and_bias(fig, &model.topo, &ws.kin, [model.params.field_x, model.params.gravity], &mut ws.m, &mut ws.gen);
    let n = ws.gen.len();
    for (c, d) in ws.damping.iter().enumerate() {
        ws.m[c * n + c] += h * d;
    }
    let ok = cholesky_solve(&mut ws.m, &mut ws.gen);
    ws.qdd[slot].copy_from_slice(&ws.gen);
    ok
}
