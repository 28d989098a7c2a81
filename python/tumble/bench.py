"""Benchmarks: how fast tumble simulates and plans, as medians and ratios (never asserted in
tests; the machine is shared and noisy). `tumble bench` runs them; `benches/bench_rollout.py`
and `benches/bench_plan.py` are the same programs with more options.

- ``rollout``: steps per second through `tumble.Simulator.rollout` on the paper's acrobot, and
  the same model in MuJoCo through its batched `mujoco.rollout.rollout` when MuJoCo is installed
  (`pip install 'tumble[bench]'`), with the ratio;
- ``plan``: trials and simulated steps per second planning a task (flip), the share of wall time
  outside stage simulation (search overhead), and what Python callables cost against
  expressions;
- ``luxo``: the whole-window search across the built-in Luxo courses with and without branch and
  bound: trials, the share saved, and trials per second;
- ``clauses``: what checking the prune clauses at every step costs: the flip, luxo-gaps and hop
  plans' stages run again through the search's stage runner with and without their clauses;
  steps per second of each and the ratio;
- ``gymnast``: the planar gymnast's tasks (five servos, key poses, feedback): trials and
  simulated steps per second planning each within a trial budget, and the plan's stages run
  again through the search's stage runner with and without the prune clauses;
- ``cores``: independent plans through ``plan_many`` on one worker against every core;
- ``parallel``: the parallel search (one plan's batch of nodes expanded on several threads) on
  every acrobot task: the sequential search, the batch on one thread and on every core, their
  wall times, the ratios, success against the sequential search, and whether the threads
  changed the plans;
- ``growth``: flip plans of 10, 30, 100 and 300 s, each in a fresh process: wall time, trials,
  peak live nodes and the process's peak resident memory, with the exponent of wall time in the
  length (a least-squares fit of log wall on log length: 1 is linear).

The rollout scenario (both simulators): the acrobot (two 10 kg, 1 m links, centres of mass at
0.5 m, I = 0.8333 kg m^2 about them) standing on flat ground at theta = pi/2 + 0.05, its waist
servo (kp 200 N m/rad, kd 20 N m s/rad) switching its target between +0.6 and -0.6 rad every
0.3 s, dt = 1 ms, one thread. The figure falls and then lies and swings on the ground with
about a third of its three contact points (foot, joint, head) in contact. Both loops record
every state (tumble: t, q, qdot and contact flags; MuJoCo: its full physics state). Rates are
given by the wall clock and per second of the calling thread's CPU time (which a busy machine's
other processes do not inflate).
"""

from __future__ import annotations

import json
import platform
import statistics
import sys
import time

import numpy as np

import tumble
from tumble import _core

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


def timed(run, steps: int, repeat: int) -> tuple[dict, object]:
    """`run()` timed `repeat` times, each simulating `steps` steps: the rates (wall clock and
    the calling thread's CPU time) and their medians, and the last result."""
    rates, cpu_rates, last = [], [], None
    for _ in range(repeat):
        last = None  # free the previous result before the next run allocates its own
        t0, c0 = time.perf_counter(), time.thread_time()
        last = run()
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        rates.append(steps / wall)
        cpu_rates.append(steps / cpu)
    return {"steps": steps, "repeats": rates, "steps_per_s": statistics.median(rates),
            "cpu_steps_per_s": statistics.median(cpu_rates)}, last


