//! Analysis of hand-built motions with known answers, and of one simulated drop.

use std::f64::consts::{FRAC_PI_2, TAU};

use super::series::runs;
use super::*;
use crate::builtin;
use crate::dynamics::{Params, Simulator};
use crate::model::parse_figure;

fn acrobot() -> Figure {
    parse_figure(builtin::figure("acrobot").unwrap(), "acrobot").unwrap()
}

/// A motion sampled every millisecond for `seconds`: `at(t)` gives q = (x, y, theta, waist)
/// and the contact flags of (foot, joint, head).
struct Built {
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    contact: Vec<u8>,
}

fn build(seconds: f64, at: impl Fn(f64) -> ([f64; 4], [u8; 3])) -> Built {
    let n = (seconds / 0.001).round() as usize + 1;
    let mut b = Built { t: Vec::new(), q: Vec::new(), qd: Vec::new(), contact: Vec::new() };
    for i in 0..n {
        let t = i as f64 * 0.001;
        let (q, c) = at(t);
        b.t.push(t);
        b.q.extend_from_slice(&q);
        b.qd.extend_from_slice(&[0.0; 4]);
        b.contact.extend_from_slice(&c);
    }
    b
}

fn run(b: &Built, settings: &Settings) -> Analysis {
    let s = Samples { t: &b.t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: None };
    analyze(&acrobot(), &Terrain::flat(0.0), &s, settings).unwrap()
}

const FOOT: [u8; 3] = [1, 0, 0];
const HEAD: [u8; 3] = [0, 0, 1];
const AIR: [u8; 3] = [0, 0, 0];

/// Stand on the foot, then somersault in the air from `t0` to `t1` turning `turns` while the
/// foot travels `travel`, then stand again.
fn somersault(turns: f64, travel: f64, t0: f64, t1: f64, seconds: f64) -> Built {
    build(seconds, move |t| {
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let air = t >= t0 && t < t1;
        let y = if air { 2.0 * (1.0 - (2.0 * u - 1.0).powi(2)) } else { -0.001 };
        ([travel * u, y, FRAC_PI_2 + TAU * turns * u, 0.0], if air { AIR } else { FOOT })
    })
}

#[test]
fn runs_are_maximal_and_end_exclusive() {
    let v = [false, true, true, false, true];
    assert_eq!(runs(v.len(), |i| v[i]), vec![(1, 3), (4, 5)]);
    assert_eq!(runs(3, |_| false), vec![]);
}

#[test]
fn a_counter_clockwise_somersault_travelling_forwards_is_a_back_flip() {
    let a = run(&somersault(1.0, 2.0, 0.5, 1.5, 2.0), &Settings::default());
    assert_eq!(a.flights.len(), 1);
    let f = &a.flights[0];
    assert!((f.t0 - 0.5).abs() < 1e-9 && (f.t1 - 1.5).abs() < 1e-9);
    assert!((f.rotation - 1.0).abs() < 1e-9, "rotation {}", f.rotation);
    assert!((f.travel - 2.0).abs() < 1e-9);
    assert_eq!(f.takeoff.as_deref(), Some(&["foot".to_string()][..]));
    assert_eq!((a.facing, a.facing_from.as_str()), (1, "setting"));
    assert_eq!(a.somersaults.count, 1);
    let s = &a.somersaults.list[0];
    assert_eq!((s.turns, s.direction, s.by_travel), (1, Direction::Back, Some(Direction::Back)));
    assert_eq!(a.somersaults.back, 1);
    let foot = &a.contacts[0];
    assert_eq!(foot.name, "foot");
    assert_eq!(foot.intervals.len(), 2);
    assert!((foot.intervals[0][1] - 0.5).abs() < 1e-9 && (foot.intervals[1][0] - 1.5).abs() < 1e-9);
    assert!((foot.time - 1.0).abs() < 1e-6, "time {}", foot.time);
    let joint = &a.contacts[1];
    assert!(joint.intervals.is_empty() && joint.time == 0.0 && joint.time.is_sign_positive(), "never in contact is +0 s");
    assert!((a.rotation - 1.0).abs() < 1e-9);
}

