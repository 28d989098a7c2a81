//! Gymnastics judgments and limits reached, on hand-built motions of the gymnast with known answers.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::*;
use crate::builtin;
use crate::model::parse_figure;

fn gymnast() -> Figure {
    parse_figure(builtin::figure("gymnast").unwrap(), "gymnast").unwrap()
}

/// Contact points in the gymnast's order.
const POINTS: [&str; 9] = ["heel", "toe", "kneecap", "pelvis", "back", "head", "shoulder_pt", "elbow_pt", "hand"];

/// Standing straight, arms hanging: the trunk at pi/2.
const STAND: [f64; 8] = [0.0, 0.0, 0.0, FRAC_PI_2, 0.0, 0.0, -PI, 0.0];

/// One sample: q, qd and the points in contact.
struct Row {
    q: [f64; 8],
    qd: [f64; 8],
    on: &'static [&'static str],
}

fn row(q: [f64; 8], on: &'static [&'static str]) -> Row {
    Row { q, qd: [0.0; 8], on }
}

/// The standing pose turned by `turns` of theta.
fn turned(turns: f64) -> [f64; 8] {
    let mut q = STAND;
    q[2] += TAU * turns;
    q
}

const FEET: &[&str] = &["heel", "toe"];
const AIR: &[&str] = &[];

struct Built {
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    contact: Vec<u8>,
    targets: Vec<f64>,
}

/// Samples every millisecond for `seconds`; the servo targets hold the standing pose.
fn build(seconds: f64, at: impl Fn(f64) -> Row) -> Built {
    let n = (seconds / 0.001).round() as usize + 1;
    let mut b = Built { t: Vec::new(), q: Vec::new(), qd: Vec::new(), contact: Vec::new(), targets: Vec::new() };
    for i in 0..n {
        let t = i as f64 * 0.001;
        let r = at(t);
        b.t.push(t);
        b.q.extend_from_slice(&r.q);
        b.qd.extend_from_slice(&r.qd);
        b.contact.extend(POINTS.iter().map(|p| r.on.contains(p) as u8));
        b.targets.extend_from_slice(&STAND[3..]);
    }
    b
}

fn run(b: &Built, settings: &Settings) -> Analysis {
    let s = Samples { t: &b.t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: Some(&b.targets) };
    analyze(&gymnast(), &Terrain::flat(0.0), &s, settings).unwrap()
}

fn judge(b: &Built) -> Gymnastics {
    run(b, &Settings::default()).gymnastics.expect("the gymnast has heel, toe and hand")
}

/// Stand until `t0`, fly until `t1` turning `turns`, land on `landing` and stay there, upright
/// by theta, until `seconds`.
fn tuck(turns: f64, t0: f64, t1: f64, seconds: f64, landing: &'static [&'static str]) -> Built {
    build(seconds, move |t| {
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let mut q = turned(turns * u);
        if t < t0 {
            row(q, FEET)
        } else if t < t1 {
            q[1] = 0.5;
            row(q, AIR)
        } else {
            row(q, landing)
        }
    })
}

#[test]
fn the_body_angle_is_the_trunks() {
    let fig = gymnast();
    assert_eq!(fig.links[fig.body].name, "trunk");
    let q = [0.0, 0.0, 0.1, 1.5, 0.3, -0.4, -3.0, 0.2];
    assert!((fig.link_angle(fig.body, &q) - (0.1 + 1.5 + 0.3 - 0.4)).abs() < 1e-12);
    // a turn of the hip alone, the feet flat on the ground, turns the body
    let b = build(1.0, |t| {
        let mut q = STAND;
        q[5] = TAU * t;
        row(q, FEET)
    });
    let a = run(&b, &Settings::default());
    assert!((a.rotation - 1.0).abs() < 1e-9, "rotation {}", a.rotation);
    assert!(a.orientation.contains("'trunk'") && a.orientation.contains("ankle + knee + hip"), "{}", a.orientation);
}

