//! Several independent states of one figure stepped together, one state per lane: the
//! kernel's step (`accelerations` and the semi-implicit Euler update) written over [`F`], a
//! small array of doubles whose every operation is the same operation on each lane, so that
//! the compiler evaluates the lanes with vector instructions where the machine has them.
//!
//! It is the kernel's arithmetic, lane by lane, in the kernel's order: each lane's results
//! are bit for bit what `kernel::step` gives for that state alone (`Simulator::rollout_batch`'s
//! tests compare them on every figure size, in and out of contact, with saturating servos,
//! joint limits and a lane that faults). Where the kernel branches on a state (a point in the
//! ground or not, a servo saturated or not, a joint past its limit or not) the lanes take both
//! sides and keep, lane by lane, the one the kernel would have taken; where the kernel skips
//! work (a point above the ground and not anchored) the lanes skip it when every lane would.
//! It covers what a batch of rollouts needs: level ground (a profile's lookups stay with the
//! scalar kernel), the semi-implicit Euler integrator, no published observation.

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use super::{Ctx, Plan};
use crate::contact::{Anchor, Ground};
use crate::dynamics::simulator::Params;
use crate::dynamics::state::Fault;
use crate::dynamics::trig::sin_cos_lanes;
use crate::model::{Joint, LimitSpring, Servo, V2};

/// Lanes stepped together: four doubles fill an AVX register, two SSE2 ones.
pub(in crate::dynamics) const LANES: usize = 4;

/// One double per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::dynamics) struct F<const W: usize>(pub [f64; W]);

/// One truth value per lane, as a double's bits (all ones or all zeros), so that choosing
/// between two lanes' values is bitwise arithmetic, not a branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::dynamics) struct Mask<const W: usize>(pub [u64; W]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl<const W: usize> $tr for F<W> {
            type Output = F<W>;
            #[inline(always)]
            fn $f(self, o: F<W>) -> F<W> {
                let mut r = self.0;
                for l in 0..W {
                    r[l] = self.0[l] $op o.0[l];
                }
                F(r)
            }
        }
        impl<const W: usize> $tr<F<W>> for f64 {
            type Output = F<W>;
            #[inline(always)]
            fn $f(self, o: F<W>) -> F<W> {
                F::splat(self) $op o
            }
        }
        impl<const W: usize> $tra for F<W> {
            #[inline(always)]
            fn $fa(&mut self, o: F<W>) {
                *self = *self $op o;
            }
        }
    };
}
lanewise!(Add, add, +, AddAssign, add_assign);
lanewise!(Sub, sub, -, SubAssign, sub_assign);
lanewise!(Mul, mul, *, MulAssign, mul_assign);
lanewise!(Div, div, /, DivAssign, div_assign);

impl<const W: usize> Neg for F<W> {
    type Output = F<W>;
    #[inline(always)]
    fn neg(self) -> F<W> {
        self.map(|x| -x)
    }
}

impl<const W: usize> F<W> {
    #[inline(always)]
    pub fn splat(x: f64) -> F<W> {
        F([x; W])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F<W> {
        let mut r = self.0;
        for v in &mut r {
            *v = f(*v);
        }
        F(r)
    }

    #[inline(always)]
    fn zip(self, o: F<W>, f: impl Fn(f64, f64) -> f64) -> F<W> {
        let mut r = self.0;
        for l in 0..W {
            r[l] = f(self.0[l], o.0[l]);
        }
        F(r)
    }

    #[inline(always)]
    fn test(self, o: F<W>, f: impl Fn(f64, f64) -> bool) -> Mask<W> {
        let mut r = [0u64; W];
        for l in 0..W {
            r[l] = if f(self.0[l], o.0[l]) { !0 } else { 0 };
        }
        Mask(r)
    }

    #[inline(always)]
    fn lt(self, o: F<W>) -> Mask<W> {
        self.test(o, |a, b| a < b)
    }

    #[inline(always)]
    fn gt(self, o: F<W>) -> Mask<W> {
        self.test(o, |a, b| a > b)
    }

    #[inline(always)]
    fn max(self, o: F<W>) -> F<W> {
        self.zip(o, f64::max)
    }

    #[inline(always)]
    fn min(self, o: F<W>) -> F<W> {
        self.zip(o, f64::min)
    }

    #[inline(always)]
    fn abs(self) -> F<W> {
        self.map(f64::abs)
    }
}

impl<const W: usize> Mask<W> {
    #[inline(always)]
    fn holds(self, l: usize) -> bool {
        self.0[l] != 0
    }

