"""A figure's convergence check: is the time step small enough for its servos?

`check_figure` simulates a figure holding its start pose, standing and dropped from a height, at
the given step and at a twentieth of it, and compares the two. It also reports, per joint, the
servo's stiffness against the step: `kd dt / I` and `kp dt^2 / I`, with I the joint's effective
inertia `1 / (M^-1)_jj` (the inertia the servo feels with the rest of the figure free to move).
An explicit step damps a servo only while `kd dt / I` stays below about 1; tumble takes the
damping implicitly (docs/physics.md), which holds far beyond that, but a large `kp dt^2 / I`
(a servo that rings faster than the step) still needs a smaller step or lower gains. Nothing is
refused: the report says whether the runs agree and what to change if they do not.

>>> r = check_figure("acrobot")
>>> r["agree"]
True
"""

from __future__ import annotations

import math

import numpy as np

from tumble.errors import InputError
from tumble.resources import PathLike

#: Two runs agree when every angle stays within this of the fine-step run, rad.
AGREE_RAD = 0.05


def _as_task(name_or_path: PathLike):
    """The task `name_or_path` names, or None when it names a figure: a built-in task, or a
    TOML file with a top-level `figure` key (every task has one, no figure does)."""
    import os
    import tomllib

    from tumble.resources import builtin_names
    from tumble.task import load_task

    s = os.fspath(name_or_path)
    if not (s.endswith(".toml") or os.sep in s):
        return load_task(s) if s in builtin_names("tasks") else None
    try:
        with open(s, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError):
        return None  # the figure loader says what is wrong with it
    return load_task(s) if "figure" in doc else None


def _start_pose(sim, q0=None) -> np.ndarray:
    """`q0`, or a default standing pose: the root link up, each joint at 0 (or the middle of
    its limits when 0 is outside them), lowered until its lowest contact point touches y = 0."""
    fig = sim.figure
    if q0 is not None:
        return np.asarray(q0, dtype=float)
    d = fig.to_dict()
    q = np.zeros(fig.nq)
    base = 0 if fig.pinned else 2
    q[base] = math.pi / 2
    for j in d["joints"]:
        lim = j["limits"]
        if lim is not None and not (lim[0] <= 0.0 <= lim[1]):
            q[j["coord"]] = 0.5 * (lim[0] + lim[1])
    if not fig.pinned and fig.contact_names:
        pts = sim.measure(q, np.zeros_like(q)).points
        low = min(pts[n][0, 1] for n in fig.contact_names)
        q[1] -= low
    return q


def _run(figure, terrain, dt, integrator, kp, kd, q0, seconds):
    from tumble.simulator import Simulator

    sim = Simulator(figure, terrain=terrain, dt=dt, integrator=integrator, kp=kp, kd=kd)
    joints = [j["coord"] for j in sim.figure.to_dict()["joints"]]
    steps = int(round(seconds / dt))
    r = sim.rollout(q0, np.zeros_like(q0), np.tile(q0[joints], (steps, 1)) if joints else np.zeros((steps, 1)))
    ke = sim.measure(r.q, r.qd).kinetic_energy
    return r, float(ke.max())


