//! Motion analysis: what a sampled motion did, in the terms of the paper's Section 4 — contact
//! timelines, flights, somersaults with their direction and turns, cartwheels and hops.
//!
//! Definitions (docs/analysis.md gives them with their reasons):
//! - in contact: a contact point's flag in the samples, as the simulator records it (the point
//!   penetrates the terrain);
//! - orientation: the root link's absolute angle theta (counter-clockwise, rad), read from q,
//!   which the integrator keeps continuous, so it needs no unwrapping;
//! - a flight: a run of samples with no point in contact lasting at least `min_flight`; shorter
//!   runs are bounces and belong to the stance around them; a stance is what lies between flights;
//! - a flight's rotation: theta at its landing sample minus theta at its first airborne sample, in
//!   turns (counter-clockwise positive); its travel: the centre of mass's x displacement likewise;
//! - a somersault: a flight that lands on exactly the points it took off from and turns at least
//!   `somersault_turns`; its turns are the nearest whole number (1 single, 2 double, 3 triple);
//! - facing: a planar figure cannot turn round (that needs a rotation out of the plane), so it
//!   faces one way for the whole motion; the acrobot has no front of its own, so the facing is a
//!   setting: +x (the default), -x, or the direction of the motion's net travel. A back flip
//!   turns the head backwards: counter-clockwise when facing +x, clockwise when facing -x; a
//!   forward flip the other way. With the default, the paper's forward-flip task (it prunes
//!   counter-clockwise momentum high in the air) makes forward flips, as the paper says;
//!   each somersault also gives its direction read from its own travel (`by_travel`);
//! - a cartwheel: support alternating between two ends (foot and head), the other contact points
//!   (the joint) never touching;
//! - a hop: a flight between two stances on the hop point (the foot) alone;
//! - gymnastics (figures with heel, toe and hand contact points): a standing back tuck, a back
//!   handspring, a kip-up and back tucks in a row judged, each with the numbers that decided it
//!   (gymnastics.rs);
//! - MuJoCo models (imported figures): a backflip and hopping judged (models.rs);
//! - limits reached: joints beyond their limits, servos at their torque limits (limits.rs).

mod cartwheel;
mod contact;
mod gymnastics;
mod hop;
mod limits;
mod models;
mod rotation;
mod series;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod gymnastics_tests;
#[cfg(test)]
mod models_tests;

use serde::{Deserialize, Serialize};

use crate::contact::Terrain;
use crate::error::TumbleError;
use crate::model::Figure;

pub use cartwheel::Cartwheel;
pub use contact::{Flight, PointContact, Stance};
pub use gymnastics::{BackHandspring, BackTuck, Flips, Gymnastics, KipUp, Standing, Touch};
pub use hop::{Hop, Hops};
pub use limits::{AngleLimit, Limits, TorqueLimit};
pub use models::{Backflip, Hopping, Models};
pub use rotation::{Direction, Somersault, Somersaults};

use series::Series;

/// A sampled motion: `rows` samples of time, coordinates, velocities and contact flags.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// time of each row, s, non-decreasing
    pub t: &'a [f64],
    /// rows x nq, row-major
    pub q: &'a [f64],
    /// rows x nq, row-major
    pub qd: &'a [f64],
    /// rows x contact points (the figure's contact-point order), non-zero = in contact
    pub contact: &'a [u8],
    /// rows x joints: the servo targets in force from each row to the next, rad (None: not
    /// known, and no servo torques are reported)
    pub targets: Option<&'a [f64]>,
}