#[test]
fn a_handcrafted_back_tuck_is_judged_a_back_tuck() {
    let g = judge(&tuck(1.0, 0.5, 1.3, 2.8, FEET));
    let bt = &g.back_tuck;
    assert!(bt.success, "{:?}", bt.reason);
    assert_eq!((bt.flights, bt.flight), (1, Some(0)));
    assert!((bt.back_turns.unwrap() - 1.0).abs() < 1e-9);
    assert!(bt.other_contact.is_empty() && bt.reason.is_none());
    assert!((bt.standing - 1.5).abs() < 1e-9, "standing {}", bt.standing);
    assert!(g.standing.success && (g.standing.t0.unwrap() - 1.3).abs() < 1e-9);
    // the other judgments say no, each for its own reason
    assert_eq!(g.back_handspring.sequence, vec!["feet".to_string()]);
    assert!(g.back_handspring.reason.as_deref().unwrap().contains("supports feet;"), "{:?}", g.back_handspring.reason);
    assert!(!g.kip_up.success && !g.kip_up.starts_lying);
    assert_eq!((g.flips.success, g.flips.landed), (false, 1));
    assert!(g.flips.reason.as_deref().unwrap().contains("1 back somersaults landed on the feet, under 3"));
}

#[test]
fn a_forward_or_short_or_double_turn_is_no_back_tuck() {
    let r = judge(&tuck(-1.0, 0.5, 1.3, 2.8, FEET)).back_tuck;
    assert!(!r.success && r.reason.as_deref().unwrap().contains("-1.00 backward turns, under 0.9"), "{:?}", r.reason);
    let r = judge(&tuck(0.85, 0.5, 1.3, 2.8, FEET)).back_tuck;
    assert!(!r.success, "0.85 turn is under 0.9");
    let r = judge(&tuck(2.0, 0.5, 1.3, 2.8, FEET)).back_tuck;
    assert!(r.reason.as_deref().unwrap().contains("more than one somersault"), "{:?}", r.reason);
    // facing -x, counter-clockwise is forwards
    let minus = Settings { facing: Facing::MinusX, ..Settings::default() };
    let a = run(&tuck(1.0, 0.5, 1.3, 2.8, FEET), &minus);
    assert!(!a.gymnastics.unwrap().back_tuck.success);
}

#[test]
fn a_fall_onto_the_hands_is_no_back_tuck() {
    let b = tuck(0.6, 0.5, 1.3, 2.8, &["hand", "elbow_pt"]);
    let r = judge(&b).back_tuck;
    assert!(!r.success);
    assert_eq!(r.other_contact.iter().map(|c| c.point.as_str()).collect::<Vec<_>>(), vec!["elbow_pt", "hand"]);
    assert!(r.reason.as_deref().unwrap().starts_with("elbow_pt touched the ground at 1.300 s (and 1 more)"), "{:?}", r.reason);
}

#[test]
fn a_flight_landing_on_the_knees_is_no_back_tuck() {
    // the turn is there, but the landing is on toe and kneecap, and the figure kneels on
    let r = judge(&tuck(1.0, 0.5, 1.3, 2.8, &["toe", "kneecap"])).back_tuck;
    assert!(!r.success);
    assert_eq!(r.other_contact[0].point, "kneecap");
    assert!((r.other_contact[0].t - 1.3).abs() < 1e-9);
    // a knee touching for a moment after a good landing spoils it too
    let mut b = tuck(1.0, 0.5, 1.3, 2.8, FEET);
    b.contact[1400 * 9 + 2] = 1;
    assert!(judge(&b).back_tuck.reason.as_deref().unwrap().contains("kneecap touched the ground at 1.400 s"));
}

#[test]
fn standing_still_for_nine_tenths_of_a_second_is_not_enough() {
    let g = judge(&tuck(1.0, 0.5, 1.3, 2.2, FEET));
    assert!(!g.back_tuck.success && !g.standing.success);
    assert!((g.standing.duration - 0.9).abs() < 1e-9);
    let why = g.back_tuck.reason.unwrap();
    assert!(why.contains("ends standing still upright for 0.900 s, under 1 s: at 1.299 s it was in the air"), "{why}");
    let shorter = Settings { stand_time: 0.8, ..Settings::default() };
    // a start 0.1 s above the ground drops before it jumps: the drop is no flight of the tuck
    let mut b = tuck(1.0, 0.5, 1.3, 2.8, FEET);
    b.contact[..100 * 9].fill(0);
    let bt = judge(&b).back_tuck;
    assert!(bt.success && bt.flights == 1 && bt.flight == Some(1), "{:?}", bt.reason);
    assert!(run(&tuck(1.0, 0.5, 1.3, 2.2, FEET), &shorter).gymnastics.unwrap().back_tuck.success);
}

