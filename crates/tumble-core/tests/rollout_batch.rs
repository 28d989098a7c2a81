//! `Simulator::rollout_batch` steps several states together, one per vector lane, and must
//! give what one `rollout` after another gives, bit for bit: every recorded row, the contact
//! flags, the faults, and the last states (anchors and clocks too). Each case is chosen to take
//! the branches the lanes replace by selects: points landing, sliding and leaving, servos
//! saturating (at speed too), joints past their limits, passive springs, a tree-shaped figure,
//! a pinned root, and lanes that fault while the others go on.

mod common;
use common::*;
use tumble_core::contact::Terrain;
use tumble_core::dynamics::{Integrator, Rollout, Simulator, State};
use tumble_core::model::parse_figure;
use tumble_core::search::splitmix64;

/// A seeded stream of uniform draws in [0, 1).
struct Stream(u64);

impl Stream {
    fn new(seed: u64, stream: u64) -> Stream {
        Stream(splitmix64(seed ^ splitmix64(stream)))
    }

    fn uniform(&mut self) -> f64 {
        self.0 = splitmix64(self.0);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Targets for `steps` steps of `nt` servos: a new target drawn in `range` every `hold` steps.
fn targets(rng: &mut Stream, steps: usize, nt: usize, range: (f64, f64), hold: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(steps * nt);
    let mut row = vec![0.0; nt];
    for k in 0..steps {
        if k % hold == 0 {
            for v in &mut row {
                *v = range.0 + (range.1 - range.0) * rng.uniform();
            }
        }
        out.extend_from_slice(&row);
    }
    out
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn same_rollout(a: &Rollout, b: &Rollout) -> bool {
    same_bits(&a.t, &b.t) && same_bits(&a.q, &b.q) && same_bits(&a.qd, &b.qd) && a.contact == b.contact && a.fault == b.fault
}

fn same_state(a: &State, b: &State) -> bool {
    same_bits(&a.q, &b.q) && same_bits(&a.qd, &b.qd) && a.step == b.step && a.t.to_bits() == b.t.to_bits() && a.anchors == b.anchors
}

/// The batch against one rollout after another from the same starts; returns the rollouts.
fn check(sim: &mut Simulator, starts: &[State], rows: &[Vec<f64>]) -> Vec<Rollout> {
    let mut one = starts.to_vec();
    let alone: Vec<Rollout> = one.iter_mut().zip(rows).map(|(s, t)| sim.rollout(s, t)).collect();
    let mut many = starts.to_vec();
    let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
    let batch = sim.rollout_batch(&mut many, &refs);
    assert_eq!(batch.len(), starts.len());
    for i in 0..starts.len() {
        assert!(same_rollout(&alone[i], &batch[i]), "state {i}: the batch's rollout differs (rows {} against {}, faults {:?} against {:?})", alone[i].t.len(), batch[i].t.len(), alone[i].fault, batch[i].fault);
        assert!(same_state(&one[i], &many[i]), "state {i}: the batch's last state differs");
    }
    alone
}

#[test]
fn acrobots_landing_sliding_and_flipping_step_alike_in_lanes() {
    let mut sim = sim(figure("acrobot"), Terrain::flat(0.0), 0.001, Integrator::Euler);
    sim.set_gains(Some(200.0), Some(20.0));
    let mut rng = Stream::new(7, 0);
    // seven states: a chunk of four and a partial one; dropped, leaning, thrown
    let starts: Vec<State> = (0..7)
        .map(|i| {
            let lean = 1.2 + 0.1 * i as f64;
            sim.state(&[0.1 * i as f64, 0.02 * (i % 3) as f64, lean, 0.3 - 0.1 * i as f64], &[0.5 - 0.2 * i as f64, 0.0, 0.3 * i as f64, 0.0]).unwrap()
        })
        .collect();
    let rows: Vec<Vec<f64>> = (0..7).map(|_| targets(&mut rng, 3000, 1, (-2.5, 2.5), 200)).collect();
    let r = check(&mut sim, &starts, &rows);
    // the case is what it claims: points touch and leave the ground in every run
    for (i, x) in r.iter().enumerate() {
        let touched = x.contact.iter().filter(|&&c| c == 1).count();
        assert!(touched > 0 && touched < x.contact.len(), "state {i}: in contact {touched} of {}", x.contact.len());
    }
}

#[test]
fn a_gymnast_at_its_limits_steps_alike_in_lanes() {
    // the tree-shaped variant too: the forearm hung from the trunk
    let src = tumble_core::builtin::figure("gymnast").unwrap();
    let tree = src.replacen("parent = \"upper_arm\"", "parent = \"trunk\"", 1);
    assert_ne!(src, tree);
    // and passive springs on the knee
    let sprung = src.replacen("name = \"knee\"", "name = \"knee\"\nstiffness = 40.0\nspring_angle = 0.5\ndamping = 2.0", 1);
    assert_ne!(src, sprung);
    for (name, text) in [("gymnast", src.to_string()), ("tree", tree), ("sprung", sprung)] {
        let fig = parse_figure(&text, name).unwrap();
        let mut sim = sim(fig, Terrain::flat(0.0), 0.001, Integrator::Euler);
        let mut rng = Stream::new(11, 1);
        let stand = [0.0, -0.002, 0.0, 1.54, 0.0, 0.0, -std::f64::consts::PI, 0.0];
        let starts: Vec<State> = (0..5)
            .map(|i| {
                let mut q = stand;
                q[1] += 0.05 * i as f64;
                q[4] += 0.2 * i as f64;
                sim.state(&q, &[0.0; 8]).unwrap()
            })
            .collect();
        // targets over and beyond the joints' ranges: limits and saturated servos
        let rows: Vec<Vec<f64>> = (0..5).map(|_| targets(&mut rng, 1500, 5, (-3.0, 3.0), 150)).collect();
        let r = check(&mut sim, &starts, &rows);
        assert!(r.iter().all(|x| x.contact.contains(&1)), "{name}: a run that never touched the ground");
    }
}

#[test]
fn a_lane_that_faults_stops_alone() {
    let mut sim = sim(figure("acrobot"), Terrain::flat(0.0), 0.001, Integrator::Euler);
    let mut rng = Stream::new(3, 2);
    let good = sim.state(&[0.0, 0.0, 1.5, 0.0], &[0.0; 4]).unwrap();
    // over the speed limit from the first step, and spinning up to it later
    let runaway = sim.state(&[0.0, 0.5, 1.5, 0.0], &[0.0, 0.0, 2e3, 0.0]).unwrap();
    let mut spin = sim.state(&[0.0, 3.0, 1.5, 0.0], &[0.0; 4]).unwrap();
    spin.qd[3] = 999.0;
    let starts = vec![good.clone(), runaway, good.clone(), spin, good];
    let rows: Vec<Vec<f64>> = (0..5).map(|_| targets(&mut rng, 800, 1, (-2.5, 2.5), 100)).collect();
    let r = check(&mut sim, &starts, &rows);
    assert!(r[1].fault.is_some() && r[3].fault.is_some(), "{:?} {:?}", r[1].fault, r[3].fault);
    assert!(r[0].fault.is_none() && r[2].fault.is_none() && r[4].fault.is_none());
    assert_eq!(r[0].t.len(), 801);
}

#[test]
fn pinned_figures_and_profiles_step_alike() {
    // a pinned root (the lanes), and a profile (one rollout after another)
    let mut rng = Stream::new(5, 3);
    let mut pinned = sim(figure("acrobot-pinned"), Terrain::flat(-10.0), 0.001, Integrator::Euler);
    let starts: Vec<State> = (0..6).map(|i| pinned.state(&[0.3 * i as f64, -0.2], &[0.0, 1.0]).unwrap()).collect();
    let rows: Vec<Vec<f64>> = (0..6).map(|_| targets(&mut rng, 1000, 1, (-2.0, 2.0), 120)).collect();
    check(&mut pinned, &starts, &rows);
    let hills = Terrain::from_points("hills", vec![[-5.0, 0.0], [0.5, 0.0], [1.0, 0.1], [5.0, 0.1]], Default::default()).unwrap();
    let mut acrobot = sim(figure("acrobot"), hills, 0.001, Integrator::Euler);
    let starts: Vec<State> = (0..3).map(|i| acrobot.state(&[0.3 * i as f64, 0.0, 1.5, 0.0], &[0.0; 4]).unwrap()).collect();
    let rows: Vec<Vec<f64>> = (0..3).map(|_| targets(&mut rng, 1000, 1, (-2.5, 2.5), 200)).collect();
    check(&mut acrobot, &starts, &rows);
    // RK4 and rows of different lengths take the same path as one rollout after another
    let mut rk4 = sim(figure("acrobot"), Terrain::flat(0.0), 0.001, Integrator::Rk4);
    let rows = vec![targets(&mut rng, 500, 1, (-2.5, 2.5), 100), targets(&mut rng, 300, 1, (-2.5, 2.5), 100)];
    let starts = vec![rk4.state(&[0.0, 0.0, 1.5, 0.0], &[0.0; 4]).unwrap(); 2];
    check(&mut rk4, &starts, &rows);
}