#[test]
fn facing_minus_x_mirrors_the_direction() {
    let minus = Settings { facing: Facing::MinusX, ..Settings::default() };
    let a = run(&somersault(1.0, 2.0, 0.5, 1.5, 2.0), &minus);
    assert_eq!((a.facing, a.somersaults.list[0].direction), (-1, Direction::Forward));
    // facing the way it travels: -x here
    let travel = Settings { facing: Facing::Travel, ..Settings::default() };
    let a = run(&somersault(1.0, -2.0, 0.5, 1.5, 2.0), &travel);
    assert_eq!((a.facing, a.facing_from.as_str()), (-1, "travel"));
    assert_eq!(a.somersaults.list[0].direction, Direction::Forward);
    let a = run(&somersault(-1.0, -2.0, 0.5, 1.5, 2.0), &travel);
    assert_eq!(a.somersaults.list[0].direction, Direction::Back);
    // the default faces +x whatever the travel; by_travel reads the flight's own travel
    let a = run(&somersault(-1.0, -2.0, 0.5, 1.5, 2.0), &Settings::default());
    let s = &a.somersaults.list[0];
    assert_eq!((a.facing, s.direction, s.by_travel), (1, Direction::Forward, Some(Direction::Back)));
}

#[test]
fn facing_by_travel_with_no_travel_faces_plus_x() {
    let travel = Settings { facing: Facing::Travel, ..Settings::default() };
    // 0.05 m in 2 s (and in the 1 s flight) is under 0.1 m/s
    let a = run(&somersault(1.0, 0.05, 0.5, 1.5, 2.0), &travel);
    assert_eq!((a.facing, a.facing_from.as_str()), (1, "default"));
    assert_eq!((a.somersaults.list[0].direction, a.somersaults.list[0].by_travel), (Direction::Back, None));
    let a = run(&somersault(-1.0, -0.1, 0.5, 1.5, 2.0), &travel);
    assert_eq!(a.somersaults.list[0].direction, Direction::Forward);
    let a = run(&somersault(-1.0, -0.3, 0.5, 1.5, 2.0), &travel);
    assert_eq!((a.facing, a.somersaults.list[0].direction), (-1, Direction::Back));
}

#[test]
fn whole_turns_round_the_rotation() {
    for (turns, want) in [(-2.2, 2), (1.8, 2), (2.9, 3), (0.6, 1)] {
        let a = run(&somersault(turns, 3.0, 0.5, 1.5, 2.0), &Settings::default());
        assert_eq!(a.somersaults.list[0].turns, want, "{turns} turns");
        assert_eq!(a.somersaults.by_turns.get(&want), Some(&1));
        assert!((a.somersaults.max_rotation - turns.abs()).abs() < 1e-9);
    }
    let a = run(&somersault(0.4, 3.0, 0.5, 1.5, 2.0), &Settings::default());
    assert_eq!(a.somersaults.count, 0, "under half a turn is no somersault");
    assert!((a.max_flight_rotation - 0.4).abs() < 1e-9);
}

/// Two somersaults, `gap` seconds apart: turns a then b, travelling +x.
fn two(a: f64, b: f64, gap: f64) -> Built {
    let (s1, e1) = (0.5, 1.5);
    let (s2, e2) = (e1 + gap, e1 + gap + 1.0);
    build(e2 + 0.5, move |t| {
        let x = 3.0 * t;
        if t >= s1 && t < e1 {
            ([x, 1.0, FRAC_PI_2 + TAU * a * (t - s1), 0.0], AIR)
        } else if t >= s2 && t < e2 {
            ([x, 1.0, FRAC_PI_2 + TAU * (a + b * (t - s2)), 0.0], AIR)
        } else {
            let th = if t < s1 { 0.0 } else if t < s2 { a } else { a + b };
            ([x, -0.001, FRAC_PI_2 + TAU * th, 0.0], FOOT)
        }
    })
}

#[test]
fn a_back_flip_followed_by_a_forward_flip_within_the_window() {
    let a = run(&two(1.0, -1.0, 1.0), &Settings::default());
    assert_eq!(a.somersaults.count, 2);
    assert_eq!(a.somersaults.back_then_forward, vec![[0, 1]]);
    let a = run(&two(1.0, -1.0, 4.0), &Settings::default());
    assert!(a.somersaults.back_then_forward.is_empty(), "4 s apart is not 'immediately'");
    let a = run(&two(-1.0, 1.0, 1.0), &Settings::default());
    assert!(a.somersaults.back_then_forward.is_empty(), "forward then back is the other order");
}

#[test]
fn short_airborne_gaps_are_bounces_not_flights() {
    let b = build(1.0, |t| {
        let air = (0.3..0.31).contains(&t) || (0.6..0.7).contains(&t);
        ([0.0, 0.0, FRAC_PI_2, 0.0], if air { AIR } else { FOOT })
    });
    let a = run(&b, &Settings::default());
    assert_eq!((a.flights.len(), a.bounces), (1, 1));
    assert_eq!(a.stances.len(), 2);
    assert_eq!(a.stances[0].support, vec!["foot".to_string()]);
}

