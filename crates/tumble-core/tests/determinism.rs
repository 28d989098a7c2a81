//! Determinism goldens: long acrobot runs hashed bit for bit.
//!
//! Each run is 20 s (20 000 steps of 1 ms) of the paper's acrobot (kp 200, kd 20) hopping,
//! falling and swinging under a servo target that jumps between -1.2 and 1.2 rad on an
//! irregular schedule, on flat ground and on a terrain of slopes and steps. The digest is the
//! SHA-256 of the little-endian bytes of every state's q, qdot and contact anchors (active flag
//! as one byte, then the anchor's x and y), from the start state to the last.
//!
//! A CHANGE OF A DIGEST MEANS THAT THE PHYSICS' FLOATING-POINT RESULTS CHANGED. That must be a
//! deliberate decision (a fix of the equations, a new integrator default, a reordering of
//! arithmetic for speed that was measured and accepted), recorded in the commit that updates
//! the digest, never a side effect. The rollout digests (q, qdot and contact flags as
//! `Simulator::rollout` returns them) are pinned again in `tests/test_determinism.py`, which
//! checks that Python gets the same bits: update both together.
//!
//! The arithmetic is plain IEEE f64 (no fused multiply-add, no fast-math, sine and cosine of
//! our own in `dynamics/trig.rs` rather than the platform's libm), so the digests should hold
//! on every platform, not only on this build.

mod common;

use common::figure;
use sha2::{Digest, Sha256};
use tumble_core::contact::{Below, Ground, Terrain};
use tumble_core::dynamics::{Integrator, Params, Simulator, State};

const STEPS: usize = 20_000;

/// Per-state digests of the 20 s Euler runs, and the digest of the rollouts' q, qdot and contact.
const GOLDEN_FLAT: &str = "ceadc1f86dbb4fa9f078057e58019128b5234bde6fc44b95c173409efda04145";
const GOLDEN_TERRAIN: &str = "8078553e87df6bfcbcdc2f011c546c3c2e2645e5b4a338d8bf6a06224b24d8cd";
const GOLDEN_FLAT_ROLLOUT: &str = "f7366fdb293122e42ab9875531b83bd98f38a4aac59ea50abd27879d4af97d93";
const GOLDEN_TERRAIN_ROLLOUT: &str = "88e4bad9800adb120903f8e54937667458d2c68d00269a2cfbaf45cd90c58249";
/// The same on flat ground with RK4, 5 s.
const GOLDEN_FLAT_RK4: &str = "ac9507507f455bdf9fc69604dc5b2f1f007f96dfa47d3cebe6ecca987c48e5ec";

/// Slopes and steps: a rise to the left, a level stretch, a step up and back down into a pit
/// with a wall, a long climb.
fn rough() -> Terrain {
    Terrain::from_points(
        "rough",
        vec![[-4.0, 0.3], [-2.0, 0.0], [0.8, 0.0], [0.8, 0.12], [1.6, 0.12], [3.0, -0.25], [3.0, -0.5], [6.0, 0.1]],
        Ground::default(),
    )
    .unwrap()
}

/// The servo target of every step: constant for 150..450 steps at a time, at one of
/// -1.2, -1.0, .., 1.2 rad, from a 64-bit linear congruential generator (so that Python can
/// draw the same schedule exactly).
fn schedule(steps: usize) -> Vec<f64> {
    let mut h: u64 = 0x2545_f491_4f6c_dd1d;
    let mut out = Vec::with_capacity(steps);
    while out.len() < steps {
        h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let len = 150 + ((h >> 33) % 300) as usize;
        let level = ((h >> 13) % 13) as i64 - 6;
        let target = level as f64 * 0.2;
        out.extend(std::iter::repeat_n(target, len.min(steps - out.len())));
    }
    out
}

fn simulator(terrain: Terrain, integrator: Integrator) -> Simulator {
    let mut s = Simulator::new(figure("acrobot"), terrain, Params { integrator, ..Params::default() }).unwrap();
    s.set_gains(Some(200.0), Some(20.0));
    s
}

