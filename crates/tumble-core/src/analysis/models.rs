//! MuJoCo models (figures imported with an `[mjcf]` table, docs/mujoco.md): a backflip and
//! hopping judged, for the tasks hopper-backflip, walker-backflip, cheetah-backflip and
//! hopper-hop.
//!
//! - the feet: the contact points of the model's geoms whose name has "foot" in it;
//! - upright: the body link's angle within `pitch_tolerance` of its first sample's, give or take
//!   whole turns;
//! - a backflip: a flight that turns at least `back_turns` backwards (counter-clockwise facing
//!   +x: the torso's top moves towards -x first, the root hinge's angle decreasing), lands on
//!   the feet alone, and goes on upright, touching the floor with the feet alone, for
//!   `stand_time` after the landing (hops allowed);
//! - hopping: the whole motion upright on the feet alone (in the air between), travelling
//!   forward at `min_speed` or more, with at least one flight per second of motion.

use serde::Serialize;
use std::f64::consts::TAU;

use super::contact::Flight;
use super::series::{Mask, Series};
use super::Settings;
use crate::model::Figure;

/// What a MuJoCo model's motion did, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Models {
    /// the geoms that count as feet
    pub feet: Vec<String>,
    pub backflip: Backflip,
    pub hopping: Hopping,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Backflip {
    pub done: bool,
    /// the largest backward rotation of one flight, turns
    pub turns: f64,
    /// (take-off, landing) of the first flight that turned `back_turns` backwards
    pub flight: Option<[f64; 2]>,
    /// it landed on the feet alone
    pub on_feet: bool,
    /// how long it went on upright on its feet after the landing, s
    pub upright_after: f64,
    pub why: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hopping {
    pub done: bool,
    pub duration: f64,
    pub flights: usize,
    /// the centre of mass's forward travel per second, m/s
    pub speed: f64,
    /// the largest distance of the body angle from its start's, rad
    pub max_pitch: f64,
    /// when a point other than a foot's first touched the floor
    pub off_feet: Option<f64>,
    pub why: String,
}

/// The judges of a figure imported from MuJoCo (None for another figure).
pub(super) fn analyze(fig: &Figure, s: &Series, flights: &[Flight], facing: i8, settings: &Settings) -> Option<Models> {
    let m = fig.mjcf.as_ref()?;
    let contacts = fig.contact_points();
    let mut feet_mask: Mask = 0;
    let mut feet = Vec::new();
    for (name, pts) in m.geoms.iter().filter(|(n, _)| n.contains("foot")) {
        feet.push(name.clone());
        for p in pts {
            if let Some(k) = contacts.iter().position(|c| c == p) {
                feet_mask |= 1 << k;
            }
        }
    }
    let n = s.rows();
    let pitch = |i: usize| {
        let d = (s.theta[i] - s.theta[0]).rem_euclid(TAU);
        d.min(TAU - d)
    };
    let upright = |i: usize| pitch(i) <= settings.pitch_tolerance;
    let on_feet_only = |i: usize| s.mask[i] & !feet_mask == 0;

    // a backflip
    let back = |f: &Flight| f64::from(facing) * f.rotation;
    let turns = flights.iter().map(back).fold(0.0, f64::max);
    let first = flights.iter().find(|f| back(f) >= settings.back_turns);
    let backflip = match first {
        None => Backflip { done: false, turns, flight: None, on_feet: false, upright_after: 0.0, why: format!("no flight turned {} turns backwards (the most: {turns:.2})", settings.back_turns) },
        Some(f) => {
            let landing = f.rows.1.min(n - 1);
            let on_feet = f.complete() && f.landing_mask.is_some_and(|l| l & !feet_mask == 0);
            let mut last = landing;
            while last + 1 < n && upright(last + 1) && on_feet_only(last + 1) {
                last += 1;
            }
            let upright_after = if on_feet && upright(landing) { s.t[last] - s.t[landing] } else { 0.0 };
            let done = on_feet && upright_after >= settings.stand_time - 1e-9;
            let why = if !f.complete() {
                "the flight does not land within the motion".to_string()
            } else if !on_feet {
                format!("it lands on {} (not the feet alone)", f.landing.as_ref().map(|l| l.join(", ")).unwrap_or_default())
            } else if !done {
                format!("upright on its feet for {upright_after:.2} s after the landing, not {} s", settings.stand_time)
            } else {
                format!("{:.2} turns backwards, landed on the feet, upright for {upright_after:.2} s", back(f))
            };
            Backflip { done, turns, flight: Some([f.t0, f.t1]), on_feet, upright_after, why }
        }
    };

    // hopping
    let duration = s.t[n - 1] - s.t[0];
    let speed = if duration > 0.0 { f64::from(facing) * (s.com_x[n - 1] - s.com_x[0]) / duration } else { 0.0 };
    let max_pitch = (0..n).map(pitch).fold(0.0, f64::max);
    let off_feet = (0..n).find(|&i| !on_feet_only(i)).map(|i| s.t[i]);
    let why = if let Some(t) = off_feet {
        format!("a point other than the feet touches the floor at {t:.2} s")
    } else if max_pitch > settings.pitch_tolerance {
        format!("the body pitches {max_pitch:.2} rad from its start (more than {})", settings.pitch_tolerance)
    } else if speed < settings.min_speed {
        format!("it travels forward at {speed:.2} m/s, under {}", settings.min_speed)
    } else if (flights.len() as f64) < duration {
        format!("{} flights in {duration:.1} s: fewer than one a second", flights.len())
    } else {
        format!("{} flights in {duration:.1} s, {speed:.2} m/s forward, upright on its feet", flights.len())
    };
    let done = off_feet.is_none() && max_pitch <= settings.pitch_tolerance && speed >= settings.min_speed && flights.len() as f64 >= duration;
    let hopping = Hopping { done, duration, flights: flights.len(), speed, max_pitch, off_feet, why };
    Some(Models { feet, backflip, hopping })
}
