//! The equations of motion in reduced coordinates, `M(q) qddot = Q(q, qdot, forces) - h(q, qdot)`.
//!
//! Built from the links' Jacobians. The centre of mass c_i of link i moves with
//! `c_i' = J_i qdot`, whose columns are `(1, 0)` for x, `(0, 1)` for y, and `perp(c_i - o_k)`
//! for each rotational coordinate k on the path from the root to link i (o_k is the pivot that
//! coordinate turns about); the link angle moves with `a_i' = sum of those coordinates' rates`.
//! ```text
//! M = sum_i m_i J_i^T J_i + I_i A_i^T A_i          (A_i: 1 for each rotational k on the path)
//! Q - h = sum_i J_i^T m_i (g - b_i) + tau + sum_c J_c^T F_c
//! ```
//! where b_i is the centre of mass's acceleration at qddot = 0 (kinematics), tau the joint
//! torques on their coordinates and F_c the contact forces at their points.

use super::kinematics::{cross, Kinematics};
use crate::model::{Figure, Root, V2};

/// Which coordinates move each link: precomputed once per figure.
#[derive(Debug, Clone)]
pub struct Topology {
    /// 2 when the root is free (x and y are `q[0]`, `q[1]`), else 0
    pub translational: usize,
    /// per link: (q index, pivot link) of every rotational coordinate on its path from the root;
    /// the pivot link's origin is the point that coordinate turns about
    pub rot_dofs: Vec<Vec<(usize, usize)>>,
}

impl Topology {
    pub fn new(fig: &Figure) -> Self {
        let th = fig.theta_index();
        let mut rot_dofs: Vec<Vec<(usize, usize)>> = vec![Vec::new(); fig.links.len()];
        rot_dofs[0] = vec![(th, 0)];
        for j in &fig.joints {
            let mut d = rot_dofs[j.parent].clone();
            d.push((j.coord, j.child));
            rot_dofs[j.child] = d;
        }
        let translational = match fig.root {
            Root::Free => 2,
            Root::Pinned { .. } => 0,
        };
        Topology { translational, rot_dofs }
    }

    /// Add the generalized force of a world force `f` applied at world point `p` on `link`:
    /// `Q += J_p^T f`.
    #[inline(always)]
    pub fn add_point_force(&self, kin: &Kinematics, link: usize, p: V2, f: V2, gen: &mut [f64]) {
        if self.translational == 2 {
            gen[0] += f[0];
            gen[1] += f[1];
        }
        for &(k, pivot) in &self.rot_dofs[link] {
            let o = kin.origin[pivot];
            gen[k] += cross([p[0] - o[0], p[1] - o[1]], f);
        }
    }
}

/// Fill the mass matrix `m` (n x n, row-major) and add the weights and the velocity terms to
/// `gen`; `field` is (the horizontal field `Params::field_x`, +x, and gravity's magnitude, along
/// -y), m/s^2.
#[inline]
pub fn mass_matrix_and_bias(fig: &Figure, topo: &Topology, kin: &Kinematics, field: [f64; 2], m: &mut [f64], gen: &mut [f64]) {
    let n = gen.len();
    m.iter_mut().for_each(|x| *x = 0.0);
    // Jacobian columns of the centre of mass: (q index, jx, jy, rotational)
    let mut cols: [(usize, f64, f64, bool); 16] = [(0, 0.0, 0.0, false); 16];
    for (i, link) in fig.links.iter().enumerate() {
        let c = kin.com[i];
        let mut nc = 0;
        if topo.translational == 2 {
            cols[0] = (0, 1.0, 0.0, false);
            cols[1] = (1, 0.0, 1.0, false);
            nc = 2;
        }
        for &(k, pivot) in &topo.rot_dofs[i] {
            let o = kin.origin[pivot];
            cols[nc] = (k, -(c[1] - o[1]), c[0] - o[0], true);
            nc += 1;
        }
        let mi = link.mass;
        let ii = link.inertia;
        // m_i (g - b_i): the force the link's weight and its velocity terms apply at c_i
        let b = kin.com_bias[i];
        let fx = mi * (field[0] - b[0]);
        let fy = mi * (-field[1] - b[1]);
        for a in 0..nc {
            let (ka, ax, ay, ra) = cols[a];
            gen[ka] += ax * fx + ay * fy;
            for &(kb, bx, by, rb) in &cols[a..nc] {
                let mut v = mi * (ax * bx + ay * by);
                if ra && rb {
                    v += ii;
                }
                m[ka * n + kb] += v;
                if kb != ka {
                    m[kb * n + ka] += v;
                }
            }
        }
    }
    // a joint's armature: rotor inertia on its own coordinate's diagonal
    for j in &fig.joints {
        m[j.coord * n + j.coord] += j.armature;
    }
}

/// Solve `m x = b` in place (b becomes x) by Cholesky factorization of the symmetric positive
/// definite `m` (destroyed). Returns false if `m` is not positive definite.
#[inline]
pub fn cholesky_solve(m: &mut [f64], b: &mut [f64]) -> bool {
    let n = b.len();
    for j in 0..n {
        let mut d = m[j * n + j];
        for k in 0..j {
            d -= m[j * n + k] * m[j * n + k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= m[i * n + k] * m[j * n + k];
            }
            m[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= m[i * n + k] * b[k];
        }
        b[i] = s / m[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= m[k * n + i] * b[k];
        }
        b[i] = s / m[i * n + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        let mut m = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3).map(|i| (0..3).map(|j| m[i * 3 + j] * x[j]).sum()).collect();
        assert!(cholesky_solve(&mut m, &mut b));
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn cholesky_refuses_an_indefinite_matrix() {
        let mut m = vec![1.0, 2.0, 2.0, 1.0];
        let mut b = vec![1.0, 1.0];
        assert!(!cholesky_solve(&mut m, &mut b));
    }
}