def bench_tumble(steps: int, repeat: int) -> dict:
    sim = tumble.Simulator("acrobot", kp=KP, kd=KD)
    tg = targets(steps)
    qd0 = np.zeros(4)
    sim.rollout(Q0, qd0, tg[: min(steps, 10_000)])  # warm up
    out, r = timed(lambda: sim.rollout(Q0, qd0, tg), steps, repeat)
    if r.fault is not None:
        raise SystemExit(f"tumble rollout stopped early: {r.fault}")
    return {**out, "contact_fraction": r.contact[:-1].mean(axis=0).tolist()}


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
    out, (state, _) = timed(lambda: mj_rollout.rollout(model, data, state0, control), steps, repeat)
    # contact fraction from the recorded positions: foot, joint and head below a sphere radius
    qpos = state[0, :, 1 : 1 + model.nq]
    x, z, th, ph = qpos.T
    joint_z = z + np.sin(th)
    head_z = joint_z + np.sin(th + ph)
    contact = [float(np.mean(h < 0.01 + 1e-9)) for h in (z, joint_z, head_z)]
    return {**out, "contact_fraction": contact, "version": mujoco.__version__}


def rollout(steps: int = 2_000_000, mujoco_steps: int | None = None, repeat: int = 5) -> dict:
    """The rollout benchmark: tumble and, when installed, MuJoCo, and their ratios."""
    if steps < 1 or repeat < 1 or (mujoco_steps is not None and mujoco_steps < 1):
        raise tumble.InputError("steps, mujoco steps and repeat must be positive")
    mj_steps = mujoco_steps if mujoco_steps is not None else min(steps, 200_000)
    tb = bench_tumble(steps, repeat)
    mj = bench_mujoco(mj_steps, repeat)
    return {
        "scenario": "acrobot on flat ground, waist servo kp 200 kd 20, target +-0.6 rad every 0.3 s, dt 1 ms",
        "machine": platform.processor() or platform.machine(),
        "repeat": repeat,
        "tumble": tb,
        "mujoco": mj,
        "ratio": (tb["steps_per_s"] / mj["steps_per_s"]) if mj else None,
        "cpu_ratio": (tb["cpu_steps_per_s"] / mj["cpu_steps_per_s"]) if mj else None,
    }


def rollout_text(out: dict) -> str:
    tb, mj, n = out["tumble"], out["mujoco"], out["repeat"]
    lines = [out["scenario"]]
    frac = " ".join(f"{c:.2f}" for c in tb["contact_fraction"])
    lines.append(f"tumble  rollout: {tb['steps_per_s'] / 1e6:8.3f} M steps/s wall, {tb['cpu_steps_per_s'] / 1e6:8.3f} "
                 f"per CPU second  (median of {n} x {tb['steps']} steps; in contact foot/joint/head {frac})")
    if mj is None:
        lines.append("mujoco  rollout: not installed (pip install mujoco, or the 'bench' extra), tumble alone")
        return "\n".join(lines)
    frac = " ".join(f"{c:.2f}" for c in mj["contact_fraction"])
    lines.append(f"mujoco  rollout: {mj['steps_per_s'] / 1e6:8.3f} M steps/s wall, {mj['cpu_steps_per_s'] / 1e6:8.3f} "
                 f"per CPU second  (median of {n} x {mj['steps']} steps; mujoco {mj['version']}; in contact {frac})")
    lines.append(f"ratio tumble / mujoco: {out['ratio']:.1f}x wall, {out['cpu_ratio']:.1f}x CPU")
    return "\n".join(lines)


def one(task, seconds, seed, **kw):
    t0 = time.perf_counter()
    p = tumble.plan(task, seconds=seconds, seed=seed, **kw)
    wall = time.perf_counter() - t0
    s = p.stats
    return {
        "seed": seed,
        "status": p.status,
        "trials": s["trials"],
        "steps": s["steps"],
        "plan_wall": s["wall_seconds"],
        "call_wall": wall,
        "trials_per_s": s["trials"] / s["wall_seconds"],
        "steps_per_s": s["steps"] / s["wall_seconds"],
        "overhead": 1.0 - s["sim_share"],
    }


