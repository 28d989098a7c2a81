//! The simulator state: what a step changes (the model, what never changes, is the Figure).

use serde::{Deserialize, Serialize};

use crate::contact::Anchor;

/// Time, generalized coordinates and velocities, and the contact anchors.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// steps taken since time 0
    pub step: u64,
    /// time, s: always `step * dt` (counted, never accumulated, so it does not drift)
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// one per contact point, in the figure's contact-point order
    pub anchors: Vec<Anchor>,
}

/// Why a step was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fault {
    /// a coordinate or velocity became NaN or infinite, or the mass matrix lost definiteness
    NonFinite,
    /// a velocity exceeded the simulator's speed limit (runaway energy)
    Runaway,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFinite => write!(f, "the state became non-finite"),
            Fault::Runaway => write!(f, "a velocity ran away past the speed limit"),
        }
    }
}
