//! Gymnastics judged: a standing back tuck, a back handspring, a kip-up and back tucks in a
//! row, for figures whose contact points include the feet (`heel`, `toe`) and a `hand`. Each
//! judgment is a verdict with the numbers that decided it and, when it fails, one line saying
//! why (docs/analysis.md gives the definitions with their reasons).
//!
//! - standing still upright, in a sample: not in a flight, no contact point but the feet in
//!   contact, the body angle within `upright_tolerance` of upright (pi/2, modulo whole turns)
//!   and the centre of mass slower than `still_speed`; a motion *ends standing* when the run of
//!   such samples that ends it lasts at least `stand_time`;
//! - back tuck: exactly one flight taking off within the motion, turning at least `back_turns` backwards (and under 1.5), only
//!   the feet ever touching, ending standing;
//! - back handspring: supports feet, hands (a hand down, the feet off), feet in that order and no
//!   other (airborne samples and samples with feet and hand both down are transitions), net
//!   rotation at least `back_turns` backwards (and under 1.5), only feet and hand ever touching,
//!   ending standing;
//! - kip-up: starts lying on the back (the body angle within `lying_tolerance` of face up at the
//!   first sample, the first contact, before any flight, on the pelvis or the back), the hand
//!   never touching, no point but the feet and the back-side points (pelvis, back, shoulder_pt,
//!   head) touching, ending standing;
//! - flips: back somersaults landed on the feet (complete flights from and to the feet alone
//!   turning at least `back_turns` backwards); at least `min_flips`, only the feet ever touching,
//!   the motion lasting `planned_duration` when that is given.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use serde::Serialize;

use super::contact::Flight;
use super::series::{Mask, Series};
use super::Settings;

/// The points the figure stands on.
pub const FEET: [&str; 2] = ["heel", "toe"];
/// The point a handspring lands on.
pub const HAND: &str = "hand";
/// The back-side points one lies on (besides the feet).
pub const LYING: [&str; 4] = ["pelvis", "back", "shoulder_pt", "head"];
/// Lying on the back: one of these touches first.
pub const TRUNK_BACK: [&str; 2] = ["pelvis", "back"];

/// A contact point that touched where it should not have, and when first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Touch {
    pub point: String,
    pub t: f64,
}

