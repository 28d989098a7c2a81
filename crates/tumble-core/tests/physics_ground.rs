//! Ground contact: landing, resting, no creep, and Coulomb friction on slopes.

mod common;
use common::*;
use tumble_core::contact::{Ground, Terrain};
use tumble_core::dynamics::{Integrator, Simulator, State};
use tumble_core::model::parse_figure;

/// Lowest point of the figure's contact points in a state.
fn lowest(s: &mut Simulator, st: &State) -> f64 {
    let fig = s.figure().clone();
    let k = s.measure(&st.q, &st.qd);
    fig.points.iter().filter(|p| p.contact).map(|p| k.point(p.link, p.at_local)[1]).fold(f64::INFINITY, f64::min)
}

/// Dropped lying flat from 0.5 m, the acrobot lands with under 3 cm of penetration, rests with
/// under 2 mm of sink, and then does not creep.
#[test]
fn dropped_acrobot_lands_settles_and_does_not_creep() {
    let mut s = sim(figure("acrobot"), Terrain::flat(0.0), 0.001, Integrator::Euler);
    let mut st = s.state(&[0.0, 0.5, 0.0, 0.0], &[0.0; 4]).unwrap();
    let mut peak: f64 = 0.0;
    for _ in 0..2000 {
        s.step(&mut st, &[0.0]).unwrap();
        peak = peak.max(-lowest(&mut s, &st));
    }
    assert!(peak > 0.0 && peak < 0.03, "peak penetration {peak} m");
    let sink = -lowest(&mut s, &st);
    assert!(sink > 0.0 && sink < 0.002, "resting sink {sink} m");
    let before = st.q.clone();
    run(&mut s, &mut st, &[0.0], 3000);
    for i in 0..4 {
        assert!((st.q[i] - before[i]).abs() < 1e-6, "q[{i}] crept from {} to {}", before[i], st.q[i]);
    }
    assert!(st.qd.iter().all(|v| v.abs() < 1e-6), "still moving: {:?}", st.qd);
}

const PLANK: &str = r#"
name = "plank"
[[link]]
name = "plank"
length = 1.0
mass = 5.0
[[point]]
name = "a"
link = "plank"
at = 0.0
contact = true
[[point]]
name = "b"
link = "plank"
at = 1.0
contact = true
"#;

/// Distance the plank slides down a slope of `deg` degrees in 2 s with friction mu.
fn slide(deg: f64, mu: f64) -> f64 {
    let a = deg.to_radians();
    let ground = Ground { friction: mu, ..Ground::default() };
    let terrain = Terrain::from_points("slope", vec![[-20.0, -20.0 * a.tan()], [20.0, 20.0 * a.tan()]], ground).unwrap();
    let fig = parse_figure(PLANK, "plank.toml").unwrap();
    let mut s = sim(fig, terrain, 0.001, Integrator::Euler);
    // lying on the slope, its root end at the origin, just touching
    let mut st = s.state(&[0.0, 0.0, a], &[0.0; 3]).unwrap();
    run(&mut s, &mut st, &[], 300);
    let start = st.q[0];
    run(&mut s, &mut st, &[], 2000);
    start - st.q[0]
}

/// Steeper than atan(mu) it slides down; shallower it stays put.
#[test]
fn friction_holds_below_atan_mu_and_slides_above() {
    let mu: f64 = 0.5;
    let critical = mu.atan().to_degrees();
    let still = slide(critical - 5.0, mu);
    assert!(still.abs() < 1e-6, "slid {still} m at {:.1} deg", critical - 5.0);
    let moved = slide(critical + 5.0, mu);
    assert!(moved > 0.5, "slid only {moved} m at {:.1} deg", critical + 5.0);
    // and with the default mu = 1 the critical angle is 45 degrees
    assert!(slide(40.0, 1.0).abs() < 1e-6);
    assert!(slide(50.0, 1.0) > 0.5);
}
