//! Dynamics: kinematics, equations of motion, servos, integration, and the Simulator that
//! steps a figure on terrain.

pub mod equations;
mod kernel;
pub mod trig;
pub mod kinematics;
pub mod servo;
mod simulator;
mod state;

pub use kinematics::Kinematics;
pub use simulator::{Detail, Integrator, Measurements, Params, Rollout, ServoWork, Simulator, GRAVITY};
pub use state::{EnergyGuard, Fault, State, ENERGY_SLACK};