/// Whether, and for how long, the motion ends standing still upright.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Standing {
    /// the final run lasts at least `stand_time`
    pub success: bool,
    /// the start of the run of standing-still samples that ends the motion (None: the last
    /// sample is not standing still)
    pub t0: Option<f64>,
    /// the length of that run, s
    pub duration: f64,
    /// at the last sample: the body angle's distance from upright, modulo whole turns, rad
    pub upright_error: f64,
    /// at the last sample: the centre of mass's speed, m/s
    pub com_speed: f64,
    /// at the last sample: the points in contact
    pub support: Vec<String>,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BackTuck {
    pub success: bool,
    /// flights that take off within the motion (a drop from the start state is not a jump)
    pub flights: usize,
    /// the flight turning furthest backwards (index into the flights; None: no flight)
    pub flight: Option<usize>,
    /// its rotation backwards, turns (rotation times facing)
    pub back_turns: Option<f64>,
    /// points other than the feet that touched
    pub other_contact: Vec<Touch>,
    /// how long the motion ends standing still upright, s
    pub standing: f64,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BackHandspring {
    pub success: bool,
    /// the supports in order, "feet" (feet only) and "hands" (a hand, the feet off), each run
    /// once however long; airborne samples and samples on feet and hand both are left out
    pub sequence: Vec<String>,
    /// time on the hands alone, s
    pub hands_time: f64,
    /// net rotation backwards, first sample to last, turns
    pub back_turns: f64,
    /// points other than the feet and the hand that touched
    pub other_contact: Vec<Touch>,
    /// how long the motion ends standing still upright, s
    pub standing: f64,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KipUp {
    pub success: bool,
    pub starts_lying: bool,
    /// at the first sample: the body angle's distance from lying face up, modulo whole turns, rad
    pub start_angle_error: f64,
    /// the points of the first contact (the first sample with any point in contact)
    pub start_support: Vec<String>,
    /// when the hand first touched (None: never)
    pub hand_contact: Option<f64>,
    /// points other than the feet, the back-side points and the hand that touched
    pub other_contact: Vec<Touch>,
    /// when the feet became the only support for good: the sample after the last one with any
    /// other point in contact (None: no other point ever touched)
    pub rise: Option<f64>,
    /// how long the motion ends standing still upright, s
    pub standing: f64,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flips {
    pub success: bool,
    /// back somersaults landed on the feet
    pub landed: usize,
    /// their landing times, s
    pub landings: Vec<f64>,
    /// only the feet ever touched
    pub clean: bool,
    pub other_contact: Vec<Touch>,
    /// the motion's duration, s
    pub duration: f64,
    /// the duration it should last (None: not checked)
    pub planned_duration: Option<f64>,
    /// the landed somersaults needed
    pub min_flips: usize,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gymnastics {
    pub standing: Standing,
    pub back_tuck: BackTuck,
    pub back_handspring: BackHandspring,
    pub kip_up: KipUp,
    pub flips: Flips,
}

/// Why a sample is not standing still upright.
enum NotStanding {
    Air,
    Other(Mask),
    Tilted(f64),
    Moving(f64),
}

struct Judge<'a> {
    s: &'a Series,
    settings: &'a Settings,
    flights: &'a [Flight],
    facing: f64,
    feet: Mask,
    hand: Mask,
    in_flight: Vec<bool>,
}

/// The gymnastics judgments, or None when the figure lacks heel, toe or hand contact points.
pub(super) fn analyze(s: &Series, flights: &[Flight], facing: i8, settings: &Settings) -> Option<Gymnastics> {
    let bit = |name: &str| s.index_of(name).map(|k| 1 << k);
    let feet = bit(FEET[0])? | bit(FEET[1])?;
    let hand = bit(HAND)?;
    let mut in_flight = vec![false; s.rows()];
    for f in flights {
        in_flight[f.rows.0..f.rows.1].fill(true);
    }
    let j = Judge { s, settings, flights, facing: facing as f64, feet, hand, in_flight };
    let standing = j.standing();
    Some(Gymnastics {
        back_tuck: j.back_tuck(&standing),
        back_handspring: j.back_handspring(&standing),
        kip_up: j.kip_up(&standing),
        flips: j.flips(),
        standing,
    })
}

/// The distance of angle `a` from angle `b` modulo whole turns, rad, in [0, pi].
fn angle_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    if d > PI {
        TAU - d
    } else {
        d
    }
}

impl Judge<'_> {
    fn mask_of(&self, names: &[&str]) -> Mask {
        names.iter().filter_map(|n| self.s.index_of(n)).fold(0, |m, k| m | 1 << k)
    }

    fn all(&self) -> Mask {
        if self.s.names.len() == Mask::BITS as usize {
            Mask::MAX
        } else {
            (1 << self.s.names.len()) - 1
        }
    }

    /// Every point of `forbidden` that touched, with when it first did, in time order.
    fn touches(&self, forbidden: Mask) -> Vec<Touch> {
        let mut out: Vec<Touch> = (0..self.s.names.len())
            .filter(|&k| forbidden & (1 << k) != 0)
            .filter_map(|k| {
                let i = self.s.mask.iter().position(|&m| m & (1 << k) != 0)?;
                Some(Touch { point: self.s.names[k].clone(), t: self.s.t[i] })
            })
            .collect();
        out.sort_by(|a, b| a.t.total_cmp(&b.t));
        out
    }

    fn touched(touches: &[Touch]) -> String {
        let first = &touches[0];
        let more = if touches.len() > 1 { format!(" (and {} more)", touches.len() - 1) } else { String::new() };
        format!("{} touched the ground at {:.3} s{more}", first.point, first.t)
    }

    fn standing_at(&self, i: usize) -> Result<(), NotStanding> {
        let (s, set) = (self.s, self.settings);
        if self.in_flight[i] {
            return Err(NotStanding::Air);
        }
        if s.mask[i] & !self.feet != 0 {
            return Err(NotStanding::Other(s.mask[i] & !self.feet));
        }
        let tilt = angle_error(s.theta[i], FRAC_PI_2);
        if tilt > set.upright_tolerance {
            return Err(NotStanding::Tilted(tilt));
        }
        if s.com_speed[i] > set.still_speed {
            return Err(NotStanding::Moving(s.com_speed[i]));
        }
        Ok(())
    }

    fn standing(&self) -> Standing {
        let (s, set) = (self.s, self.settings);
        let n = s.rows();
        let mut a = n;
        let mut why = None;
        while a > 0 {
            match self.standing_at(a - 1) {
                Ok(()) => a -= 1,
                Err(w) => {
                    why = Some((a - 1, w));
                    break;
                }
            }
        }
        let duration = if a < n { s.t[n - 1] - s.t[a] } else { 0.0 };
        let success = a < n && duration >= set.stand_time;
        let reason = (!success).then(|| {
            let because = match &why {
                None => "the motion is shorter than that".to_string(),
                Some((i, w)) => {
                    let at = s.t[*i];
                    match w {
                        NotStanding::Air => format!("at {at:.3} s it was in the air"),
                        NotStanding::Other(m) => format!("at {at:.3} s {} touched", s.names_of(*m).join(", ")),
                        NotStanding::Tilted(e) => {
                            format!("at {at:.3} s the body was {e:.2} rad from upright (tolerance {:.2})", set.upright_tolerance)
                        }
                        NotStanding::Moving(v) => {
                            format!("at {at:.3} s the centre of mass moved at {v:.2} m/s (still: at most {:.2})", set.still_speed)
                        }
                    }
                }
            };
            format!("ends standing still upright for {duration:.3} s, under {} s: {because}", set.stand_time)
        });
        Standing {
            success,
            t0: (a < n).then(|| s.t[a]),
            duration,
            upright_error: angle_error(s.theta[n - 1], FRAC_PI_2),
            com_speed: s.com_speed[n - 1],
            support: s.names_of(s.mask[n - 1]),
            reason,
        }
    }

    /// Turns backwards of a rotation (turns, counter-clockwise positive).
    fn backwards(&self, rotation: f64) -> f64 {
        rotation * self.facing
    }

    /// Why `back` turns backwards is not one somersault, if it is not.
    fn not_one_turn(&self, what: &str, back: f64) -> Option<String> {
        let need = self.settings.back_turns;
        if back < need {
            Some(format!("{what} turns {back:.2} backward turns, under {need}"))
        } else if back >= 1.5 {
            Some(format!("{what} turns {back:.2} backward turns, more than one somersault"))
        } else {
            None
        }
    }

    fn back_tuck(&self, standing: &Standing) -> BackTuck {
        let other_contact = self.touches(self.all() & !self.feet);
        // jumps: flights that take off within the motion (a drop from the start state is none)
        let jumps: Vec<usize> = (0..self.flights.len()).filter(|&i| self.flights[i].takeoff_mask.is_some()).collect();
        let flight = jumps.iter().copied().max_by(|&a, &b| self.backwards(self.flights[a].rotation).total_cmp(&self.backwards(self.flights[b].rotation)));
        let back_turns = flight.map(|f| self.backwards(self.flights[f].rotation));
        let reason = if !other_contact.is_empty() {
            Some(Self::touched(&other_contact))
        } else if jumps.len() != 1 {
            Some(format!("{} flights; a back tuck has exactly one", jumps.len()))
        } else if !self.flights[jumps[0]].complete() {
            Some("the flight does not land within the motion".to_string())
        } else if let Some(r) = self.not_one_turn("the flight", back_turns.unwrap()) {
            Some(r)
        } else {
            standing.reason.clone()
        };
        BackTuck { success: reason.is_none(), flights: jumps.len(), flight, back_turns, other_contact, standing: standing.duration, reason }
    }

    fn back_handspring(&self, standing: &Standing) -> BackHandspring {
        let s = self.s;
        let other_contact = self.touches(self.all() & !self.feet & !self.hand);
        let mut sequence: Vec<String> = Vec::new();
        let mut hands_time = 0.0;
        for i in 0..s.rows() {
            let (m, feet, hand) = (s.mask[i], s.mask[i] & self.feet != 0, s.mask[i] & self.hand != 0);
            let phase = if feet && !hand && m & !self.feet == 0 {
                "feet"
            } else if hand && !feet {
                hands_time += s.weight(i);
                "hands"
            } else {
                continue;
            };
            if sequence.last().is_none_or(|p| p != phase) {
                sequence.push(phase.to_string());
            }
        }
        let back_turns = self.backwards(s.turns(0, s.rows() - 1));
        let reason = if !other_contact.is_empty() {
            Some(Self::touched(&other_contact))
        } else if sequence != ["feet", "hands", "feet"] {
            Some(format!("supports {}; a back handspring is feet, hands, feet", if sequence.is_empty() { "none".to_string() } else { sequence.join(", ") }))
        } else if let Some(r) = self.not_one_turn("the body", back_turns) {
            Some(r)
        } else {
            standing.reason.clone()
        };
        BackHandspring { success: reason.is_none(), sequence, hands_time, back_turns, other_contact, standing: standing.duration, reason }
    }

    fn kip_up(&self, standing: &Standing) -> KipUp {
        let (s, set) = (self.s, self.settings);
        let lying = self.mask_of(&LYING);
        let face_up = FRAC_PI_2 + self.facing * FRAC_PI_2;
        let start_angle_error = angle_error(s.theta[0], face_up);
        let first_flight = self.flights.first().map_or(s.rows(), |f| f.rows.0);
        let first = s.mask.iter().position(|&m| m != 0).filter(|&i| i < first_flight);
        let start_support = first.map_or(Vec::new(), |i| s.names_of(s.mask[i]));
        let on_back = first.is_some_and(|i| s.mask[i] & self.mask_of(&TRUNK_BACK) != 0);
        let starts_lying = on_back && start_angle_error <= set.lying_tolerance;
        let hand_contact = s.mask.iter().position(|&m| m & self.hand != 0).map(|i| s.t[i]);
        let other_contact = self.touches(self.all() & !self.feet & !lying & !self.hand);
        let rise = s.mask.iter().rposition(|&m| m & !self.feet != 0).map(|i| s.t[(i + 1).min(s.rows() - 1)]);
        let reason = if !starts_lying {
            Some(if first.is_none() {
                "it does not start on the ground".to_string()
            } else if !on_back {
                format!("it does not start lying on the back: first contact {}, not the pelvis or the back", start_support.join(", "))
            } else {
                format!("it does not start lying on the back: the body is {start_angle_error:.2} rad from face up (tolerance {:.2})", set.lying_tolerance)
            })
        } else if let Some(t) = hand_contact {
            Some(format!("the hand touched the ground at {t:.3} s"))
        } else if !other_contact.is_empty() {
            Some(Self::touched(&other_contact))
        } else {
            standing.reason.clone()
        };
        KipUp { success: reason.is_none(), starts_lying, start_angle_error, start_support, hand_contact, other_contact, rise, standing: standing.duration, reason }
    }

    fn flips(&self) -> Flips {
        let (s, set) = (self.s, self.settings);
        let on_feet = |m: Option<Mask>| m.is_some_and(|m| m != 0 && m & !self.feet == 0);
        let landings: Vec<f64> = self
            .flights
            .iter()
            .filter(|f| on_feet(f.takeoff_mask) && on_feet(f.landing_mask) && self.backwards(f.rotation) >= set.back_turns)
            .map(|f| f.t1)
            .collect();
        let other_contact = self.touches(self.all() & !self.feet);
        let n = s.rows();
        let duration = s.t[n - 1] - s.t[0];
        let reason = if !other_contact.is_empty() {
            Some(Self::touched(&other_contact))
        } else if landings.len() < set.min_flips {
            Some(format!("{} back somersaults landed on the feet, under {}", landings.len(), set.min_flips))
        } else {
            // one sample's time short still lasts: a plan's length need not be a whole number of samples
            set.planned_duration
                .filter(|&p| duration + s.median_dt() < p - 1e-9)
                .map(|p| format!("lasts {duration:.2} s of the {p:.2} s planned"))
        };
        Flips {
            success: reason.is_none(),
            landed: landings.len(),
            landings,
            clean: other_contact.is_empty(),
            other_contact,
            duration,
            planned_duration: set.planned_duration,
            min_flips: set.min_flips,
            reason,
        }
    }
}
