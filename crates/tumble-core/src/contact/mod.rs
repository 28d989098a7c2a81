//! Penalty ground contact: a one-sided spring-damper along the surface normal and a tangential
//! anchor spring capped by Coulomb friction, in the style of the paper's era.

mod terrain;

pub use terrain::{Below, Ground, Penetration, Terrain, MAX_TERRAIN_COORD, MAX_TERRAIN_POINTS};

use crate::model::V2;

/// The tangential memory of one contact point: where it first touched (and has slid to since).
/// Part of the simulator state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Anchor {
    /// the point penetrated the ground at the last force evaluation
    pub active: bool,
    /// anchor position in the world, m (meaningful when active)
    pub at: V2,
}

/// Contact force on a point at `p` moving with `v`, given its penetration (None when above the
/// ground). With `update`, the anchor is set on first touch, slid when friction saturates, and
/// released when the point leaves the ground.
///
/// ```text
/// f_n = max(0, k d - c v_n)                       (damping never pulls the point down)
/// f_t = -k_t (p - a)·t - c_t v_t,  |f_t| <= mu f_n  (when capped, the anchor a slides so that
///                                                  the spring alone gives the capped force)
/// F   = f_n n + f_t t,   t = (n_y, -n_x)
/// ```
#[inline]
pub fn contact_force(g: &Ground, pen: Option<Penetration>, p: V2, v: V2, anchor: &mut Anchor, update: bool) -> V2 {
    let Some(pen) = pen else {
        if update {
            anchor.active = false;
        }
        return [0.0, 0.0];
    };
    let n = pen.normal;
    let t = [n[1], -n[0]];
    let vn = v[0] * n[0] + v[1] * n[1];
    let vt = v[0] * t[0] + v[1] * t[1];
    let f_n = (g.stiffness * pen.depth - g.damping * vn).max(0.0);
    let a = if anchor.active { anchor.at } else { p };
    let e = (p[0] - a[0]) * t[0] + (p[1] - a[1]) * t[1];
    let mut f_t = -g.tangential_stiffness * e - g.tangential_damping * vt;
    let cap = g.friction * f_n;
    let mut a_new = a;
    if f_t.abs() > cap {
        f_t = cap.copysign(f_t);
        let s = if g.tangential_stiffness > 0.0 { f_t / g.tangential_stiffness } else { 0.0 };
        a_new = [p[0] + t[0] * s, p[1] + t[1] * s];
    }
    if update {
        *anchor = Anchor { active: true, at: a_new };
    }
    [f_n * n[0] + f_t * t[0], f_n * n[1] + f_t * t[1]]
}

/// `contact_force` on level ground (normal (0, 1), tangent (1, 0)), given the penetration
/// depth (None when above the ground): the same equations with the zero terms left out.
#[inline(always)]
pub fn contact_force_level(g: &Ground, depth: Option<f64>, p: V2, v: V2, anchor: &mut Anchor, update: bool) -> V2 {
    let Some(depth) = depth else {
        if update {
            anchor.active = false;
        }
        return [0.0, 0.0];
    };
    let f_n = (g.stiffness * depth - g.damping * v[1]).max(0.0);
    let a = if anchor.active { anchor.at } else { p };
    let mut f_t = -g.tangential_stiffness * (p[0] - a[0]) - g.tangential_damping * v[0];
    let cap = g.friction * f_n;
    let mut a_new = a;
    if f_t.abs() > cap {
        f_t = cap.copysign(f_t);
        let s = if g.tangential_stiffness > 0.0 { f_t / g.tangential_stiffness } else { 0.0 };
        a_new = [p[0] + s, p[1]];
    }
    if update {
        *anchor = Anchor { active: true, at: a_new };
    }
    [f_t, f_n]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pen(d: f64) -> Option<Penetration> {
        Some(Penetration { depth: d, normal: [0.0, 1.0] })
    }

    #[test]
    fn normal_spring_and_one_sided_damping() {
        let g = Ground::default();
        let mut a = Anchor::default();
        let f = contact_force(&g, pen(0.01), [0.0, -0.01], [0.0, 0.0], &mut a, true);
        assert!((f[1] - 1000.0).abs() < 1e-9);
        // leaving fast: damping would pull down, so the force is zero, never negative
        let f = contact_force(&g, pen(0.001), [0.0, -0.001], [0.0, 5.0], &mut a, true);
        assert_eq!(f[1], 0.0);
    }

    #[test]
    fn anchor_set_on_touch_released_on_leaving() {
        let g = Ground::default();
        let mut a = Anchor::default();
        contact_force(&g, pen(0.001), [2.0, -0.001], [0.0, 0.0], &mut a, true);
        assert!(a.active);
        assert_eq!(a.at, [2.0, -0.001]);
        contact_force(&g, None, [2.0, 0.1], [0.0, 0.0], &mut a, true);
        assert!(!a.active);
    }

    #[test]
    fn friction_caps_the_tangential_force_and_slides_the_anchor() {
        let g = Ground { friction: 0.5, ..Ground::default() };
        let mut a = Anchor { active: true, at: [0.0, -0.01] };
        // 10 cm from the anchor: the spring would give 5000 N, friction caps at 0.5 * 1000
        let f = contact_force(&g, pen(0.01), [0.1, -0.01], [0.0, 0.0], &mut a, true);
        assert!((f[0] + 500.0).abs() < 1e-9, "{f:?}");
        assert!((a.at[0] - (0.1 - 500.0 / g.tangential_stiffness)).abs() < 1e-12);
        // below the cap it sticks: the anchor does not move
        let mut b = Anchor { active: true, at: [0.0, -0.01] };
        let f = contact_force(&g, pen(0.01), [0.001, -0.01], [0.0, 0.0], &mut b, true);
        assert!((f[0] + g.tangential_stiffness * 0.001).abs() < 1e-9);
        assert_eq!(b.at, [0.0, -0.01]);
    }

    #[test]
    fn the_level_ground_force_is_the_general_one() {
        let g = Ground { friction: 0.6, ..Ground::default() };
        for (d, p, v, anchor) in [
            (0.01, [0.3, -0.01], [0.2, -0.5], Anchor { active: true, at: [0.29, -0.01] }),
            (0.002, [0.3, -0.002], [3.0, 0.1], Anchor { active: true, at: [0.0, -0.002] }),
            (0.002, [0.3, -0.002], [-3.0, 9.0], Anchor::default()),
        ] {
            let (mut a, mut b) = (anchor, anchor);
            let f = contact_force(&g, pen(d), p, v, &mut a, true);
            let f_level = contact_force_level(&g, Some(d), p, v, &mut b, true);
            assert_eq!(f, f_level);
            assert_eq!(a, b);
        }
        let (mut a, mut b) = (Anchor { active: true, at: [1.0, 0.0] }, Anchor { active: true, at: [1.0, 0.0] });
        assert_eq!(contact_force(&g, None, [1.0, 0.1], [0.0; 2], &mut a, true), contact_force_level(&g, None, [1.0, 0.1], [0.0; 2], &mut b, true));
        assert_eq!(a, b);
    }

    #[test]
    fn without_update_the_anchor_is_left_alone() {
        let g = Ground::default();
        let mut a = Anchor::default();
        contact_force(&g, pen(0.01), [0.0, -0.01], [0.0, 0.0], &mut a, false);
        assert!(!a.active);
    }
}