fn start(s: &Simulator) -> State {
    s.state(&[0.0, 0.0, std::f64::consts::FRAC_PI_2 + 0.05, 0.0], &[0.0; 4]).unwrap()
}

fn hash_state(h: &mut Sha256, st: &State) {
    for x in st.q.iter().chain(&st.qd) {
        h.update(x.to_le_bytes());
    }
    for a in &st.anchors {
        h.update([a.active as u8]);
        h.update(a.at[0].to_le_bytes());
        h.update(a.at[1].to_le_bytes());
    }
}

fn hex(d: impl AsRef<[u8]>) -> String {
    d.as_ref().iter().map(|b| format!("{b:02x}")).collect()
}

/// Step `steps` times through `Simulator::step`, hashing every state.
fn digest_steps(s: &mut Simulator, steps: usize) -> String {
    let targets = schedule(steps);
    let mut st = start(s);
    let mut h = Sha256::new();
    hash_state(&mut h, &st);
    for (k, tg) in targets.iter().enumerate() {
        s.step(&mut st, std::slice::from_ref(tg)).unwrap_or_else(|f| panic!("fault at step {k}: {f}"));
        hash_state(&mut h, &st);
    }
    hex(h.finalize())
}

/// One `Simulator::rollout` of `steps` steps: the digest of its q, then qdot, then contact flags.
fn digest_rollout(s: &mut Simulator, steps: usize) -> String {
    let mut st = start(s);
    let r = s.rollout(&mut st, &schedule(steps));
    assert!(r.fault.is_none(), "{:?}", r.fault);
    assert_eq!(r.t.len(), steps + 1);
    let mut h = Sha256::new();
    for x in r.q.iter().chain(&r.qd) {
        h.update(x.to_le_bytes());
    }
    h.update(&r.contact);
    hex(h.finalize())
}

fn check(what: &str, got: String, want: &str) {
    assert_eq!(
        got, want,
        "{what}: the digest changed, so the physics' floating-point results changed; if that is deliberate, \
         pin the new digest here (and in tests/test_determinism.py for the rollouts) and say why in the commit"
    );
}

#[test]
fn twenty_seconds_on_flat_ground_give_the_pinned_bits() {
    check("flat", digest_steps(&mut simulator(Terrain::flat(0.0), Integrator::Euler), STEPS), GOLDEN_FLAT);
    check("flat rollout", digest_rollout(&mut simulator(Terrain::flat(0.0), Integrator::Euler), STEPS), GOLDEN_FLAT_ROLLOUT);
}

#[test]
fn twenty_seconds_on_slopes_and_steps_give_the_pinned_bits() {
    check("rough", digest_steps(&mut simulator(rough(), Integrator::Euler), STEPS), GOLDEN_TERRAIN);
    check("rough rollout", digest_rollout(&mut simulator(rough(), Integrator::Euler), STEPS), GOLDEN_TERRAIN_ROLLOUT);
}

#[test]
fn five_seconds_of_rk4_give_the_pinned_bits() {
    check("flat rk4", digest_steps(&mut simulator(Terrain::flat(0.0), Integrator::Rk4), 5_000), GOLDEN_FLAT_RK4);
}

/// The schedule really makes the runs hop and tumble: every contact point both touches and
/// leaves the ground, and the figure goes through flight phases with no point down.
#[test]
fn the_runs_exercise_contact_and_flight() {
    for terrain in [Terrain::flat(0.0), rough()] {
        let mut s = simulator(terrain, Integrator::Euler);
        let mut st = start(&s);
        let r = s.rollout(&mut st, &schedule(STEPS));
        let rows = r.t.len();
        for c in 0..3 {
            let down = (0..rows).filter(|&k| r.contact[k * 3 + c] == 1).count();
            assert!(down > 100 && down < rows - 100, "point {c} was down in {down} of {rows} states");
        }
        let airborne = (0..rows).filter(|&k| r.contact[k * 3..k * 3 + 3].iter().all(|&b| b == 0)).count();
        assert!(airborne > 50, "only {airborne} states with no point down");
    }
}