def plan(task: str = "flip", seconds: float = 30.0, seeds: int = 5) -> dict:
    """The planning benchmark: medians over seeds 1..`seeds`; for flip, also the same functions
    as Python callables."""
    if not seconds > 0 or seeds < 1:
        raise tumble.InputError("seconds and seeds must be positive")
    tk = tumble.load_task(task)
    rows = [one(tk, seconds, seed) for seed in range(1, seeds + 1)]
    med = {k: statistics.median(r[k] for r in rows) for k in ("trials", "trials_per_s", "steps_per_s", "overhead",
                                                              "plan_wall")}
    py = None
    if tk.name == "flip":
        def score(v):
            return -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"]

        prune = [lambda v: v["joint.y"] < 0.2, lambda v: v["head.y"] < 0.4]
        secs = min(seconds, 2.0)
        e = one(tk, secs, 1)
        c = one(tk, secs, 1, score=score, prune=prune)
        py = {"seconds": secs, "expr_trials_per_s": e["trials_per_s"], "callable_trials_per_s": c["trials_per_s"],
              "slowdown": e["trials_per_s"] / c["trials_per_s"]}
    return {"task": tk.name, "seconds": seconds, "seeds": seeds, "runs": rows, "median": med, "python_callables": py}


def plan_text(out: dict) -> str:
    med, py = out["median"], out["python_callables"]
    lines = [f"{out['task']}, {out['seconds']:g} s motions, {out['seeds']} seeds (medians):",
             f"  trials per plan      {med['trials']:>12,.0f}",
             f"  trials per second    {med['trials_per_s']:>12,.0f}",
             f"  sim steps per second {med['steps_per_s']:>12,.0f}",
             f"  plan wall time       {med['plan_wall']:>12.3f} s",
             f"  search overhead      {100 * med['overhead']:>11.2f} %  (wall time outside stage simulation)"]
    if py:
        lines.append(f"  Python callables: {py['callable_trials_per_s']:,.0f} trials/s vs {py['expr_trials_per_s']:,.0f} "
                     f"with expressions ({py['slowdown']:.0f}x slower), {py['seconds']:g} s motion")
    return "\n".join(lines)


def luxo(seeds: int = 3) -> dict:
    """The whole-window search across the four built-in Luxo courses on seeds 1..`seeds`, with
    and without branch and bound: trials (totals, and the share saved) and trials per second."""
    from tumble.luxo import COURSES, TRIALS

    if seeds < 1:
        raise tumble.InputError("seeds must be positive")
    rows = []
    for course, name in COURSES.items():
        tk = tumble.load_task(name)
        for seed in range(1, seeds + 1):
            a = tumble.plan(tk, seed=seed, trials=TRIALS).stats
            b = tumble.plan(tk, seed=seed, trials=TRIALS, branch_and_bound=False).stats
            rows.append({"course": course, "seed": seed, "trials": a["trials"], "trials_without": b["trials"],
                         "trials_per_s": a["trials"] / a["wall_seconds"], "plan_wall": a["wall_seconds"],
                         "crossed": bool(a["goal_reached"]), "crossed_without": bool(b["goal_reached"])})
    total, total_without = sum(r["trials"] for r in rows), sum(r["trials_without"] for r in rows)
    return {"courses": list(COURSES), "seeds": seeds, "runs": rows, "trials": total, "trials_without": total_without,
            "saved": 1 - total / total_without,
            "median": {k: statistics.median(r[k] for r in rows) for k in ("trials_per_s", "plan_wall")}}


def luxo_text(out: dict) -> str:
    med = out["median"]
    crossed = sum(r["crossed"] for r in out["runs"])
    crossed_without = sum(r["crossed_without"] for r in out["runs"])
    return "\n".join([
        f"Luxo, whole-window search, courses {', '.join(out['courses'])}, {out['seeds']} seeds:",
        f"  trials with branch and bound {out['trials']:>10,d}  ({100 * out['saved']:.0f}% fewer than "
        f"{out['trials_without']:,d} without)",
        f"  trials per second (median)   {med['trials_per_s']:>10,.0f}",
        f"  plan wall time (median)      {med['plan_wall']:>10.3f} s",
        f"  crossed                      {crossed:>10d} of {len(out['runs'])} ({crossed_without} without)",
    ])


