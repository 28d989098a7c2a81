//! Limits reached (DESIGN.md section 8): joint angles beyond their `limits` and servo torques at
//! their `torque_limit`, with how far, how hard and for how long.
//!
//! A servo's torque is recomputed per sample from the state and the targets in force from that
//! sample to the next, with the gains in force (the figure's, after the task's overrides):
//!
//!   demand = kp (target - phi) - kd phidot,   tau = clamp(demand, -limit, limit)
//!
//! (dynamics/servo.rs; the integrator's implicit damping does not change the torque at the
//! sample's own state). `demand` is reported too: "saturated" means |demand| > limit.

use serde::Serialize;

use super::series::Series;
use super::Samples;
use crate::dynamics::servo::servo_torque;
use crate::model::{Figure, Servo};

/// One joint with `limits`: how far beyond [low, high] it went and for how long.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AngleLimit {
    pub joint: String,
    /// the joint's limits, rad
    pub low: f64,
    pub high: f64,
    /// the largest excess beyond [low, high], rad (0 when never beyond)
    pub max_excess: f64,
    /// "low" or "high": the side of the largest excess (None when never beyond)
    pub side: Option<String>,
    /// time beyond the limits, s
    pub time_beyond: f64,
    /// when it first went beyond, s
    pub first: Option<f64>,
}

/// One joint with a `torque_limit`: its largest servo torque and the time saturated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueLimit {
    pub joint: String,
    /// the torque limit, N m
    pub limit: f64,
    /// the largest |servo torque| applied (after clamping, so at most `limit`), N m
    pub max_torque: f64,
    /// the largest |kp (target - phi) - kd phidot| before clamping, N m
    pub max_demand: f64,
    /// time with |demand| > limit, s
    pub time_saturated: f64,
    /// when it first saturated, s
    pub first: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// every joint with `limits`
    pub angles: Vec<AngleLimit>,
    /// every joint with a `torque_limit`; None when the samples carry no servo targets
    pub torques: Option<Vec<TorqueLimit>>,
    /// the joints that went beyond their limits or saturated, in joint order
    pub reached: Vec<String>,
}

pub(super) fn analyze(figure: &Figure, s: &Series, samples: &Samples<'_>) -> Limits {
    let (n, nq, nj) = (s.rows(), s.nq, figure.joints.len());
    let angles: Vec<AngleLimit> = figure
        .joints
        .iter()
        .filter_map(|j| {
            let (low, high) = j.limits?;
            let mut a = AngleLimit { joint: j.name.clone(), low, high, max_excess: 0.0, side: None, time_beyond: 0.0, first: None };
            for i in 0..n {
                let phi = samples.q[i * nq + j.coord];
                let (excess, side) = if phi < low { (low - phi, "low") } else { (phi - high, "high") };
                if excess > 0.0 {
                    a.time_beyond += s.weight(i);
                    a.first.get_or_insert(s.t[i]);
                    if excess > a.max_excess {
                        a.max_excess = excess;
                        a.side = Some(side.to_string());
                    }
                }
            }
            Some(a)
        })
        .collect();

    let torques = samples.targets.map(|targets| {
        figure
            .joints
            .iter()
            .enumerate()
            .filter_map(|(k, j)| {
                let limit = j.servo.torque_limit?;
                let free = Servo { torque_limit: None, ..j.servo };
                let mut tl = TorqueLimit { joint: j.name.clone(), limit, max_torque: 0.0, max_demand: 0.0, time_saturated: 0.0, first: None };
                for i in 0..n {
                    let (phi, phid, target) = (samples.q[i * nq + j.coord], samples.qd[i * nq + j.coord], targets[i * nj + k]);
                    let demand = servo_torque(&free, target, phi, phid).abs();
                    tl.max_demand = tl.max_demand.max(demand);
                    tl.max_torque = tl.max_torque.max(servo_torque(&j.servo, target, phi, phid).abs());
                    if demand > limit {
                        tl.time_saturated += s.weight(i);
                        tl.first.get_or_insert(s.t[i]);
                    }
                }
                Some(tl)
            })
            .collect::<Vec<_>>()
    });

    let reached = figure
        .joints
        .iter()
        .map(|j| &j.name)
        .filter(|name| {
            angles.iter().any(|a| &a.joint == *name && a.first.is_some())
                || torques.iter().flatten().any(|t| &t.joint == *name && t.first.is_some())
        })
        .cloned()
        .collect();
    Limits { angles, torques, reached }
}