impl<'a> Samples<'a> {
    /// The samples of a replay: every simulation step.
    pub fn of_replay(r: &'a crate::task::Replay) -> Samples<'a> {
        Samples { t: &r.t, q: &r.q, qd: &r.qd, contact: &r.contact, targets: Some(&r.targets) }
    }
}

/// Thresholds and names the analyses use; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// shortest time with no point in contact that counts as a flight, s
    pub min_flight: f64,
    /// least rotation of a flight that counts as a somersault, turns
    pub somersault_turns: f64,
    /// which way the figure faces: +x, -x, or the direction of its net travel
    pub facing: Facing,
    /// the least travel per second that counts as travel, m/s: for `Facing::Travel` (slower
    /// net travel faces +x) and for a somersault's `by_travel`
    pub min_speed: f64,
    /// longest gap between a back flip's landing and the next somersault's take-off for the
    /// pair to count as "a back flip followed immediately by a forward flip", s
    pub follow_within: f64,
    /// the point hops are made on (default: `foot` if the figure has it, else the first contact point)
    pub hop_point: Option<String>,
    /// the two ends a cartwheel alternates between (default: `foot` and `head` if the figure has
    /// them, else the first and last contact points)
    pub ends: Option<[String; 2]>,
    /// least backward rotation of a gymnast's somersault (back tuck, handspring, flips), turns
    pub back_turns: f64,
    /// largest distance of the body angle from upright (modulo whole turns) that stands, rad
    pub upright_tolerance: f64,
    /// fastest centre-of-mass speed that stands still, m/s
    pub still_speed: f64,
    /// least time standing still upright that ends a gymnast's motion, s
    pub stand_time: f64,
    /// largest distance of the first sample's body angle from face up that lies on the back, rad
    pub lying_tolerance: f64,
    /// least back somersaults landed on the feet for `flips` to succeed
    pub min_flips: usize,
    /// the duration `flips` must last, s (None: not checked); `tumble.analyze` sets the plan's
    pub planned_duration: Option<f64>,
    /// largest distance of a MuJoCo model's body angle from its start's (modulo whole turns)
    /// that is upright, rad (Gymnasium's Hopper is healthy within 0.2; a hop leans more)
    pub pitch_tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            min_flight: 0.02,
            somersault_turns: 0.5,
            facing: Facing::PlusX,
            min_speed: 0.1,
            follow_within: 3.0,
            hop_point: None,
            ends: None,
            back_turns: 0.9,
            upright_tolerance: 0.35,
            still_speed: 0.2,
            stand_time: 1.0,
            lying_tolerance: 0.5,
            min_flips: 3,
            planned_duration: None,
            pitch_tolerance: 0.6,
        }
    }
}

/// Which way a figure faces (its front), for telling back flips from forward flips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Facing {
    #[serde(rename = "+x")]
    PlusX,
    #[serde(rename = "-x")]
    MinusX,
    /// the direction of the net travel of the centre of mass (+x when slower than `min_speed`)
    #[serde(rename = "travel")]
    Travel,
}

/// The range of one joint's angle over the motion, rad.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointRange {
    pub name: String,
    pub min: f64,
    pub max: f64,
}

/// Everything the analysis found. Times in s, distances in m, rotations in turns
/// (counter-clockwise positive).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// last sample time minus the first
    pub duration: f64,
    pub samples: usize,
    /// the median time between samples
    pub dt: f64,
    /// the body link: the link whose absolute angle is the orientation (the figure's `body`)
    pub body: String,
    /// the orientation the rotations measure
    pub orientation: String,
    /// net rotation of the orientation, first sample to last
    pub rotation: f64,
    /// net x displacement of the centre of mass
    pub travel: f64,
    /// +1 (faces +x) or -1 (faces -x)
    pub facing: i8,
    /// "setting" (+x or -x as set), "travel" (the net travel set it) or "default" (facing by
    /// travel, but the travel was slower than `min_speed`: +x)
    pub facing_from: String,
    pub contacts: Vec<PointContact>,
    pub flights: Vec<Flight>,
    /// runs with no point in contact shorter than `min_flight`
    pub bounces: usize,
    pub stances: Vec<Stance>,
    /// the largest |rotation| of any flight
    pub max_flight_rotation: f64,
    pub somersaults: Somersaults,
    /// None when the figure has fewer than two contact points
    pub cartwheel: Option<Cartwheel>,
    /// None when the figure has no contact point
    pub hops: Option<Hops>,
    pub joints: Vec<JointRange>,
    /// None unless the figure has heel, toe and hand contact points
    pub gymnastics: Option<Gymnastics>,
    /// None unless the figure was imported from a MuJoCo model
    pub models: Option<Models>,
    pub limits: Limits,
    pub settings: Settings,
}