#: tasks whose prune clauses the clause benchmark measures, and the motion planned for each (s)
CLAUSE_TASKS = {"flip": 10.0, "luxo-gaps": 30.0, "hop": 10.0}


def clauses(repeat: int = 50, seed: int = 1) -> dict:
    """What checking the prune clauses at every step costs: each task is planned (seed `seed`),
    then the plan's stages run again through the search's own stage runner with the task's
    clauses and without them, `repeat` times each, alternating (fastest pass of each). The
    ratio is the share of the clause-free step rate kept with the clauses."""
    if repeat < 1:
        raise tumble.InputError("repeat must be positive")
    rows = []
    for name, seconds in CLAUSE_TASKS.items():
        tk = tumble.load_task(name)
        p = tumble.plan(tk, seconds=seconds, seed=seed, trials=500_000)
        c = _core.clause_cost(tk, json.dumps(p.inputs), repeat)
        rows.append({"task": name, "stages": len(p.inputs), "clauses": len(tk.prune), **c})
    return {"seed": seed, "repeat": repeat, "runs": rows}


def clauses_text(out: dict) -> str:
    lines = [f"prune clauses checked at every step, a plan's stages run again ({out['repeat']} passes each, fastest):"]
    for r in out["runs"]:
        lines.append(f"  {r['task']:<10} {r['clauses']} clauses: {r['with_clauses'] / 1e6:6.2f} M steps/s with them, "
                     f"{r['without_clauses'] / 1e6:6.2f} M without: {100 * r['ratio']:.0f}%  ({r['steps']:,} steps a pass)")
    return "\n".join(lines)


#: the gymnast's tasks the gymnast benchmark plans
GYMNAST_BENCH = ("gymnast-back-tuck", "gymnast-back-handspring", "gymnast-kip-up")


def gymnast(trials: int = 100_000, seeds: int = 3, repeat: int = 5) -> dict:
    """The gymnast benchmark: each of `GYMNAST_BENCH` planned on seeds 1..`seeds` within `trials`
    trials (the task's length; most plans end at the budget, which is the point: the rate of a
    search at work), medians of trials and simulated steps per second; then seed 1's plan (its
    best path) run again through the search's stage runner, `repeat` passes with the task's
    prune clauses and as many without (fastest of each): what checking the clauses at every
    step costs. (The path's stages are not the search's: mostly stances and one flight, where
    the search's are mostly stages cut short by a clause, so their rates are not planning's.)"""
    if trials < 1 or seeds < 1 or repeat < 1:
        raise tumble.InputError("trials, seeds and repeat must be positive")
    rows = []
    for name in GYMNAST_BENCH:
        tk = tumble.load_task(name)
        runs = []
        first = None
        for seed in range(1, seeds + 1):
            t0 = time.perf_counter()
            p = tumble.plan(tk, seed=seed, trials=trials)
            s = p.stats
            runs.append({"seed": seed, "status": p.status, "trials": s["trials"], "steps": s["steps"],
                         "plan_wall": s["wall_seconds"], "call_wall": time.perf_counter() - t0,
                         "trials_per_s": s["trials"] / s["wall_seconds"], "steps_per_s": s["steps"] / s["wall_seconds"],
                         "overhead": 1.0 - s["sim_share"]})
            first = first or p
        c = _core.clause_cost(tk, json.dumps(first.inputs), repeat)
        med = {k: statistics.median(r[k] for r in runs)
               for k in ("trials", "trials_per_s", "steps_per_s", "plan_wall", "overhead")}
        rows.append({"task": name, "runs": runs, "median": med, "stages": len(first.inputs), "stage_runner": c})
    return {"trials": trials, "seeds": seeds, "repeat": repeat, "tasks": rows}


