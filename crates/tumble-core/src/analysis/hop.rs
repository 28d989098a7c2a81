//! Hops: flights between two stances on the hop point (the foot) alone, with the distance each
//! covers and how far the figure turns in it.

use serde::Serialize;

use super::contact::{Flight, Stance};
use super::series::Series;
use super::Settings;
use crate::error::TumbleError;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hop {
    /// index into the flights
    pub flight: usize,
    pub t0: f64,
    pub t1: f64,
    /// the hop point's x displacement over the flight, m
    pub distance: f64,
    /// turns over the flight, counter-clockwise positive
    pub rotation: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hops {
    /// the point hopped on
    pub point: String,
    pub count: usize,
    /// the sum of the hops' distances, m
    pub distance: f64,
    /// the hop point's net x displacement over the whole motion, m
    pub progress: f64,
    /// the largest |rotation| of a hop, turns (0 when there is none)
    pub max_rotation: f64,
    pub list: Vec<Hop>,
}

/// The contact index of the hop point, or None when the figure has no contact point.
pub(super) fn point(s: &Series, settings: &Settings) -> Result<Option<usize>, TumbleError> {
    match &settings.hop_point {
        Some(name) => s
            .index_of(name)
            .map(Some)
            .ok_or_else(|| TumbleError::input(format!("hop point '{name}' is not a contact point (contact points: {})", s.names.join(", ")))),
        None => Ok(s.index_of("foot").or((!s.names.is_empty()).then_some(0))),
    }
}

pub(super) fn analyze(s: &Series, point: usize, flights: &[Flight], stances: &[Stance]) -> Hops {
    let only = 1u64 << point;
    let on_point_alone = |row_end: usize, before: bool| {
        stances.iter().find(|st| if before { st.rows.1 == row_end } else { st.rows.0 == row_end }).is_some_and(|st| st.mask == only)
    };
    let list: Vec<Hop> = flights
        .iter()
        .enumerate()
        .filter(|(_, f)| f.complete() && on_point_alone(f.rows.0, true) && on_point_alone(f.rows.1, false))
        .map(|(i, f)| Hop {
            flight: i,
            t0: f.t0,
            t1: f.t1,
            distance: s.px[point][f.rows.1] - s.px[point][f.rows.0],
            rotation: f.rotation,
        })
        .collect();
    let n = s.rows();
    Hops {
        point: s.names[point].clone(),
        count: list.len(),
        distance: list.iter().map(|h| h.distance).fold(0.0, |a, d| a + d),
        progress: s.px[point][n - 1] - s.px[point][0],
        max_rotation: list.iter().map(|h| h.rotation.abs()).fold(0.0, f64::max),
        list,
    }
}
