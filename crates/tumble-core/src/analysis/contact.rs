//! Contact timelines: each contact point's intervals in contact, the flights (no point in
//! contact for at least `min_flight`) and the stances between them.

use serde::Serialize;

use super::series::{runs, Mask, Series};

/// One contact point's timeline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointContact {
    pub name: String,
    /// [start, end] of every interval in contact, s
    pub intervals: Vec<[f64; 2]>,
    /// time in contact, s
    pub time: f64,
    /// share of the motion's duration in contact
    pub share: f64,
    /// the lowest height above the terrain the point reached, m (negative: it penetrated)
    pub min_clearance: f64,
}

/// A flight: no point in contact from `t0` (the first airborne sample) to `t1` (the landing).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flight {
    pub t0: f64,
    pub t1: f64,
    pub duration: f64,
    /// turns of the orientation from t0 to t1, counter-clockwise positive
    pub rotation: f64,
    /// the centre of mass's x displacement from t0 to t1, m
    pub travel: f64,
    /// the points in contact just before take-off (None: the motion starts in the air)
    pub takeoff: Option<Vec<String>>,
    /// the points the flight lands on (None: the motion ends in the air)
    pub landing: Option<Vec<String>>,
    /// rows a..b (b exclusive) of the samples
    #[serde(skip)]
    pub rows: (usize, usize),
    #[serde(skip)]
    pub takeoff_mask: Option<Mask>,
    #[serde(skip)]
    pub landing_mask: Option<Mask>,
}

impl Flight {
    /// Took off and landed within the motion.
    pub fn complete(&self) -> bool {
        self.takeoff_mask.is_some() && self.landing_mask.is_some()
    }
}

/// What lies between flights: rows in contact, and any bounces among them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stance {
    pub t0: f64,
    pub t1: f64,
    /// every point in contact at some time in the stance
    pub support: Vec<String>,
    #[serde(skip)]
    pub rows: (usize, usize),
    #[serde(skip)]
    pub mask: Mask,
}

pub(super) fn per_point(s: &Series) -> Vec<PointContact> {
    let n = s.rows();
    let duration = s.t[n - 1] - s.t[0];
    (0..s.names.len())
        .map(|k| {
            let bit = 1 << k;
            let intervals: Vec<[f64; 2]> = runs(n, |i| s.mask[i] & bit != 0).into_iter().map(|(a, b)| s.span(a, b)).collect();
            let time: f64 = (0..n).filter(|&i| s.mask[i] & bit != 0).map(|i| s.weight(i)).fold(0.0, |a, w| a + w);
            PointContact {
                name: s.names[k].clone(),
                intervals,
                time,
                share: if duration > 0.0 { time / duration } else { 0.0 },
                min_clearance: s.clearance[k].iter().copied().fold(f64::INFINITY, f64::min),
            }
        })
        .collect()
}

/// The flights, and the number of airborne runs too short to be one. A figure without contact
/// points has neither: it never takes off.
pub(super) fn flights(s: &Series, min_flight: f64) -> (Vec<Flight>, usize) {
    let n = s.rows();
    if s.names.is_empty() {
        return (Vec::new(), 0);
    }
    let mut out = Vec::new();
    let mut bounces = 0;
    for (a, b) in runs(n, |i| s.mask[i] == 0) {
        let [t0, t1] = s.span(a, b);
        if t1 - t0 < min_flight {
            bounces += 1;
            continue;
        }
        let end = b.min(n - 1);
        let takeoff_mask = (a > 0).then(|| s.mask[a - 1]);
        let landing_mask = (b < n).then(|| s.mask[b]);
        out.push(Flight {
            t0,
            t1,
            duration: t1 - t0,
            rotation: s.turns(a, end),
            travel: s.com_x[end] - s.com_x[a],
            takeoff: takeoff_mask.map(|m| s.names_of(m)),
            landing: landing_mask.map(|m| s.names_of(m)),
            rows: (a, b),
            takeoff_mask,
            landing_mask,
        });
    }
    (out, bounces)
}

/// The stances: the rows before, between and after the flights (bounces included); none for a
/// figure without contact points.
pub(super) fn stances(s: &Series, flights: &[Flight]) -> Vec<Stance> {
    let n = s.rows();
    if s.names.is_empty() {
        return Vec::new();
    }
    let mut bounds = Vec::new();
    let mut from = 0;
    for f in flights {
        if f.rows.0 > from {
            bounds.push((from, f.rows.0));
        }
        from = f.rows.1;
    }
    if from < n {
        bounds.push((from, n));
    }
    bounds
        .into_iter()
        .map(|(a, b)| {
            let mask = s.mask[a..b].iter().fold(0, |m, &x| m | x);
            let [t0, t1] = s.span(a, b);
            Stance { t0, t1, support: s.names_of(mask), rows: (a, b), mask }
        })
        .collect()
}
