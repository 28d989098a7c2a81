//! Exact nearest-neighbour and radius queries for SST (`search/sst.rs`), in place of scans over
//! every node and witness (OMPL keeps both in a nearest-neighbour structure; a scan made a run's
//! cost grow with the square of its length).
//!
//! The metric, [`Scale::distance`], is a root-mean-square of per-coordinate differences over
//! ranges that widen as the tree grows, so it is known only at query time. The index is a bucket
//! k-d tree over the raw coordinates whose every node keeps the box of the points that went into
//! it: the box's distance under the query's scale is computed with the same operations in the
//! same order as a point's, each term no larger, so it never exceeds the distance of a point in
//! the box (floating-point rounding is monotone), and pruning on it drops nothing a scan would
//! find. Ties go to the smallest id, as a scan in id order keeps the first: the answers are the
//! scans' own, bit for bit, and so are the plans.
//!
//! Removal takes an id out of its leaf and leaves the boxes as they were (still bounds).

/// The box of the points seen, for scaling distances.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scale {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Scale {
    pub fn grow(&mut self, p: &[f64]) {
        if self.lo.is_empty() {
            self.lo = p.to_vec();
            self.hi = p.to_vec();
        }
        widen(&mut self.lo, &mut self.hi, p);
    }

    /// Root-mean-square of the coordinates' differences over their ranges.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.rms(a.len().min(b.len()), |k| a[k] - b[k])
    }

    /// A lower bound of `distance(q, p)` over every point p in the box [lo, hi]: the same sum,
    /// each coordinate's difference replaced by the query's gap to the box (none inside it).
    fn to_box(&self, q: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
        self.rms(q.len().min(lo.len()), |k| {
            if q[k] < lo[k] {
                lo[k] - q[k]
            } else if q[k] > hi[k] {
                q[k] - hi[k]
            } else {
                0.0
            }
        })
    }

    /// The one sum both share, so that they round alike: `diff(k)` over coordinate k's range,
    /// squared, summed in order over the first `len` coordinates.
    #[inline(always)]
    fn rms(&self, len: usize, diff: impl Fn(usize) -> f64) -> f64 {
        let mut sum = 0.0;
        for k in 0..len {
            let range = self.hi[k] - self.lo[k];
            if range > 0.0 {
                let d = diff(k) / range;
                sum += d * d;
            }
        }
        (sum / len.max(1) as f64).sqrt()
    }
}

