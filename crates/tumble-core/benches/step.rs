//! Acrobot stepping speed: `cargo bench -p tumble-core --bench step`.
//!
//! Throughput is reported in elements per second, one element being one simulation step
//! (dt = 1 ms). Scenarios:
//! - `ground`: standing and swinging on flat ground with the waist servo (kp 200, kd 20)
//!   alternating between +0.6 and -0.6 rad every 0.3 s, as in `benches/bench_rollout.py`; the
//!   figure falls, lies and swings with about a third of its three contact points in contact;
//! - `flight`: the same figure tumbling far above any ground (no contact work);
//! each with semi-implicit Euler (the default) and RK4, through `Simulator::step` and through
//! `Simulator::rollout` (which also records every state).
//!
//! This is a benchmark, not a test: nothing here asserts a speed.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use tumble_core::builtin;
use tumble_core::contact::Terrain;
use tumble_core::dynamics::{Integrator, Params, Simulator, State};
use tumble_core::model::parse_figure;

/// Steps per measured iteration.
const CHUNK: usize = 3000;

/// The servo target of step k: +0.6 rad for 0.3 s, then -0.6 rad for 0.3 s, and so on.
fn target(k: usize) -> f64 {
    if (k / 300) % 2 == 0 {
        0.6
    } else {
        -0.6
    }
}

fn simulator(terrain: Terrain, integrator: Integrator) -> Simulator {
    let fig = parse_figure(builtin::figure("acrobot").unwrap(), "acrobot").unwrap();
    let mut sim = Simulator::new(fig, terrain, Params { integrator, ..Params::default() }).unwrap();
    sim.set_gains(Some(200.0), Some(20.0));
    sim
}

/// The start state of a scenario: upright-ish on the ground, or tumbling in the sky.
fn start(sim: &Simulator, flight: bool) -> State {
    let half_pi = std::f64::consts::FRAC_PI_2;
    if flight {
        sim.state(&[0.0, 0.0, half_pi + 0.05, 0.0], &[1.0, 3.0, 4.0, -2.0]).unwrap()
    } else {
        sim.state(&[0.0, 0.0, half_pi + 0.05, 0.0], &[0.0; 4]).unwrap()
    }
}

fn bench(c: &mut Criterion) {
    let targets: Vec<f64> = (0..CHUNK).map(target).collect();
    let mut g = c.benchmark_group("acrobot");
    g.throughput(Throughput::Elements(CHUNK as u64));
    for (scene, terrain, flight) in [("ground", Terrain::flat(0.0), false), ("flight", Terrain::flat(-1e6), true)] {
        for integrator in [Integrator::Euler, Integrator::Rk4] {
            let mut sim = simulator(terrain.clone(), integrator);
            let s0 = start(&sim, flight);
            g.bench_function(format!("{scene}/{}/step", integrator.name()), |b| {
                b.iter_batched_ref(
                    || s0.clone(),
                    |s| {
                        for tg in &targets {
                            let _ = sim.step(s, std::slice::from_ref(tg));
                        }
                    },
                    BatchSize::SmallInput,
                )
            });
            g.bench_function(format!("{scene}/{}/rollout", integrator.name()), |b| {
                b.iter_batched_ref(|| s0.clone(), |s| black_box(sim.rollout(s, &targets)), BatchSize::SmallInput)
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