def gymnast_text(out: dict) -> str:
    lines = [f"the gymnast, {out['seeds']} seeds of at most {out['trials']:,} trials each (medians); a plan's stages "
             f"run again ({out['repeat']} passes, fastest):"]
    for r in out["tasks"]:
        med, c = r["median"], r["stage_runner"]
        lines.append(f"  {r['task']:<24} planning {med['trials_per_s']:>7,.0f} trials/s, {med['steps_per_s'] / 1e6:5.2f} M "
                     f"steps/s, {100 * med['overhead']:4.1f}% outside stages; its path again "
                     f"{c['with_clauses'] / 1e6:5.2f} M steps/s with clauses, {c['without_clauses'] / 1e6:5.2f} M without "
                     f"({100 * c['ratio']:.0f}%)")
    return "\n".join(lines)


def cores(plans: int = 8, seconds: float = 20.0, workers: int | None = None, repeat: int = 3) -> dict:
    """Independent plans on every core against one: `plans` flip plans (seeds 1..`plans`) through
    ``plan_many`` on one worker and on `workers` (default: every core), `repeat` times each,
    alternating; the median wall times, their ratio, and whether the plans were the same."""
    from tumble.planning import default_workers, plan_many

    workers = workers or default_workers()
    if plans < 1 or repeat < 1 or workers < 1:
        raise tumble.InputError("plans, repeat and workers must be positive")
    tk = tumble.load_task("flip")
    seeds = list(range(1, plans + 1))
    walls: dict[int, list[float]] = {1: [], workers: []}
    same = True
    for _ in range(repeat):
        got = {}
        for w in (1, workers):
            t0 = time.perf_counter()
            got[w] = plan_many(seeds, task=tk, seconds=seconds, workers=w)
            walls[w].append(time.perf_counter() - t0)
        same = same and [p.inputs for p in got[1]] == [p.inputs for p in got[workers]]
    one_core, all_cores = statistics.median(walls[1]), statistics.median(walls[workers])
    return {"plans": plans, "seconds": seconds, "workers": workers, "repeat": repeat, "one_worker_wall": one_core,
            "workers_wall": all_cores, "speedup": one_core / all_cores, "same_plans": same}


def cores_text(out: dict) -> str:
    return (f"{out['plans']} flip plans of {out['seconds']:g} s through plan_many: {out['one_worker_wall']:.2f} s on one "
            f"worker, {out['workers_wall']:.2f} s on {out['workers']} (medians of {out['repeat']}): "
            f"{out['speedup']:.2f}x; the same plans: {out['same_plans']}")


ACROBOT_TASKS = ("flip", "forward-flip", "double-flip", "triple-flip", "cartwheel", "hop")


def parallel(tasks: tuple[str, ...] = ACROBOT_TASKS, seconds: float = 30.0, seeds: int = 5, batch: int = 16,
             threads: int | None = None, repeat: int = 3) -> dict:
    """The parallel search against the sequential one: each task planned on seeds 1..`seeds` by
    the paper's sequential search, by the batch of `batch` on one thread and on `threads`
    (default: every core), the three in turn, `repeat` times; per task the median over seeds of
    each plan's fastest wall time, the ratios, how many plans completed, whether the threads
    changed any plan (they must not), and how many times faster than real time the sequential
    search plans (the motion's seconds over the median wall time)."""
    from tumble.planning import default_workers

    threads = threads or default_workers()
    if seeds < 1 or repeat < 1 or batch < 1 or threads < 1:
        raise tumble.InputError("seeds, repeat, batch and threads must be positive")
    ways = {"sequential": {}, "batch_one_thread": {"batch": batch, "threads": 1},
            "batch_threads": {"batch": batch, "threads": threads}}
    rows = []
    for name in tasks:
        tk = tumble.load_task(name)
        walls = {w: [] for w in ways}
        complete = {w: 0 for w in ways}
        same = True
        for seed in range(1, seeds + 1):
            best = {w: float("inf") for w in ways}
            for _ in range(repeat):
                got = {}
                for w, kw in ways.items():
                    t0 = time.perf_counter()
                    got[w] = tumble.plan(tk, seconds=seconds, seed=seed, **kw)
                    best[w] = min(best[w], time.perf_counter() - t0)
                same = same and got["batch_one_thread"].inputs == got["batch_threads"].inputs
            for w in ways:
                walls[w].append(best[w])
                complete[w] += got[w].status == "complete"
        med = {w: statistics.median(v) for w, v in walls.items()}
        rows.append({"task": name, "walls": walls, "median_wall": med, "complete": complete, "same_plans": same,
                     "realtime_factor": seconds / med["sequential"],
                     "threads_speedup": med["batch_one_thread"] / med["batch_threads"],
                     "against_sequential": med["sequential"] / med["batch_threads"]})
    return {"seconds": seconds, "seeds": seeds, "batch": batch, "threads": threads, "repeat": repeat, "rows": rows}


