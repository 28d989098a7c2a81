//! The stepping kernel: one force evaluation and one integration step, specialised at compile
//! time for the size of the figure (`N` generalized coordinates, `L` links) so that everything
//! lives in fixed-size stack arrays, every loop over coordinates or links is unrolled and the
//! mass matrix stays in registers. Figures of up to `MAX_Q` coordinates take this path; larger
//! ones the general path of `equations.rs`. It is generic over the figure: the tree's shape is
//! data (`Plan`), only its size is a compile-time constant.
//!
//! It evaluates the equations stated in `kinematics.rs`, `equations.rs`, `servo.rs` and
//! `contact/` (the same terms, so the same numbers up to the rounding of a different order of
//! operations):
//! ```text
//! kinematics   a_i = a_p + phi_j,  o_i = o_p + R(a_p) at_j,  c_i = o_i + R(a_i) com_i, ...
//! dynamics     M = sum_i m_i J_i^T J_i + I_i A_i^T A_i
//!              Q - h = sum_i J_i^T m_i (g - b_i) + tau + sum_c J_c^T F_c
//!              M qddot = Q - h
//! implicit     (M + h D) qddot = Q - h,  D = diag(d_j) on the joints' coordinates
//! integration  semi-implicit Euler: qdot += dt qddot, then q += dt qdot;  or classic RK4
//! ```
//! The servos' and limit springs' damping is taken at the end of the step (h = dt), the way
//! MuJoCo's implicit integrators treat joint damping: with `tau_j = ... - d_j phidot_j`,
//! `tau_j(qdot + h qddot) = tau_j(qdot) - h d_j qddot_j`, and moving the last term to the left
//! adds `h d_j` to M's diagonal entry of joint j. A light link under a strong servo (kd h / I
//! far above 1) is then damped as it should be instead of ringing up. A saturated servo has
//! d_j = 0 (its torque does not change with the speed). h = 0 gives the plain accelerations.
//! A figure's rotational coordinates map one to one to its links: link 0 turns with theta
//! (q index `th`), link i > 0 with its parent joint's angle (q index `th + i`); that
//! coordinate turns the subtree of link i about link i's origin o_i. The Jacobian column of a
//! point p on link i for coordinate `th + k` is `perp(p - o_k)` when link k is on the path from
//! the root to link i (`anc[i]` bit k), else zero; for a free root the x and y columns are
//! (1, 0) and (0, 1). The vectors p - o_k are built from link-relative offsets (`rel`), not
//! as differences of world positions, so they do not lose digits far from the origin.
//!
//! The solve. For a free root, M = [[m I, B], [B^T, C]] with m the total mass (the x and y
//! columns of every link are the constant unit vectors), so qddot follows from the Schur
//! complement S = C - B^T B / m of the rotational block:
//! ```text
//! S qddot_r = Q_r - B^T Q_t / m,    qddot_t = (Q_t - B qddot_r) / m
//! ```
//! (for a pinned root S = C). M is positive definite exactly when S is. S is solved in closed
//! form when it is 1 x 1 or 2 x 2 (Cramer's rule: one division), else by the square-root-free
//! Cholesky factorization S = G D G^T through the reciprocals of D.

use std::ops::ControlFlow;

use super::kinematics::{cross, perp, rot, Kinematics};
use super::servo::{limit_torque_damping, servo_torque_damping};
use super::simulator::{Integrator, Params, Rollout};
use super::state::{Fault, State};
use crate::contact::{contact_force, contact_force_level, Anchor, Below, Terrain};
use crate::model::{Figure, Root, Servo, V2};

/// The largest figure the kernel handles, in generalized coordinates.
pub(super) const MAX_Q: usize = 9;

