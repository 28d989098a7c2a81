"""Acrobot simulation speed: steps per second through `tumble.Simulator.rollout`, and the same
model in MuJoCo through its native batched loop `mujoco.rollout.rollout`, in one run.

    python benches/bench_rollout.py [--steps N] [--mujoco-steps M] [--repeat K] [--json]

The scenario (both simulators): the paper's acrobot (two 10 kg, 1 m links, centres of mass at
0.5 m, I = 0.8333 kg m^2 about them) standing on flat ground at theta = pi/2 + 0.05, its waist
servo (kp 200 N m/rad, kd 20 N m s/rad) switching its target between +0.6 and -0.6 rad every
0.3 s, dt = 1 ms, one thread. The figure falls and then lies and swings on the ground with
about a third of its three contact points (foot, joint, head) in contact. Both loops record
every state (tumble: t, q, qdot and contact flags; MuJoCo: its full physics state).

Prints the median steps per second over the repeats for each, by the wall clock and per second of
the calling thread's CPU time (which a busy machine's other processes do not inflate), and the
ratios tumble / MuJoCo.
MuJoCo is optional (`pip install 'tumble[bench]'`, or `pip install mujoco`); without it the
script says so and prints tumble's numbers alone. Single-threaded by construction: numpy's
BLAS threads are pinned to one before numpy loads so that they do not compete for cores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import tumble  # noqa: E402

KP, KD = 200.0, 20.0
DT = 0.001
SWITCH = 300  # steps between target switches (0.3 s)
TARGET = 0.6  # rad
Q0 = np.array([0.0, 0.0, np.pi / 2 + 0.05, 0.0])

# The acrobot in MuJoCo: the x-z plane is tumble's x-y plane. Joints slide-x, slide-z and a
# hinge at the foot (the root), a hinge at the waist; hinges turn about -y so that positive
# angles are counter-clockwise seen with x right and z up, as in tumble. Each link's x axis
# runs along it. Explicit inertias: 10 kg, centre of mass at 0.5 m, I = m l^2 / 12 about the
# in-plane axis (y) and the axis across the link (z), a thin rod's 1e-3 about its own axis (x:
# it never turns about it). Contact: small spheres at foot, joint and head against the floor
# plane (friction 1, the links themselves do not collide); the waist servo is a PD through
# gainprm/biasprm: tau = kp (ctrl - q) - kd qdot.
MJCF = f"""
<mujoco model="acrobot">
  <option timestep="{DT}" gravity="0 0 -9.81" integrator="Euler"/>
  <default>
    <geom contype="0" conaffinity="0" friction="1 0.005 0.0001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" contype="1" conaffinity="1"/>
    <body name="leg" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0" damping="0"/>
      <joint name="z" type="slide" axis="0 0 1" damping="0"/>
      <joint name="theta" type="hinge" axis="0 -1 0" damping="0"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="0.001 0.8333333333333334 0.8333333333333334"/>
      <geom name="leg" type="capsule" fromto="0 0 0 1 0 0" size="0.02"/>
      <geom name="foot" type="sphere" pos="0 0 0" size="0.01" contype="1" conaffinity="1"/>
      <body name="body" pos="1 0 0">
        <joint name="waist" type="hinge" axis="0 -1 0" damping="0"/>
        <inertial pos="0.5 0 0" mass="10" diaginertia="0.001 0.8333333333333334 0.8333333333333334"/>
        <geom name="body" type="capsule" fromto="0 0 0 1 0 0" size="0.02"/>
        <geom name="joint" type="sphere" pos="0 0 0" size="0.01" contype="1" conaffinity="1"/>
        <geom name="head" type="sphere" pos="1 0 0" size="0.01" contype="1" conaffinity="1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="waist" joint="waist" gaintype="fixed" gainprm="{KP}" biastype="affine" biasprm="0 {-KP} {-KD}"/>
  </actuator>
