//! The simulator state: what a step changes (the model, what never changes, is the Figure).

use serde::{Deserialize, Serialize};

use crate::contact::Anchor;

/// Time, generalized coordinates and velocities, the contact anchors, and the servo targets in
/// force.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// steps taken since time 0
    pub step: u64,
    /// time, s: always `step * dt` (counted, never accumulated, so it does not drift)
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// one per contact point, in the figure's contact-point order
    pub anchors: Vec<Anchor>,
    /// the servo targets held over the step that led here, one per joint, rad; empty for a
    /// state that no step led to (a start) and for engines that do not keep them (the native
    /// engine keeps them only for a task that reads `j.dtarget`: they are the parent stage's
    /// targets when a child stage begins here)
    pub targets: Vec<f64>,
    /// what an engine other than the native one keeps beyond q and qd (the MuJoCo engine: its
    /// whole physics state and the observation of it); empty for the native engine
    pub ext: Vec<f64>,
}

/// Why a step was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fault {
    /// a coordinate or velocity became NaN or infinite, or the mass matrix lost definiteness
    NonFinite,
    /// a velocity exceeded the simulator's speed limit (runaway energy)
    Runaway,
    /// over a stage the energy grew by far more than the servos supplied (a blow-up that
    /// stayed under the speed limit)
    EnergyGain,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFinite => write!(f, "the state became non-finite"),
            Fault::Runaway => write!(f, "a velocity ran away past the speed limit"),
            Fault::EnergyGain => write!(f, "the energy grew by more than the servos supplied (a numerical blow-up)"),
        }
    }
}

/// Watches a stage for a blow-up that stays under the speed limit: the energy at the end may
/// exceed the energy at the start plus the servos' work only by the allowance
/// `ENERGY_SLACK * (E_kinetic,0 + |W| + 1 J)` (integration error and penalty-spring round-off
/// are far smaller; a blow-up is orders of magnitude larger).
#[derive(Debug, Clone, Copy, Default)]
pub struct EnergyGuard {
    start: f64,
    scale: f64,
    work: f64,
    abs_work: f64,
}

/// The allowance of [`EnergyGuard`], as a share of the stage's energy scale.
pub const ENERGY_SLACK: f64 = 1.0;

impl EnergyGuard {
    /// A guard for a stage that starts with energy `energy` and kinetic energy `kinetic`.
    pub fn new(energy: f64, kinetic: f64) -> Self {
        EnergyGuard { start: energy, scale: kinetic.abs() + 1.0, work: 0.0, abs_work: 0.0 }
    }

    /// Add one step's servo work, J.
    #[inline]
    pub fn add_work(&mut self, w: f64) {
        self.work += w;
        self.abs_work += w.abs();
    }

    /// The fault, if the stage ending with energy `energy` gained more than it could have.
    pub fn check(&self, energy: f64) -> Result<(), Fault> {
        let allowed = self.start + self.work + ENERGY_SLACK * (self.scale + self.abs_work);
        if energy > allowed || !energy.is_finite() {
            return Err(Fault::EnergyGain);
        }
        Ok(())
    }
}