#[test]
fn a_flight_landing_on_another_point_is_no_somersault() {
    let b = build(2.0, |t| {
        let u = ((t - 0.5) / 1.0).clamp(0.0, 1.0);
        let c = if t < 0.5 { FOOT } else if t < 1.5 { AIR } else { HEAD };
        ([2.0 * u, 1.0, FRAC_PI_2 + TAU * 1.2 * u, 0.0], c)
    });
    let a = run(&b, &Settings::default());
    assert_eq!(a.flights[0].landing.as_deref(), Some(&["head".to_string()][..]));
    assert_eq!(a.somersaults.count, 0);
}

/// Leg-over-arm: support alternates foot, head, foot, ... every 0.5 s while theta turns
/// clockwise `turns` in all; the joint stays `joint_y` up.
fn cartwheel(turns: f64, seconds: f64, both_at: Option<f64>) -> Built {
    build(seconds, move |t| {
        let theta = FRAC_PI_2 - TAU * turns * t / seconds;
        let phase = (t / 0.5).floor() as usize;
        let mut c = if phase.is_multiple_of(2) { FOOT } else { HEAD };
        if both_at.is_some_and(|b| (t - b).abs() < 0.0005) {
            c = [1, 0, 1];
        }
        ([0.5 * t, 0.0, theta, 0.0], c)
    })
}

#[test]
fn cartwheel_counts_alternations_and_clockwise_turns() {
    let a = run(&cartwheel(2.5, 3.9, None), &Settings::default());
    let c = a.cartwheel.as_ref().unwrap();
    assert_eq!(c.ends, ["foot".to_string(), "head".to_string()]);
    assert_eq!(c.middle, vec!["joint".to_string()]);
    assert_eq!(c.alternations, 7, "8 supports of 0.5 s");
    assert_eq!((c.full_turns, c.direction.as_str()), (2, "clockwise"));
    assert!((c.rotation + 2.5).abs() < 1e-9);
    assert_eq!((c.both_ends_down, c.middle_contact), (0.0, 0.0));
    // the joint is 1 m from the foot along the leg: its lowest point is the leg pointing down
    assert!((c.min_middle_clearance.unwrap() + 1.0).abs() < 1e-3);
    let a = run(&cartwheel(2.5, 3.9, Some(1.2)), &Settings::default());
    assert!((a.cartwheel.unwrap().both_ends_down - 0.001).abs() < 1e-9);
}

/// Hops of 0.2 s every 0.5 s, each 0.3 m forward and turning +0.05 in the air;
/// `head_touch` puts the head down in the stance after the second hop.
fn hops(count: usize, head_touch: bool) -> Built {
    build(0.5 * count as f64 + 0.3, move |t| {
        let k = (t / 0.5).floor();
        let u = t - 0.5 * k;
        let air = (0.3..0.5).contains(&u) && (k as usize) < count;
        let done = k + if u >= 0.5 { 1.0 } else { 0.0 };
        let x = 0.3 * (done + if air { (u - 0.3) / 0.2 } else { 0.0 });
        let theta = FRAC_PI_2 + 0.05 * TAU * (done + if air { (u - 0.3) / 0.2 } else { 0.0 });
        let mut c = if air { AIR } else { FOOT };
        if head_touch && k == 2.0 && u < 0.1 {
            c = [1, 0, 1];
        }
        ([x, if air { 0.2 } else { -0.001 }, theta, 0.0], c)
    })
}

#[test]
fn hops_are_flights_between_stances_on_the_foot_alone() {
    let a = run(&hops(6, false), &Settings::default());
    let h = a.hops.as_ref().unwrap();
    assert_eq!(h.point, "foot");
    assert_eq!(h.count, 6);
    assert!((h.distance - 6.0 * 0.3).abs() < 0.01, "distance {}", h.distance);
    assert!((h.progress - 6.0 * 0.3).abs() < 0.01, "progress {}", h.progress);
    assert!((h.max_rotation - 0.05).abs() < 0.001);
    // a stance touching the head spoils the hops on either side of it
    let a = run(&hops(6, true), &Settings::default());
    assert_eq!(a.hops.unwrap().count, 4);
}

#[test]
fn settings_choose_the_points() {
    let b = hops(3, false);
    let s = Settings { hop_point: Some("head".into()), ..Settings::default() };
    assert_eq!(run(&b, &s).hops.unwrap().count, 0);
    let s = Settings { ends: Some(["foot".into(), "joint".into()]), ..Settings::default() };
    assert_eq!(run(&b, &s).cartwheel.unwrap().middle, vec!["head".to_string()]);
}

