//! Terrain: a height profile drawn as a polyline of (x, y) vertices, and the ground's material.
//!
//! The polyline runs left to right (x never decreases; equal x draws a vertical wall). Beyond
//! its ends the ground continues level at the end heights. Flat ground at y = 0 is the default.
//! Steps, slopes and pits (an abyss is a deep pit) are drawn in the profile.

use serde::Deserialize;

use crate::error::{show, ErrorKind, Location, TumbleError};
use crate::model::{Pair, V2};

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

/// The terrain below a point, as last looked up: the point's x, the height there and the
/// segment it lies over (where the next lookup for the same point starts: a point moves
/// little from one step to the next). `Below::default()` knows nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Below {
    pub x: f64,
    pub height: f64,
    segment: usize,
    /// x lies strictly inside the profile's x range, over `segment`
    inside: bool,
}

impl Default for Below {
    fn default() -> Self {
        Below { x: f64::NAN, height: f64::NAN, segment: 0, inside: false }
    }
}

/// Most vertices a terrain may have.
pub const MAX_TERRAIN_POINTS: usize = 100_000;

/// Largest magnitude of a vertex coordinate, m (a thousand kilometres).
pub const MAX_TERRAIN_COORD: f64 = 1e6;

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
    /// where the course starts and ends (`terrain.start`, `terrain.end`) when that is not its
    /// first and last vertex: a closed-loop world's ground reaches further than the course it
    /// perturbs, and its course still ends where the task's does
    span: Option<(f64, f64)>,
    /// the angle from +x of each segment, points[k] to points[k + 1], rad (libm's atan2)
    slopes: Vec<f64>,
    /// where to look for the segment below x: equal cells over the vertices' x range
    index: SegmentIndex,
}

/// Equal cells over [x0, x0 + cells / inv): `first[c]`, the number of vertices with x at or left
/// of cell c's left edge (as computed here), so that the segment below an x in cell c is among
/// the vertices `first[c] ..= first[c + 1]`. Only a place to start: `Terrain::segment_at`
/// checks what it finds against the vertices and falls back to a search of them all, so the
/// index changes no result, however x rounds at a cell's edge.
#[derive(Debug, Clone, Default, PartialEq)]
struct SegmentIndex {
    x0: f64,
    inv: f64,
    first: Vec<u32>,
}

impl SegmentIndex {
    fn new(points: &[V2]) -> SegmentIndex {
        let n = points.len();
        let (x0, x1) = (points[0][0], points[n - 1][0]);
        if n < 8 || !(x1 > x0) {
            // a binary search of a few vertices is as quick
            return SegmentIndex::default();
        }
        let cells = n;
        let inv = cells as f64 / (x1 - x0);
        let first = (0..=cells)
            .map(|c| {
                let edge = x0 + c as f64 / inv;
                points.partition_point(|v| v[0] <= edge) as u32
            })
            .collect();
        SegmentIndex { x0, inv, first }
    }

