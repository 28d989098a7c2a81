//! A MuJoCo model's judges (models.rs), on hand-built motions of a two-link "hopper" whose
//! figure carries an [mjcf] table: a backflip that lands and stands, one that lands on its
//! back, and hopping.

use std::f64::consts::{FRAC_PI_2, TAU};

use super::*;
use crate::model::parse_figure;

const HOPPER: &str = r#"
name = "mini"
[root]
link = "torso"
[[link]]
name = "torso"
length = 0.5
mass = 3.0
[[link]]
name = "leg"
length = 0.5
mass = 2.0
[[joint]]
name = "knee"
parent = "torso"
child = "leg"
at = 0.0
[[point]]
name = "head_tip"
link = "torso"
at = 0.5
contact = true
[[point]]
name = "foot_tip"
link = "leg"
at = 0.5
contact = true
[mjcf]
model = "mini.xml"
[mjcf.joints]
rootx = { coord = "x", sign = 1.0, offset = 0.0, qpos0 = 0.0 }
rootz = { coord = "y", sign = 1.0, offset = 0.0, qpos0 = 0.0 }
rooty = { coord = "theta", sign = -1.0, offset = 1.5707963267948966, qpos0 = 0.0 }
knee = { coord = "knee", sign = 1.0, offset = 3.141592653589793, qpos0 = 0.0 }
[mjcf.geoms]
torso_geom = ["head_tip"]
foot_geom = ["foot_tip"]
"#;

/// Samples every 10 ms: (theta turned by `turns(t)`, x moving at `vx`, in contact as `on(t)`:
/// 0 air, 1 foot, 2 head).
fn judge(seconds: f64, vx: f64, turns: impl Fn(f64) -> f64, on: impl Fn(f64) -> u8) -> Models {
    let fig = parse_figure(HOPPER, "mini").unwrap();
    let n = (seconds / 0.01).round() as usize + 1;
    let (mut t, mut q, mut qd, mut contact) = (vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let ti = i as f64 * 0.01;
        t.push(ti);
        q.extend_from_slice(&[vx * ti, 1.0, FRAC_PI_2 + TAU * turns(ti), std::f64::consts::PI]);
        qd.extend_from_slice(&[vx, 0.0, 0.0, 0.0]);
        let c = on(ti);
        contact.extend_from_slice(&[(c == 2) as u8, (c == 1) as u8]);
    }
    let s = Samples { t: &t, q: &q, qd: &qd, contact: &contact, targets: None };
    analyze(&fig, &crate::contact::Terrain::flat(0.0), &s, &Settings::default()).unwrap().models.expect("an imported figure")
}

/// A full turn counter-clockwise (backwards, facing +x) in a flight from 0.5 s to 1.1 s.
fn flip(t: f64) -> f64 {
    ((t - 0.5) / 0.6).clamp(0.0, 1.0)
}

#[test]
fn a_backflip_lands_on_the_feet_and_stands_a_second() {
    let m = judge(2.5, 0.0, flip, |t| if (0.5..1.1).contains(&t) { 0 } else { 1 });
    assert_eq!(m.feet, ["foot_geom"]);
    assert!(m.backflip.done, "{}", m.backflip.why);
    assert!((m.backflip.turns - 1.0).abs() < 0.02 && m.backflip.on_feet);
    assert!(m.backflip.upright_after >= 1.0);
}

#[test]
fn a_backflip_that_lands_on_the_head_or_falls_after_is_not_done() {
    let head = judge(2.5, 0.0, flip, |t| if (0.5..1.1).contains(&t) { 0 } else if t < 0.5 { 1 } else { 2 });
    assert!(!head.backflip.done && !head.backflip.on_feet, "{}", head.backflip.why);
    // upright for 0.5 s after the landing, then tipped over a quarter turn
    let tips = judge(2.5, 0.0, |t| flip(t) + if t > 1.6 { 0.25 } else { 0.0 }, |t| if (0.5..1.1).contains(&t) { 0 } else { 1 });
    assert!(!tips.backflip.done && (tips.backflip.upright_after - 0.5).abs() < 0.02, "{}", tips.backflip.why);
    // a forward turn is not a backflip
    let fwd = judge(2.5, 0.0, |t| -flip(t), |t| if (0.5..1.1).contains(&t) { 0 } else { 1 });
    assert!(!fwd.backflip.done && fwd.backflip.flight.is_none());
}

#[test]
fn hopping_is_upright_on_the_feet_forward_with_a_flight_a_second() {
    // a 0.2 s flight every 0.5 s, moving forward at 0.5 m/s
    let hop = |t: f64| if (t % 0.5) > 0.3 { 0 } else { 1 };
    let m = judge(10.0, 0.5, |_| 0.0, hop);
    assert!(m.hopping.done, "{}", m.hopping.why);
    assert_eq!(m.hopping.flights, 20);
    assert!(!judge(10.0, -0.5, |_| 0.0, hop).hopping.done);
    assert!(!judge(10.0, 0.5, |_| 0.0, |_| 1).hopping.done);
    assert!(!judge(10.0, 0.5, |t| if t > 5.0 { 0.2 } else { 0.0 }, hop).hopping.done);
}
