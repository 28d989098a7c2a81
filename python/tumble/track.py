"""Closed loop: replanning every stage from the state of a world the planner does not know
(pushes, mass error, terrain noise, servo delay), against open-loop replay of the nominal plan in
the same world. See docs/closed-loop.md.

>>> import tumble
>>> r = tumble.track("flip", seconds=2, seed=1, push=5)
>>> r.closed_loop["status"], r.motion.duration
('complete', 2.0)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from tumble import _core
from tumble.errors import InputError
from tumble.motion import DEFAULT_FPS, Motion, motion_from_replay, motion_header
from tumble.resources import PathLike
from tumble.task import load_task

#: A policy: given (stage index, time s, q, qd) it returns the stage's input (targets, or a
#: primitive's index).
PolicyFn = Callable[[int, float, np.ndarray, np.ndarray], Any]


@dataclass
class Tracked:
    """What :func:`track` gave: the world's closed-loop motion (a normal motion file), the
    open-loop one, and their summaries."""

    motion: Motion
    open_motion: Motion | None
    closed_loop: dict
    open_loop: dict | None
    pushes: list[dict]
    world: dict
    realtime_factor: float
    replan_ms: dict
    nominal: dict | None = None
    meta: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The JSON ``tumble track --json`` prints."""
        return {
            "task": self.motion.name,
            "closed_loop": self.closed_loop,
            "open_loop": self.open_loop,
            "pushes": len(self.pushes),
            "realtime_factor": self.realtime_factor,
            "replan_ms": self.replan_ms,
            **self.meta,
        }


