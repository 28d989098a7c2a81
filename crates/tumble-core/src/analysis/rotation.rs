//! Somersaults: flights that land on the points they took off from after turning at least
//! `somersault_turns`, with their whole turns and their direction relative to the facing.

use std::collections::BTreeMap;

use serde::Serialize;

use super::contact::Flight;
use super::Settings;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// the head goes backwards: counter-clockwise when facing +x
    Back,
    /// the head goes forwards: clockwise when facing +x
    Forward,
}

impl Direction {
    /// The direction of a rotation (turns, counter-clockwise positive) for a figure facing
    /// `facing` (+1: +x, -1: -x).
    pub fn of(rotation: f64, facing: i8) -> Direction {
        if rotation * facing as f64 > 0.0 {
            Direction::Back
        } else {
            Direction::Forward
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Somersault {
    /// index into the flights
    pub flight: usize,
    pub t0: f64,
    pub t1: f64,
    /// turns, counter-clockwise positive
    pub rotation: f64,
    /// whole turns: the nearest whole number to |rotation| (1 single, 2 double, 3 triple)
    pub turns: u32,
    pub direction: Direction,
    /// the centre of mass's x displacement over the flight, m
    pub travel: f64,
    /// the direction were the figure to face the way this flight travels (None: it travels
    /// slower than `min_speed`)
    pub by_travel: Option<Direction>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Somersaults {
    pub count: usize,
    pub back: usize,
    pub forward: usize,
    /// somersaults by whole turns: {"1": singles, "2": doubles, ...}
    pub by_turns: BTreeMap<u32, usize>,
    /// the largest |rotation| of a somersault, turns (0 when there is none)
    pub max_rotation: f64,
    /// [i, i + 1]: somersault i is a back flip and the next one, taking off within
    /// `follow_within` of its landing, a forward flip
    pub back_then_forward: Vec<[usize; 2]>,
    pub list: Vec<Somersault>,
}

pub(super) fn somersaults(flights: &[Flight], facing: i8, settings: &Settings) -> Somersaults {
    let list: Vec<Somersault> = flights
        .iter()
        .enumerate()
        .filter(|(_, f)| f.complete() && f.takeoff_mask == f.landing_mask && f.rotation.abs() >= settings.somersault_turns)
        .map(|(i, f)| Somersault {
            flight: i,
            t0: f.t0,
            t1: f.t1,
            rotation: f.rotation,
            turns: f.rotation.abs().round() as u32,
            direction: Direction::of(f.rotation, facing),
            travel: f.travel,
            by_travel: (f.travel.abs() >= settings.min_speed * f.duration).then(|| Direction::of(f.rotation, if f.travel > 0.0 { 1 } else { -1 })),
        })
        .collect();
    let mut by_turns = BTreeMap::new();
    for s in &list {
        *by_turns.entry(s.turns).or_insert(0) += 1;
    }
    let back_then_forward = list
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0].direction == Direction::Back && w[1].direction == Direction::Forward && w[1].t0 - w[0].t1 <= settings.follow_within)
        .map(|(i, _)| [i, i + 1])
        .collect();
    Somersaults {
        count: list.len(),
        back: list.iter().filter(|s| s.direction == Direction::Back).count(),
        forward: list.iter().filter(|s| s.direction == Direction::Forward).count(),
        by_turns,
        max_rotation: list.iter().map(|s| s.rotation.abs()).fold(0.0, f64::max),
        back_then_forward,
        list,
    }
}
