//! Pinned figures: the pendulum's period and the double pendulum's energy.

mod common;
use common::*;
use tumble_core::dynamics::Integrator;
use tumble_core::model::parse_figure;

const PENDULUM: &str = r#"
name = "pendulum"
[root]
kind = "pinned"
pin = [0.0, 2.0]
[[link]]
name = "rod"
length = 1.2
mass = 3.0
com = 0.8
inertia = 0.05
"#;

/// Small swings of a pinned link have period 2 pi sqrt(I_pivot / (m g c)).
#[test]
fn pendulum_small_angle_period() {
    let fig = parse_figure(PENDULUM, "pendulum.toml").unwrap();
    let mut s = sim(fig, sky(), 0.0001, Integrator::Rk4);
    let down = -std::f64::consts::FRAC_PI_2;
    let mut st = s.state(&[down + 0.01], &[0.0]).unwrap();
    let (m, c, i): (f64, f64, f64) = (3.0, 0.8, 0.05);
    let want = 2.0 * std::f64::consts::PI * ((i + m * c * c) / (m * 9.81 * c)).sqrt();
    // time the upward zero crossings of the angle's offset from straight down
    let mut crossings = Vec::new();
    let mut prev = st.q[0] - down;
    while crossings.len() < 4 {
        s.step(&mut st, &[]).unwrap();
        let x = st.q[0] - down;
        if prev < 0.0 && x >= 0.0 {
            // linear interpolation inside the step
            crossings.push(st.t - 0.0001 * x / (x - prev));
        }
        prev = x;
    }
    let period = (crossings[3] - crossings[0]) / 3.0;
    assert!((period - want).abs() / want < 1e-5, "period {period}, want {want}");
}

/// The pinned double pendulum (the classic acrobot) with the servo off conserves energy.
#[test]
fn pinned_double_pendulum_conserves_energy() {
    let mut s = sim(figure("acrobot-pinned"), sky(), 0.001, Integrator::Rk4);
    s.set_gains(Some(0.0), Some(0.0));
    let mut st = s.state(&[0.3, 1.0], &[2.0, -1.0]).unwrap();
    let e0 = energy(&mut s, &st);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        run(&mut s, &mut st, &[0.0], 400);
        worst = worst.max((energy(&mut s, &st) - e0).abs());
    }
    assert!(worst < 1e-5, "energy drift {worst} J over 2 s");
    // the pin holds: the foot stays at the origin
    let fig = s.figure().clone();
    let k = s.measure(&st.q, &st.qd);
    let foot = k.point(fig.points[0].link, fig.points[0].at_local);
    assert!(foot[0].abs() < 1e-15 && foot[1].abs() < 1e-15);
}
