//! The equations of motion against DESIGN.md's reference accelerations and analytic cases.

mod common;
use common::*;
use tumble_core::dynamics::Integrator;

/// DESIGN.md section 2: the paper's acrobot at q = (0, 1, pi/2 + 0.3, 0.7),
/// qdot = (0.5, -1, 2, -3), joint torque 15 N m, no contact.
#[test]
fn reference_accelerations_of_the_free_acrobot() {
    let mut s = sim(figure("acrobot"), sky(), 0.001, Integrator::Euler);
    s.set_gains(Some(0.0), Some(0.0));
    let q = [0.0, 1.0, std::f64::consts::FRAC_PI_2 + 0.3, 0.7];
    let qd = [0.5, -1.0, 2.0, -3.0];
    let st = s.state(&q, &qd).unwrap();
    let qdd = s.accelerations(&st, &[0.0], Some(&[15.0])).unwrap();
    let want = [-8.1336800418, -7.1104664970, -11.9179039085, 23.0409708750];
    for i in 0..4 {
        assert!((qdd[i] - want[i]).abs() < 1e-9, "qdd[{i}] = {:.10}, want {:.10}", qdd[i], want[i]);
    }
}

/// The same torque through the servo law gives the same accelerations: kp (target - phi) = 15.
#[test]
fn servo_torque_enters_as_a_joint_torque() {
    let mut s = sim(figure("acrobot"), sky(), 0.001, Integrator::Euler);
    s.set_gains(Some(100.0), Some(0.0));
    let q = [0.0, 1.0, std::f64::consts::FRAC_PI_2 + 0.3, 0.7];
    let qd = [0.5, -1.0, 2.0, -3.0];
    let st = s.state(&q, &qd).unwrap();
    let qdd = s.accelerations(&st, &[0.7 + 0.15], None).unwrap();
    assert!((qdd[3] - 23.0409708750).abs() < 1e-9);
}