/// The shape of a figure as the kernel needs it, precomputed once.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    /// number of links
    pub nl: usize,
    /// number of generalized coordinates
    pub nq: usize,
    /// root pin position (pinned root)
    pin: V2,
    /// per link i > 0: its parent link and its hinge in the parent's frame
    parent: [usize; MAX_Q],
    at_parent: [V2; MAX_Q],
    com_local: [V2; MAX_Q],
    mass: [f64; MAX_Q],
    /// per link: bit k set when link k is on the path from the root to it (itself included)
    anc: [u32; MAX_Q],
    /// the constant inertia part of the rotational block of M: `sum_i I_i A_i^T A_i`
    ibar: [[f64; MAX_Q]; MAX_Q],
    /// free root: 1 / total mass
    inv_mass: f64,
    /// the contact points (index in the figure's contact order, position on the link, index
    /// among the figure's named points), sorted by link, and the range of them on each link
    contacts: Vec<(usize, V2, usize)>,
    contacts_of: [(usize, usize); MAX_Q],
}

impl Plan {
    /// The plan of a figure, or None if it is too large or not in the canonical layout
    /// (`joints[j].child == j + 1`, `joints[j].coord == base + j`, parents before children).
    pub fn new(fig: &Figure) -> Option<Plan> {
        let nl = fig.links.len();
        let nq = fig.nq();
        if nq > MAX_Q || nl == 0 || nl > MAX_Q || fig.joints.len() + 1 != nl {
            return None;
        }
        let base = fig.base_dofs();
        let mut p = Plan {
            nl,
            nq,
            pin: match fig.root {
                Root::Pinned { at } => at,
                Root::Free => [0.0, 0.0],
            },
            parent: [0; MAX_Q],
            at_parent: [[0.0; 2]; MAX_Q],
            com_local: [[0.0; 2]; MAX_Q],
            mass: [0.0; MAX_Q],
            anc: [0; MAX_Q],
            ibar: [[0.0; MAX_Q]; MAX_Q],
            inv_mass: 0.0,
            contacts: Vec::new(),
            contacts_of: [(0, 0); MAX_Q],
        };
        let points: Vec<(usize, usize, V2, usize)> = fig
            .points
            .iter()
            .enumerate()
            .filter(|(_, pt)| pt.contact)
            .enumerate()
            .map(|(c, (k, pt))| (pt.link, c, pt.at_local, k))
            .collect();
        for i in 0..nl {
            let from = p.contacts.len();
            p.contacts.extend(points.iter().filter(|pt| pt.0 == i).map(|pt| (pt.1, pt.2, pt.3)));
            p.contacts_of[i] = (from, p.contacts.len());
        }
        p.anc[0] = 1;
        for (j, joint) in fig.joints.iter().enumerate() {
            let i = j + 1;
            if joint.child != i || joint.coord != base + j || joint.parent >= i {
                return None;
            }
            p.parent[i] = joint.parent;
            p.at_parent[i] = joint.at_parent;
            p.anc[i] = p.anc[joint.parent] | (1 << i);
        }
        let mut total = 0.0;
        for (i, l) in fig.links.iter().enumerate() {
            p.com_local[i] = l.com_local;
            p.mass[i] = l.mass;
            total += l.mass;
            for a in 0..nl {
                for b in 0..nl {
                    if p.anc[i] & (1 << a) != 0 && p.anc[i] & (1 << b) != 0 {
                        p.ibar[a][b] += l.inertia;
                    }
                }
            }
        }
        if !(total > 0.0) {
            return None;
        }
        // a joint's armature: rotor inertia on its own coordinate's diagonal
        for (j, joint) in fig.joints.iter().enumerate() {
            p.ibar[j + 1][j + 1] += joint.armature;
        }
        p.inv_mass = 1.0 / total;
        Some(p)
    }

    /// Whether the links form one serial chain (every link hangs from the one before it).
    pub fn chain(&self) -> bool {
        (1..self.nl).all(|i| self.parent[i] == i - 1)
    }

    /// The parent of link i > 0; `C`: the figure is a chain (known at compile time).
    #[inline(always)]
    fn parent<const C: bool>(&self, i: usize) -> usize {
        if C {
            i - 1
        } else {
            self.parent[i]
        }
    }

    /// Whether link k is on the path from the root to link i (i itself included).
    #[inline(always)]
    fn on_path<const C: bool>(&self, i: usize, k: usize) -> bool {
        if C {
            k <= i
        } else {
            self.anc[i] & (1 << k) != 0
        }
    }
}