def _compare(coarse, fine, every: int, angles: slice) -> float:
    """The largest angle difference between the runs at the coarse run's rows, rad."""
    n = min(len(coarse.t), (len(fine.t) - 1) // every + 1)
    return float(np.abs(coarse.q[:n, angles] - fine.q[: n * every : every, angles]).max()) if n else math.inf


def check_figure(
    figure: PathLike,
    *,
    dt: float = 0.001,
    integrator: str = "euler",
    seconds: float = 1.5,
    drop: float = 0.3,
    q0=None,
    kp: float | None = None,
    kd: float | None = None,
) -> dict:
    """Simulate `figure` (a figure, or a task for its figure, start and gains) standing and
    dropped from `drop` m, at `dt` and at `dt / 20`, holding the start angles for `seconds`.

    Returns a dict: ``agree`` (both runs within 0.05 rad of the fine step's, neither faulted),
    ``runs`` (per run: the largest angle difference, faults, the largest kinetic energy at each
    step), ``joints`` (per joint: effective inertia, ``kd_dt_over_i``, ``kp_dt2_over_i``),
    ``worst_kd_dt_over_i`` and ``advice`` (a list of sentences).
    """
    from tumble.resources import load_figure, load_terrain
    from tumble.simulator import Simulator

    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive number of seconds, got {dt!r}")
    task = _as_task(figure)
    if task is not None:
        fig, terrain = task.figure, task.terrain
        q0 = task.q0 if q0 is None else q0
        tkp, tkd = task.gains
        kp, kd = (tkp if kp is None else kp), (tkd if kd is None else kd)
    else:
        fig, terrain = load_figure(figure), load_terrain(None)
    sim = Simulator(fig, terrain=terrain, dt=dt, integrator=integrator, kp=kp, kd=kd)
    start = _start_pose(sim, q0)
    d = fig.to_dict()
    minv = np.linalg.inv(sim.mass_matrix(start))
    joints = []
    for j, (jkp, jkd) in zip(d["joints"], sim.gains):
        inertia = 1.0 / minv[j["coord"], j["coord"]]
        joints.append({"joint": j["name"], "kp": jkp, "kd": jkd, "inertia": inertia,
                       "kd_dt_over_i": jkd * dt / inertia, "kp_dt2_over_i": jkp * dt * dt / inertia})
    angles = slice(0 if fig.pinned else 2, fig.nq)
    runs = []
    starts = [("standing", start)]
    if not fig.pinned:
        dropped = start.copy()
        dropped[1] += drop
        starts.append((f"dropped {drop:g} m", dropped))
    for name, q in starts:
        coarse, ke_c = _run(fig, terrain, dt, integrator, kp, kd, q, seconds)
        fine, ke_f = _run(fig, terrain, dt / 20, integrator, kp, kd, q, seconds)
        diff = _compare(coarse, fine, 20, angles) if coarse.fault is None and fine.fault is None else math.inf
        runs.append({"start": name, "max_angle_difference": diff, "fault": coarse.fault, "fine_fault": fine.fault,
                     "max_kinetic_energy": ke_c, "fine_max_kinetic_energy": ke_f,
                     "agree": coarse.fault is None and fine.fault is None and diff <= AGREE_RAD})
    agree = all(r["agree"] for r in runs)
    worst = max(joints, key=lambda j: j["kd_dt_over_i"], default=None)
    stiff = max(joints, key=lambda j: j["kp_dt2_over_i"], default=None)
    advice = []
    if agree:
        advice.append(f"dt = {dt:g} s is small enough for this figure: the runs agree with dt / 20 "
                      f"within {AGREE_RAD} rad.")
    else:
        bad = [r["start"] for r in runs if not r["agree"]]
        advice.append(f"dt = {dt:g} s is too large for this figure ({', '.join(bad)} disagree with dt / 20 or fault).")
        if stiff is not None and stiff["kp_dt2_over_i"] > 0.05:
            safe = dt * math.sqrt(0.05 / stiff["kp_dt2_over_i"])
            advice.append(f"joint '{stiff['joint']}' rings fast (kp dt^2 / I = {stiff['kp_dt2_over_i']:.3g}): "
                          f"use dt <= {safe:.2g} s, or lower its kp.")
        advice.append(f"try dt = {dt / 4:g} s, or lower the gains of the stiffest joints.")
    if worst is not None and worst["kd_dt_over_i"] > 1:
        advice.append(f"joint '{worst['joint']}' has kd dt / I = {worst['kd_dt_over_i']:.3g}: an explicit step would "
                      "ring up; tumble's implicit damping keeps it stable.")
    return {"figure": fig.name, "dt": dt, "integrator": integrator, "seconds": seconds, "agree": agree,
            "runs": runs, "joints": joints, "worst_kd_dt_over_i": worst["kd_dt_over_i"] if worst else 0.0,
            "advice": advice}


def describe(r: dict) -> str:
    """The report as text."""
    lines = [f"{r['figure']}: dt = {r['dt']:g} s ({r['integrator']}) against dt / 20, {r['seconds']:g} s holding the start angles"]
    for run in r["runs"]:
        what = "agree" if run["agree"] else "DISAGREE"
        fault = f"; fault {run['fault']}" if run["fault"] else ""
        lines.append(f"  {run['start']}: {what}, largest angle difference {run['max_angle_difference']:.3g} rad, "
                     f"kinetic energy at most {run['max_kinetic_energy']:.4g} J (fine step {run['fine_max_kinetic_energy']:.4g} J){fault}")
    lines.append("  joint        kp        kd    inertia kg m^2   kd dt / I   kp dt^2 / I")
    for j in r["joints"]:
        lines.append(f"  {j['joint']:<10} {j['kp']:>8.4g} {j['kd']:>8.4g} {j['inertia']:>14.4g} {j['kd_dt_over_i']:>11.3g} {j['kp_dt2_over_i']:>13.3g}")
    lines += [f"  {a}" for a in r["advice"]]
    return "\n".join(lines)
