//! Joint torques: PD servos towards target angles, and one-sided springs at the joint limits.

use crate::model::{Joint, LimitSpring, Servo};

/// The servo's torque bound for a torque `tau` at joint speed `phid`, N m, and how fast the
/// bound falls with the speed, N m s/rad: `torque_limit` while the joint stands still or turns
/// against the torque; with `max_speed` and the joint turning the way the torque pushes,
/// `torque_limit (1 - |phid| / max_speed)`, floored at 0 (a linear torque-velocity relation).
#[inline(always)]
fn torque_bound(lim: f64, max_speed: Option<f64>, tau: f64, phid: f64) -> (f64, f64) {
    match max_speed {
        Some(v) if tau * phid > 0.0 => {
            let b = lim * (1.0 - phid.abs() / v);
            if b > 0.0 {
                (b, lim / v)
            } else {
                (0.0, 0.0)
            }
        }
        _ => (lim, 0.0),
    }
}

/// The servos' work over a step, J: `sum torque (angle after - angle)`, from each servo's torque
/// and joint angle before the step and the joint angles after it (one sum, in joint order, for
/// the engine's guard and the kernel alike).
#[inline(always)]
pub fn servo_work(torque: &[f64], angle: &[f64], after: impl Iterator<Item = f64>) -> f64 {
    torque.iter().zip(angle).zip(after).map(|((t, a), b)| t * (b - a)).sum()
}

/// Servo torque, N m: `tau = kp (target - phi) - kd phidot`, clamped to the torque bound
/// (the torque limit, lowered with the speed when the joint has a `max_speed`).
#[inline(always)]
pub fn servo_torque(s: &Servo, target: f64, phi: f64, phid: f64) -> f64 {
    servo_torque_damping(s, target, phi, phid).0
}

/// Servo torque, N m, and its damping for the implicit step, N m s/rad: `-d tau / d phidot`,
/// which is kd while the servo is within its torque bound; once it saturates, the torque is
/// the bound, which does not change with the speed (0) or falls with it (`torque_limit /
/// max_speed` while the joint turns the way the torque pushes).
#[inline(always)]
pub fn servo_torque_damping(s: &Servo, target: f64, phi: f64, phid: f64) -> (f64, f64) {
    let tau = s.kp * (target - phi) - s.kd * phid;
    match s.torque_limit {
        Some(lim) => {
            let (b, slope) = torque_bound(lim, s.max_speed, tau, phid);
            if tau.abs() > b {
                (tau.clamp(-b, b), slope)
            } else {
                (tau, s.kd)
            }
        }
        None => (tau, s.kd),
    }
}

/// The servo torque a step applied, N m, from the joint's angle and rate at the step's start
/// (`phi`, `phid`) and its rate at the step's end (`phid_end`). The step evaluates
/// `servo_torque_damping` at its start and, with implicit damping, takes the damping d at its
/// end (kernel.rs: `tau - h d qddot`, h = dt), so what it applied is
/// `tau - d (phid_end - phid)`: `kp (target - phi) - kd phid_end` within the torque limit, and
/// the limit itself when the servo is saturated at the step's start (then d = 0). A step that
/// starts just inside the limit can so end slightly past it (by `kd |phid_end - phid|`).
/// Without implicit damping it is `tau`. The joint-limit spring is not included.
#[inline(always)]
pub fn applied_servo_torque(s: &Servo, target: f64, phi: f64, phid: f64, phid_end: f64, implicit: bool) -> f64 {
    let (tau, d) = servo_torque_damping(s, target, phi, phid);
    if implicit {
        tau - d * (phid_end - phid)
    } else {
        tau
    }
}

/// Joint-limit torque, N m, and its damping for the implicit step: the limit spring's damping
/// while it pushes, else 0.
#[inline(always)]
pub fn limit_torque_damping(j: &Joint, spring: &LimitSpring, phi: f64, phid: f64) -> (f64, f64) {
    let tau = limit_torque(j, spring, phi, phid);
    (tau, if tau != 0.0 { spring.damping } else { 0.0 })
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
        let s = Servo { kp: 50.0, kd: 5.0, torque_limit: None, max_speed: None };
        assert_eq!(servo_torque(&s, 1.0, 0.5, 2.0), 50.0 * 0.5 - 10.0);
        let s = Servo { torque_limit: Some(3.0), ..s };
        assert_eq!(servo_torque(&s, 1.0, 0.0, 0.0), 3.0);
        assert_eq!(servo_torque(&s, -1.0, 0.0, 0.0), -3.0);
    }

    #[test]
    fn damping_is_kd_until_the_servo_saturates() {
        let s = Servo { kp: 50.0, kd: 5.0, torque_limit: Some(3.0), max_speed: None };
        assert_eq!(servo_torque_damping(&s, 0.01, 0.0, 0.0), (0.5, 5.0));
        assert_eq!(servo_torque_damping(&s, 1.0, 0.0, 0.0), (3.0, 0.0));
        let free = Servo { torque_limit: None, ..s };
        assert_eq!(servo_torque_damping(&free, 1.0, 0.0, 0.0), (50.0, 5.0));
    }

    #[test]
    fn the_limit_falls_with_speed_in_the_direction_of_push() {
        let s = Servo { kp: 1000.0, kd: 0.0, torque_limit: Some(100.0), max_speed: Some(10.0) };
        // at rest, and turning against the torque: the whole limit
        assert_eq!(servo_torque(&s, 1.0, 0.0, 0.0), 100.0);
        assert_eq!(servo_torque(&s, 1.0, 0.0, -5.0), 100.0);
        // turning the way it pushes at half the top speed: half the limit, falling at lim / v
        assert_eq!(servo_torque_damping(&s, 1.0, 0.0, 5.0), (50.0, 10.0));
        assert_eq!(servo_torque(&s, -1.0, 0.0, -5.0), -50.0);
        // at and past the top speed it cannot push at all
        assert_eq!(servo_torque_damping(&s, 1.0, 0.0, 12.0), (0.0, 0.0));
        // within the bound, the PD law and its damping as before
        let s = Servo { kd: 2.0, ..s };
        assert_eq!(servo_torque_damping(&s, 0.01, 0.0, 1.0), (8.0, 2.0));
    }

    #[test]
    fn limit_spring_pushes_back_only() {
        let j = Joint {
            name: "j".into(),
            parent: 0,
            child: 1,
            at_parent: [1.0, 0.0],
            servo: Servo { kp: 0.0, kd: 0.0, torque_limit: None, max_speed: None },
            limits: Some((-1.0, 1.0)),
            coord: 3,
            armature: 0.0,
            damping: 0.0,
            stiffness: 0.0,
            spring_angle: 0.0,
        };
        let sp = LimitSpring { stiffness: 100.0, damping: 10.0 };
        assert_eq!(limit_torque(&j, &sp, 0.0, 5.0), 0.0);
        assert!((limit_torque(&j, &sp, 1.1, 0.0) + 10.0).abs() < 1e-12);
        // moving back into range fast: damping would pull outward, so nothing
        assert_eq!(limit_torque(&j, &sp, 1.01, -10.0), 0.0);
        assert!(limit_torque(&j, &sp, -1.2, 0.0) > 0.0);
    }
}