#[test]
fn standing_still_means_upright_and_slow() {
    // a lean of 0.5 rad (over the 0.35 tolerance) from 1.0 s to 1.5 s, then upright again
    let lean = |from: f64, to: f64, angle: f64| {
        build(3.0, move |t| {
            let mut q = STAND;
            if (from..to).contains(&t) {
                q[5] = angle;
            }
            row(q, FEET)
        })
    };
    let g = judge(&lean(1.5, 2.5, -0.5));
    assert!(!g.standing.success, "only 0.5 s upright at the end");
    assert!(g.standing.reason.unwrap().contains("at 2.499 s the body was 0.50 rad from upright (tolerance 0.35)"));
    let g = judge(&lean(1.0, 1.5, -0.3));
    assert!(g.standing.success && (g.standing.duration - 3.0).abs() < 1e-9, "0.3 rad of lean stands");
    // a whole turn later it is still upright
    let g = judge(&build(2.0, |_| row(turned(3.0), FEET)));
    assert!(g.standing.success && g.standing.upright_error < 1e-9);
    // moving at 0.3 m/s (sliding on the feet) is not still
    let g = judge(&build(2.0, |t| Row { q: STAND, qd: if t > 1.5 { [0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] } else { [0.0; 8] }, on: FEET }));
    assert!((g.standing.com_speed - 0.3).abs() < 1e-9);
    assert!(g.standing.reason.unwrap().contains("the centre of mass moved at 0.30 m/s (still: at most 0.20)"));
    // a bounce (airborne under min_flight) does not break the stand
    let g = judge(&build(2.0, |t| row(STAND, if (1.0..1.005).contains(&t) { AIR } else { FEET })));
    assert!(g.standing.success && (g.standing.duration - 2.0).abs() < 1e-9);
}

/// Feet until 0.5 s, air to 0.6, hands to 0.9 (hand and elbow if `elbow`), air to 1.1, feet on
/// to `seconds`; the body turns `turns` from 0.5 s to 1.1 s.
fn handspring(turns: f64, elbow: bool, seconds: f64) -> Built {
    build(seconds, move |t| {
        let q = turned(turns * ((t - 0.5) / 0.6).clamp(0.0, 1.0));
        let hands: &'static [&'static str] = if elbow { &["hand", "elbow_pt"] } else { &["hand"] };
        let on = if t < 0.5 {
            FEET
        } else if t < 0.6 || (0.9..1.1).contains(&t) {
            AIR
        } else if t < 0.9 {
            hands
        } else {
            FEET
        };
        row(q, on)
    })
}

#[test]
fn a_back_handspring_is_feet_hands_feet_with_one_backward_turn() {
    let g = judge(&handspring(1.0, false, 2.5));
    let h = &g.back_handspring;
    assert!(h.success, "{:?}", h.reason);
    assert_eq!(h.sequence, vec!["feet", "hands", "feet"]);
    assert!((h.hands_time - 0.3).abs() < 1e-6 && (h.back_turns - 1.0).abs() < 1e-9);
    assert!(!g.back_tuck.success, "two flights and a hand");
    // the elbow down too, under-rotated, or a second visit to the hands: no
    let h = judge(&handspring(1.0, true, 2.5)).back_handspring;
    assert!(h.reason.unwrap().starts_with("elbow_pt touched the ground at 0.600 s"));
    let h = judge(&handspring(0.7, false, 2.5)).back_handspring;
    assert!(h.reason.unwrap().contains("the body turns 0.70 backward turns, under 0.9"));
    let mut b = handspring(1.0, false, 2.5);
    for i in 2000..2100 {
        b.contact[i * 9] = 0;
        b.contact[i * 9 + 1] = 0;
        b.contact[i * 9 + 8] = 1;
    }
    let h = judge(&b).back_handspring;
    assert_eq!(h.sequence, vec!["feet", "hands", "feet", "hands", "feet"]);
    assert!(!h.success);
    // feet and hand down together on the way is a transition, not a phase
    let mut b = handspring(1.0, false, 2.5);
    for i in 550..650 {
        b.contact[i * 9] = 1;
        b.contact[i * 9 + 8] = 1;
    }
    assert!(judge(&b).back_handspring.success);
}