    /// Vertices `lo..hi` among which the first with vx > x lies, if the index knows.
    #[inline(always)]
    fn window(&self, x: f64) -> Option<(usize, usize)> {
        if self.first.len() < 2 {
            return None;
        }
        let c = ((x - self.x0) * self.inv) as usize;
        let c = c.min(self.first.len() - 2);
        Some((self.first[c] as usize, self.first[c + 1] as usize + 1))
    }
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
    points: toml::Spanned<Vec<toml::Spanned<Pair>>>,
    #[serde(default)]
    ground: Option<GroundFile>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct GroundFile {
    stiffness: Option<toml::Spanned<f64>>,
    damping: Option<toml::Spanned<f64>>,
    tangential_stiffness: Option<toml::Spanned<f64>>,
    tangential_damping: Option<toml::Spanned<f64>>,
    friction: Option<toml::Spanned<f64>>,
}

/// A fault in a list of vertices: the index of the vertex it is about, and the message.
type PointFault = (usize, String);

/// Check a profile's vertices: one at least, at most MAX_TERRAIN_POINTS, every coordinate
/// finite and within MAX_TERRAIN_COORD, x never decreasing, at most two vertices (a wall) per x.
fn check_points(points: &[V2]) -> Result<(), PointFault> {
    if points.is_empty() {
        return Err((0, "a terrain needs at least one point".into()));
    }
    if points.len() > MAX_TERRAIN_POINTS {
        return Err((
            MAX_TERRAIN_POINTS,
            format!("a terrain has at most {MAX_TERRAIN_POINTS} points, got {}", points.len()),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err((i, format!("point {i} is not finite ([{}, {}])", show(p[0]), show(p[1]))));
        }
        if p[0].abs() > MAX_TERRAIN_COORD || p[1].abs() > MAX_TERRAIN_COORD {
            return Err((i, format!("point {i} ([{}, {}]) is beyond {} m", show(p[0]), show(p[1]), show(MAX_TERRAIN_COORD))));
        }
        if i > 0 && p[0] < points[i - 1][0] {
            return Err((
                i,
                format!("point {i} goes back in x ({} after {}): x must never decrease", show(p[0]), show(points[i - 1][0])),
            ));
        }
        if i > 1 && p[0] == points[i - 1][0] && p[0] == points[i - 2][0] {
            return Err((i, format!("points {} to {i} share x = {}: a wall is two points", i - 2, show(p[0]))));
        }
    }
    Ok(())
}

/// Check the ground's material: every value finite and zero or more. The error names the field.
fn check_ground(g: &Ground) -> Result<(), (&'static str, String)> {
    for (what, v) in [
        ("stiffness", g.stiffness),
        ("damping", g.damping),
        ("tangential_stiffness", g.tangential_stiffness),
        ("tangential_damping", g.tangential_damping),
        ("friction", g.friction),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err((what, format!("ground {what} must be zero or more and finite, got {}", show(v))));
        }
    }
    Ok(())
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
            span: None,
            slopes: Vec::new(),
            index: SegmentIndex::default(),
        }
    }

    /// A terrain from its vertices; refuses an empty list, too many vertices, non-finite or
    /// far-off values, x going back, three vertices at one x and a negative or non-finite ground.
    pub fn from_points(name: &str, points: Vec<V2>, ground: Ground) -> Result<Terrain, TumbleError> {
        check_points(&points).map_err(|(_, m)| TumbleError::new(ErrorKind::Terrain, m))?;
        check_ground(&ground).map_err(|(_, m)| TumbleError::new(ErrorKind::Terrain, m))?;
        Ok(Terrain::new_checked(name, points, ground))
    }

    /// Build from vertices and ground that passed the checks: the level height and the
    /// segments' slopes are computed here, once.
    fn new_checked(name: &str, points: Vec<V2>, ground: Ground) -> Terrain {
        let flat = if points.iter().all(|p| p[1] == points[0][1]) { Some(points[0][1]) } else { None };
        let slopes = points.windows(2).map(|w| libm::atan2(w[1][1] - w[0][1], w[1][0] - w[0][0])).collect();
        let index = SegmentIndex::new(&points);
        Terrain {
            index,
            name: name.to_string(),
            description: String::new(),
            points,
            ground,
            source: String::new(),
            flat,
            span: None,
            slopes,
        }
    }

    /// The x where the course starts (`terrain.start`): its first vertex's, unless `with_span`
    /// set it.
    pub fn start(&self) -> f64 {
        self.span.map_or(self.points[0][0], |s| s.0)
    }

    /// The x where the course ends (`terrain.end`): its last vertex's, unless `with_span` set it.
    pub fn end(&self) -> f64 {
        self.span.map_or(self.points[self.points.len() - 1][0], |s| s.1)
    }

    /// The same ground, its course starting and ending at `start` and `end` (another terrain's
    /// course, when this ground extends it).
    pub fn with_span(mut self, start: f64, end: f64) -> Terrain {
        self.span = Some((start, end));
        self
    }

    /// Parse a terrain file. `file` names it in error messages; a fault in a vertex points at
    /// that vertex, a fault in the ground at its field.
    pub fn parse(src: &str, file: &str) -> Result<Terrain, TumbleError> {
        TumbleError::check_source_size(ErrorKind::Terrain, file, src)?;
        let f: TerrainFile =
            toml::from_str(src).map_err(|e| TumbleError::from_toml(ErrorKind::Terrain, file, src, &e))?;
        let at = |span: std::ops::Range<usize>, m: String| {
            TumbleError::new(ErrorKind::Terrain, m).at(Some(file), Some(Location::of_offset(src, span.start)))
        };
        let d = Ground::default();
        let g = f.ground.unwrap_or_default();
        let value = |v: &Option<toml::Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());
        let ground = Ground {
            stiffness: value(&g.stiffness, d.stiffness),
            damping: value(&g.damping, d.damping),
            tangential_stiffness: value(&g.tangential_stiffness, d.tangential_stiffness),
            tangential_damping: value(&g.tangential_damping, d.tangential_damping),
            friction: value(&g.friction, d.friction),
        };
        let points_span = f.points.span();
        let spanned = f.points.into_inner();
        let points: Vec<V2> = spanned.iter().map(|p| p.get_ref().0).collect();
        check_points(&points).map_err(|(i, m)| {
            let span = spanned.get(i).map_or(points_span.clone(), |p| p.span());
            at(span, m)
        })?;
        check_ground(&ground).map_err(|(what, m)| {
            let field = match what {
                "stiffness" => &g.stiffness,
                "damping" => &g.damping,
                "tangential_stiffness" => &g.tangential_stiffness,
                "tangential_damping" => &g.tangential_damping,
                _ => &g.friction,
            };
            at(field.as_ref().map_or(0..0, |s| s.span()), m)
        })?;
        let mut t = Terrain::new_checked(&f.name, points, ground);
        t.description = f.description;
        t.source = src.to_string();
        Ok(t)
    }

    /// The segment below x, points[k] to points[k + 1], or None on the level extensions beyond
    /// the ends (and for NaN). At a wall's x it is the segment right of the wall.
    #[inline]
    fn segment_at(&self, x: f64) -> Option<usize> {
        let p = &self.points;
        let n = p.len();
        if !(x > p[0][0] && x < p[n - 1][0]) {
            return None;
        }
        // the first vertex with vx > x: 1 ..= n - 1, as p[0].x < x < p[n - 1].x; the index
        // gives a window to look in, whose answer is kept only if the vertices confirm it
        if let Some((lo, hi)) = self.index.window(x) {
            let hi = hi.min(n);
            if lo < hi {
                let i = lo + p[lo..hi].partition_point(|v| v[0] <= x);
                if i >= 1 && i < n && p[i - 1][0] <= x && p[i][0] > x {
                    return Some(i - 1);
                }
            }
        }
        Some(p.partition_point(|v| v[0] <= x) - 1)
    }

    /// Ground height at x (the highest surface point above x at a wall). Total: the end heights
    /// beyond the ends (infinities included); for a NaN x, NaN on a profile and the height of
    /// level ground, which is the same for every x.
    pub fn height(&self, x: f64) -> f64 {
        if let Some(y) = self.flat {
            return y;
        }
        if x.is_nan() {
            return x;
        }
        let p = &self.points;
        match self.segment_at(x) {
            Some(k) => self.on_segment(k, x),
            None if x <= p[0][0] => p[0][1],
            None => p[p.len() - 1][1],
        }
    }

    /// `height(x)`, bit for bit, starting from where the last lookup for the same point found
    /// the segment below it (`last`); the lookup's own result, for the next one.
    #[inline]
    pub fn height_near(&self, x: f64, last: &Below) -> Below {
        let p = &self.points;
        let n = p.len();
        let k = last.segment;
        // the segment `segment_at` would find: the last vertex at or left of x, strictly
        // inside the profile's x range
        if self.flat.is_none() && k + 1 < n && p[k][0] <= x && x < p[k + 1][0] && x > p[0][0] && x < p[n - 1][0] {
            return Below { x, height: self.on_segment(k, x), segment: k, inside: true };
        }
        match (self.flat, x.is_nan()) {
            (None, false) => match self.segment_at(x) {
                Some(s) => Below { x, height: self.on_segment(s, x), segment: s, inside: true },
                None => Below { x, height: self.height(x), segment: k, inside: false },
            },
            _ => Below { x, height: self.height(x), segment: k, inside: false },
        }
    }

    /// The height at x of segment k (points[k] to points[k + 1]).
    #[inline(always)]
    fn on_segment(&self, k: usize, x: f64) -> f64 {
        let (a, b) = (self.points[k], self.points[k + 1]);
        a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
    }

    /// `slope(below.x)`, bit for bit, from a lookup's result (no search).
    #[inline]
    pub fn slope_below(&self, below: &Below) -> f64 {
        if self.flat.is_some() {
            0.0
        } else if below.x.is_nan() {
            below.x
        } else if below.inside {
            self.slopes[below.segment]
        } else {
            0.0
        }
    }

    /// The angle from +x of the ground below x (rad): the segment's, precomputed; 0 beyond the
    /// ends, where the ground is level; at a wall's x, that of the segment right of the wall.
    /// For a NaN x, NaN on a profile and 0 on level ground.
    pub fn slope(&self, x: f64) -> f64 {
        if self.flat.is_some() {
            return 0.0;
        }
        if x.is_nan() {
            return x;
        }
        match self.segment_at(x) {
            Some(k) => self.slopes[k],
            None => 0.0,
        }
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
        self.penetration_of_profile(pt, self.height(pt[0]))
    }

    /// `penetration` of a point on a profile that is not level, given `h = height(pt.x)` (as
    /// measured already by the caller); the same answer as `penetration(pt)`.
    #[inline(always)]
    pub fn penetration_below(&self, pt: V2, h: f64) -> Option<Penetration> {
        debug_assert!(self.flat.is_none());
        self.penetration_of_profile(pt, h)
    }

    /// `penetration` on a profile that is not level, `h` the height below the point.
    #[inline(never)]
    fn penetration_of_profile(&self, pt: V2, h: f64) -> Option<Penetration> {
        // above or on the surface, or NaN anywhere: no contact
        if pt[1].is_nan() || h.is_nan() || pt[1] >= h {
            return None;
        }
        if !pt[0].is_finite() {
            // infinitely far out, on a level extension
            return Some(Penetration { depth: h - pt[1], normal: [0.0, 1.0] });
        }
        // The surface point straight above is at distance h - y, so the closest point lies
        // within that horizontal reach: test the segments (and the level extensions) there.
        let reach = h - pt[1];
        let p = &self.points;
        let n = p.len();
        let mut best = (f64::INFINITY, [0.0, 1.0]);
        // the closest point `c` of a piece of the surface, inside it or at one of its ends,
        // and the piece's outward normal
        let mut offer = |c: V2, inside: bool, piece_n: V2| {
            let (ex, ey) = (c[0] - pt[0], c[1] - pt[1]);
            let d2 = ex * ex + ey * ey;
            if d2 < best.0 {
                let d = d2.sqrt();
                let normal = if inside || d < 1e-12 { piece_n } else { [ex / d, ey / d] };
                best = (d2, normal);
            }
        };
        // The level extensions beyond the ends are rays, and the closest point of a level ray
        // is taken directly: straight above or below the point while it is over the ray, else
        // the ray's end. (As segments 1e9 m long, `a + s (b - a)` lost about 1e-7 m of x.)
        let (first, last) = (p[0], p[n - 1]);
        offer(if pt[0] < first[0] { [pt[0], first[1]] } else { first }, pt[0] < first[0], [0.0, 1.0]);
        offer(if pt[0] > last[0] { [pt[0], last[1]] } else { last }, pt[0] > last[0], [0.0, 1.0]);
        let mut consider = |a: V2, b: V2| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let s = if len2 > 0.0 { (((pt[0] - a[0]) * dx + (pt[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let len = len2.sqrt();
            // outward normal of a left-to-right segment is its direction turned left
            let seg_n = if len > 0.0 { [-dy / len, dx / len] } else { [0.0, 1.0] };
            offer([a[0] + s * dx, a[1] + s * dy], s > 0.0 && s < 1.0, seg_n);
        };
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
    fn the_segment_index_finds_what_a_search_of_every_vertex_finds() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..40 {
            // uneven spacing, walls (two vertices at one x), long flat stretches
            let mut x = 0.0;
            let mut pts = vec![];
            for k in 0..(8 + case * 7) {
                let wall = k > 0 && rng.random::<f64>() < 0.15 && pts.last().map_or(true, |p: &V2| p[0] != x);
                if !wall {
                    x += if rng.random::<f64>() < 0.2 { 5.0 * rng.random::<f64>() } else { 0.01 + 0.3 * rng.random::<f64>() };
                }
                pts.push([x, rng.random::<f64>() - 0.5]);
            }
            let t = Terrain::from_points("t", pts.clone(), Ground::default()).unwrap();
            let (a, b) = (pts[0][0], pts[pts.len() - 1][0]);
            let mut queries: Vec<f64> = (0..2000).map(|_| a - 1.0 + (b - a + 2.0) * rng.random::<f64>()).collect();
            // every vertex's x, and the floats either side of it
            for p in &pts {
                queries.extend([p[0], f64::from_bits(p[0].to_bits() + 1), f64::from_bits(p[0].to_bits().saturating_sub(1))]);
            }
            // a lookup from where the last one ended (a point moving along), or from nowhere
            let mut last = Below::default();
            for x in queries {
                let want = if x > a && x < b { Some(pts.partition_point(|v| v[0] <= x) - 1) } else { None };
                assert_eq!(t.segment_at(x), want, "case {case} at x = {x}");
                for from in [last, Below::default()] {
                    let near = t.height_near(x, &from);
                    assert_eq!((near.x.to_bits(), near.height.to_bits()), (x.to_bits(), t.height(x).to_bits()), "case {case} at x = {x}");
                    assert_eq!(t.slope_below(&near).to_bits(), t.slope(x).to_bits(), "case {case} at x = {x}");
                }
                let step = x + 0.02 * (rng.random::<f64>() - 0.5);
                last = t.height_near(step, &t.height_near(x, &last));
                assert_eq!(last.height.to_bits(), t.height(step).to_bits(), "case {case} at x = {step}");
            }
        }
        let flat = Terrain::flat(0.3);
        assert_eq!(flat.height_near(2.0, &Below::default()).height, 0.3);
        assert_eq!(flat.slope_below(&flat.height_near(2.0, &Below::default())), 0.0);
        let t = Terrain::from_points("t", vec![[0.0, 0.0], [1.0, 1.0]], Ground::default()).unwrap();
        assert!(t.slope_below(&t.height_near(f64::NAN, &Below::default())).is_nan());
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
    fn beyond_the_ends_the_ground_is_exactly_level() {
        // The extensions are taken as rays: a point over one meets the same depth, to the bit,
        // as on flat ground at the end's height, however far out (as 1e9-m segments they were
        // off by up to 1e-7 m).
        let t = Terrain::from_points("t", vec![[0.25, 0.1], [1.0, 0.3], [2.0, 0.3], [2.5, -0.2]], Ground::default()).unwrap();
        let (left, right) = (Terrain::flat(0.1), Terrain::flat(-0.2));
        for &x in &[-1e6, -3.0, -0.3, -0.01, 0.2] {
            for &y in &[0.09, 0.05, 0.0999999] {
                let (a, b) = (t.penetration([x, y]).unwrap(), left.penetration([x, y]).unwrap());
                assert_eq!((a.depth.to_bits(), a.normal), (b.depth.to_bits(), b.normal), "x = {x}, y = {y}");
            }
        }
        for &x in &[2.6, 3.0, 17.0, 1e6] {
            let (a, b) = (t.penetration([x, -0.21]).unwrap(), right.penetration([x, -0.21]).unwrap());
            assert_eq!((a.depth.to_bits(), a.normal), (b.depth.to_bits(), b.normal), "x = {x}");
        }
        // under the end's corner, over the ray, the ray is nearer than the slope beside it
        let p = t.penetration([0.24, 0.08]).unwrap();
        assert_eq!((p.depth.to_bits(), p.normal), ((0.1f64 - 0.08).to_bits(), [0.0, 1.0]));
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

    #[test]
    fn a_nan_x_gives_nan_height_and_slope_not_a_panic() {
        let t = Terrain::from_points("t", vec![[0.0, 0.0], [1.0, 1.0]], Ground::default()).unwrap();
        assert!(t.height(f64::NAN).is_nan());
        assert!(t.slope(f64::NAN).is_nan());
        assert!(t.penetration([f64::NAN, -1.0]).is_none());
        assert!(t.penetration([0.5, f64::NAN]).is_none());
        // level ground has one height and slope for every x
        let f = Terrain::flat(0.25);
        assert_eq!((f.height(f64::NAN), f.slope(f64::NAN)), (0.25, 0.0));
    }

    #[test]
    fn infinite_x_clamps_to_the_end_segments() {
        let t = step();
        assert_eq!(t.height(f64::INFINITY), 0.5);
        assert_eq!(t.height(f64::NEG_INFINITY), 0.0);
        assert_eq!((t.slope(f64::INFINITY), t.slope(f64::NEG_INFINITY)), (0.0, 0.0));
        let p = t.penetration([f64::INFINITY, 0.25]).unwrap();
        assert_eq!((p.depth, p.normal), (0.25, [0.0, 1.0]));
        assert!(t.penetration([f64::NEG_INFINITY, 0.25]).is_none());
        // an infinitely deep point does not panic either
        assert!(t.penetration([2.0, f64::NEG_INFINITY]).is_some());
    }

    #[test]
    fn each_segment_slope_is_precomputed_with_libm() {
        let t = Terrain::from_points("r", vec![[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.0, 3.0], [5.0, 2.0]], Ground::default())
            .unwrap();
        assert_eq!(t.slopes.len(), 4);
        assert_eq!(t.slope(1.5).to_bits(), libm::atan2(1.0, 1.0).to_bits());
        assert_eq!(t.slope(0.5), 0.0);
        // at the wall's x: the segment right of the wall
        assert_eq!(t.slope(2.0).to_bits(), libm::atan2(-1.0, 3.0).to_bits());
        assert_eq!(t.slope(9.0), 0.0);
    }

    #[test]
    fn a_bad_vertex_is_located_at_its_own_line() {
        let src = "name = \"s\"\npoints = [\n  [0, 0],\n  [2, 1],\n  [1, nan],\n]\n";
        let e = Terrain::parse(src, "s.toml").unwrap_err();
        assert_eq!(e.location, Some(Location { line: 5, col: 3 }), "{e}");
        assert!(e.message.contains("point 2 is not finite"), "{e}");
        let back = "name = \"s\"\npoints = [\n  [0, 0],\n  [2, 1],\n  [1, 0],\n]\n";
        let e = Terrain::parse(back, "s.toml").unwrap_err();
        assert_eq!(e.location.unwrap().line, 5, "{e}");
        assert!(e.message.contains("goes back"), "{e}");
    }

    #[test]
    fn an_empty_terrain_is_refused() {
        let e = Terrain::parse("name = \"e\"\npoints = []\n", "e.toml").unwrap_err();
        assert_eq!(e.to_string(), "e.toml:2:10: a terrain needs at least one point");
        assert!(Terrain::from_points("e", vec![], Ground::default()).is_err());
    }

    #[test]
    fn nan_and_infinite_literals_are_refused_anywhere() {
        for (src, words) in [
            ("name = \"n\"\npoints = [[nan, 0]]\n", "point 0 is not finite"),
            ("name = \"n\"\npoints = [[0, -inf]]\n", "point 0 is not finite"),
            ("name = \"n\"\npoints = [[0, 0]]\n[ground]\nfriction = nan\n", "ground friction"),
            ("name = \"n\"\npoints = [[0, 0]]\n[ground]\nstiffness = inf\n", "ground stiffness"),
            ("name = \"n\"\npoints = [[0, 0]]\n[ground]\ndamping = -1\n", "ground damping"),
        ] {
            let e = Terrain::parse(src, "n.toml").unwrap_err();
            assert!(e.message.contains(words), "{src:?}: {e}");
            assert!(e.location.is_some(), "{e}");
        }
        let e = Terrain::parse("name = \"n\"\npoints = [[0, 0]]\n[ground]\nfriction = nan\n", "n.toml").unwrap_err();
        assert_eq!(e.location, Some(Location { line: 4, col: 12 }));
    }

    #[test]
    fn absurd_sizes_and_coordinates_are_refused_with_the_limit() {
        let many: Vec<V2> = (0..=MAX_TERRAIN_POINTS).map(|i| [i as f64 * 1e-3, 0.0]).collect();
        let e = Terrain::from_points("m", many, Ground::default()).unwrap_err();
        assert!(e.message.contains("at most 100000 points"), "{e}");
        let e = Terrain::parse("name = \"far\"\npoints = [[0, 0], [1e300, 0]]\n", "far.toml").unwrap_err();
        assert!(e.message.contains("beyond"), "{e}");
        let big = format!("name = \"big\"\n# {}\npoints = [[0, 0]]\n", "x".repeat(crate::error::MAX_SOURCE_BYTES));
        let e = Terrain::parse(&big, "big.toml").unwrap_err();
        assert!(e.message.contains("the limit is"), "{e}");
    }

    #[test]
    fn syntax_errors_wrong_types_and_unknown_fields_are_one_line_with_a_place() {
        for (src, line, words) in [
            ("name = \"s\"\npoints = [[0.0, 0.0]\n", 2, "unclosed array"),
            ("name = \"s\"\npoints = [[0.0, \"a\"]]\n", 2, "invalid type"),
            ("name = \"s\"\npoints = [[0.0, 0.0, 1.0]]\n", 2, "invalid length 3, expected an array of two numbers"),
            ("name = \"s\"\npoints = [[0.0]]\n", 2, "invalid length 1"),
            ("name = \"s\"\npoints = [[0, 0]]\n[ground]\nfrction = 1.0\n", 4, "did you mean `friction`?"),
            ("name = \"s\"\npointz = [[0, 0]]\n", 2, "did you mean `points`?"),
            ("name = \"s\"\npoints = [[0, 99999999999999999999]]\n", 2, ""),
        ] {
            let e = Terrain::parse(src, "s.toml").unwrap_err();
            let text = e.to_string();
            assert!(!text.contains('\n'), "{text}");
            assert!(text.starts_with(&format!("s.toml:{line}:")), "{src:?}: {text}");
            assert!(text.contains(words), "{src:?}: {text}");
        }
        let e = Terrain::parse("points = [[0, 0]]\n", "s.toml").unwrap_err();
        assert!(e.message.contains("missing field `name`"), "{e}");
    }
}
