//! Flight: the free acrobot in the air obeys the conservation laws and the integrators converge
//! at their orders.

mod common;
use common::*;
use tumble_core::dynamics::{Integrator, Simulator, State};

const Q0: [f64; 4] = [0.3, 2.0, 1.2, 0.4];
const QD0: [f64; 4] = [1.5, 4.0, 3.0, -2.0];

fn com(s: &mut Simulator, st: &State) -> ([f64; 2], [f64; 2]) {
    let fig = s.figure().clone();
    s.measure(&st.q, &st.qd).total_com(&fig)
}

fn momentum(s: &mut Simulator, st: &State) -> f64 {
    let fig = s.figure().clone();
    s.measure(&st.q, &st.qd).angular_momentum(&fig)
}

/// The centre of mass follows c0 + v0 t - g t^2 / 2 whatever the servo does (internal torque).
#[test]
fn centre_of_mass_follows_the_parabola() {
    for (integrator, tol) in [(Integrator::Rk4, 2e-6)] {
        let mut s = sim(figure("acrobot"), sky(), 0.001, integrator);
        let mut st = s.state(&Q0, &QD0).unwrap();
        let (c0, v0) = com(&mut s, &st);
        for k in 1..=1000 {
            let target = if (k / 100) % 2 == 0 { 1.5 } else { -1.5 };
            s.step(&mut st, &[target]).unwrap();
            if k % 100 == 0 {
                let t = k as f64 * 0.001;
                let (c, _) = com(&mut s, &st);
                let want = [c0[0] + v0[0] * t, c0[1] + v0[1] * t - 0.5 * 9.81 * t * t];
                let err = ((c[0] - want[0]).powi(2) + (c[1] - want[1]).powi(2)).sqrt();
                assert!(err < tol, "{integrator:?} t={t}: com off the parabola by {err}");
            }
        }
    }
}

/// Largest drift of the angular momentum about the centre of mass over 1 s of flight at `dt`,
/// with the servo swinging the body between +2 and -2 rad every 0.15 s.
fn momentum_drift(dt: f64) -> (f64, f64, f64) {
    let mut s = sim(figure("acrobot"), sky(), dt, Integrator::Rk4);
    let mut st = s.state(&Q0, &QD0).unwrap();
    let l0 = momentum(&mut s, &st);
    let (mut worst, mut swing): (f64, f64) = (0.0, 0.0);
    let n = (1.0 / dt).round() as usize;
    for k in 0..n {
        let target = if ((k as f64 + 0.5) * dt / 0.15) as usize % 2 == 0 { 2.0 } else { -2.0 };
        s.step(&mut st, &[target]).unwrap();
        worst = worst.max((momentum(&mut s, &st) - l0).abs());
        swing = swing.max((st.q[3] - Q0[3]).abs());
    }
    (worst, l0, swing)
}

/// Angular momentum about the centre of mass stays constant while the servo swings the body:
/// what drift there is, is RK4's truncation error (it shrinks 16 times when dt halves).
#[test]
fn angular_momentum_about_the_centre_of_mass_is_conserved_in_flight() {
    let (d1, l0, swing) = momentum_drift(0.001);
    assert!(swing > 1.0, "the servo must swing the body: {swing} rad");
    assert!(d1 < 2e-6, "angular momentum drifted by {d1} from {l0}");
    let (d2, _, _) = momentum_drift(0.0005);
    assert!(d1 / d2 > 12.0, "drift {d1} -> {d2} when dt halves: not truncation error");
}

/// With the servos off, energy is conserved: RK4 drifts less than 1e-6 J over 1 s.
#[test]
fn energy_is_conserved_with_servos_off() {
    let mut s = sim(figure("acrobot"), sky(), 0.001, Integrator::Rk4);
    s.set_gains(Some(0.0), Some(0.0));
    let mut st = s.state(&Q0, &QD0).unwrap();
    let e0 = energy(&mut s, &st);
    run(&mut s, &mut st, &[0.0], 1000);
    let drift = (energy(&mut s, &st) - e0).abs();
    assert!(drift < 1e-6, "RK4 energy drift {drift} J over 1 s");
    // semi-implicit Euler is symplectic: bounded, small error
    let mut s = sim(figure("acrobot"), sky(), 0.001, Integrator::Euler);
    s.set_gains(Some(0.0), Some(0.0));
    let mut st = s.state(&Q0, &QD0).unwrap();
    run(&mut s, &mut st, &[0.0], 1000);
    let drift = (energy(&mut s, &st) - e0).abs();
    assert!(drift < 1.0, "Euler energy error {drift} J of {e0} J over 1 s");
}

fn final_q(integrator: Integrator, dt: f64, t_end: f64) -> Vec<f64> {
    let mut s = sim(figure("acrobot"), sky(), dt, integrator);
    s.set_gains(Some(0.0), Some(0.0));
    let mut st = s.state(&Q0, &QD0).unwrap();
    let steps = (t_end / dt).round() as usize;
    run(&mut s, &mut st, &[0.0], steps);
    let mut v = st.q.clone();
    v.extend(st.qd);
    v
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

/// Halving dt shrinks RK4's error about 16 times and Euler's about 2 times.
#[test]
fn integrators_converge_at_their_orders() {
    let t_end = 0.5;
    let reference = final_q(Integrator::Rk4, 0.0000625, t_end);
    let e1 = dist(&final_q(Integrator::Rk4, 0.004, t_end), &reference);
    let e2 = dist(&final_q(Integrator::Rk4, 0.002, t_end), &reference);
    let r = e1 / e2;
    assert!((13.0..19.0).contains(&r), "RK4 error ratio {r} ({e1} -> {e2})");
    let e1 = dist(&final_q(Integrator::Euler, 0.002, t_end), &reference);
    let e2 = dist(&final_q(Integrator::Euler, 0.001, t_end), &reference);
    let r = e1 / e2;
    assert!((1.7..2.3).contains(&r), "Euler error ratio {r} ({e1} -> {e2})");
}