/// Lying on the back until 0.6 s (pelvis, back, head and heel down, the body face up), the hand
/// touching from 0.3 s to 0.4 s if `hand`; then on the feet, rising upright by 1.0 s, standing
/// to 2.2 s.
fn kip_up(hand: bool) -> Built {
    build(2.2, move |t| {
        let lying: &'static [&'static str] = if hand && (0.3..0.4).contains(&t) { &["heel", "pelvis", "back", "head", "hand"] } else { &["heel", "pelvis", "back", "head"] };
        let mut q = STAND;
        q[2] = FRAC_PI_2 * (1.0 - ((t - 0.6) / 0.4).clamp(0.0, 1.0));
        row(q, if t < 0.6 { lying } else { FEET })
    })
}

#[test]
fn a_kip_up_starts_on_the_back_and_ends_standing_without_the_hands() {
    let g = judge(&kip_up(false));
    let k = &g.kip_up;
    assert!(k.success, "{:?}", k.reason);
    assert!(k.starts_lying && k.start_angle_error < 1e-9);
    assert_eq!(k.start_support, vec!["heel", "pelvis", "back", "head"]);
    assert!((k.rise.unwrap() - 0.6).abs() < 1e-9 && k.hand_contact.is_none());
    assert!(k.standing > 1.2, "upright within 0.35 rad before 1.0 s: {}", k.standing);
    let k = judge(&kip_up(true)).kip_up;
    assert!(!k.success && (k.hand_contact.unwrap() - 0.3).abs() < 1e-9);
    assert_eq!(k.reason.as_deref(), Some("the hand touched the ground at 0.300 s"));
    // standing from the start is not a kip-up, nor is lying face down
    let k = judge(&tuck(1.0, 0.5, 1.3, 2.8, FEET)).kip_up;
    assert!(k.reason.unwrap().contains("first contact heel, toe, not the pelvis or the back"));
    let mut b = kip_up(false);
    for i in 0..600 {
        b.q[i * 8 + 2] = -FRAC_PI_2;
    }
    let k = judge(&b).kip_up;
    assert!(!k.starts_lying && (k.start_angle_error - PI).abs() < 1e-9, "face down is pi from face up");
}

/// `count` back somersaults of 0.6 s, 1.2 s apart on the feet, standing 1 s at the end.
fn flips(count: usize, turns: f64) -> Built {
    let seconds = 0.5 + 1.2 * count as f64 + 1.0;
    build(seconds, move |t| {
        let k = ((t - 0.5) / 1.2).floor();
        let u = t - 0.5 - 1.2 * k;
        let air = t >= 0.5 && (k as usize) < count && u < 0.6;
        let done = if t < 0.5 { 0.0 } else { k.min(count as f64) + if air { u / 0.6 } else if (k as usize) < count { 1.0 } else { 0.0 } };
        let mut q = turned(turns * done);
        q[1] = if air { 0.5 } else { 0.0 };
        row(q, if air { AIR } else { FEET })
    })
}