def _nonneg(name: str, v: object, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0 or (positive and v == 0):
        need = "a positive number" if positive else "a number at least 0"
        raise InputError(f"{name} must be {need}, got {v!r}")
    return float(v)


def _run_summary(run: dict) -> dict:
    out = {"status": run["status"], "seconds": float(run["seconds"])}
    if run.get("clause"):
        out["clause"] = run["clause"]
    if run.get("failure"):
        out["failure"] = run["failure"]
    return out


def track(
    task: _core.Task | PathLike,
    *,
    seconds: float | None = None,
    seed: int = 0,
    push: float = 0.0,
    every: float = 2.0,
    mass_error: float = 0.0,
    terrain_noise: float = 0.0,
    delay: float = 0.0,
    horizon: float | None = None,
    replan_trials: int | None = None,
    replan_ms: float | None = None,
    nominal_trials: int | None = None,
    open_loop: bool = True,
    policy: "PolicyFn | PathLike | None" = None,
    planner_task: "_core.Task | PathLike | None" = None,
    engine: str | None = None,
    robust: bool = True,
    fps: float = DEFAULT_FPS,
) -> Tracked:
    """Track a task in a disturbed world: replan every stage from the world's state (closed
    loop), and replay the nominal plan's inputs in the same world (open loop).

    Args:
        task: a Task, a built-in task name or a task file.
        seconds: how long the world runs (default: the task's duration).
        seed: draws the world (push times and signs, mass factors, the terrain's curve) and the
            replans; a tracked run is a pure function of its arguments when the replans are
            budgeted in trials.
        push: each push's impulse, N s, horizontal at the centre of mass, random sign, over
            0.05 s; ``every``: the mean interval between pushes, s (exponential).
        mass_error: every link's mass (and inertia) scaled by a factor drawn in 1 +- this,
            unknown to the planner.
        terrain_noise: the world's ground height perturbed smoothly by up to this, m.
        delay: the servo targets reach the world's servos this late, s.
        horizon: each replan's look-ahead, s (default: the task's window, depth_max + 1 stages).
        replan_trials, replan_ms: each replan's budget in trials, or wall time in ms (default
            2000 trials).
        nominal_trials: the open-loop plan's trial budget (default the task's).
        open_loop: also plan the nominal motion and replay it in the world.
        policy: a learned policy instead of replanning (a ``policy.npz`` from ``tumble learn``,
            a :class:`tumble.learn.Policy`, or a callable ``(k, t, q, qd) -> input``).
        planner_task: plan with this task instead of `task` (the same figure, inputs and
            stages): its clauses, score or model may differ, e.g. clauses with safety margins.
        engine: "native" to track a task on a MuJoCo model on tumble's import of it (closed loop's
            world and planner are tumble's engine).
        robust: replan robustly: a stage must also survive the disturbances' worst cases (masses
            all heavier, all lighter, alternating; a push either way at its start); False
            replans in the model alone.
        fps: frame rate of the motions.
    """
    tk = load_task(task, engine=engine)
    secs = tk.duration if seconds is None else _nonneg("seconds", seconds, positive=True)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be a whole number at least 0, got {seed!r}")
    dist = {
        "push": _nonneg("push", push),
        "every": _nonneg("every", every, positive=True),
        "mass_error": _nonneg("mass_error", mass_error),
        "terrain_noise": _nonneg("terrain_noise", terrain_noise),
        "delay": _nonneg("delay", delay),
    }
    h = None
    if horizon is not None:
        h = max(1, tk.stages_for(_nonneg("horizon", horizon, positive=True)))
    for name, v in (("replan_trials", replan_trials), ("nominal_trials", nominal_trials)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise InputError(f"{name} must be a whole number at least 1, got {v!r}")
    replan_s = None if replan_ms is None else _nonneg("replan_ms", replan_ms, positive=True) / 1000.0
    fn, policy_name = _policy_fn(policy, tk)
    model = load_task(planner_task) if planner_task is not None else None
    r = _core.track(tk, secs, seed, json.dumps(dist), h, replan_trials, replan_s, nominal_trials, open_loop, fn, model, bool(robust))
    world = json.loads(r["world"])
    choose_ms = np.asarray(r["choose_seconds"], dtype=np.float64) * 1000.0
    closed = _run_summary(r["closed"])
    opened = _run_summary(r["open"]) if r["open"] is not None else None
    simulated = float(r["closed"]["t"][-1] - r["closed"]["t"][0]) if len(r["closed"]["t"]) else 0.0
    realtime = simulated / r["wall_seconds"] if r["wall_seconds"] > 0 else math.inf
    replan = {
        "median": float(np.median(choose_ms)) if len(choose_ms) else 0.0,
        "p99": float(np.percentile(choose_ms, 99)) if len(choose_ms) else 0.0,
    }
    settings = {
        "seed": seed, "seconds": secs, "disturbances": dict(dist, push_seconds=0.05),
        "controller": policy_name or "replan",
        "horizon_stages": h if h is not None else tk.depth_max + 1,
        "replan_trials": replan_trials if replan_trials is not None or replan_ms is not None else 2000,
        "replan_ms": replan_ms,
        "planner_task": model.name if model is not None else None,
        "robust": bool(robust),
    }
    nominal = None
    if r["nominal"] is not None:
        nominal = {"status": r["nominal"]["status"], "trials": r["nominal"]["stats"]["trials"]}

    def motion_of(run: dict, loop: str) -> Motion:
        status = run["status"]
        meta = {
            **motion_header(tk),
            "plan": {"planner": "track", "seed": seed, "seconds": secs, "status": status},
            "inputs": run["inputs"],
            "stats": {"replan_trials": list(r["replan_trials"])} if loop == "closed" else {},
            "track": {
                "loop": loop,
                "world": world,
                **settings,
                "closed_loop": closed,
                "open_loop": opened,
                "realtime_factor": realtime if loop == "closed" else None,
                "replan_ms": replan if loop == "closed" else None,
            },
        }
        return motion_from_replay(tk, run, meta, fps)

    motion = motion_of(r["closed"], "closed")
    open_motion = motion_of(r["open"], "open") if r["open"] is not None else None
    return Tracked(
        motion=motion, open_motion=open_motion, closed_loop=closed, open_loop=opened,
        pushes=world["pushes"], world=world, realtime_factor=realtime, replan_ms=replan,
        nominal=nominal, meta={"seed": seed, "seconds": secs, "controller": settings["controller"]},
    )


def _policy_fn(policy: object, tk: _core.Task) -> tuple[PolicyFn | None, str | None]:
    """The callable and the name of a policy argument."""
    if policy is None:
        return None, None
    from tumble.learn import Policy

    if isinstance(policy, Policy):
        return policy.controller(tk), "policy"
    if callable(policy):
        return policy, getattr(policy, "__name__", "policy")
    p = Policy.load(policy)  # a path
    return p.controller(tk), "policy"


def replay_world(motion: Motion) -> dict:
    """A tracked motion's run again in its world (``_core.replay_world``'s dict)."""
    tr = motion.meta["track"]
    return _core.replay_world(motion.task, json.dumps(tr["world"]), json.dumps(motion.inputs),
                              float(motion.meta["plan"]["seconds"]), str(motion.path or "<motion>"))


def sweep(
    task: _core.Task | PathLike,
    *,
    pushes: list[float],
    seeds: list[int],
    seconds: float = 30.0,
    every: float = 2.0,
    mass_error: float = 0.0,
    policy: PathLike | None = None,
    workers: int | None = None,
    out: PathLike | None = None,
    ray: str | None = None,
) -> dict:
    """Closed loop, open loop and (with `policy`) a learned policy against push size: every
    push size and seed tracked; returns (and with `out`, writes) the runs, a Markdown table of
    successes and the median time survived, and a plot (``sweep.png``). The runs go on
    `workers` threads, or with `ray` as Ray tasks on that cluster (:mod:`tumble.sweep`)."""
    from pathlib import Path

    from tumble.sweep import pmap

    tk = load_task(task)
    pol = None
    if policy is not None:
        from tumble.learn import Policy

        pol = Policy.load(policy)
    jobs = [(p, s) for p in pushes for s in seeds]

    def one(job: tuple[float, int]) -> dict:
        push, seed = job
        r = track(tk, seconds=seconds, seed=seed, push=push, every=every, mass_error=mass_error)
        row = {"push": push, "seed": seed, "closed_loop": r.closed_loop, "open_loop": r.open_loop,
               "pushes": len(r.pushes), "realtime_factor": r.realtime_factor, "replan_ms": r.replan_ms}
        if pol is not None:
            row["policy"] = track(tk, seconds=seconds, seed=seed, push=push, every=every, mass_error=mass_error,
                                  policy=pol, open_loop=False).closed_loop
        return row

    runs = pmap(one, jobs, workers=workers, ray=ray)
    kinds = ["closed_loop", "open_loop"] + (["policy"] if pol is not None else [])
    summary = []
    for push in pushes:
        rows = [r for r in runs if r["push"] == push]
        entry = {"push": push, "runs": len(rows)}
        for k in kinds:
            entry[k] = {
                "complete": sum(r[k]["status"] == "complete" for r in rows),
                "median_seconds": float(np.median([r[k]["seconds"] for r in rows])),
            }
        summary.append(entry)
    names = {"closed_loop": "closed loop", "open_loop": "open loop", "policy": "learned policy"}
    head = "| push (N s) | " + " | ".join(f"{names[k]}: complete | {names[k]}: median s" for k in kinds) + " |"
    lines = [head, "|" + "---|" * (1 + 2 * len(kinds))]
    for e in summary:
        cells = [f"{e[k]['complete']}/{e['runs']} | {e[k]['median_seconds']:.1f}" for k in kinds]
        lines.append(f"| {e['push']:g} | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    result = {"task": tk.name, "seconds": seconds, "every": every, "mass_error": mass_error, "seeds": list(seeds),
              "policy": str(policy) if policy is not None else None, "summary": summary, "runs": runs, "table": table}
    if out is not None:
        from tumble.resources import write_atomic

        o = Path(out)
        o.mkdir(parents=True, exist_ok=True)
        write_atomic(o / "sweep.json", json.dumps({k: v for k, v in result.items() if k != "table"}, indent=1))
        cmd = f"tumble track-sweep {tk.name} --pushes {','.join(f'{p:g}' for p in pushes)} --seconds {seconds:g}"
        write_atomic(o / "sweep.md", f"# {tk.name}: success against push size\n\n"
                     f"{len(seeds)} seeds, {seconds:g} s runs, a push every {every:g} s on average"
                     f"{f', mass error {mass_error:g}' if mass_error else ''}.\n\n{table}\n\nMade by `{cmd}`.\n")
        _plot(summary, kinds, names, tk.name, len(seeds), o / "sweep.png")
    return result


def _plot(summary: list[dict], kinds: list[str], names: dict, task: str, n: int, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    x = [e["push"] for e in summary]
    for k, style in zip(kinds, ("o-", "s--", "^-.")):
        ax.plot(x, [e[k]["complete"] / e["runs"] for e in summary], style, label=names[k])
    ax.set_xlabel("push impulse, N s (every 2 s on average)")
    ax.set_ylabel(f"complete (share of {n} seeds)")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{task}: success against push size")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


__all__ = ["Tracked", "track", "replay_world", "sweep"]