/// Analyse a sampled motion of `figure` on `terrain`; servo torques are recomputed with the
/// figure's gains, so give the figure with any task's gain overrides applied
/// (`Task::figure_in_force`).
pub fn analyze(figure: &Figure, terrain: &Terrain, samples: &Samples<'_>, settings: &Settings) -> Result<Analysis, TumbleError> {
    check_settings(settings)?;
    let s = Series::new(figure, terrain, samples)?;
    let n = s.rows();

    let contacts = contact::per_point(&s);
    let (flights, bounces) = contact::flights(&s, settings.min_flight);
    let stances = contact::stances(&s, &flights);
    let max_flight_rotation = flights.iter().map(|f| f.rotation.abs()).fold(0.0, f64::max);

    let travel = s.com_x[n - 1] - s.com_x[0];
    let duration = s.t[n - 1] - s.t[0];
    let (facing, facing_from) = match settings.facing {
        Facing::PlusX => (1, "setting"),
        Facing::MinusX => (-1, "setting"),
        Facing::Travel if duration > 0.0 && travel.abs() >= settings.min_speed * duration => (if travel > 0.0 { 1 } else { -1 }, "travel"),
        Facing::Travel => (1, "default"),
    };
    let somersaults = rotation::somersaults(&flights, facing, settings);

    let cartwheel = cartwheel::ends(&s, settings)?.map(|ends| cartwheel::analyze(&s, ends));
    let hops = hop::point(&s, settings)?.map(|p| hop::analyze(&s, p, &flights, &stances));

    let gymnastics = gymnastics::analyze(&s, &flights, facing, settings);
    let models = models::analyze(figure, &s, &flights, facing, settings);
    let limits = limits::analyze(figure, &s, samples);

    let joints = figure
        .joints
        .iter()
        .map(|j| {
            let (min, max) = (0..n).map(|i| samples.q[i * s.nq + j.coord]).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            JointRange { name: j.name.clone(), min, max }
        })
        .collect();

    Ok(Analysis {
        duration,
        samples: n,
        dt: s.median_dt(),
        body: figure.links[figure.body].name.clone(),
        orientation: orientation(figure),
        rotation: s.turns(0, n - 1),
        travel,
        facing,
        facing_from: facing_from.to_string(),
        contacts,
        flights,
        bounces,
        stances,
        max_flight_rotation,
        somersaults,
        cartwheel,
        hops,
        joints,
        gymnastics,
        models,
        limits,
        settings: settings.clone(),
    })
}

/// What the orientation measures, in words.
fn orientation(figure: &Figure) -> String {
    let body = &figure.links[figure.body].name;
    if figure.body == 0 {
        return format!("theta: the absolute angle of the root link '{body}'");
    }
    let chain: Vec<&str> = figure.angle_coords(figure.body)[1..].iter().map(|&c| figure.joints[c - figure.base_dofs()].name.as_str()).collect();
    format!("the absolute angle of the body link '{body}': theta + {}", chain.join(" + "))
}

fn check_settings(s: &Settings) -> Result<(), TumbleError> {
    let named = [
        ("min_flight", s.min_flight),
        ("somersault_turns", s.somersault_turns),
        ("min_speed", s.min_speed),
        ("follow_within", s.follow_within),
        ("back_turns", s.back_turns),
        ("upright_tolerance", s.upright_tolerance),
        ("still_speed", s.still_speed),
        ("stand_time", s.stand_time),
        ("lying_tolerance", s.lying_tolerance),
        ("planned_duration", s.planned_duration.unwrap_or(0.0)),
        ("pitch_tolerance", s.pitch_tolerance),
    ];
    for (name, v) in named {
        if !(v.is_finite() && v >= 0.0) {
            return Err(TumbleError::input(format!("analysis setting {name} must be a number >= 0, got {v}")));
        }
    }
    Ok(())
}