/// What the kernel reads besides the state: the figure's shape and the model around it.
pub(super) struct Ctx<'a> {
    pub plan: &'a Plan,
    pub fig: &'a Figure,
    pub servos: &'a [Servo],
    pub terrain: &'a Terrain,
    pub gravity: f64,
    /// the horizontal field (`Params::field_x`), m/s^2
    pub field_x: f64,
    /// link frames measured at some state (an observation's): where a link angle is bit for
    /// bit the one a force evaluation needs, its sine and cosine are taken from here rather
    /// than computed again (the same function of the same bits, so the same values)
    pub frames: Option<&'a Kinematics>,
    /// per named point, an x and the terrain's height there as some observation measured
    /// them: a contact point whose x is bit for bit that one takes the height from here rather
    /// than looking it up again (the same function of the same bits)
    pub ground: Option<&'a [Below]>,
}

/// Where a step writes what it measured of the state it starts from, so that the state can be
/// observed after the step (`Simulator::step_observing`): the links' angles, frames and origins
/// into `kin` (`Kinematics::update_positions`' values, bit for bit), and, on a profile, each
/// contact point's x and the terrain's height there into `ground` (indexed by named point).
pub(super) struct Publish<'a> {
    pub kin: &'a mut Kinematics,
    pub ground: &'a mut [Below],
    /// the coordinates and rates of the state the step starts from, when these have its
    /// length (else they are left as they are)
    pub q: &'a mut [f64],
    pub qd: &'a mut [f64],
    /// how much of `kin` to write
    pub detail: Detail,
    /// the servos' torques and the joints' angles at the state the step starts from, and their
    /// work over the step (written when the torques have the joints' length)
    pub servo: &'a mut ServoWork,
}

/// What a step measured of the servos for the energy guard: each servo's torque at the state
/// the step started from (`servo::servo_torque`'s value, bit for bit), each joint's angle there,
/// and the servos' work over the step, `sum torque (angle after - angle)` (`Simulator::
/// servo_work`'s value, bit for bit).
#[derive(Debug, Clone, Default)]
pub struct ServoWork {
    pub torque: Vec<f64>,
    pub angle: Vec<f64>,
    pub work: f64,
}

impl ServoWork {
    /// Whether it has room for a figure of `links` links (one servo a joint).
    #[inline(always)]
    fn fits(&self, links: usize) -> bool {
        self.torque.len() + 1 == links && self.angle.len() + 1 == links
    }
}

/// How much of a state's kinematics a step writes for a later observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Detail {
    /// the links' angles, frames and origins (`Kinematics::update_positions`)
    Positions,
    /// and their angular velocities and the origins' velocities (`update_velocities`)
    Velocities,
    /// and the links' centres of mass and their velocities: what `Kinematics::update` gives an
    /// observation (the bias terms, which no observation reads, are not written)
    Motion,
}

/// Link frames of one (q, qdot): the quantities of `Kinematics` that the dynamics read (by the
/// same formulas: `origin` is bit for bit `Kinematics::origin`), plus link-relative offsets.
struct Kin<const L: usize> {
    /// absolute link angles
    angle: [f64; L],
    cs: [V2; L],
    omega: [f64; L],
    origin: [V2; L],
    origin_vel: [V2; L],
    /// `rel[i][k] = o_i - o_k` for link k on the path to link i (zero elsewhere)
    rel: [[V2; L]; L],
    /// centre of mass relative to the link origin, `R(a_i) com_i`
    rc: [V2; L],
    /// centre of mass acceleration at qddot = 0
    com_bias: [V2; L],
}

