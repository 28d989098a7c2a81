//! tumble-core: planar articulated figures, their dynamics on terrain, the task language and
//! the best-first planner of Huang & van de Panne (1996). Pure Rust, no Python.

pub mod analysis;
pub mod builtin;
pub mod contact;
pub mod crew;
pub mod dynamics;
pub mod engine;
pub mod error;
pub mod fuzz;
pub mod model;
pub mod search;
pub mod task;
pub mod track;
