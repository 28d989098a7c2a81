//! Stiff figures at the paper's 1 ms step: a light foot under strong servos (kd dt / I about 20)
//! is stable with the damping implicit, in both integrators, and agrees with a fine-step
//! reference; a stage that must blow up is a fault, never a survived stage.

mod common;
use common::*;
use tumble_core::contact::Terrain;
use tumble_core::dynamics::{EnergyGuard, Integrator, Params, Simulator, State};
use tumble_core::model::parse_figure;

/// The stiff gymnast: standing, every servo holding its start angle (heel at the origin).
const Q0: [f64; 8] = [0.0, 0.0, 0.0, 1.45, 0.0, 0.0, -std::f64::consts::PI, 0.0];

fn gymnast(dt: f64, integrator: Integrator, implicit: bool) -> Simulator {
    let fig = parse_figure(include_str!("data/stiff-gymnast.toml"), "stiff-gymnast.toml").unwrap();
    Simulator::new(fig, Terrain::flat(0.0), Params { dt, integrator, implicit, ..Params::default() }).unwrap()
}

struct Run {
    /// the foot's angle (the root link's) at 1.5 s
    foot: f64,
    /// the largest kinetic energy on the way, J
    ke_max: f64,
    fault: Option<usize>,
}

/// 1.5 s holding the start angles.
fn stand(dt: f64, integrator: Integrator, implicit: bool) -> Run {
    let mut s = gymnast(dt, integrator, implicit);
    let mut st: State = s.state(&Q0, &[0.0; 8]).unwrap();
    let hold = Q0[3..].to_vec();
    let fig = s.figure().clone();
    let n = (1.5 / dt).round() as usize;
    let mut ke_max: f64 = 0.0;
    for k in 0..n {
        if s.step(&mut st, &hold).is_err() {
            return Run { foot: f64::NAN, ke_max, fault: Some(k) };
        }
        ke_max = ke_max.max(s.measure(&st.q, &st.qd).kinetic_energy(&fig));
    }
    Run { foot: st.q[2], ke_max, fault: None }
}

/// The reference: semi-implicit Euler at 0.05 ms, where even the explicit step is stable.
#[test]
fn the_fine_step_reference_tips_forward_onto_the_toe() {
    let explicit = stand(0.00005, Integrator::Euler, false);
    let implicit = stand(0.00005, Integrator::Euler, true);
    assert!(explicit.fault.is_none() && implicit.fault.is_none());
    assert!((explicit.foot - -0.669).abs() < 0.01, "explicit reference {}", explicit.foot);
    assert!((implicit.foot - explicit.foot).abs() < 0.01, "implicit {} explicit {}", implicit.foot, explicit.foot);
    assert!(explicit.ke_max < 100.0);
}

/// At 1 ms, both integrators: no fault, the foot within 0.05 rad of the reference, the kinetic
/// energy never above 150 J.
#[test]
fn the_stiff_gymnast_at_one_millisecond_agrees_with_the_reference() {
    let reference = stand(0.00005, Integrator::Euler, true).foot;
    for integrator in [Integrator::Euler, Integrator::Rk4] {
        let r = stand(0.001, integrator, true);
        assert_eq!(r.fault, None, "{integrator:?} faulted");
        assert!((r.foot - reference).abs() < 0.05, "{integrator:?}: foot {} against {reference}", r.foot);
        assert!(r.ke_max < 150.0, "{integrator:?}: kinetic energy reached {}", r.ke_max);
    }
}

/// The round-1 explicit step is what failed: Euler runs away (the bug this issue fixed).
#[test]
fn the_explicit_step_runs_away_at_one_millisecond() {
    let r = stand(0.001, Integrator::Euler, false);
    assert!(r.fault.is_some(), "explicit Euler at 1 ms: foot {}, ke {}", r.foot, r.ke_max);
}

/// A servo of kp 1e9 on the acrobot cannot be followed at 1 ms: every integrator reports a
/// fault within a stage, never a finite-looking state.
#[test]
fn a_stage_that_must_blow_up_is_a_fault() {
    for integrator in [Integrator::Euler, Integrator::Rk4] {
        let mut s = sim(figure("acrobot"), Terrain::flat(0.0), 0.001, integrator);
        s.set_gains(Some(1e9), Some(0.0));
        let mut st = s.state(&[0.0, 0.0, 1.2, 0.3], &[0.0; 4]).unwrap();
        let fault = (0..200).find(|_| s.step(&mut st, &[2.0]).is_err());
        assert!(fault.is_some(), "{integrator:?}: 200 steps at kp 1e9 without a fault");
    }
}

/// The round-1 explicit RK4 at 1 ms lets the stiff gymnast's energy climb to 1e5 J without a
/// fault of the step: the stage's energy guard reports it, so a planner counts the stage as
/// failed (the stage runner checks the guard at every stage's end).
#[test]
fn the_energy_guard_catches_a_blow_up_the_step_does_not() {
    let mut s = gymnast(0.001, Integrator::Rk4, false);
    let mut st: State = s.state(&Q0, &[0.0; 8]).unwrap();
    let hold = Q0[3..].to_vec();
    let (mut torque, mut angle) = (vec![0.0; 5], vec![0.0; 5]);
    let fig = s.figure().clone();
    let mut caught = None;
    'stages: for stage in 0..10 {
        let kinetic = s.measure(&st.q, &st.qd).kinetic_energy(&fig);
        let mut guard = EnergyGuard::new(s.energy(&st), kinetic);
        for _ in 0..200 {
            s.servo_torques(&st, &hold, &mut torque, &mut angle);
            if s.step(&mut st, &hold).is_err() {
                break 'stages;
            }
            guard.add_work(s.servo_work(&st, &torque, &angle));
        }
        if guard.check(s.energy(&st)).is_err() {
            caught = Some(stage);
            break;
        }
    }
    let stage = caught.expect("the energy guard never fired, or a step fault came first");
    assert!(stage < 10);
    // and the implicit step's stages all pass the guard
    let mut s = gymnast(0.001, Integrator::Rk4, true);
    let mut st: State = s.state(&Q0, &[0.0; 8]).unwrap();
    for _ in 0..7 {
        let kinetic = s.measure(&st.q, &st.qd).kinetic_energy(&fig);
        let mut guard = EnergyGuard::new(s.energy(&st), kinetic);
        for _ in 0..200 {
            s.servo_torques(&st, &hold, &mut torque, &mut angle);
            s.step(&mut st, &hold).unwrap();
            guard.add_work(s.servo_work(&st, &torque, &angle));
        }
        guard.check(s.energy(&st)).unwrap();
    }
}