impl<const L: usize> Kin<L> {
    #[inline(always)]
    fn new<const N: usize, const C: bool>(plan: &Plan, q: &[f64; N], qd: &[f64; N], frames: Option<&Kinematics>) -> Self {
        let th = N - L;
        // every link angle first, so that the sines and cosines are independent of each other
        let mut angle = [0.0; L];
        angle[0] = q[th];
        for i in 1..L {
            angle[i] = angle[plan.parent::<C>(i)] + q[th + i];
        }
        let mut cs = [[1.0, 0.0]; L];
        match frames {
            Some(f) if f.angle.len() == L && (0..L).all(|i| f.angle[i].to_bits() == angle[i].to_bits()) => {
                cs.copy_from_slice(&f.cs);
            }
            _ => {
                let sc = super::trig::sin_cos_lanes(angle);
                for i in 0..L {
                    cs[i] = [sc[i].1, sc[i].0];
                }
            }
        }
        let mut k = Kin {
            angle,
            cs,
            omega: [0.0; L],
            origin: [[0.0; 2]; L],
            origin_vel: [[0.0; 2]; L],
            rel: [[[0.0; 2]; L]; L],
            rc: [[0.0; 2]; L],
            com_bias: [[0.0; 2]; L],
        };
        let mut origin_bias = [[0.0; 2]; L];
        let (o0, v0) = if N == L + 2 { ([q[0], q[1]], [qd[0], qd[1]]) } else { (plan.pin, [0.0, 0.0]) };
        k.origin[0] = o0;
        k.origin_vel[0] = v0;
        k.omega[0] = qd[th];
        for i in 1..L {
            let p = plan.parent::<C>(i);
            let r = rot(k.cs[p], plan.at_parent[i]);
            let wp = k.omega[p];
            k.origin[i] = [k.origin[p][0] + r[0], k.origin[p][1] + r[1]];
            k.origin_vel[i] = [k.origin_vel[p][0] - wp * r[1], k.origin_vel[p][1] + wp * r[0]];
            origin_bias[i] = [origin_bias[p][0] - wp * wp * r[0], origin_bias[p][1] - wp * wp * r[1]];
            k.omega[i] = wp + qd[th + i];
            for j in 0..L {
                if plan.on_path::<C>(p, j) {
                    k.rel[i][j] = [k.rel[p][j][0] + r[0], k.rel[p][j][1] + r[1]];
                }
            }
        }
        for i in 0..L {
            let rc = rot(k.cs[i], plan.com_local[i]);
            let w = k.omega[i];
            k.rc[i] = rc;
            k.com_bias[i] = [origin_bias[i][0] - w * w * rc[0], origin_bias[i][1] - w * w * rc[1]];
        }
        k
    }
}

