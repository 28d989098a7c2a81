//! Forward kinematics of a planar tree: link frames, centres of mass and their velocities.
//!
//! ```text
//! a_i  = a_p + phi_j            w_i = w_p + phidot_j          (link i hangs from joint j on p)
//! r    = R(a_p) at_j            o_i = o_p + r
//! v_i  = v_p + w_p perp(r)      b_i = b_p - w_p^2 r           (b: acceleration when qddot = 0)
//! c_i  = o_i + R(a_i) com_i,    and likewise for its velocity and b
//! ```
//! `perp(x, y) = (-y, x)`, so `w perp(r)` is the velocity of a point at r rotating at w.

use crate::model::{Figure, Root, V2};

/// R(a) v given cos and sin of a.
#[inline(always)]
pub fn rot(cs: V2, v: V2) -> V2 {
    [cs[0] * v[0] - cs[1] * v[1], cs[1] * v[0] + cs[0] * v[1]]
}

#[inline(always)]
pub fn perp(v: V2) -> V2 {
    [-v[1], v[0]]
}

/// 2-D cross product a x b (a scalar).
#[inline(always)]
pub fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Link frames and centres of mass for one (q, qdot).
#[derive(Debug, Clone, Default)]
pub struct Kinematics {
    /// absolute link angle, rad
    pub angle: Vec<f64>,
    /// (cos, sin) of the link angle
    pub cs: Vec<V2>,
    /// absolute angular velocity, rad/s
    pub omega: Vec<f64>,
    /// link origin (proximal end) in the world, m
    pub origin: Vec<V2>,
    pub origin_vel: Vec<V2>,
    /// origin acceleration when qddot = 0 (centripetal terms), m/s^2
    pub origin_bias: Vec<V2>,
    /// centre of mass in the world
    pub com: Vec<V2>,
    pub com_vel: Vec<V2>,
    pub com_bias: Vec<V2>,
}

impl Kinematics {
    pub fn new(fig: &Figure) -> Self {
        let n = fig.links.len();
        Kinematics {
            angle: vec![0.0; n],
            cs: vec![[1.0, 0.0]; n],
            omega: vec![0.0; n],
            origin: vec![[0.0; 2]; n],
            origin_vel: vec![[0.0; 2]; n],
            origin_bias: vec![[0.0; 2]; n],
            com: vec![[0.0; 2]; n],
            com_vel: vec![[0.0; 2]; n],
            com_bias: vec![[0.0; 2]; n],
        }
    }

    /// Recompute everything for (q, qd).
    #[inline]
    pub fn update(&mut self, fig: &Figure, q: &[f64], qd: &[f64]) {
        let th = fig.theta_index();
        let (o0, v0) = match fig.root {
            Root::Free => ([q[0], q[1]], [qd[0], qd[1]]),
            Root::Pinned { at } => (at, [0.0, 0.0]),
        };
        self.set_link(fig, 0, q[th], qd[th], o0, v0, [0.0, 0.0]);
        for j in &fig.joints {
            let p = j.parent;
            let r = rot(self.cs[p], j.at_parent);
            let wp = self.omega[p];
            let o = [self.origin[p][0] + r[0], self.origin[p][1] + r[1]];
            let v = [self.origin_vel[p][0] - wp * r[1], self.origin_vel[p][1] + wp * r[0]];
            let b = [self.origin_bias[p][0] - wp * wp * r[0], self.origin_bias[p][1] - wp * wp * r[1]];
            let a = self.angle[p] + q[j.coord];
            let w = wp + qd[j.coord];
            self.set_link(fig, j.child, a, w, o, v, b);
        }
    }

    /// Recompute the links' angles, frames, origins and their velocities for (q, qdot): what
    /// point positions and velocities need (centres of mass and bias terms are left stale).
    /// The same arithmetic as `update` for what it computes.
    #[inline]
    pub fn update_velocities(&mut self, fig: &Figure, q: &[f64], qd: &[f64]) {
        let th = fig.theta_index();
        let (o0, v0) = match fig.root {
            Root::Free => ([q[0], q[1]], [qd[0], qd[1]]),
            Root::Pinned { at } => (at, [0.0, 0.0]),
        };
        self.set_frame(0, q[th], o0);
        self.omega[0] = qd[th];
        self.origin_vel[0] = v0;
        for j in &fig.joints {
            let p = j.parent;
            let r = rot(self.cs[p], j.at_parent);
            let wp = self.omega[p];
            let o = [self.origin[p][0] + r[0], self.origin[p][1] + r[1]];
            self.origin_vel[j.child] = [self.origin_vel[p][0] - wp * r[1], self.origin_vel[p][1] + wp * r[0]];
            self.omega[j.child] = wp + qd[j.coord];
            self.set_frame(j.child, self.angle[p] + q[j.coord], o);
        }
    }