#[test]
fn bad_samples_and_settings_are_refused_with_a_reason() {
    let b = hops(2, false);
    let fig = acrobot();
    let flat = Terrain::flat(0.0);
    let short = Samples { t: &b.t, q: &b.q[4..], qd: &b.qd, contact: &b.contact, targets: None };
    let e = analyze(&fig, &flat, &short, &Settings::default()).unwrap_err();
    assert!(e.message.contains("q must have"), "{e}");
    let mut t = b.t.clone();
    t[5] = 0.0;
    let back = Samples { t: &t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: None };
    assert!(analyze(&fig, &flat, &back, &Settings::default()).unwrap_err().message.contains("never decrease"));
    let ok = Samples { t: &b.t, q: &b.q, qd: &b.qd, contact: &b.contact, targets: None };
    let s = Settings { hop_point: Some("hand".into()), ..Settings::default() };
    assert!(analyze(&fig, &flat, &ok, &s).unwrap_err().message.contains("'hand' is not a contact point"));
    let s = Settings { min_flight: f64::NAN, ..Settings::default() };
    assert!(analyze(&fig, &flat, &ok, &s).is_err());
    let none = Samples { t: &[], q: &[], qd: &[], contact: &[], targets: None };
    assert!(analyze(&fig, &flat, &none, &Settings::default()).is_err());
}

#[test]
fn settings_read_from_json_with_defaults() {
    let s: Settings = serde_json::from_str(r#"{"min_flight": 0.05, "facing": "travel"}"#).unwrap();
    assert_eq!(s, Settings { min_flight: 0.05, facing: Facing::Travel, ..Settings::default() });
    assert!(serde_json::from_str::<Settings>(r#"{"facing": "up"}"#).is_err());
    assert!(serde_json::from_str::<Settings>(r#"{"min_flite": 0.05}"#).is_err());
}

/// A straight acrobot dropped from 1 m (foot lowest) falls freely for sqrt(2 h / g) before
/// the foot touches: the analysis finds that flight, from the first sample, then the stance.
#[test]
fn a_simulated_drop_is_one_flight_of_the_free_fall_time() {
    let fig = acrobot();
    let mut sim = Simulator::new(fig.clone(), Terrain::flat(0.0), Params::default()).unwrap();
    let mut st = sim.state(&[0.0, 1.0, FRAC_PI_2, 0.0], &[0.0; 4]).unwrap();
    let r = sim.rollout(&mut st, &vec![0.0; 700]);
    assert!(r.fault.is_none());
    let s = Samples { t: &r.t, q: &r.q, qd: &r.qd, contact: &r.contact, targets: None };
    let a = analyze(&fig, &Terrain::flat(0.0), &s, &Settings::default()).unwrap();
    let f = &a.flights[0];
    assert!(f.takeoff.is_none() && f.landing.as_deref() == Some(&["foot".to_string()][..]));
    let fall = (2.0 / crate::dynamics::GRAVITY).sqrt();
    assert!((f.t1 - fall).abs() < 0.002, "landed at {} s, free fall takes {fall} s", f.t1);
    assert!(f.rotation.abs() < 1e-9 && a.somersaults.count == 0);
    assert!(a.stances[0].t0 == f.t1 && a.stances[0].support == vec!["foot".to_string()]);
    assert!(a.contacts[0].min_clearance < 0.0 && a.contacts[2].min_clearance > 1.9);
}

/// The pinned acrobot has no contact points: no flights, no stances, no cartwheel, no hops;
/// its rotation is still measured.
#[test]
fn a_figure_without_contact_points_has_only_its_rotation() {
    let fig = parse_figure(builtin::figure("acrobot-pinned").unwrap(), "acrobot-pinned").unwrap();
    let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.001).collect();
    let q: Vec<f64> = t.iter().flat_map(|&x| [FRAC_PI_2 + TAU * x, 0.3]).collect();
    let qd = vec![0.0; q.len()];
    let s = Samples { t: &t, q: &q, qd: &qd, contact: &[], targets: None };
    let a = analyze(&fig, &Terrain::flat(0.0), &s, &Settings::default()).unwrap();
    assert!(a.flights.is_empty() && a.stances.is_empty() && a.contacts.is_empty());
    assert!(a.cartwheel.is_none() && a.hops.is_none());
    assert!((a.rotation - 1.0).abs() < 1e-9);
    assert_eq!(a.joints[0].name, "waist");
    assert!((a.joints[0].min - 0.3).abs() < 1e-12 && (a.joints[0].max - 0.3).abs() < 1e-12);
}