/// qddot of (q, qdot) under the servo targets and optional extra joint torques: servo torques,
/// contact forces, M qddot = Q - h. With `update`, the contact anchors follow the contact model.
/// False when M is not positive definite.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn accelerations<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    q: &[f64; N],
    qd: &[f64; N],
    targets: &[f64],
    anchors: &mut [Anchor],
    update: bool,
    extra_torque: Option<&[f64]>,
    h: f64,
    qdd: &mut [f64; N],
    mut publish: Option<&mut Publish>,
) -> bool {
    let free = N == L + 2;
    let th = N - L;
    let plan = cx.plan;
    let kin = Kin::<L>::new::<N, C>(plan, q, qd, cx.frames);
    if let Some(p) = publish.as_deref_mut() {
        let (angle, cs, origin) = (&mut p.kin.angle[..L], &mut p.kin.cs[..L], &mut p.kin.origin[..L]);
        angle.copy_from_slice(&kin.angle);
        cs.copy_from_slice(&kin.cs);
        origin.copy_from_slice(&kin.origin);
        if p.detail >= Detail::Velocities {
            p.kin.omega[..L].copy_from_slice(&kin.omega);
            p.kin.origin_vel[..L].copy_from_slice(&kin.origin_vel);
        }
        if p.detail == Detail::Motion {
            let (com, com_vel) = (&mut p.kin.com[..L], &mut p.kin.com_vel[..L]);
            for i in 0..L {
                // `Kinematics::set_link`'s formulas
                let (o, v, w, rc) = (kin.origin[i], kin.origin_vel[i], kin.omega[i], kin.rc[i]);
                com[i] = [o[0] + rc[0], o[1] + rc[1]];
                com_vel[i] = [v[0] - w * rc[1], v[1] + w * rc[0]];
            }
        }
    }

    // the generalized forces Q - h of the servos, joint limits, gravity and velocity terms
    // (t: x and y of a free root, r: the rotational coordinates, r[k] turning link k)
    let mut gen_t = [0.0; 2];
    let mut gen_r = [0.0; L];
    let mut damping = [0.0; L];
    // where a measuring step writes the servos' torques and angles (see `Publish`)
    let mut servo_out = publish.as_deref_mut().map(|p| &mut *p.servo).filter(|sw| sw.fits(L));
    for i in 1..L {
        let c = th + i;
        let (phi, phid) = (q[c], qd[c]);
        let (servo, d_servo) = servo_torque_damping(&cx.servos[i - 1], targets[i - 1], phi, phid);
        if let Some(sw) = servo_out.as_deref_mut() {
            sw.torque[i - 1] = servo;
            sw.angle[i - 1] = phi;
        }
        let (limit, d_limit) = limit_torque_damping(&cx.fig.joints[i - 1], &cx.fig.limit_spring, phi, phid);
        let (passive, d_passive) = cx.fig.joints[i - 1].passive_torque_damping(phi, phid);
        let mut tau = servo + limit + passive;
        if let Some(extra) = extra_torque {
            tau += extra[i - 1];
        }
        gen_r[i] = tau;
        damping[i] = d_servo + d_limit + d_passive;
    }

    // M and the weight and velocity terms, link by link: the centre of mass of link i has the
    // rotational Jacobian columns perp(c_i - o_k), and feels m_i (g - b_i)
    let mut c_rr = [[0.0; L]; L]; // C: the rotational block, upper triangle
    let mut b_t = [[0.0; L]; 2]; // B^T's rows: the x and y rows of M's rotational columns
    for a in 0..L {
        for b in 0..L {
            c_rr[a][b] = plan.ibar[a][b];
        }
        // the implicit damping: h D on the diagonal (D is zero for the root's rotation)
        c_rr[a][a] += h * damping[a];
    }
    for i in 0..L {
        let mi = plan.mass[i];
        let bias = kin.com_bias[i];
        let f = [mi * (cx.field_x - bias[0]), mi * (-cx.gravity - bias[1])];
        let mut col = [[0.0; 2]; L];
        for k in 0..L {
            if plan.on_path::<C>(i, k) {
                let d = [kin.rel[i][k][0] + kin.rc[i][0], kin.rel[i][k][1] + kin.rc[i][1]];
                col[k] = perp(d);
            }
        }
        if free {
            gen_t[0] += f[0];
            gen_t[1] += f[1];
        }
        for a in 0..L {
            if !plan.on_path::<C>(i, a) {
                continue;
            }
            let ca = col[a];
            let sa = [mi * ca[0], mi * ca[1]];
            gen_r[a] += ca[0] * f[0] + ca[1] * f[1];
            if free {
                b_t[0][a] += sa[0];
                b_t[1][a] += sa[1];
            }
            for b in 0..L {
                if b >= a && plan.on_path::<C>(i, b) {
                    c_rr[a][b] += sa[0] * col[b][0] + sa[1] * col[b][1];
                }
            }
        }
    }

    // contact forces, mapped through the points' Jacobians: Q += J_p^T f
    // (link by link, so that each link's frame is a compile-time index)
    let level = cx.terrain.level();
    for link in 0..L {
        let (from, to) = plan.contacts_of[link];
        for &(c, local, point) in &plan.contacts[from..to] {
            let r = rot(kin.cs[link], local);
            let p = [kin.origin[link][0] + r[0], kin.origin[link][1] + r[1]];
            let anchor = &mut anchors[c];
            let w = kin.omega[link];
            let f = if let Some(y0) = level {
                let depth = if p[1] < y0 { Some(y0 - p[1]) } else { None };
                if depth.is_none() && !anchor.active {
                    continue;
                }
                let v = [kin.origin_vel[link][0] - w * r[1], kin.origin_vel[link][1] + w * r[0]];
                contact_force_level(&cx.terrain.ground, depth, p, v, anchor, update)
            } else {
                let known = cx.ground.map(|g| g[point]).filter(|g| g.x.to_bits() == p[0].to_bits());
                let pen = match (known, publish.as_deref_mut()) {
                    (Some(g), _) => cx.terrain.penetration_below(p, g.height),
                    (None, Some(out)) => {
                        let below = cx.terrain.height_near(p[0], &out.ground[point]);
                        out.ground[point] = below;
                        cx.terrain.penetration_below(p, below.height)
                    }
                    (None, None) => cx.terrain.penetration(p),
                };
                if pen.is_none() && !anchor.active {
                    continue;
                }
                let v = [kin.origin_vel[link][0] - w * r[1], kin.origin_vel[link][1] + w * r[0]];
                contact_force(&cx.terrain.ground, pen, p, v, anchor, update)
            };
            if free {
                gen_t[0] += f[0];
                gen_t[1] += f[1];
            }
            for k in 0..L {
                if plan.on_path::<C>(link, k) {
                    let d = [kin.rel[link][k][0] + r[0], kin.rel[link][k][1] + r[1]];
                    gen_r[k] += cross(d, f);
                }
            }
        }
    }

    // the Schur complement S = C - B^T B / m and the reduced forces Q_r - B^T Q_t / m
    let mut s_rr = c_rr;
    let mut rhs = gen_r;
    if free {
        let im = plan.inv_mass;
        for a in 0..L {
            for b in 0..L {
                if b >= a {
                    s_rr[a][b] = c_rr[a][b] - (b_t[0][a] * b_t[0][b] + b_t[1][a] * b_t[1][b]) * im;
                }
            }
            rhs[a] = gen_r[a] - (b_t[0][a] * gen_t[0] + b_t[1][a] * gen_t[1]) * im;
        }
    }
    let mut x = [0.0; L];
    if !solve_spd::<L>(&s_rr, &rhs, &mut x) {
        return false;
    }
    for k in 0..L {
        qdd[th + k] = x[k];
    }
    if free {
        let im = plan.inv_mass;
        for a in 0..2 {
            let mut s = gen_t[a];
            for k in 0..L {
                s -= b_t[a][k] * x[k];
            }
            qdd[a] = s * im;
        }
    }
    true
}

