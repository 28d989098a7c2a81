//! Joint torques: PD servos towards target angles, and one-sided springs at the joint limits.

use crate::model::{Joint, LimitSpring, Servo};

/// Servo torque, N m: `tau = kp (target - phi) - kd phidot`, clamped to the torque limit.
#[inline(always)]
pub fn servo_torque(s: &Servo, target: f64, phi: f64, phid: f64) -> f64 {
    let tau = s.kp * (target - phi) - s.kd * phid;
    match s.torque_limit {
        Some(lim) => tau.clamp(-lim, lim),
        None => tau,
    }
}

/// Joint-limit torque, N m: a spring-damper that only pushes back into the range.
#[inline(always)]
pub fn limit_torque(j: &Joint, spring: &LimitSpring, phi: f64, phid: f64) -> f64 {
    match j.limits {
        Some((lo, _)) if phi < lo => (spring.stiffness * (lo - phi) - spring.damping * phid).max(0.0),
        Some((_, hi)) if phi > hi => (spring.stiffness * (hi - phi) - spring.damping * phid).min(0.0),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_law_and_limit() {
        let s = Servo { kp: 50.0, kd: 5.0, torque_limit: None };
        assert_eq!(servo_torque(&s, 1.0, 0.5, 2.0), 50.0 * 0.5 - 10.0);
        let s = Servo { torque_limit: Some(3.0), ..s };
        assert_eq!(servo_torque(&s, 1.0, 0.0, 0.0), 3.0);
        assert_eq!(servo_torque(&s, -1.0, 0.0, 0.0), -3.0);
    }

    #[test]
    fn limit_spring_pushes_back_only() {
        let j = Joint {
            name: "j".into(),
            parent: 0,
            child: 1,
            at_parent: [1.0, 0.0],
            servo: Servo { kp: 0.0, kd: 0.0, torque_limit: None },
            limits: Some((-1.0, 1.0)),
            coord: 3,
        };
        let sp = LimitSpring { stiffness: 100.0, damping: 10.0 };
        assert_eq!(limit_torque(&j, &sp, 0.0, 5.0), 0.0);
        assert!((limit_torque(&j, &sp, 1.1, 0.0) + 10.0).abs() < 1e-12);
        // moving back into range fast: damping would pull outward, so nothing
        assert_eq!(limit_torque(&j, &sp, 1.01, -10.0), 0.0);
        assert!(limit_torque(&j, &sp, -1.2, 0.0) > 0.0);
    }
}