/// Two simulators stepped in alternation, a third run alone afterwards, and a clone: all the
/// same bits. No state is shared between simulators or left behind by a run.
#[test]
fn simulators_side_by_side_agree_bit_for_bit() {
    for terrain in [Terrain::flat(0.0), rough()] {
        let targets = schedule(STEPS);
        let mut a = simulator(terrain.clone(), Integrator::Euler);
        let mut b = simulator(terrain.clone(), Integrator::Euler);
        let (mut sa, mut sb) = (start(&a), start(&b));
        for tg in &targets {
            let row = std::slice::from_ref(tg);
            let ra = a.step(&mut sa, row);
            let rb = b.step(&mut sb, row);
            assert_eq!(ra, rb);
            assert_eq!(sa, sb);
        }
        let mut alone = simulator(terrain.clone(), Integrator::Euler);
        let mut clone = a.clone();
        assert_eq!(digest_steps(&mut alone, STEPS), digest_steps(&mut a, STEPS));
        assert_eq!(digest_steps(&mut clone, STEPS), digest_steps(&mut b, STEPS));
    }
}

/// `rollout` records exactly the states `step` goes through, and its contact flags are the
/// anchors' (the points in the ground at the recorded state).
#[test]
fn rollout_records_the_states_that_step_goes_through() {
    let targets = schedule(5_000);
    let mut s = simulator(rough(), Integrator::Euler);
    let mut st = start(&s);
    let r = s.rollout(&mut st, &targets);
    let mut st2 = start(&s);
    for (k, tg) in targets.iter().enumerate() {
        assert_eq!(&r.q[k * 4..k * 4 + 4], &st2.q[..]);
        assert_eq!(&r.qd[k * 4..k * 4 + 4], &st2.qd[..]);
        assert_eq!(r.t[k], st2.t);
        s.step(&mut st2, std::slice::from_ref(tg)).unwrap();
        let flags: Vec<u8> = st2.anchors.iter().map(|a| a.active as u8).collect();
        assert_eq!(&r.contact[k * 3..k * 3 + 3], &flags[..]);
    }
    assert_eq!(st, st2);
}

/// `digest_steps` with what an observation measured handed to every step: the link frames and
/// terrain heights below the points of the state being stepped, those of the state before it
/// (stale), nothing at all, or (`"false heights"`) the current points' x with heights 1 mm off.
fn digest_steps_measured(s: &mut Simulator, steps: usize, measured: &str) -> String {
    use tumble_core::dynamics::Kinematics;
    let fig = s.figure().clone();
    let terrain = s.terrain().clone();
    let mut kin = Kinematics::new(&fig);
    let mut ground = vec![Below::default(); fig.points.len()];
    let measure = |kin: &mut Kinematics, ground: &mut Vec<Below>, st: &State, off: f64| {
        kin.update_positions(&fig, &st.q);
        for (g, p) in ground.iter_mut().zip(&fig.points) {
            let at = kin.point(p.link, p.at_local);
            *g = terrain.height_near(at[0], g);
            assert_eq!(g.height.to_bits(), terrain.height(at[0]).to_bits());
            g.height += off;
        }
    };
    let targets = schedule(steps);
    let mut st = start(s);
    let mut h = Sha256::new();
    hash_state(&mut h, &st);
    for (k, tg) in targets.iter().enumerate() {
        let (frames, heights) = match measured {
            "current" => {
                measure(&mut kin, &mut ground, &st, 0.0);
                (Some(&kin), Some(&ground[..]))
            }
            "false heights" => {
                measure(&mut kin, &mut ground, &st, 1e-3);
                (Some(&kin), Some(&ground[..]))
            }
            // the last step's state: never the one stepped, so never used
            "stale" => (Some(&kin), Some(&ground[..])),
            _ => (None, None),
        };
        s.step_measured(&mut st, std::slice::from_ref(tg), frames, heights).unwrap_or_else(|f| panic!("fault at step {k}: {f}"));
        if measured == "stale" {
            measure(&mut kin, &mut ground, &st, 0.0);
            kin.angle.iter_mut().for_each(|a| *a = f64::from_bits(a.to_bits() ^ 1));
            ground.iter_mut().for_each(|g| g.x = f64::from_bits(g.x.to_bits() ^ 1));
        }
        hash_state(&mut h, &st);
    }
    hex(h.finalize())
}