    /// `a` where the mask holds, else `b` (bit for bit either).
    #[inline(always)]
    fn select(self, a: F<W>, b: F<W>) -> F<W> {
        let mut r = [0.0; W];
        for l in 0..W {
            r[l] = f64::from_bits((a.0[l].to_bits() & self.0[l]) | (b.0[l].to_bits() & !self.0[l]));
        }
        F(r)
    }

    #[inline(always)]
    fn and(self, o: Mask<W>) -> Mask<W> {
        let mut r = self.0;
        for l in 0..W {
            r[l] &= o.0[l];
        }
        Mask(r)
    }

    #[inline(always)]
    fn or(self, o: Mask<W>) -> Mask<W> {
        let mut r = self.0;
        for l in 0..W {
            r[l] |= o.0[l];
        }
        Mask(r)
    }

    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
}

/// The contact anchors of one point in every lane (`contact::Anchor`'s fields, lane by lane).
#[derive(Clone, Copy, Debug)]
pub(in crate::dynamics) struct Anchors<const W: usize> {
    active: Mask<W>,
    at: [F<W>; 2],
}

impl<const W: usize> Anchors<W> {
    fn get(&self, l: usize) -> Anchor {
        Anchor { active: self.active.holds(l), at: [self.at[0].0[l], self.at[1].0[l]] }
    }

