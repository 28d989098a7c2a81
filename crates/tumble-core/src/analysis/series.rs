//! The per-sample quantities every analysis reads, computed once from the samples: the
//! orientation (the body link's absolute angle), the centre of mass and its speed, each contact
//! point's position and clearance, contact sets.

use std::f64::consts::TAU;

use super::Samples;
use crate::contact::Terrain;
use crate::dynamics::Kinematics;
use crate::error::TumbleError;
use crate::model::Figure;

/// A set of contact points, bit k for the figure's k-th contact point.
pub(super) type Mask = u64;

pub(super) struct Series {
    pub nq: usize,
    pub t: Vec<f64>,
    /// the body link's absolute angle (theta plus the joint angles down the chain to it), rad
    pub theta: Vec<f64>,
    /// centre of mass x, m
    pub com_x: Vec<f64>,
    /// centre of mass speed, m/s
    pub com_speed: Vec<f64>,
    /// contact point names, in the figure's contact order
    pub names: Vec<String>,
    /// per contact point: world x of every row, m
    pub px: Vec<Vec<f64>>,
    /// per contact point: height above the terrain below it of every row, m
    pub clearance: Vec<Vec<f64>>,
    /// the contact set of every row
    pub mask: Vec<Mask>,
}

impl Series {
    pub fn new(fig: &Figure, terrain: &Terrain, s: &Samples<'_>) -> Result<Series, TumbleError> {
        let nq = fig.nq();
        let cps = fig.contact_points();
        let nc = cps.len();
        let n = s.t.len();
        if n == 0 {
            return Err(TumbleError::input("a motion to analyse needs at least one sample"));
        }
        if nc > Mask::BITS as usize {
            return Err(TumbleError::input(format!("the analysis handles at most {} contact points, the figure has {nc}", Mask::BITS)));
        }
        for (what, len, want) in [("q", s.q.len(), n * nq), ("qd", s.qd.len(), n * nq), ("contact", s.contact.len(), n * nc)] {
            if len != want {
                return Err(TumbleError::input(format!("{what} must have {n} rows of {} values ({want} in all), got {len}", want / n)));
            }
        }
        if let Some(targets) = s.targets {
            let nj = fig.joints.len();
            if targets.len() != n * nj {
                return Err(TumbleError::input(format!("targets must have {n} rows of {nj} values ({} in all), got {}", n * nj, targets.len())));
            }
        }
        if s.t.iter().chain(s.q).chain(s.qd).chain(s.targets.unwrap_or(&[])).any(|v| !v.is_finite()) {
            return Err(TumbleError::input("t, q, qd and targets must be finite"));
        }
        if let Some(i) = (1..n).find(|&i| s.t[i] < s.t[i - 1]) {
            return Err(TumbleError::input(format!("t must never decrease (row {i}: {} after {})", s.t[i], s.t[i - 1])));
        }

        let body = fig.angle_coords(fig.body);
        let mut kin = Kinematics::new(fig);
        let mut series = Series {
            nq,
            t: s.t.to_vec(),
            theta: Vec::with_capacity(n),
            com_x: Vec::with_capacity(n),
            com_speed: Vec::with_capacity(n),
            names: cps.iter().map(|&p| fig.points[p].name.clone()).collect(),
            px: vec![Vec::with_capacity(n); nc],
            clearance: vec![Vec::with_capacity(n); nc],
            mask: Vec::with_capacity(n),
        };
        for i in 0..n {
            let (q, qd) = (&s.q[i * nq..(i + 1) * nq], &s.qd[i * nq..(i + 1) * nq]);
            kin.update(fig, q, qd);
            series.theta.push(body.iter().map(|&c| q[c]).sum());
            let (com, com_vel) = kin.total_com(fig);
            series.com_x.push(com[0]);
            series.com_speed.push(com_vel[0].hypot(com_vel[1]));
            let mut m: Mask = 0;
            for (k, &p) in cps.iter().enumerate() {
                let at = kin.point(fig.points[p].link, fig.points[p].at_local);
                series.px[k].push(at[0]);
                series.clearance[k].push(at[1] - terrain.height(at[0]));
                if s.contact[i * nc + k] != 0 {
                    m |= 1 << k;
                }
            }
            series.mask.push(m);
        }
        Ok(series)
    }

    pub fn rows(&self) -> usize {
        self.t.len()
    }

    /// Time row `i` stands for: from t[i] to t[i + 1] (the last row: none).
    pub fn weight(&self, i: usize) -> f64 {
        if i + 1 < self.t.len() {
            self.t[i + 1] - self.t[i]
        } else {
            0.0
        }
    }

    /// The time span of rows a..b (b exclusive): t[a] to t[b], or to the last row's time.
    pub fn span(&self, a: usize, b: usize) -> [f64; 2] {
        [self.t[a], self.t[b.min(self.rows() - 1)]]
    }

    /// Rotation from row a to row b, turns (counter-clockwise positive).
    pub fn turns(&self, a: usize, b: usize) -> f64 {
        (self.theta[b] - self.theta[a]) / TAU
    }

    pub fn median_dt(&self) -> f64 {
        let mut d: Vec<f64> = self.t.windows(2).map(|w| w[1] - w[0]).collect();
        if d.is_empty() {
            return 0.0;
        }
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn names_of(&self, m: Mask) -> Vec<String> {
        (0..self.names.len()).filter(|k| m & (1 << k) != 0).map(|k| self.names[k].clone()).collect()
    }
}

/// Maximal runs a..b (b exclusive) of rows where `pred` holds.
pub(super) fn runs(n: usize, pred: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for i in 0..n {
        match (pred(i), start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                out.push((a, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, n));
    }
    out
}
