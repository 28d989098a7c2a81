//! Terrain: a height profile drawn as a polyline of (x, y) vertices, and the ground's material.
//!
//! The polyline runs left to right (x never decreases; equal x draws a vertical wall). Beyond
//! its ends the ground continues level at the end heights. Flat ground at y = 0 is the default.
//! Steps, slopes and pits (an abyss is a deep pit) are drawn in the profile.

use serde::Deserialize;

use crate::error::{ErrorKind, Location, TumbleError};
use crate::model::V2;

/// The penalty ground's material (DESIGN.md section 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// normal stiffness, N/m
    pub stiffness: f64,
    /// normal damping, N s/m (one-sided: it never pulls a point into the ground)
    pub damping: f64,
    /// tangential stiffness of the anchor spring, N/m
    pub tangential_stiffness: f64,
    /// tangential damping, N s/m
    pub tangential_damping: f64,
    /// Coulomb friction coefficient
    pub friction: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            stiffness: 1e5,
            damping: 1000.0,
            tangential_stiffness: 5e4,
            tangential_damping: 700.0,
            friction: 1.0,
        }
    }
}

/// Where a point meets the ground: the penetration depth and the outward surface normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// distance from the point to the surface, m (> 0)
    pub depth: f64,
    /// unit outward normal of the surface at the closest point
    pub normal: V2,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    pub name: String,
    pub description: String,
    /// polyline vertices, x non-decreasing; at least one
    pub points: Vec<V2>,
    pub ground: Ground,
    /// the TOML source it was read from, if any (carried into motion files)
    pub source: String,
    flat: Option<f64>,
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain::flat(0.0)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TerrainFile {
    name: String,
    #[serde(default)]
    description: String,
    points: toml::Spanned<Vec<[f64; 2]>>,
    #[serde(default)]
    ground: Option<GroundFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundFile {
    stiffness: Option<f64>,
    damping: Option<f64>,
    tangential_stiffness: Option<f64>,
    tangential_damping: Option<f64>,
    friction: Option<f64>,
}

impl Terrain {
    /// Level ground at height `y`.
    pub fn flat(y: f64) -> Terrain {
        Terrain {
            name: "flat".into(),
            description: "level ground".into(),
            points: vec![[0.0, y]],
            ground: Ground::default(),
            source: String::new(),
            flat: Some(y),
        }
    }

    /// A terrain from its vertices; refuses an empty list, non-finite values or x going back.
    pub fn from_points(name: &str, points: Vec<V2>, ground: Ground) -> Result<Terrain, TumbleError> {
        if points.is_empty() {
            return Err(TumbleError::new(ErrorKind::Terrain, "a terrain needs at least one point"));
        }
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(TumbleError::new(ErrorKind::Terrain, format!("point {i} is not finite")));
            }
            if i > 0 && p[0] < points[i - 1][0] {
                return Err(TumbleError::new(
                    ErrorKind::Terrain,
                    format!("point {i} goes back in x ({} after {}): x must never decrease", p[0], points[i - 1][0]),
                ));
            }
            if i > 1 && p[0] == points[i - 1][0] && p[0] == points[i - 2][0] {
                return Err(TumbleError::new(
                    ErrorKind::Terrain,
                    format!("points {} to {i} share x = {}: a wall is two points", i - 2, p[0]),
                ));
            }
        }
        let g = ground;
        for (what, v) in [
            ("stiffness", g.stiffness),
            ("damping", g.damping),
            ("tangential_stiffness", g.tangential_stiffness),
            ("tangential_damping", g.tangential_damping),
            ("friction", g.friction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(TumbleError::new(ErrorKind::Terrain, format!("ground {what} must be zero or more")));
            }
        }
        let flat = if points.iter().all(|p| p[1] == points[0][1]) { Some(points[0][1]) } else { None };
        Ok(Terrain {
            name: name.to_string(),
            description: String::new(),
            points,
            ground,
            source: String::new(),
            flat,
        })
    }

    /// Parse a terrain file. `file` names it in error messages.
    pub fn parse(src: &str, file: &str) -> Result<Terrain, TumbleError> {
        let f: TerrainFile =
            toml::from_str(src).map_err(|e| TumbleError::from_toml(ErrorKind::Terrain, file, src, &e))?;
        let d = Ground::default();
        let g = f.ground.unwrap_or(GroundFile {
            stiffness: None,
            damping: None,
            tangential_stiffness: None,
            tangential_damping: None,
            friction: None,
        });
        let ground = Ground {
            stiffness: g.stiffness.unwrap_or(d.stiffness),
            damping: g.damping.unwrap_or(d.damping),
            tangential_stiffness: g.tangential_stiffness.unwrap_or(d.tangential_stiffness),
            tangential_damping: g.tangential_damping.unwrap_or(d.tangential_damping),
            friction: g.friction.unwrap_or(d.friction),
        };
        let span = f.points.span();
        let mut t = Terrain::from_points(&f.name, f.points.into_inner(), ground)
            .map_err(|e| e.at(Some(file), Some(Location::of_offset(src, span.start))))?;
        t.description = f.description;
        t.source = src.to_string();
        Ok(t)
    }

    /// Ground height at x (the highest surface point above x at a wall).
    pub fn height(&self, x: f64) -> f64 {
        if let Some(y) = self.flat {
            return y;
        }
        let p = &self.points;
        let n = p.len();
        if x <= p[0][0] {
            return p[0][1];
        }
        if x >= p[n - 1][0] {
            return p[n - 1][1];
        }
        // first vertex with vx > x
        let i = p.partition_point(|v| v[0] <= x);
        let (a, b) = (p[i - 1], p[i]);
        a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
    }

    /// The height of level ground (a profile whose vertices all share one height), else None.
    #[inline(always)]
    pub fn level(&self) -> Option<f64> {
        self.flat
    }

    /// The penetration of point `pt`, if it is below the surface (y < height(x)).
    ///
    /// Depth and normal come from the closest point of the profile, so a point pushed into the
    /// face of a step is pushed back out of the face, not up through the step.
    #[inline(always)]
    pub fn penetration(&self, pt: V2) -> Option<Penetration> {
        if let Some(y0) = self.flat {
            return if pt[1] < y0 { Some(Penetration { depth: y0 - pt[1], normal: [0.0, 1.0] }) } else { None };
        }
        self.penetration_of_profile(pt)
    }

    /// `penetration` on a profile that is not level.
    #[inline(never)]
    fn penetration_of_profile(&self, pt: V2) -> Option<Penetration> {
        let h = self.height(pt[0]);
        if pt[1] >= h {
            return None;
        }
        // The surface point straight above is at distance h - y, so the closest point lies
        // within that horizontal reach: test the segments (and the level extensions) there.
        let reach = h - pt[1];
        let p = &self.points;
        let n = p.len();
        let mut best = (f64::INFINITY, [0.0, 1.0]);
        let mut consider = |a: V2, b: V2| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let s = if len2 > 0.0 { (((pt[0] - a[0]) * dx + (pt[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let c = [a[0] + s * dx, a[1] + s * dy];
            let (ex, ey) = (c[0] - pt[0], c[1] - pt[1]);
            let d2 = ex * ex + ey * ey;
            if d2 < best.0 {
                let len = len2.sqrt();
                // outward normal of a left-to-right segment is its direction turned left
                let seg_n = if len > 0.0 { [-dy / len, dx / len] } else { [0.0, 1.0] };
                let d = d2.sqrt();
                let normal = if s > 0.0 && s < 1.0 || d < 1e-12 { seg_n } else { [ex / d, ey / d] };
                best = (d2, normal);
            }
        };
        let far = 1e9;
        consider([p[0][0] - far, p[0][1]], p[0]);
        consider(p[n - 1], [p[n - 1][0] + far, p[n - 1][1]]);
        let lo = p.partition_point(|v| v[0] < pt[0] - reach).saturating_sub(1);
        let hi = p.partition_point(|v| v[0] <= pt[0] + reach).min(n - 1);
        for i in lo..hi {
            consider(p[i], p[i + 1]);
        }
        let depth = best.0.sqrt();
        if depth > 0.0 {
            Some(Penetration { depth, normal: best.1 })
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step() -> Terrain {
        Terrain::from_points("step", vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [3.0, 0.5]], Ground::default()).unwrap()
    }

    #[test]
    fn flat_ground_height_and_normal() {
        let t = Terrain::flat(0.25);
        assert_eq!(t.height(-5.0), 0.25);
        let p = t.penetration([3.0, 0.2]).unwrap();
        assert!((p.depth - 0.05).abs() < 1e-15);
        assert_eq!(p.normal, [0.0, 1.0]);
        assert!(t.penetration([3.0, 0.25]).is_none());
    }

    #[test]
    fn slope_normal_is_perpendicular_to_the_surface() {
        let t = Terrain::from_points("slope", vec![[0.0, 0.0], [1.0, 1.0]], Ground::default()).unwrap();
        assert!((t.height(0.5) - 0.5).abs() < 1e-15);
        let p = t.penetration([0.5, 0.4]).unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((p.normal[0] + s).abs() < 1e-12 && (p.normal[1] - s).abs() < 1e-12);
        assert!((p.depth - 0.1 * s).abs() < 1e-12);
        // beyond the ends the ground is level
        assert_eq!(t.height(5.0), 1.0);
        assert_eq!(t.height(-5.0), 0.0);
    }

    #[test]
    fn a_point_pushed_into_a_step_face_is_pushed_back_out_of_the_face() {
        let t = step();
        let p = t.penetration([1.01, 0.2]).unwrap();
        assert!((p.depth - 0.01).abs() < 1e-12, "{p:?}");
        assert_eq!(p.normal, [-1.0, 0.0]);
        // on top of the step, the normal is up
        let p = t.penetration([2.0, 0.49]).unwrap();
        assert_eq!(p.normal, [0.0, 1.0]);
    }

    #[test]
    fn refuses_x_going_back() {
        let e = Terrain::from_points("bad", vec![[0.0, 0.0], [-1.0, 0.0]], Ground::default()).unwrap_err();
        assert!(e.message.contains("goes back"), "{e}");
    }

    #[test]
    fn parses_a_file_and_names_the_line_of_a_fault() {
        let src = "name = \"s\"\npoints = [[0, 0], [2, 1]]\n[ground]\nfriction = 0.5\n";
        let t = Terrain::parse(src, "s.toml").unwrap();
        assert_eq!(t.ground.friction, 0.5);
        assert_eq!(t.height(1.0), 0.5);
        let bad = "name = \"s\"\npoints = [[0, 0], [-2, 1]]\n";
        let e = Terrain::parse(bad, "s.toml").unwrap_err();
        assert_eq!(e.file.as_deref(), Some("s.toml"));
        assert_eq!(e.location.unwrap().line, 2);
    }
}