#[test]
fn flips_count_back_somersaults_landed_on_the_feet() {
    let a = run(&flips(3, 1.0), &Settings::default());
    let f = &a.gymnastics.as_ref().unwrap().flips;
    assert_eq!(a.flights.len(), 3);
    assert!(f.success && f.clean && f.landed == 3, "{:?}", f.reason);
    assert!((f.landings[0] - 1.1).abs() < 1e-9);
    let f = judge(&flips(2, 1.0)).flips;
    assert!(!f.success && f.landed == 2);
    let f = judge(&flips(4, -1.0)).flips;
    assert_eq!(f.landed, 0, "forward somersaults are not back ones");
    // lasting the planned duration: 5.1 s of 6 s planned is short
    let planned = Settings { planned_duration: Some(6.0), ..Settings::default() };
    let f = run(&flips(3, 1.0), &planned).gymnastics.unwrap().flips;
    assert_eq!(f.reason.as_deref(), Some("lasts 5.10 s of the 6.00 s planned"));
    let planned = Settings { planned_duration: Some(5.1), ..Settings::default() };
    assert!(run(&flips(3, 1.0), &planned).gymnastics.unwrap().flips.success);
    // a hand put down once spoils the run
    let mut b = flips(3, 1.0);
    b.contact[1500 * 9 + 8] = 1;
    let f = judge(&b).flips;
    assert!(!f.success && !f.clean && f.landed == 3);
}

#[test]
fn a_figure_without_feet_and_hand_has_no_gymnastics() {
    let fig = parse_figure(builtin::figure("acrobot").unwrap(), "acrobot").unwrap();
    let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
    let q: Vec<f64> = t.iter().flat_map(|_| [0.0, 0.0, FRAC_PI_2, 0.0]).collect();
    let qd = vec![0.0; q.len()];
    let contact: Vec<u8> = t.iter().flat_map(|_| [1, 0, 0]).collect();
    let s = Samples { t: &t, q: &q, qd: &qd, contact: &contact, targets: None };
    let a = analyze(&fig, &Terrain::flat(0.0), &s, &Settings::default()).unwrap();
    assert!(a.gymnastics.is_none());
    assert!(a.limits.torques.is_none() && a.limits.angles.is_empty() && a.limits.reached.is_empty());
}

#[test]
fn limits_reached_report_the_excess_and_the_saturation() {
    // the knee over-straightened to -0.1 rad (limits [0, 2.6]) from 1.0 s to 1.2 s
    let mut b = build(2.0, |t| {
        let mut q = STAND;
        if (1.0..1.2).contains(&t) {
            q[4] = -0.1;
        }
        row(q, FEET)
    });
    // and the hip servo asked for 1.0 rad of extension from 0.5 s to 0.6 s: 1500 N m, limit 600
    for i in 500..600 {
        b.targets[i * 5 + 2] = 1.0;
    }
    let a = run(&b, &Settings::default());
    let l = &a.limits;
    assert_eq!(l.angles.len(), 5);
    let knee = &l.angles[1];
    assert_eq!((knee.joint.as_str(), knee.low, knee.high), ("knee", 0.0, 2.6));
    assert!((knee.max_excess - 0.1).abs() < 1e-12 && knee.side.as_deref() == Some("low"));
    assert!((knee.time_beyond - 0.2).abs() < 1e-9 && (knee.first.unwrap() - 1.0).abs() < 1e-9);
    let torques = l.torques.as_ref().unwrap();
    let hip = &torques[2];
    assert_eq!((hip.joint.as_str(), hip.limit), ("hip", 600.0));
    assert!((hip.max_demand - 1500.0).abs() < 1e-9 && hip.max_torque == 600.0);
    assert!((hip.time_saturated - 0.1).abs() < 1e-9 && (hip.first.unwrap() - 0.5).abs() < 1e-9);
    // the knee servo pushes back against the over-straightening: 1500 x 0.1 = 150 N m, unsaturated
    let knee_servo = &torques[1];
    assert!((knee_servo.max_torque - 150.0).abs() < 1e-9 && knee_servo.time_saturated == 0.0);
    assert_eq!(l.reached, vec!["knee", "hip"]);
    assert!(l.angles[0].first.is_none() && l.angles[0].max_excess == 0.0 && l.angles[0].side.is_none());
    // without targets the torques are not known
    let s = Samples { t: &b.t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: None };
    let a = analyze(&gymnast(), &Terrain::flat(0.0), &s, &Settings::default()).unwrap();
    assert!(a.limits.torques.is_none() && a.limits.reached == vec!["knee"]);
    // targets of the wrong shape are refused
    let s = Samples { t: &b.t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: Some(&b.targets[5..]) };
    assert!(analyze(&gymnast(), &Terrain::flat(0.0), &s, &Settings::default()).unwrap_err().message.contains("targets must have"));
}
