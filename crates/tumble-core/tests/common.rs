//! Shared helpers for the physics tests.
#![allow(dead_code)]

use tumble_core::builtin;
use tumble_core::contact::Terrain;
use tumble_core::dynamics::{Integrator, Params, Simulator, State};
use tumble_core::model::{parse_figure, Figure};

pub fn figure(name: &str) -> Figure {
    parse_figure(builtin::figure(name).unwrap(), name).unwrap()
}

pub fn sim(fig: Figure, terrain: Terrain, dt: f64, integrator: Integrator) -> Simulator {
    Simulator::new(fig, terrain, Params { dt, integrator, ..Params::default() }).unwrap()
}

/// A terrain far below, so nothing touches it.
pub fn sky() -> Terrain {
    Terrain::flat(-1e6)
}

/// Run `steps` steps holding `targets`.
pub fn run(s: &mut Simulator, st: &mut State, targets: &[f64], steps: usize) {
    for _ in 0..steps {
        s.step(st, targets).unwrap();
    }
}

pub fn energy(s: &mut Simulator, st: &State) -> f64 {
    let g = s.params().gravity;
    let fig = s.figure().clone();
    let k = s.measure(&st.q, &st.qd);
    k.kinetic_energy(&fig) + k.potential_energy(&fig, g)
}