def parallel_text(out: dict) -> str:
    n, t = out["seeds"], out["threads"]
    lines = [f"the parallel search, batch {out['batch']}, {out['seconds']:g} s plans on seeds 1-{n} (medians over the seeds"
             f" of each plan's fastest of {out['repeat']}):",
             f"  task           sequential: complete, s (x real time)   batch, 1 thread: complete, s   {t} threads, s"
             f"   {t} threads against 1   against sequential   same plans"]
    for r in out["rows"]:
        c, m = r["complete"], r["median_wall"]
        lines.append(f"  {r['task']:<14} {c['sequential']:>5}/{n} {m['sequential']:>9.3f} ({r['realtime_factor']:>6.0f}x)       "
                     f"{c['batch_one_thread']:>11}/{n} {m['batch_one_thread']:>9.3f}   {m['batch_threads']:>13.3f}"
                     f"   {r['threads_speedup']:>19.2f}x   {r['against_sequential']:>17.2f}x   {r['same_plans']}")
    return "\n".join(lines)


# One plan in a fresh process, so that its peak resident memory is its own: prints its figures
# as JSON on stdout.
_GROWTH_CHILD = """
import json, sys, time, tumble
task, seconds, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
tk = tumble.load_task(task)
t0 = time.perf_counter()
p = tumble.plan(tk, seconds=seconds, seed=seed)
wall = time.perf_counter() - t0
s = p.stats
print(json.dumps({"status": p.status, "wall": wall, "trials": s["trials"], "steps": s["steps"],
                  "peak_live_nodes": s["peak_live_nodes"], "planned": p.motion.duration}))
"""


def _plan_in_child(task: str, seconds: float, seed: int) -> dict:
    """`_GROWTH_CHILD` in a new interpreter; its figures and its peak resident set (MiB, from
    the child's own resource usage)."""
    import os
    import subprocess
    import tempfile

    with tempfile.TemporaryFile() as out:
        child = subprocess.Popen([sys.executable, "-c", _GROWTH_CHILD, task, repr(seconds), str(seed)], stdout=out)
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        if child.returncode != 0:
            raise RuntimeError(f"the {seconds:g}-s {task} plan (seed {seed}) exited with {child.returncode}")
        out.seek(0)
        got = json.loads(out.read().decode())
    # ru_maxrss is in KiB on Linux, bytes on macOS
    got["rss_mib"] = usage.ru_maxrss / (1024 * 1024 if sys.platform == "darwin" else 1024)
    return got