    fn set(&mut self, l: usize, a: Anchor) {
        self.active.0[l] = if a.active { !0 } else { 0 };
        (self.at[0].0[l], self.at[1].0[l]) = (a.at[0], a.at[1]);
    }
}

type V<const W: usize> = [F<W>; 2];

#[inline(always)]
fn rot<const W: usize>(cs: V<W>, v: V2) -> V<W> {
    [cs[0] * F::splat(v[0]) - cs[1] * F::splat(v[1]), cs[1] * F::splat(v[0]) + cs[0] * F::splat(v[1])]
}

#[inline(always)]
fn cross<const W: usize>(a: V<W>, b: V<W>) -> F<W> {
    a[0] * b[1] - a[1] * b[0]
}

/// `servo::servo_torque_damping`, lane by lane.
#[inline(always)]
fn servo_torque_damping<const W: usize>(s: &Servo, target: F<W>, phi: F<W>, phid: F<W>) -> (F<W>, F<W>) {
    let tau = s.kp * (target - phi) - s.kd * phid;
    let kd = F::splat(s.kd);
    let Some(lim) = s.torque_limit else { return (tau, kd) };
    // `servo::torque_bound`
    let (b, slope) = match s.max_speed {
        Some(v) => {
            let pushing = (tau * phid).gt(F::splat(0.0));
            let b = lim * (1.0 - phid.abs() / F::splat(v));
            let positive = b.gt(F::splat(0.0));
            (
                pushing.select(positive.select(b, F::splat(0.0)), F::splat(lim)),
                pushing.select(positive.select(F::splat(lim / v), F::splat(0.0)), F::splat(0.0)),
            )
        }
        None => (F::splat(lim), F::splat(0.0)),
    };
    let saturated = tau.abs().gt(b);
    // `tau.clamp(-b, b)` where saturated (neither is NaN there)
    let clamped = tau.lt(-b).select(-b, tau.gt(b).select(b, tau));
    (saturated.select(clamped, tau), saturated.select(slope, kd))
}

/// `servo::limit_torque_damping`, lane by lane.
#[inline(always)]
fn limit_torque_damping<const W: usize>(j: &Joint, spring: &LimitSpring, phi: F<W>, phid: F<W>) -> (F<W>, F<W>) {
    let zero = F::splat(0.0);
    let Some((lo, hi)) = j.limits else { return (zero, zero) };
    let below = phi.lt(F::splat(lo));
    let above = phi.gt(F::splat(hi));
    if !below.or(above).any() {
        return (zero, zero);
    }
    let low = (spring.stiffness * (F::splat(lo) - phi) - spring.damping * phid).max(zero);
    let high = (spring.stiffness * (F::splat(hi) - phi) - spring.damping * phid).min(zero);
    let tau = below.select(low, above.select(high, zero));
    let pushing = tau.test(zero, |a, b| a != b);
    (tau, pushing.select(F::splat(spring.damping), zero))
}

/// `contact::contact_force_level` for the lanes where `inside` holds (the point is in the
/// ground, `depth` deep); the others get no force and lose their anchor.
#[inline(always)]
fn contact_force_level<const W: usize>(g: &Ground, inside: Mask<W>, depth: F<W>, p: V<W>, v: V<W>, anchor: &mut Anchors<W>) -> V<W> {
    let zero = F::splat(0.0);
    let f_n = (g.stiffness * depth - g.damping * v[1]).max(zero);
    let a = [anchor.active.select(anchor.at[0], p[0]), anchor.active.select(anchor.at[1], p[1])];
    let f_t = -g.tangential_stiffness * (p[0] - a[0]) - g.tangential_damping * v[0];
    let cap = g.friction * f_n;
    let slips = f_t.abs().gt(cap);
    let capped = cap.zip(f_t, f64::copysign);
    let f_t = slips.select(capped, f_t);
    let s = if g.tangential_stiffness > 0.0 { f_t / F::splat(g.tangential_stiffness) } else { zero };
    let a_new = [slips.select(p[0] + s, a[0]), slips.select(p[1], a[1])];
    anchor.at = [inside.select(a_new[0], anchor.at[0]), inside.select(a_new[1], anchor.at[1])];
    anchor.active = inside;
    [inside.select(f_t, zero), inside.select(f_n, zero)]
}

/// `kernel::accelerations` on level ground at height `y0`, lane by lane, with the anchors
/// updated (the first force evaluation of a step) and implicit damping over `h`. The mask
/// says in which lanes M was positive definite (the others' accelerations are not defined).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn accelerations<const N: usize, const L: usize, const C: bool, const W: usize>(
    cx: &Ctx,
    y0: f64,
    q: &[F<W>; N],
    qd: &[F<W>; N],
    targets: &[F<W>],
    anchors: &mut [Anchors<W>],
    h: f64,
    qdd: &mut [F<W>; N],
) -> Mask<W> {
    let free = N == L + 2;
    let th = N - L;
    let plan: &Plan = cx.plan;
    let zero = F::splat(0.0);

    // `Kin::new`
    let mut angle = [zero; L];
    angle[0] = q[th];
    for i in 1..L {
        angle[i] = angle[plan.parent::<C>(i)] + q[th + i];
    }
    let mut cs = [[F::splat(1.0), zero]; L];
    for i in 0..L {
        let sc = sin_cos_lanes(angle[i].0);
        for l in 0..W {
            cs[i][0].0[l] = sc[l].1;
            cs[i][1].0[l] = sc[l].0;
        }
    }
    let mut omega = [zero; L];
    let mut origin = [[zero; 2]; L];
    let mut origin_vel = [[zero; 2]; L];
    let mut rel = [[[zero; 2]; L]; L];
    let mut rc = [[zero; 2]; L];
    let mut com_bias = [[zero; 2]; L];
    let mut origin_bias = [[zero; 2]; L];
    let (o0, v0) = if free { ([q[0], q[1]], [qd[0], qd[1]]) } else { ([F::splat(plan.pin[0]), F::splat(plan.pin[1])], [zero, zero]) };
    origin[0] = o0;
    origin_vel[0] = v0;
    omega[0] = qd[th];
    for i in 1..L {
        let p = plan.parent::<C>(i);
        let r = rot(cs[p], plan.at_parent[i]);
        let wp = omega[p];
        origin[i] = [origin[p][0] + r[0], origin[p][1] + r[1]];
        origin_vel[i] = [origin_vel[p][0] - wp * r[1], origin_vel[p][1] + wp * r[0]];
        origin_bias[i] = [origin_bias[p][0] - wp * wp * r[0], origin_bias[p][1] - wp * wp * r[1]];
        omega[i] = wp + qd[th + i];
        for j in 0..L {
            if plan.on_path::<C>(p, j) {
                rel[i][j] = [rel[p][j][0] + r[0], rel[p][j][1] + r[1]];
            }
        }
    }
    for i in 0..L {
        let c = rot(cs[i], plan.com_local[i]);
        let w = omega[i];
        rc[i] = c;
        com_bias[i] = [origin_bias[i][0] - w * w * c[0], origin_bias[i][1] - w * w * c[1]];
    }

    // the generalized forces of the servos, joint limits, gravity and velocity terms
    let mut gen_t = [zero; 2];
    let mut gen_r = [zero; L];
    let mut damping = [zero; L];
    for i in 1..L {
        let c = th + i;
        let (phi, phid) = (q[c], qd[c]);
        let (servo, d_servo) = servo_torque_damping(&cx.servos[i - 1], targets[i - 1], phi, phid);
        let (limit, d_limit) = limit_torque_damping(&cx.fig.joints[i - 1], &cx.fig.limit_spring, phi, phid);
        let joint = &cx.fig.joints[i - 1];
        let passive = -joint.stiffness * (phi - F::splat(joint.spring_angle)) - joint.damping * phid;
        gen_r[i] = servo + limit + passive;
        damping[i] = d_servo + d_limit + F::splat(joint.damping);
    }

    let mut c_rr = [[zero; L]; L];
    let mut b_t = [[zero; L]; 2];
    for a in 0..L {
        for b in 0..L {
            c_rr[a][b] = F::splat(plan.ibar[a][b]);
        }
        c_rr[a][a] += h * damping[a];
    }
    for i in 0..L {
        let mi = plan.mass[i];
        let bias = com_bias[i];
        let f = [mi * (F::splat(cx.field_x) - bias[0]), mi * (F::splat(-cx.gravity) - bias[1])];
        let mut col = [[zero; 2]; L];
        for k in 0..L {
            if plan.on_path::<C>(i, k) {
                let d = [rel[i][k][0] + rc[i][0], rel[i][k][1] + rc[i][1]];
                col[k] = [-d[1], d[0]];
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

    // contact forces on level ground, mapped through the points' Jacobians
    let ground = &cx.terrain.ground;
    for link in 0..L {
        let (from, to) = plan.contacts_of[link];
        for &(c, local, _) in &plan.contacts[from..to] {
            let r = rot(cs[link], local);
            let p = [origin[link][0] + r[0], origin[link][1] + r[1]];
            let anchor = &mut anchors[c];
            let inside = p[1].lt(F::splat(y0));
            // the kernel's lanes that skip this point: above the ground and not anchored
            let touched = inside.or(anchor.active);
            if !touched.any() {
                continue;
            }
            let w = omega[link];
            let v = [origin_vel[link][0] - w * r[1], origin_vel[link][1] + w * r[0]];
            let depth = F::splat(y0) - p[1];
            let f = contact_force_level(ground, inside, depth, p, v, anchor);
            if free {
                gen_t[0] = touched.select(gen_t[0] + f[0], gen_t[0]);
                gen_t[1] = touched.select(gen_t[1] + f[1], gen_t[1]);
            }
            for k in 0..L {
                if plan.on_path::<C>(link, k) {
                    let d = [rel[link][k][0] + r[0], rel[link][k][1] + r[1]];
                    gen_r[k] = touched.select(gen_r[k] + cross(d, f), gen_r[k]);
                }
            }
        }
    }

    // the Schur complement and the reduced forces
    let mut s_rr = c_rr;
    let mut rhs = gen_r;
    if free {
        let im = plan.inv_mass;
        for a in 0..L {
            for b in 0..L {
                if b >= a {
                    s_rr[a][b] = c_rr[a][b] - (b_t[0][a] * b_t[0][b] + b_t[1][a] * b_t[1][b]) * F::splat(im);
                }
            }
            rhs[a] = gen_r[a] - (b_t[0][a] * gen_t[0] + b_t[1][a] * gen_t[1]) * F::splat(im);
        }
    }
    let mut x = [zero; L];
    let ok = solve_spd::<L, W>(&s_rr, &rhs, &mut x);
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
            qdd[a] = s * F::splat(im);
        }
    }
    ok
}

/// `kernel::solve_spd`, lane by lane: the mask says where `s` is positive definite.
#[inline(always)]
fn solve_spd<const R: usize, const W: usize>(s: &[[F<W>; R]; R], b: &[F<W>; R], x: &mut [F<W>; R]) -> Mask<W> {
    let zero = F::splat(0.0);
    let positive = |v: F<W>| v.gt(zero);
    if R == 1 {
        x[0] = b[0] / s[0][0];
        return positive(s[0][0]);
    }
    if R == 2 {
        let det = s[0][0] * s[1][1] - s[0][1] * s[0][1];
        let r = 1.0 / det;
        x[0] = (s[1][1] * b[0] - s[0][1] * b[1]) * r;
        x[1] = (s[0][0] * b[1] - s[0][1] * b[0]) * r;
        return positive(s[0][0]).and(positive(det));
    }
    let mut ok = Mask([!0; W]);
    let mut g = [[zero; R]; R];
    let mut u = [[zero; R]; R];
    let mut rd = [zero; R];
    for j in 0..R {
        let mut d = s[j][j];
        for k in 0..R {
            if k < j {
                d -= u[j][k] * g[j][k];
            }
        }
        ok = ok.and(positive(d));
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
    ok
}

/// One semi-implicit Euler step of every lane (`kernel::step` with `Integrator::Euler`): the
/// lanes' faults, None where the step is good. A lane that faulted holds what the step left.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(in crate::dynamics) fn step<const N: usize, const L: usize, const C: bool, const W: usize>(
    cx: &Ctx,
    params: &Params,
    y0: f64,
    q: &mut [F<W>; N],
    qd: &mut [F<W>; N],
    targets: &[F<W>],
    anchors: &mut [Anchors<W>],
    clock: &mut [(u64, f64); W],
) -> [Option<Fault>; W] {
    let dt = params.dt;
    let mut qdd = [F::splat(0.0); N];
    let ok = accelerations::<N, L, C, W>(cx, y0, q, qd, targets, anchors, params.implicit_step(), &mut qdd);
    let (q0, qd0) = (*q, *qd);
    for i in 0..N {
        qd[i] += dt * qdd[i];
        q[i] += dt * qd[i];
    }
    let mut faults = [None; W];
    for l in 0..W {
        faults[l] = if !ok.holds(l) {
            // the kernel stops before the update: the lane keeps the state it started from
            for i in 0..N {
                (q[i].0[l], qd[i].0[l]) = (q0[i].0[l], qd0[i].0[l]);
            }
            Some(Fault::NonFinite)
        } else {
            // the kernel counts the step before it checks the state
            clock[l].0 += 1;
            clock[l].1 = clock[l].0 as f64 * dt;
            None
        };
        if faults[l].is_some() {
            continue;
        }
        faults[l] = if (0..N).any(|i| !q[i].0[l].is_finite() || !qd[i].0[l].is_finite()) {
            Some(Fault::NonFinite)
        } else if (0..N).any(|i| qd[i].0[l].abs() > params.max_speed) {
            Some(Fault::Runaway)
        } else {
            None
        };
    }
    faults
}

/// `kernel::rollout` for up to [`LANES`] states at once on level ground at `y0`, each with its
/// own rows of targets (`targets[l]`: `steps` rows of `nt`), recording into `out[l]` what
/// `kernel::rollout` records for that state alone (its fault too). The states hold the last
/// state of each, as `kernel::rollout` leaves them.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(in crate::dynamics) fn rollout<const N: usize, const L: usize, const C: bool>(
    cx: &Ctx,
    params: &Params,
    y0: f64,
    states: &mut [crate::dynamics::State],
    targets: &[&[f64]],
    nt: usize,
    steps: usize,
    out: &mut [crate::dynamics::Rollout],
) {
    const W: usize = LANES;
    let n = states.len();
    assert!(n >= 1 && n <= W && targets.len() == n && out.len() == n, "one to {W} states, each with its targets and its record");
    let nc = states[0].anchors.len();
    // lanes past the states' count step a copy of the first state and are never read
    let lane = |l: usize| l.min(n - 1);
    let mut q = [F::<W>::splat(0.0); N];
    let mut qd = [F::<W>::splat(0.0); N];
    let mut anchors = vec![Anchors { active: Mask([0; W]), at: [F::splat(0.0); 2] }; nc];
    let mut clock = [(0u64, 0.0f64); W];
    for l in 0..W {
        let s = &states[lane(l)];
        for i in 0..N {
            (q[i].0[l], qd[i].0[l]) = (s.q[i], s.qd[i]);
        }
        for c in 0..nc {
            anchors[c].set(l, s.anchors[c]);
        }
        clock[l] = (s.step, s.t);
    }
    let mut live = [false; W];
    live[..n].fill(true);
    let mut row = [F::<W>::splat(0.0); super::MAX_Q];
    let keep = |l: usize, q: &[F<W>; N], qd: &[F<W>; N], anchors: &[Anchors<W>], clock: (u64, f64), s: &mut crate::dynamics::State| {
        for i in 0..N {
            (s.q[i], s.qd[i]) = (q[i].0[l], qd[i].0[l]);
        }
        for (c, a) in anchors.iter().enumerate() {
            s.anchors[c] = a.get(l);
        }
        (s.step, s.t) = clock;
    };
    for k in 0..steps {
        for l in 0..n {
            if live[l] {
                let r = &mut out[l];
                r.t.push(clock[l].1);
                r.q.extend((0..N).map(|i| q[i].0[l]));
                r.qd.extend((0..N).map(|i| qd[i].0[l]));
            }
        }
        for j in 0..nt {
            for l in 0..W {
                row[j].0[l] = targets[lane(l)][k * nt + j];
            }
        }
        let faults = step::<N, L, C, W>(cx, params, y0, &mut q, &mut qd, &row[..nt], &mut anchors, &mut clock);
        let mut any_live = false;
        for l in 0..n {
            if !live[l] {
                continue;
            }
            let r = &mut out[l];
            r.contact.extend(anchors.iter().map(|a| a.active.holds(l) as u8));
            if let Some(f) = faults[l] {
                r.fault = Some((k, f));
                live[l] = false;
                keep(l, &q, &qd, &anchors, clock[l], &mut states[l]);
            }
            any_live |= live[l];
        }
        if !any_live {
            return;
        }
        // a lane no state reads any more (one that faulted, or one past the states' count
        // whose state faulted) steps a copy of a live one, so that it never holds NaN and
        // never makes the other lanes do work they would skip
        let from = (0..n).find(|&l| live[l]).expect("a live lane");
        for l in 0..W {
            if (l >= n || !live[l]) && faults[l].is_some() {
                for i in 0..N {
                    (q[i].0[l], qd[i].0[l]) = (q[i].0[from], qd[i].0[from]);
                }
                for a in anchors.iter_mut() {
                    let at = a.get(from);
                    a.set(l, at);
                }
                clock[l] = clock[from];
            }
        }
    }
    for l in 0..n {
        if live[l] {
            keep(l, &q, &qd, &anchors, clock[l], &mut states[l]);
        }
    }
}