/// Solve `s x = b` for a symmetric `s` given by its upper triangle; false unless `s` is
/// positive definite. Closed form up to 2 x 2, else `s = G D G^T` (G unit lower triangular,
/// D diagonal) through the reciprocals of D, each sum subtracting its latest term last.
#[inline(always)]
fn solve_spd<const R: usize>(s: &[[f64; R]; R], b: &[f64; R], x: &mut [f64; R]) -> bool {
    if R == 1 {
        if !(s[0][0] > 0.0) {
            return false;
        }
        x[0] = b[0] / s[0][0];
        return true;
    }
    if R == 2 {
        let det = s[0][0] * s[1][1] - s[0][1] * s[0][1];
        if !(s[0][0] > 0.0 && det > 0.0) {
            return false;
        }
        let r = 1.0 / det;
        x[0] = (s[1][1] * b[0] - s[0][1] * b[1]) * r;
        x[1] = (s[0][0] * b[1] - s[0][1] * b[0]) * r;
        return true;
    }
    let mut g = [[0.0; R]; R]; // g[i][j] = G_ij (i > j)
    let mut u = [[0.0; R]; R]; // u[i][j] = G_ij D_j
    let mut rd = [0.0; R]; // 1 / D_j
    for j in 0..R {
        let mut d = s[j][j];
        for k in 0..R {
            if k < j {
                d -= u[j][k] * g[j][k];
            }
        }
        if !(d > 0.0) {
            return false;
        }
        let r = 1.0 / d;
        rd[j] = r;
        for i in 0..R {
            if i > j {
                let mut t = s[j][i];
                for k in 0..R {
                    if k < j {
                        t -= u[i][k] * g[j][k];
                    }
                }
                u[i][j] = t;
                g[i][j] = t * r;
            }
        }
    }
    // G z = b, then G^T x = D^-1 z
    let mut z = *b;
    for i in 0..R {
        for k in 0..R {
            if k < i {
                z[i] -= g[i][k] * z[k];
            }
        }
    }
    for i in (0..R).rev() {
        let mut t = z[i] * rd[i];
        for k in (0..R).rev() {
            if k > i {
                t -= g[k][i] * x[k];
            }
        }
        x[i] = t;
    }
    true
}