def growth(lengths: tuple[float, ...] = (10.0, 30.0, 100.0, 300.0), seeds: int = 3, task: str = "flip") -> dict:
    """How planning grows with the motion's length: a plan of each length for seeds 1..`seeds`,
    each in its own process; per length the medians of wall time, trials, peak live nodes and
    peak resident memory; and the exponent of wall time in the length (least squares on the
    logarithms of the medians: 1 is linear)."""
    if seeds < 1 or len(lengths) < 2 or not all(x > 0 for x in lengths):
        raise tumble.InputError("growth needs at least two positive lengths and one seed")
    rows = []
    for length in lengths:
        runs = [_plan_in_child(task, length, seed) for seed in range(1, seeds + 1)]
        rows.append({"seconds": length, "runs": runs,
                     **{k: statistics.median(r[k] for r in runs) for k in ("wall", "trials", "peak_live_nodes", "rss_mib")},
                     "complete": sum(r["status"] == "complete" for r in runs)})
    x, y = np.log([r["seconds"] for r in rows]), np.log([r["wall"] for r in rows])
    exponent = float(np.polyfit(x, y, 1)[0])
    return {"task": task, "seeds": seeds, "rows": rows, "wall_exponent": exponent,
            "trials_exponent": float(np.polyfit(x, np.log([r["trials"] for r in rows]), 1)[0])}


def growth_text(out: dict) -> str:
    lines = [f"{out['task']} plans by length, seeds 1-{out['seeds']}, each in a fresh process (medians):",
             "  length s   complete     wall s       trials   peak live nodes   peak RSS MiB"]
    for r in out["rows"]:
        lines.append(f"  {r['seconds']:>8g}   {r['complete']:>4}/{out['seeds']:<3} {r['wall']:>9.3f} {r['trials']:>12,.0f}"
                     f" {r['peak_live_nodes']:>17,.0f} {r['rss_mib']:>14.1f}")
    lines.append(f"  wall time ~ length^{out['wall_exponent']:.2f}; trials ~ length^{out['trials_exponent']:.2f}"
                 " (1 is linear)")
    return "\n".join(lines)


#: name -> (run(quick) -> dict, text(dict) -> str)
BENCHES = {
    "rollout": (lambda quick: rollout(200_000 if quick else 2_000_000, 50_000 if quick else None, 3 if quick else 5),
                rollout_text),
    "plan": (lambda quick: plan("flip", 5.0 if quick else 30.0, 2 if quick else 5), plan_text),
    "luxo": (lambda quick: luxo(1 if quick else 3), luxo_text),
    "clauses": (lambda quick: clauses(5 if quick else 50), clauses_text),
    "gymnast": (lambda quick: gymnast(5_000 if quick else 100_000, 1 if quick else 3, 2 if quick else 5), gymnast_text),
    "cores": (lambda quick, workers=None: cores(4 if quick else 8, 5.0 if quick else 20.0, workers, 1 if quick else 3),
              cores_text),
    "parallel": (lambda quick, workers=None: parallel(("flip", "hop") if quick else ACROBOT_TASKS, 5.0 if quick else 30.0,
                                                      2 if quick else 5, 16, workers, 1 if quick else 3), parallel_text),
    "growth": (lambda quick: growth((5.0, 10.0, 20.0) if quick else (10.0, 30.0, 100.0, 300.0), 1 if quick else 10),
               growth_text),
}


def cmd_bench(a) -> int:
    names = a.only or list(BENCHES)
    results = {}
    for name in names:
        run, text = BENCHES[name]
        results[name] = run(a.quick, a.workers) if name in ("cores", "parallel") else run(a.quick)
        if not a.json:
            print(text(results[name]), flush=True)
    if a.json:
        print(json.dumps(results, indent=2))
    return 0


def register(sub) -> None:
    p = sub.add_parser("bench", help="how fast tumble simulates and plans: medians and ratios (MuJoCo if installed)",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--only", action="append", choices=list(BENCHES),
                   help="one benchmark (repeatable): rollout, plan, luxo, clauses, gymnast, cores, parallel or growth; "
                            "default all")
    from tumble.cli import whole

    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None,
                   help="the workers of the cores benchmark and the threads of the parallel one (default: every core); the others time one thread")
    p.add_argument("--quick", action="store_true", help="smaller runs (seconds), for a look")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=cmd_bench)


__all__ = ["rollout", "plan", "luxo", "clauses", "cores", "parallel", "growth", "BENCHES", "MJCF"]