    /// Recompute only the links' angles, frames and origins for q: what point positions need
    /// (velocities, centres of mass and bias terms are left stale).
    #[inline]
    pub fn update_positions(&mut self, fig: &Figure, q: &[f64]) {
        let th = fig.theta_index();
        let o0 = match fig.root {
            Root::Free => [q[0], q[1]],
            Root::Pinned { at } => at,
        };
        self.set_frame(0, q[th], o0);
        for j in &fig.joints {
            let p = j.parent;
            let r = rot(self.cs[p], j.at_parent);
            let o = [self.origin[p][0] + r[0], self.origin[p][1] + r[1]];
            self.set_frame(j.child, self.angle[p] + q[j.coord], o);
        }
    }

    #[inline(always)]
    fn set_frame(&mut self, i: usize, a: f64, o: V2) {
        let (s, c) = super::trig::sin_cos(a);
        self.angle[i] = a;
        self.cs[i] = [c, s];
        self.origin[i] = o;
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn set_link(&mut self, fig: &Figure, i: usize, a: f64, w: f64, o: V2, v: V2, b: V2) {
        let (s, c) = super::trig::sin_cos(a);
        let cs = [c, s];
        self.angle[i] = a;
        self.cs[i] = cs;
        self.omega[i] = w;
        self.origin[i] = o;
        self.origin_vel[i] = v;
        self.origin_bias[i] = b;
        let rc = rot(cs, fig.links[i].com_local);
        self.com[i] = [o[0] + rc[0], o[1] + rc[1]];
        self.com_vel[i] = [v[0] - w * rc[1], v[1] + w * rc[0]];
        self.com_bias[i] = [b[0] - w * w * rc[0], b[1] - w * w * rc[1]];
    }

    /// World position of a point given in link `link`'s frame.
    #[inline(always)]
    pub fn point(&self, link: usize, local: V2) -> V2 {
        let r = rot(self.cs[link], local);
        [self.origin[link][0] + r[0], self.origin[link][1] + r[1]]
    }

    /// World velocity of a point given in link `link`'s frame.
    #[inline(always)]
    pub fn point_vel(&self, link: usize, local: V2) -> V2 {
        let r = rot(self.cs[link], local);
        let w = self.omega[link];
        [self.origin_vel[link][0] - w * r[1], self.origin_vel[link][1] + w * r[0]]
    }

    /// Whole-figure centre of mass and its velocity.
    pub fn total_com(&self, fig: &Figure) -> (V2, V2) {
        let (mut c, mut v, mut m) = ([0.0; 2], [0.0; 2], 0.0);
        for (i, l) in fig.links.iter().enumerate() {
            m += l.mass;
            for k in 0..2 {
                c[k] += l.mass * self.com[i][k];
                v[k] += l.mass * self.com_vel[i][k];
            }
        }
        ([c[0] / m, c[1] / m], [v[0] / m, v[1] / m])
    }

    /// Angular momentum about the whole-figure centre of mass, counter-clockwise, kg m^2/s:
    /// `L = sum_i I_i w_i + m_i (c_i - C) x (v_i - V)`.
    pub fn angular_momentum(&self, fig: &Figure) -> f64 {
        let (c, v) = self.total_com(fig);
        fig.links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let r = [self.com[i][0] - c[0], self.com[i][1] - c[1]];
                let u = [self.com_vel[i][0] - v[0], self.com_vel[i][1] - v[1]];
                l.inertia * self.omega[i] + l.mass * cross(r, u)
            })
            .sum()
    }

    /// Kinetic energy, J: `sum_i m_i |v_i|^2 / 2 + I_i w_i^2 / 2`.
    pub fn kinetic_energy(&self, fig: &Figure) -> f64 {
        fig.links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let v = self.com_vel[i];
                0.5 * l.mass * (v[0] * v[0] + v[1] * v[1]) + 0.5 * l.inertia * self.omega[i] * self.omega[i]
            })
            .sum::<f64>()
            + fig
                .joints
                .iter()
                .map(|j| {
                    // the rotor's energy: the joint's rate is the child's spin relative to the parent's
                    let w = self.omega[j.child] - self.omega[j.parent];
                    0.5 * j.armature * w * w
                })
                .sum::<f64>()
    }

    /// Gravitational potential energy, J, zero at y = 0.
    pub fn potential_energy(&self, fig: &Figure, gravity: f64) -> f64 {
        fig.links.iter().enumerate().map(|(i, l)| l.mass * gravity * self.com[i][1]).sum()
    }
}