/// Advance (t, q, qdot) and the anchors by one step of `integrator` (the same arithmetic as
/// `Simulator::step` on the general path). On a fault the state is left part-way.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn step<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    params: &Params,
    step: &mut u64,
    t: &mut f64,
    q: &mut [f64; N],
    qd: &mut [f64; N],
    targets: &[f64],
    anchors: &mut [Anchor],
    publish: Option<&mut Publish>,
) -> Result<(), Fault> {
    let dt = params.dt;
    let h = params.implicit_step();
    match params.integrator {
        Integrator::Euler => {
            let mut qdd = [0.0; N];
            if !accelerations::<N, L, C>(cx, q, qd, targets, anchors, true, None, h, &mut qdd, publish) {
                return Err(Fault::NonFinite);
            }
            for i in 0..N {
                qd[i] += dt * qdd[i];
                q[i] += dt * qd[i];
            }
        }
        Integrator::Rk4 => rk4::<N, L, C>(cx, dt, h, q, qd, targets, anchors, publish)?,
    }
    *step += 1;
    *t = *step as f64 * dt;
    check(q, qd, params.max_speed)
}

/// Classic RK4 on the accelerations with implicit damping over `h` (see the module header);
/// k1 alone updates the anchors, which k2..k4 then read.
#[inline(never)]
fn rk4<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    dt: f64,
    h_implicit: f64,
    q: &mut [f64; N],
    qd: &mut [f64; N],
    targets: &[f64],
    anchors: &mut [Anchor],
    publish: Option<&mut Publish>,
) -> Result<(), Fault> {
    let h = 0.5 * dt;
    let mut qdd = [[0.0; N]; 4];
    let mut qd_k = [[0.0; N]; 3];
    if !accelerations::<N, L, C>(cx, q, qd, targets, anchors, true, None, h_implicit, &mut qdd[0], publish) {
        return Err(Fault::NonFinite);
    }
    for k in 1..4 {
        let w = if k == 3 { dt } else { h };
        let mut q_tmp = [0.0; N];
        let mut qd_tmp = [0.0; N];
        for i in 0..N {
            let qd_prev = if k == 1 { qd[i] } else { qd_k[k - 2][i] };
            q_tmp[i] = q[i] + w * qd_prev;
            qd_tmp[i] = qd[i] + w * qdd[k - 1][i];
            qd_k[k - 1][i] = qd_tmp[i];
        }
        // a blown-up sub-step is a fault here, before it reaches the contact and terrain code
        if !finite(&q_tmp) || !finite(&qd_tmp) {
            return Err(Fault::NonFinite);
        }
        let rest = &mut qdd[k..];
        if !accelerations::<N, L, C>(cx, &q_tmp, &qd_tmp, targets, anchors, false, None, h_implicit, &mut rest[0], None) {
            return Err(Fault::NonFinite);
        }
    }
    let c = dt / 6.0;
    for i in 0..N {
        let v = qd[i] + 2.0 * qd_k[0][i] + 2.0 * qd_k[1][i] + qd_k[2][i];
        let a = qdd[0][i] + 2.0 * qdd[1][i] + 2.0 * qdd[2][i] + qdd[3][i];
        q[i] += c * v;
        qd[i] += c * a;
    }
    Ok(())
}

/// Whether every entry is finite.
#[inline(always)]
pub(super) fn finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// A finite state under the speed limit, or the fault.
#[inline(always)]
pub(super) fn check(q: &[f64], qd: &[f64], max_speed: f64) -> Result<(), Fault> {
    if q.iter().chain(qd).any(|x| !x.is_finite()) {
        return Err(Fault::NonFinite);
    }
    if qd.iter().any(|x| x.abs() > max_speed) {
        return Err(Fault::Runaway);
    }
    Ok(())
}