/// Widens the box [lo, hi] to hold p.
fn widen(lo: &mut [f64], hi: &mut [f64], p: &[f64]) {
    for ((lo, hi), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(p) {
        *lo = lo.min(x);
        *hi = hi.max(x);
    }
}

/// Where the index reads a point by its id, and how ids rank for [`Index::best_within`].
pub(crate) trait Points {
    fn point(&self, id: usize) -> &[f64];

    /// Whether id `a` ranks above id `b` (a strict total order; by default the smaller id).
    fn wins(&self, a: usize, b: usize) -> bool {
        a < b
    }
}

/// Points to a leaf before it splits.
const BUCKET: usize = 24;

#[derive(Clone, Debug)]
enum Kind {
    Leaf { ids: Vec<usize>, split_at: usize },
    Split { dim: usize, value: f64, left: usize, right: usize },
}

#[derive(Clone, Debug)]
struct Cell {
    kind: Kind,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The highest-ranked id that went into the cell (it may have been removed since: still
    /// a bound on the rank of every id in it).
    top: usize,
}

/// A bucket k-d tree of ids (see the module's documentation).
#[derive(Clone, Debug, Default)]
pub(crate) struct Index {
    cells: Vec<Cell>,
}

fn goes_left(p: &[f64], dim: usize, value: f64) -> bool {
    p[dim] < value
}

impl Index {
    /// The ids held.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.cells.iter().map(|c| if let Kind::Leaf { ids, .. } = &c.kind { ids.len() } else { 0 }).sum()
    }

    pub fn insert(&mut self, id: usize, points: &impl Points, scale: &Scale) {
        let p = points.point(id);
        if self.cells.is_empty() {
            self.cells.push(Cell { kind: Kind::Leaf { ids: vec![id], split_at: BUCKET }, lo: p.to_vec(), hi: p.to_vec(), top: id });
            return;
        }
        let mut at = 0;
        loop {
            let cell = &mut self.cells[at];
            widen(&mut cell.lo, &mut cell.hi, p);
            if points.wins(id, cell.top) {
                cell.top = id;
            }
            match &mut cell.kind {
                Kind::Split { dim, value, left, right } => at = if goes_left(p, *dim, *value) { *left } else { *right },
                Kind::Leaf { ids, split_at } => {
                    ids.push(id);
                    if ids.len() > *split_at {
                        self.split(at, points, scale);
                    }
                    return;
                }
            }
        }
    }

    /// Splits a full leaf at the median of its widest coordinate (in the scale's units); a
    /// leaf that cannot be split (its points alike there) tries again at twice the size.
    fn split(&mut self, at: usize, points: &impl Points, scale: &Scale) {
        let Cell { kind: Kind::Leaf { ids, split_at }, lo, hi, .. } = &mut self.cells[at] else { return };
        let mut dim = 0;
        let mut widest = -1.0;
        for k in 0..lo.len() {
            let range = scale.hi.get(k).zip(scale.lo.get(k)).map_or(0.0, |(h, l)| h - l);
            let w = if range > 0.0 { (hi[k] - lo[k]) / range } else { 0.0 };
            if w > widest {
                (widest, dim) = (w, k);
            }
        }
        let mut values: Vec<f64> = ids.iter().map(|&i| points.point(i)[dim]).filter(|x| !x.is_nan()).collect();
        values.sort_by(f64::total_cmp);
        let value = values.get(values.len() / 2).copied().unwrap_or(f64::NAN);
        let (left, right): (Vec<usize>, Vec<usize>) = ids.iter().partition(|&&i| goes_left(points.point(i), dim, value));
        if left.is_empty() || right.is_empty() {
            *split_at *= 2;
            return;
        }
        let leaf = |ids: Vec<usize>| {
            let mut lo = points.point(ids[0]).to_vec();
            let mut hi = lo.clone();
            let mut top = ids[0];
            for &i in &ids[1..] {
                widen(&mut lo, &mut hi, points.point(i));
                if points.wins(i, top) {
                    top = i;
                }
            }
            Cell { kind: Kind::Leaf { ids, split_at: BUCKET }, lo, hi, top }
        };
        let (l, r) = (self.cells.len(), self.cells.len() + 1);
        self.cells[at].kind = Kind::Split { dim, value, left: l, right: r };
        self.cells.push(leaf(left));
        self.cells.push(leaf(right));
    }

    /// Takes `id` out (its point must be the one it went in with).
    pub fn remove(&mut self, id: usize, points: &impl Points) -> bool {
        let p = points.point(id);
        let mut at = 0;
        while at < self.cells.len() {
            match &mut self.cells[at].kind {
                Kind::Split { dim, value, left, right } => at = if goes_left(p, *dim, *value) { *left } else { *right },
                Kind::Leaf { ids, .. } => {
                    let Some(k) = ids.iter().position(|&i| i == id) else { return false };
                    ids.swap_remove(k);
                    return true;
                }
            }
        }
        false
    }

    /// Visits every id within `radius` of `q` (`distance <= radius`), with its distance, cells
    /// nearest first.
    pub fn within(&self, q: &[f64], radius: f64, points: &impl Points, scale: &Scale, mut visit: impl FnMut(usize, f64)) {
        self.search(q, points, scale, || radius, |id, d| {
            if d <= radius {
                visit(id, d);
            }
        });
    }

    /// The highest-ranked id within `radius` of `q` (`distance <= radius`): cells are visited
    /// the higher-ranked first, and a cell none of whose ids can outrank the one found is
    /// skipped.
    pub fn best_within(&self, q: &[f64], radius: f64, points: &impl Points, scale: &Scale) -> Option<usize> {
        if self.cells.is_empty() {
            return None;
        }
        let mut found: Option<usize> = None;
        let mut stack = vec![0usize];
        while let Some(at) = stack.pop() {
            let cell = &self.cells[at];
            if found.is_some_and(|f| !points.wins(cell.top, f)) || scale.to_box(q, &cell.lo, &cell.hi) > radius {
                continue;
            }
            match &cell.kind {
                Kind::Leaf { ids, .. } => {
                    for &id in ids {
                        if found.is_none_or(|f| points.wins(id, f)) && scale.distance(q, points.point(id)) <= radius {
                            found = Some(id);
                        }
                    }
                }
                &Kind::Split { left, right, .. } => {
                    if points.wins(self.cells[left].top, self.cells[right].top) {
                        stack.push(right);
                        stack.push(left);
                    } else {
                        stack.push(left);
                        stack.push(right);
                    }
                }
            }
        }
        found
    }

    /// The nearest id to `q` and its distance, the smallest id among equals; `None` when the
    /// index is empty or no distance is a number below infinity.
    pub fn nearest(&self, q: &[f64], points: &impl Points, scale: &Scale) -> Option<(f64, usize)> {
        let best = std::cell::Cell::new((f64::INFINITY, usize::MAX));
        self.search(q, points, scale, || best.get().0, |id, d| {
            let (bd, bi) = best.get();
            if d < bd || (d == bd && bi != usize::MAX && id < bi) {
                best.set((d, id));
            }
        });
        let (d, id) = best.get();
        (id != usize::MAX).then_some((d, id))
    }

    /// Depth first, the nearer child first; a cell whose box is farther than `bound()` is
    /// skipped.
    fn search(&self, q: &[f64], points: &impl Points, scale: &Scale, bound: impl Fn() -> f64, mut leaf: impl FnMut(usize, f64)) {
        if self.cells.is_empty() {
            return;
        }
        let mut stack: Vec<(usize, f64)> = vec![(0, scale.to_box(q, &self.cells[0].lo, &self.cells[0].hi))];
        while let Some((at, lb)) = stack.pop() {
            if lb > bound() {
                continue;
            }
            match &self.cells[at].kind {
                Kind::Leaf { ids, .. } => {
                    for &id in ids {
                        leaf(id, scale.distance(q, points.point(id)));
                    }
                }
                &Kind::Split { left, right, .. } => {
                    let dl = scale.to_box(q, &self.cells[left].lo, &self.cells[left].hi);
                    let dr = scale.to_box(q, &self.cells[right].lo, &self.cells[right].hi);
                    if dl <= dr {
                        stack.push((right, dr));
                        stack.push((left, dl));
                    } else {
                        stack.push((left, dl));
                        stack.push((right, dr));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Points, and ranks with many ties.
    struct Flat(Vec<Vec<f64>>, Vec<u32>);

    impl Points for Flat {
        fn point(&self, id: usize) -> &[f64] {
            &self.0[id]
        }

        fn wins(&self, a: usize, b: usize) -> bool {
            self.1[a] > self.1[b] || (self.1[a] == self.1[b] && a < b)
        }
    }

    /// The scans the index replaces.
    fn scan_nearest(q: &[f64], pts: &Flat, live: &[bool], scale: &Scale) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (i, p) in pts.0.iter().enumerate() {
            let d = scale.distance(q, p);
            if live[i] && best.is_none_or(|(bd, _)| d < bd) && d < f64::INFINITY {
                best = Some((d, i));
            }
        }
        best
    }

    /// Random points on a few coarse levels (so that ties and equal coordinates are common),
    /// some removed, queried against scans under a scale that keeps growing.
    #[test]
    fn answers_are_the_scans() {
        for seed in 0..12u64 {
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            let dim = 1 + (seed as usize % 6);
            let levels = [2.0, 5.0, 1000.0][seed as usize % 3];
            let mut pts = Flat(Vec::new(), Vec::new());
            let mut live = Vec::new();
            let mut index = Index::default();
            let mut scale = Scale::default();
            for step in 0..1500 {
                let p: Vec<f64> = (0..dim).map(|k| (rng.random::<f64>() * levels).floor() * (k as f64 + 1.0) / levels).collect();
                scale.grow(&p);
                pts.0.push(p);
                pts.1.push(rng.random_range(0..20));
                live.push(true);
                index.insert(step, &pts, &scale);
                if rng.random::<f64>() < 0.3 {
                    let k = rng.random_range(0..pts.0.len());
                    if live[k] {
                        assert!(index.remove(k, &pts));
                        live[k] = false;
                    }
                }
                let q: Vec<f64> = if rng.random::<f64>() < 0.5 {
                    scale.lo.iter().zip(&scale.hi).map(|(&l, &h)| l + (h - l) * rng.random::<f64>()).collect()
                } else {
                    pts.0[rng.random_range(0..pts.0.len())].clone()
                };
                assert_eq!(index.nearest(&q, &pts, &scale), scan_nearest(&q, &pts, &live, &scale), "seed {seed} step {step}");
                let r = [0.0, 0.05, 0.2, 0.5][step % 4];
                let mut got: Vec<usize> = Vec::new();
                index.within(&q, r, &pts, &scale, |i, _| got.push(i));
                got.sort_unstable();
                let want: Vec<usize> = (0..pts.0.len()).filter(|&i| live[i] && scale.distance(&q, &pts.0[i]) <= r).collect();
                assert_eq!(got, want, "seed {seed} step {step} radius {r}");
                let top = want.iter().copied().reduce(|f, i| if pts.wins(i, f) { i } else { f });
                assert_eq!(index.best_within(&q, r, &pts, &scale), top, "seed {seed} step {step} radius {r}");
            }
            assert_eq!(index.len(), live.iter().filter(|&&l| l).count());
        }
    }

    #[test]
    fn empty_and_alike() {
        let pts = Flat(vec![vec![1.0, 2.0]; 100], vec![0; 100]);
        let mut index = Index::default();
        let mut scale = Scale::default();
        assert_eq!(index.nearest(&[0.0, 0.0], &pts, &scale), None);
        for i in 0..100 {
            scale.grow(&pts.0[i]);
            index.insert(i, &pts, &scale);
        }
        // every point alike: the first id, whatever the leaves did
        assert_eq!(index.nearest(&[0.0, 0.0], &pts, &scale), Some((0.0, 0)));
        assert!(index.remove(0, &pts));
        assert_eq!(index.nearest(&[5.0, 5.0], &pts, &scale), Some((0.0, 1)));
        assert_eq!(index.best_within(&[1.0, 2.0], 0.0, &pts, &scale), Some(1));
    }
}