</mujoco>
"""


def targets(steps: int) -> np.ndarray:
    """The servo target of every step: +0.6 rad for 0.3 s, then -0.6 rad, and so on."""
    return np.where((np.arange(steps) // SWITCH) % 2 == 0, TARGET, -TARGET).reshape(-1, 1)


def bench_tumble(steps: int, repeat: int) -> dict:
    sim = tumble.Simulator("acrobot", kp=KP, kd=KD)
    tg = targets(steps)
    qd0 = np.zeros(4)
    sim.rollout(Q0, qd0, tg[: min(steps, 10_000)])  # warm up
    rates, cpu_rates, contact = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        r = sim.rollout(Q0, qd0, tg)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        if r.fault is not None:
            raise SystemExit(f"tumble rollout stopped early: {r.fault}")
        rates.append(steps / wall)
        cpu_rates.append(steps / cpu)
        contact = r.contact[:-1].mean(axis=0).tolist()
        del r
    return {
        "steps": steps,
        "repeats": rates,
        "steps_per_s": statistics.median(rates),
        "cpu_steps_per_s": statistics.median(cpu_rates),
        "contact_fraction": contact,
    }


def bench_mujoco(steps: int, repeat: int) -> dict | None:
    try:
        import mujoco
        from mujoco import rollout as mj_rollout
    except ImportError:
        return None
    model = mujoco.MjModel.from_xml_string(MJCF)
    data = mujoco.MjData(model)
    # the start: foot on the ground (its sphere resting on the plane), leaning as tumble's
    data.qpos[:] = [Q0[0], 0.01, Q0[2], Q0[3]]
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    control = targets(steps).reshape(1, steps, 1)
    mj_rollout.rollout(model, data, state0, control[:, : min(steps, 10_000)])  # warm up
    rates, cpu_rates, state = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        state, _ = mj_rollout.rollout(model, data, state0, control)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        rates.append(steps / wall)
        cpu_rates.append(steps / cpu)
    # contact fraction from the recorded positions: foot, joint and head below a sphere radius
    qpos = state[0, :, 1 : 1 + model.nq]
    x, z, th, ph = qpos.T
    joint_z = z + np.sin(th)
    head_z = joint_z + np.sin(th + ph)
    contact = [float(np.mean(h < 0.01 + 1e-9)) for h in (z, joint_z, head_z)]
    return {
        "steps": steps,
        "repeats": rates,
        "steps_per_s": statistics.median(rates),
        "cpu_steps_per_s": statistics.median(cpu_rates),
        "contact_fraction": contact,
        "version": mujoco.__version__,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2_000_000, help="steps per tumble rollout (default 2e6)")
    ap.add_argument(
        "--mujoco-steps", type=int, default=None, help="steps per MuJoCo rollout (default: --steps, at most 200000)"
    )
    ap.add_argument("--repeat", type=int, default=5, help="rollouts timed per simulator; medians are reported")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    a = ap.parse_args()
    if a.steps < 1 or a.repeat < 1 or (a.mujoco_steps is not None and a.mujoco_steps < 1):
        print("bench_rollout: --steps, --mujoco-steps and --repeat must be positive", file=sys.stderr)
        raise SystemExit(2)
    mj_steps = a.mujoco_steps if a.mujoco_steps is not None else min(a.steps, 200_000)

    tb = bench_tumble(a.steps, a.repeat)
    mj = bench_mujoco(mj_steps, a.repeat)
    out = {
        "scenario": "acrobot on flat ground, waist servo kp 200 kd 20, target +-0.6 rad every 0.3 s, dt 1 ms",
        "machine": platform.processor() or platform.machine(),
        "tumble": tb,
        "mujoco": mj,
        "ratio": (tb["steps_per_s"] / mj["steps_per_s"]) if mj else None,
        "cpu_ratio": (tb["cpu_steps_per_s"] / mj["cpu_steps_per_s"]) if mj else None,
    }
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(out["scenario"])
    frac = " ".join(f"{c:.2f}" for c in tb["contact_fraction"])
    print(f"tumble  rollout: {tb['steps_per_s'] / 1e6:8.3f} M steps/s wall, {tb['cpu_steps_per_s'] / 1e6:8.3f} per CPU "
          f"second  (median of {a.repeat} x {a.steps} steps; in contact foot/joint/head {frac})")
    if mj is None:
        print("mujoco  rollout: not installed (pip install mujoco, or the 'bench' extra), tumble alone")
        return
    frac = " ".join(f"{c:.2f}" for c in mj["contact_fraction"])
    print(f"mujoco  rollout: {mj['steps_per_s'] / 1e6:8.3f} M steps/s wall, {mj['cpu_steps_per_s'] / 1e6:8.3f} per CPU "
          f"second  (median of {a.repeat} x {mj_steps} steps; mujoco {mj['version']}; in contact {frac})")
    print(f"ratio tumble / mujoco: {out['ratio']:.1f}x wall, {out['cpu_ratio']:.1f}x CPU")


if __name__ == "__main__":
    main()
