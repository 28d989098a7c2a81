//! Cartwheels: support alternating between two ends (the acrobot's foot and head), the other
//! contact points (the joint) never touching, and the turns the figure makes.

use serde::Serialize;

use super::series::Series;
use super::Settings;
use crate::error::TumbleError;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cartwheel {
    /// the two ends
    pub ends: [String; 2],
    /// the other contact points
    pub middle: Vec<String>,
    /// changes of support from one end to the other (samples with neither or both ends down
    /// are skipped): foot, head, foot is two alternations
    pub alternations: usize,
    /// time with both ends in contact, s
    pub both_ends_down: f64,
    /// time with any middle point in contact, s
    pub middle_contact: f64,
    /// the lowest height above the terrain of a middle point, m (None: no middle point)
    pub min_middle_clearance: Option<f64>,
    /// net rotation, turns (counter-clockwise positive)
    pub rotation: f64,
    /// whole turns made: floor(|rotation|)
    pub full_turns: u32,
    /// "clockwise", "counter-clockwise" or "none" (no whole turn)
    pub direction: String,
}

/// The contact indices of the two ends, or None when the figure has fewer than two contact points.
pub(super) fn ends(s: &Series, settings: &Settings) -> Result<Option<[usize; 2]>, TumbleError> {
    if let Some([a, b]) = &settings.ends {
        let find = |name: &str| {
            s.index_of(name).ok_or_else(|| TumbleError::input(format!("cartwheel end '{name}' is not a contact point (contact points: {})", s.names.join(", "))))
        };
        let (i, j) = (find(a)?, find(b)?);
        if i == j {
            return Err(TumbleError::input("the two cartwheel ends must be different points"));
        }
        return Ok(Some([i, j]));
    }
    if let (Some(i), Some(j)) = (s.index_of("foot"), s.index_of("head")) {
        return Ok(Some([i, j]));
    }
    Ok((s.names.len() >= 2).then(|| [0, s.names.len() - 1]))
}

pub(super) fn analyze(s: &Series, ends: [usize; 2]) -> Cartwheel {
    let n = s.rows();
    let (ea, eb) = (1u64 << ends[0], 1u64 << ends[1]);
    let middle: Vec<usize> = (0..s.names.len()).filter(|k| !ends.contains(k)).collect();
    let middle_mask = middle.iter().fold(0u64, |m, &k| m | (1 << k));

    let mut alternations = 0;
    let mut last: Option<bool> = None;
    let (mut both, mut mid) = (0.0, 0.0);
    for i in 0..n {
        let m = s.mask[i];
        let (a, b) = (m & ea != 0, m & eb != 0);
        if a && b {
            both += s.weight(i);
        }
        if m & middle_mask != 0 {
            mid += s.weight(i);
        }
        if a != b {
            if last.is_some_and(|l| l != a) {
                alternations += 1;
            }
            last = Some(a);
        }
    }
    let min_middle_clearance = middle.iter().flat_map(|&k| s.clearance[k].iter().copied()).reduce(f64::min);
    let rotation = s.turns(0, n - 1);
    let full_turns = rotation.abs().floor() as u32;
    let direction = match (full_turns, rotation < 0.0) {
        (0, _) => "none",
        (_, true) => "clockwise",
        (_, false) => "counter-clockwise",
    };
    Cartwheel {
        ends: [s.names[ends[0]].clone(), s.names[ends[1]].clone()],
        middle: middle.iter().map(|&k| s.names[k].clone()).collect(),
        alternations,
        both_ends_down: both,
        middle_contact: mid,
        min_middle_clearance,
        rotation,
        full_turns,
        direction: direction.to_string(),
    }
}