/// `Simulator::step` on a State.
#[inline(never)]
pub(super) fn step_state<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    params: &Params,
    s: &mut State,
    targets: &[f64],
    publish: Option<&mut Publish>,
) -> Result<(), Fault> {
    // stepped in place (the state's own storage seen as arrays)
    let State { q, qd, step: k, t, anchors, .. } = s;
    let q: &mut [f64; N] = (&mut q[..]).try_into().expect("q has nq entries");
    let qd: &mut [f64; N] = (&mut qd[..]).try_into().expect("qd has nq entries");
    let mut publish = publish;
    if let Some(p) = publish.as_deref_mut() {
        if p.q.len() == N && p.qd.len() == N {
            p.q.copy_from_slice(q);
            p.qd.copy_from_slice(qd);
        }
    }
    let res = step::<N, L, C>(cx, params, k, t, q, qd, targets, anchors, publish.as_deref_mut());
    if let (Ok(()), Some(p)) = (&res, publish) {
        let sw = &mut *p.servo;
        if sw.fits(L) {
            sw.work = super::servo::servo_work(&sw.torque, &sw.angle, q[N - L + 1..].iter().copied());
        }
    }
    res
}

/// `n` steps of `s` under `targets` by `step_state`, each publishing into `publish`, with
/// `after` called after each (given the step's index from 0, its result, and what the step
/// published of the state it started from); `after` breaks to stop. The same steps as `n`
/// calls of `step_state`: only the set-up around them is done once.
pub(super) fn step_states<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    params: &Params,
    s: &mut State,
    targets: &[f64],
    n: usize,
    publish: &mut Publish,
    after: &mut impl FnMut(usize, Result<(), Fault>, &Kinematics, &ServoWork) -> ControlFlow<()>,
) -> ControlFlow<()> {
    for k in 0..n {
        let res = step_state::<N, L, C>(cx, params, s, targets, Some(&mut *publish));
        after(k, res, publish.kin, publish.servo)?;
    }
    ControlFlow::Continue(())
}

/// `Simulator::accelerations` on a State (anchors not updated).
#[inline(never)]
pub(super) fn accelerations_state<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    s: &State,
    anchors: &mut [Anchor],
    targets: &[f64],
    extra_torque: Option<&[f64]>,
) -> Result<Vec<f64>, Fault> {
    let q: [f64; N] = s.q[..].try_into().expect("q has nq entries");
    let qd: [f64; N] = s.qd[..].try_into().expect("qd has nq entries");
    let mut qdd = [0.0; N];
    if !accelerations::<N, L, C>(cx, &q, &qd, targets, anchors, false, extra_torque, 0.0, &mut qdd, None) {
        return Err(Fault::NonFinite);
    }
    Ok(qdd.to_vec())
}

/// The stepping loop of `Simulator::rollout`: one step per row of `targets` (`nt` columns, or
/// one empty row per entry when the figure has no joints), recording the state before each
/// step into `r` and the contact flags its first force evaluation saw. Returns the fault that
/// stopped it, if any; `s` holds the last state.
#[inline(never)]
pub(super) fn rollout<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    params: &Params,
    s: &mut State,
    targets: &[f64],
    nt: usize,
    steps: usize,
    r: &mut Rollout,
) -> Option<(usize, Fault)> {
    let mut q: [f64; N] = s.q[..].try_into().expect("q has nq entries");
    let mut qd: [f64; N] = s.qd[..].try_into().expect("qd has nq entries");
    let (mut k_step, mut t) = (s.step, s.t);
    let mut fault = None;
    for k in 0..steps {
        r.t.push(t);
        r.q.extend_from_slice(&q);
        r.qd.extend_from_slice(&qd);
        let row = &targets[k * nt..(k + 1) * nt];
        let res = step::<N, L, C>(cx, params, &mut k_step, &mut t, &mut q, &mut qd, row, &mut s.anchors, None);
        r.contact.extend(s.anchors.iter().map(|a| a.active as u8));
        if let Err(f) = res {
            fault = Some((k, f));
            break;
        }
    }
    (s.step, s.t) = (k_step, t);
    s.q.copy_from_slice(&q);
    s.qd.copy_from_slice(&qd);
    fault
}
