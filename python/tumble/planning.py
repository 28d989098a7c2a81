"""Planning: the paper's best-first search over simulated stages, run in Rust."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from tumble import _core
from tumble.engines import engine_for
from tumble.errors import InputError
from tumble.motion import DEFAULT_FPS, Motion, build_motion, motion_header
from tumble.resources import PathLike, sigint_deferred
from tumble.task import load_task

#: Keys of the statistics that vary with the machine and are kept out of motion files, so the
#: same task and seed give a byte-identical file.
TIMING_KEYS = ("wall_seconds", "expand_seconds")

#: Nodes alive at once by default (the core's default: about a gigabyte for a few links).
MAX_NODES = 2_000_000

ScoreFn = Callable[[Mapping[str, float]], float]
PruneFn = Callable[[Mapping[str, float]], bool]
GoalFn = Callable[[Mapping[str, float]], bool]
BoundFn = Callable[[Mapping[str, float]], float]


def _callable_name(f: Callable) -> str:
    """How a motion file names a callable: its module and qualified name."""
    return f"{getattr(f, '__module__', None) or '?'}.{getattr(f, '__qualname__', None) or repr(f)}"


def _callables_meta(score, prune, goal, bound) -> dict | None:
    """What a motion file records of the Python callables a plan was made with (None: none)."""
    out = {}
    if score is not None:
        out["score"] = _callable_name(score)
    if prune is not None:
        out["prune"] = [_callable_name(f) for f in prune]
    if goal is not None:
        out["goal"] = _callable_name(goal)
    if bound is not None:
        out["bound"] = _callable_name(bound)
    return out or None


@dataclass
class Plan:
    """The outcome of :func:`plan`.

    Attributes:
        status: ``"complete"``, ``"budget_exhausted"``, ``"interrupted"`` or ``"infeasible"``.
        stats: trials, survived, pruned (by clause name), failed, trial_depths (the paper's
            Figure 11; motion files keep it only for a traced plan), depth_histogram (trials
            by depth), committed, peak_live_nodes, live_nodes, steps, wall_seconds,
            expand_seconds and sim_share (the share of wall time spent simulating).
        motion: the planned motion (complete, or the best partial one).
        inputs: one input per stage.
        trace: every trial when planned with ``trace=True``, else None.
    """

    status: str
    stats: dict
    motion: Motion
    inputs: list[dict]
    trace: dict | None = None
    infeasible: dict | None = None
    task: _core.Task | None = field(default=None, repr=False)
    #: Ctrl-C came after the search ended, while its motion was being built: the plan is whole,
    #: and the command line still exits 130.
    ctrl_c: bool = False

    @property
    def complete(self) -> bool:
        return self.status == "complete"

    def summary(self) -> str:
        """One paragraph: what was planned and how the search went."""
        s = self.stats
        m = self.motion
        pruned = ", ".join(f"{k} {v}" for k, v in s["pruned"].items()) or "none"
        rate = s["trials"] / s["wall_seconds"] if s["wall_seconds"] > 0 else float("inf")
        bound = ""
        if s.get("bound_cuts"):
            bound = f"branch and bound set aside {s['bound_cuts']} nodes; "
        if s.get("bound_exceeded"):
            bound += (f"WARNING: {s['bound_exceeded']} stages beat the task's bound, which is not conservative "
                      "(branch and bound may have cut the best branch); ")
        return (
            f"{m.name}: {self.status}, {m.duration:.2f} s planned in {len(self.inputs)} stages "
            f"from {s['trials']} trials ({rate:,.0f} trials/s, {s['wall_seconds']:.2f} s wall, "
            f"{100 * s['sim_share']:.0f}% simulating); pruned: {pruned}; failed {s['failed']}; "
            f"{bound}committed {s['committed']} stages; peak live nodes {s['peak_live_nodes']}; "
            f"{s['steps']:,} simulated steps."
        )


def _whole(name: str, value: object, least: int) -> None:
    """Refuse anything but a whole number from `least` to 2^64 - 1 (the core's u64)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not least <= value <= 2**64 - 1:
        raise InputError(f"{name} must be a whole number from {least} to {2**64 - 1}, got {value!r}")


def _stats(raw: dict, clause_names: list[str]) -> dict:
    s = dict(raw)
    by = s.pop("pruned_by_clause")
    s["pruned"] = {name: (by[i] if i < len(by) else 0) for i, name in enumerate(clause_names)}
    s["pruned_total"] = sum(by)
    s["sim_share"] = s["expand_seconds"] / s["wall_seconds"] if s["wall_seconds"] > 0 else 1.0
    return s


def plan(
    task: _core.Task | PathLike,
    *,
    seconds: float | None = None,
    seed: int = 0,
    trials: int | None = None,
    time_limit: float | None = None,
    steps: int | None = None,
    trace: bool = False,
    progress: bool | Callable[[dict], bool | None] = False,
    score: ScoreFn | None = None,
    prune: Sequence[PruneFn] | None = None,
    goal: GoalFn | None = None,
    bound: BoundFn | None = None,
    terrain: PathLike | _core.Terrain | None = None,
    max_nodes: int | None = MAX_NODES,
    planner: str | None = None,
    space: str | None = None,
    space_settings: Mapping[str, object] | None = None,
    fps: float = DEFAULT_FPS,
    engine: str | None = None,
    **planner_settings: object,
) -> Plan:
    """Plan a motion with the best-first search of Huang & van de Panne (1996).

    Args:
        task: a Task, a built-in task name or a path to a task TOML file.
        seconds: motion length to plan, s (default: the task's ``duration``).
        seed: the random seed; a plan is a pure function of (task, seed, trials).
        trials: a trial budget; ``time_limit``: a wall-clock budget, s. Either ends the plan
            early with status ``"budget_exhausted"`` and the best partial motion. With
            neither, the task's own budget holds (``[search] trials``, ``Task.trials``), if it
            has one. ``steps``: a budget of simulation steps over every stage the planner
            simulates (the arena's currency: it counts every simulation however a planner
            spends it); the plan stops before a stage that could take it past the budget.
        trace: record every trial (for the viewer's ghost branches).
        progress: True for a progress bar on stderr, or a callable given a dict (trials,
            best_depth, target_depth, committed, live_nodes, elapsed) about every 0.1 s;
            returning False stops the plan (status ``"interrupted"``). Ctrl-C also interrupts.
            An exception the callable raises is raised from ``plan``.
        score, prune: Python callables that replace the task's score expression and its prune
            clauses (one per clause, in order); each is given a dict of every task variable.
            They run in Python at every simulation step and are much slower than expressions.
        goal, bound: callables that replace the task's goal and its branch-and-bound bound
            (given the same dict, with ``remaining`` set for the bound). The bound bounds the
            score in use: with a ``score`` callable and no ``bound`` callable, branch and bound
            is off. The goal is the task's unless replaced. The motion records which callables
            were used, and :func:`replay` takes the same ones.
        max_nodes: the most nodes alive in the tree at once (each holds a simulator state);
            reaching it ends the plan ``"budget_exhausted"`` (``stats["limit"]`` says which
            budget ended a plan). None: no limit but memory.
        planner: the planner by name (default ``"best_first"``, the paper's search); the
            arena's baselines are ``"predictive_sampling"``, ``"cem"``, ``"mppi"``,
            ``"samcon"`` and ``"sst"`` (docs/arena.md).
        **planner_settings: the planner's own settings over the task's, typed values by name:
            for best-first ``v_retry``, ``depth_max``, ``commit`` ("first" or "best") and
            ``branch_and_bound``; for the baselines those docs/arena.md lists (``samples``,
            ``horizon``, ``noise`` ...); a name the planner does not take is an InputError.
        space: the input space by name instead of the task's ``[inputs] space``: ``"uniform"``
            (the paper's draw), ``"local"``, ``"poses"`` or ``"adaptive"`` (docs/tasks.md).
        space_settings: the space's settings (over the task's, when it is the task's space), a
            dict by name: ``spread`` and ``min_spread`` as a number, a list (input order) or a
            dict by joint; ``poses`` as a dict of name to a dict by joint (a joint left out
            takes its start angle) or a list; ``elite``, ``batch``, ``smoothing``,
            ``patience``. A name the space does not take is an InputError.
        terrain: a course to plan on instead of the task's terrain: a Terrain, a built-in
            terrain name, a terrain ``.toml`` file or a text file of "x y" points.
        fps: frame rate of the motion's sampled states.
        engine: "native" or "mujoco" in place of the task's own (a task on an imported MuJoCo
            model runs on either: docs/mujoco.md).

    >>> p = plan("flip", seconds=2, seed=1)
    >>> p.status, p.motion.duration
    ('complete', 2.0)
    """
    tk = load_task(task, engine=engine)
    if terrain is not None:
        from tumble.task import on_terrain

        tk = on_terrain(tk, terrain)
    secs = tk.duration if seconds is None else float(seconds)
    if not secs > 0:
        raise InputError(f"seconds must be positive, got {seconds}")
    _whole("seed", seed, 0)
    if trials is not None:
        _whole("trials", trials, 0)
    if steps is not None:
        _whole("steps", steps, 1)
    if max_nodes is not None:
        _whole("max_nodes", max_nodes, 1)
    if time_limit is not None and not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    bar = None
    cb = None
    if progress is True:
        from tqdm import tqdm

        target = tk.stages_for(secs)
        bar = tqdm(total=target, unit="stage", desc=tk.name, leave=False, dynamic_ncols=True)

        def cb(p: dict) -> bool:
            bar.n = p["best_depth"]
            rate = p["trials"] / p["elapsed"] if p["elapsed"] > 0 else 0.0
            bar.set_postfix_str(f"{p['best_depth'] * tk.stage:.1f}/{secs:g} s, {p['trials']} trials, {rate:,.0f}/s")
            return True
    elif callable(progress):
        cb = progress
    if space_settings is not None and not isinstance(space_settings, Mapping):
        raise InputError(f"space_settings must be a dict of settings by name, got {space_settings!r}")
    prune = list(prune) if prune is not None else None
    try:
        r = _core.plan(tk, secs, seed, trials, time_limit, trace, cb, score, prune, goal, bound, max_nodes,
                       planner, json.dumps(planner_settings) if planner_settings else None,
                       space, json.dumps(dict(space_settings)) if space_settings is not None else None,
                       engine_for(tk), steps)
    finally:
        if bar is not None:
            bar.close()
    status = r["status"]
    if r["interrupted"] and status != "complete":
        status = "interrupted"
    clause_names = [name for name, _ in tk.prune]
    stats = _stats(r["stats"], clause_names)
    inputs = r["inputs"]
    # the per-trial depths grow with the trial count: files keep them only for a traced plan
    dropped = TIMING_KEYS + ("sim_share",) + (() if trace else ("trial_depths",))
    saved_stats = {k: v for k, v in stats.items() if k not in dropped}
    meta = {
        **motion_header(tk),
        "plan": {
            "planner": r["planner"]["name"],
            "planner_settings": r["planner"]["settings"],
            "sampler": r["planner"]["sampler"],
            "seed": seed,
            "seconds": secs,
            # the budget in force: the caller's, or the task's when the caller named none
            "trials_budget": trials if trials is not None or time_limit is not None or steps is not None else tk.trials,
            "time_limit": time_limit,
            "steps_budget": steps,
            "max_nodes": max_nodes,
            "status": status,
            "infeasible": r["infeasible"],
            "callables": _callables_meta(score, prune, goal, bound),
            # a MuJoCo plan is a pure function of its inputs for one MuJoCo version only
            "mujoco": _mujoco_version() if tk.engine == "mujoco" else None,
        },
        "inputs": inputs,
        "stats": saved_stats,
    }
    tr = r["trace"]
    if tr is not None:
        meta["trace"] = tr
    # the search is over: Ctrl-C while its motion is built (a full replay) is held, not lost
    with sigint_deferred() as ctrl_c:
        motion = build_motion(tk, json.dumps(inputs), meta, fps=fps)
    return Plan(status=status, stats=stats, motion=motion, inputs=inputs, trace=tr,
                infeasible=meta["plan"]["infeasible"], task=tk, ctrl_c=bool(ctrl_c))


def default_workers() -> int:
    """The cores this process may run on: the default of every ``workers`` argument."""
    from tumble.sweep import default_workers as cores

    return cores()


def _job(item: object, task: object) -> dict:
    """One job of :func:`plan_many` as :func:`plan`'s arguments."""
    if isinstance(item, Mapping):
        job = dict(item)
        if "task" not in job:
            if task is None:
                raise InputError(f"plan_many: job {item!r} names no task and no task= was given")
            job["task"] = task
        return job
    if isinstance(item, tuple) and len(item) == 2:
        return {"task": item[0], "seed": item[1]}
    if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
        if task is None:
            raise InputError(f"plan_many: seed {item!r} needs task=")
        return {"task": task, "seed": int(item)}
    return {"task": item}


def _plan_spec(spec: dict) -> Plan:
    return plan(**spec)


def plan_many(
    jobs: Sequence[object],
    *,
    task: _core.Task | PathLike | None = None,
    workers: int | None = None,
    ray: str | None = None,
    **options: object,
) -> list[Plan]:
    """Independent plans on `workers` threads (default: every core), in the order of `jobs`;
    with `ray` (a Ray cluster's address, or "auto"), as Ray tasks on that cluster instead
    (:mod:`tumble.sweep`).

    Each job is a seed (of `task`), a task (a Task, a name or a path; with ``seed`` from
    `options`, default 0), a ``(task, seed)`` pair, or a dict of :func:`plan`'s arguments. The
    other `options` go to every plan (``trials``, ``seconds``, ``space`` ...). The search runs
    without Python's lock, so the plans use the cores at once; each is a pure function of its
    task, seed and budget, so the plans, and the files written from them, are the same as
    planning them one by one (their timings aside). Ctrl-C stops every plan still running: each
    ends ``"interrupted"`` with its best partial motion.

    >>> plans = plan_many([1, 2, 3], task="flip", seconds=2, workers=2)
    >>> [p.status for p in plans]
    ['complete', 'complete', 'complete']
    """
    import threading
    from concurrent.futures import ThreadPoolExecutor

    if workers is None:
        workers = default_workers()
    _whole("workers", workers, 1)
    if "progress" in options:
        raise InputError("plan_many reports no progress: plan one at a time for a progress bar or callback")
    specs = [{**options, **_job(item, task)} for item in jobs]
    if ray is not None:
        from tumble.sweep import pmap

        return pmap(_plan_spec, specs, ray=ray)
    stop = threading.Event()

    def one(spec: dict) -> Plan:
        return plan(progress=lambda _: not stop.is_set(), **spec)

    with ThreadPoolExecutor(max_workers=min(workers, max(1, len(specs)))) as pool:
        futures = [pool.submit(one, spec) for spec in specs]
        try:
            return [f.result() for f in futures]
        except BaseException:
            stop.set()
            for f in futures:
                f.cancel()
            raise


class OtherMujoco(InputError):
    """A MuJoCo-planned motion replayed with another MuJoCo version: refused, it would drift."""


def _mujoco_version() -> str:
    import mujoco

    return mujoco.__version__


def replay(
    motion: Motion,
    *,
    score: ScoreFn | None = None,
    prune: Sequence[PruneFn] | None = None,
    goal: GoalFn | None = None,
    bound: BoundFn | None = None,
) -> dict:
    """Re-simulate a motion from its inputs: whether every stored frame is reproduced bit for
    bit and no prune clause is ever violated.

    A motion planned with Python callables records their names; pass the same callables here.
    Its prune clauses are then checked with them; without them the clauses are not checked
    (``clauses_checked`` is False), since the task's own clauses were not the plan's.

    Returns a dict: ``identical`` (bool), ``mismatch`` (first differing frame or None),
    ``violation`` ((time, clause) or None), ``fault`` (None or (row, reason)), ``frames``,
    ``clauses_checked`` (bool).
    """
    from tumble.motion import frame_rows

    tk = motion.task
    planned_on = (motion.meta.get("plan") or {}).get("mujoco")
    if tk.engine == "mujoco" and planned_on and planned_on != _mujoco_version():
        raise OtherMujoco(f"{motion.name}: planned with MuJoCo {planned_on}, this is MuJoCo {_mujoco_version()}: "
                         f"a replay would drift, not reproduce it (install mujoco=={planned_on})")
    planned_with = (motion.meta.get("plan") or {}).get("callables") or {}
    prune = list(prune) if prune is not None else None
    clauses_checked = "prune" not in planned_with or prune is not None
    if motion.meta.get("track") is not None:
        # a tracked motion: the world's run again, in the world it records
        from tumble.track import replay_world

        r = replay_world(motion)
    else:
        r = _core.replay(tk, json.dumps(motion.inputs), score, prune, goal, bound, engine=engine_for(tk))
    every = motion.meta["frames"]["every"]
    n_steps = len(r["t"]) - 1
    rows = frame_rows(n_steps, every)
    same_shape = len(rows) == len(motion.t)
    mismatch = None
    if same_shape:
        for name, stored, fresh in (("q", motion.q, r["q"][rows]), ("qd", motion.qd, r["qd"][rows])):
            eq = np.all(stored == fresh, axis=1)
            if not eq.all():
                k = int(np.argmin(eq))
                mismatch = (k, float(motion.t[k]), name) if mismatch is None or k < mismatch[0] else mismatch
    else:
        mismatch = (min(len(rows), len(motion.t)), None, "frame count")
    violation = None
    if r["violation"] is not None and clauses_checked:
        row, clause = r["violation"]
        violation = (float(r["t"][row]), clause)
    return {
        "identical": same_shape and mismatch is None and r["fault"] is None,
        "mismatch": mismatch,
        "violation": violation,
        "fault": r["fault"],
        "frames": len(rows),
        "clauses_checked": clauses_checked,
    }