#[test]
fn what_an_observation_measured_changes_no_bit_of_a_step() {
    for measured in ["current", "stale", "none"] {
        check(&format!("rough, {measured} measurements"), digest_steps_measured(&mut simulator(rough(), Integrator::Euler), STEPS, measured), GOLDEN_TERRAIN);
    }
    check("flat rk4, current frames", digest_steps_measured(&mut simulator(Terrain::flat(0.0), Integrator::Rk4), 5_000, "current"), GOLDEN_FLAT_RK4);
    // the heights handed over are the ones the contact test uses: heights 1 mm off move the run
    assert_ne!(digest_steps_measured(&mut simulator(rough(), Integrator::Euler), STEPS, "false heights"), GOLDEN_TERRAIN);
}

/// A step that measures for a later observation also writes the servo torques and joint angles
/// it started from and the servos' work over it, which the stage runner's energy guard sums:
/// they are `Simulator::servo_torques`' and `servo_work`'s values bit for bit, saturated and
/// speed-limited servos included (the gymnast's), and writing them changes no bit of the step.
#[test]
fn a_measuring_step_writes_the_servo_torques_it_applied() {
    use tumble_core::dynamics::{Detail, Kinematics, ServoWork};
    let gymnast = {
        let mut s = Simulator::new(figure("gymnast"), Terrain::flat(0.0), Params::default()).unwrap();
        s.set_gains(None, None);
        s
    };
    let cases = [(simulator(rough(), Integrator::Euler), 0.2), (simulator(Terrain::flat(0.0), Integrator::Rk4), 0.2), (gymnast, 1.3)];
    let (mut checked, mut saturated) = (0, 0);
    for (mut sim, swing) in cases {
        let fig = sim.figure().clone();
        let nj = fig.joints.len();
        let (mut kin, mut ground) = (Kinematics::new(&fig), vec![Below::default(); fig.points.len()]);
        let mut st = if nj == 1 { start(&sim) } else { sim.state(&[0.0, 0.0, 0.0, 1.54, 0.0, 0.0, -std::f64::consts::PI, 0.0], &[0.0; 8]).unwrap() };
        let mut twin = st.clone();
        let mut out = ServoWork { torque: vec![f64::NAN; nj], angle: vec![f64::NAN; nj], work: f64::NAN };
        let (mut want_t, mut want_a) = (vec![0.0; nj], vec![0.0; nj]);
        let (mut q, mut qd) = (vec![0.0; fig.nq()], vec![0.0; fig.nq()]);
        for k in 0..3000 {
            // targets that jump every 0.15 s, so that servos saturate
            let phase = (k / 150) as f64;
            let targets: Vec<f64> = (0..nj).map(|j| st.q[fig.joints[j].coord] + swing * (phase + j as f64).sin()).collect();
            sim.servo_torques(&st, &targets, &mut want_t, &mut want_a);
            sim.step_observing(&mut st, &targets, &mut kin, &mut ground, &mut q, &mut qd, Detail::Positions, &mut out).unwrap();
            sim.step(&mut twin, &targets).unwrap();
            let want_w = sim.servo_work(&twin, &want_t, &want_a);
            assert_eq!(out.work.to_bits(), want_w.to_bits(), "step {k}");
            for j in 0..nj {
                assert_eq!(out.torque[j].to_bits(), want_t[j].to_bits(), "step {k}, joint {j}");
                assert_eq!(out.angle[j].to_bits(), want_a[j].to_bits(), "step {k}, joint {j}");
                let lim = fig.joints[j].servo.torque_limit.unwrap_or(f64::INFINITY);
                saturated += (want_t[j].abs() >= lim - 1e-9) as u32;
                checked += 1;
            }
            assert!(st.q.iter().zip(&twin.q).chain(st.qd.iter().zip(&twin.qd)).all(|(a, b)| a.to_bits() == b.to_bits()), "step {k}");
        }
    }
    assert!(checked > 10_000 && saturated > 100, "{checked} torques checked, {saturated} saturated");
}
