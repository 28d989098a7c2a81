"""Luxo across rugged terrain (Huang & van de Panne 1996, Section 5): measuring the jump
primitives, planning the courses, and the experiment's rows (docs/luxo.md).

>>> rows = measure_primitives()
>>> [r["primitive"] for r in rows]
['hop', 'skip', 'jump', 'stride', 'leap']
"""

from __future__ import annotations

import json
import re
import statistics
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from tumble import _core
from tumble.task import load_task, rebuild

#: The built-in courses and their tasks.
COURSES = {"steps": "luxo-steps", "slopes": "luxo-slopes", "gap": "luxo-gap", "gaps": "luxo-gaps"}
#: Prune clauses that are falls (the paper's pruning): every clause of the built-in Luxo tasks.
FALLS = ("fall", "tilted", "pit")
#: Trial budget of a plan: far above what a course needs (a few hundred).
TRIALS = 200_000


def primitive_phases(task: _core.Task) -> list[tuple[str, list[tuple[float, list[float]]]]]:
    """(name, [(duration, targets for every joint), ...]) of each of the task's primitives, as
    the core parsed them; a joint a phase leaves out holds its start angle."""
    return task.primitive_phases


def measure_primitives(task: _core.Task | str = "luxo", rest: float = 1.5, terrain: _core.Terrain | None = None,
                       x: float = 0.0) -> list[dict]:
    """Each primitive from a standing start (on level ground, or on `terrain` with the base's
    back end at `x`): the jump, then the start pose held for `rest` s. Distance and height are
    the base centre's (the midpoint of `back` and `front`): its displacement at rest and its
    highest rise; air time is the longest spell with neither end of the base on the ground;
    `clean` says no point but the base's ends touched, the base came to rest level (within
    0.05 rad) and on the ground (not in a pit)."""
    from tumble.simulator import Simulator

    tk = load_task(task)
    kp, kd = tk.gains
    ground = _core.Terrain.flat(0.0) if terrain is None else terrain
    sim = Simulator(tk.figure, terrain=ground, dt=tk.dt, integrator=tk.integrator, kp=kp, kd=kd)
    q0 = np.array(tk.q0)
    q0[0], q0[1] = x, ground.height(x)
    joints = tk.figure.joint_names
    hold = list(tk.q0[len(tk.q0) - len(joints):])
    contacts = tk.figure.contact_names
    ends = [contacts.index("back"), contacts.index("front")]
    others = [i for i in range(len(contacts)) if i not in ends]
    rows = []
    for name, phases in primitive_phases(tk):
        targets = [tg for d, tg in phases for _ in range(round(d / tk.dt))]
        targets += [hold] * round(rest / tk.dt)
        r = sim.rollout(q0, np.array(tk.qd0), np.array(targets))
        m = sim.measure(r.q, r.qd)
        base = (m.points["back"][:, :2] + m.points["front"][:, :2]) / 2
        on = r.contact[:, ends].any(axis=1)
        spells, run = [], 0
        for x in ~on:
            run = run + 1 if x else 0
            spells.append(run)
        settled = abs(r.q[-1, 2]) < 0.05 and base[-1, 1] > ground.height(base[-1, 0]) - 0.05
        clean = not r.contact[:, others].any() and settled and r.fault is None
        rows.append({
            "primitive": name,
            "phases": [tg for _, tg in phases],
            "distance": float(base[-1, 0] - base[0, 0]),
            "height": float(base[:, 1].max() - base[0, 1]),
            "air": float(max(spells) * tk.dt),
            "clean": bool(clean),
        })
    return rows


@dataclass
class CourseRun:
    """One plan across a course."""

    course: str
    seed: int
    status: str
    crossed: bool
    trials: int
    pruned: dict
    falls: int
    seconds: float
    replay_ok: bool
    bound_cuts: int
    stages: int
    #: stages whose gain beat the bound (non-zero: the bound is not conservative)
    bound_exceeded: int = 0
    #: the planned primitives, by index
    inputs: list = field(default_factory=list, repr=False)
    #: the longest stage any trial of the search kept, m (NaN unless asked for)
    largest_gain: float = float("nan")
    #: the search alone (the plan's wall_seconds), s
    search_seconds: float = 0.0
    #: wall time spent simulating per simulated second
    sim_ratio: float = 0.0
    motion: object = field(default=None, repr=False)

    @property
    def fall_share(self) -> float:
        return self.falls / self.trials if self.trials else 0.0


def largest_gain(trace: dict) -> float:
    """The largest rise in score over one stage among every stage a search tried and kept
    (from its trace): for a distance score, the longest jump it saw."""
    score = {0: trace["start_score"]}
    best = float("-inf")
    for t in trace["trials"]:
        out = t["outcome"]
        if out["kind"] == "survived":
            score[out["child"]] = out["score"]
            best = max(best, out["score"] - score[t["parent"]])
    return best


def run(task: _core.Task, course: str, seed: int, *, replay: bool = True, gains: bool = False,
        **search: object) -> CourseRun:
    """Plan `task` on `seed` with the search settings `search` over the task's (typed:
    ``depth_max=6``, the paper's remedy, a longer window; ``commit="first"``, Figure 5's rule;
    ``branch_and_bound=False``); crossed means the plan ended at the task's goal and, when
    `replay`, that re-simulating it step by step reproduces it with no prune clause holding;
    `gains` records the search's longest stage (`CourseRun.largest_gain`)."""
    import tumble

    t0 = time.perf_counter()
    p = tumble.plan(task, seed=seed, trials=TRIALS, trace=gains, **search)
    secs = time.perf_counter() - t0
    ok = True
    if replay:
        r = tumble.replay(p.motion)
        ok = r["identical"] and r["violation"] is None
    goal = bool(p.stats.get("goal_reached"))
    falls = sum(p.stats["pruned"].get(k, 0) for k in FALLS)
    st = p.stats
    ratio = st["expand_seconds"] / (st["steps"] * task.dt) if st["steps"] else 0.0
    return CourseRun(course, seed, p.status, goal and ok, st["trials"], st["pruned"], falls, secs, ok,
                     st.get("bound_cuts", 0), len(p.inputs), st.get("bound_exceeded", 0),
                     [i["primitive"] for i in p.inputs], largest_gain(p.trace) if gains else float("nan"),
                     st["wall_seconds"], ratio, p.motion)


def generated_task(seed: int, base: str = "luxo") -> _core.Task:
    """The task `base` on the rugged course generated from `seed`."""
    from tumble.terrain_gen import generate

    return rebuild(load_task(base), terrain=(f"rugged-{seed}", generate(seed)))


def takeoff_jump(motion, far_lip: float) -> str:
    """The primitive running when the base last touched the ground before its back end passed
    `far_lip` (x of a pit's far edge): the jump that carried the lamp over the pit."""
    back = motion.point("back")
    names = motion.contact_names
    touch = motion.contact[:, [names.index("back"), names.index("front")]].any(axis=1)
    passed = int(np.argmax(back[:, 0] > far_lip))
    if back[passed, 0] <= far_lip:
        raise ValueError(f"the base never passes x = {far_lip}")
    last = max(i for i in range(passed) if touch[i])
    starts = [round(t * motion.fps) for t in motion.meta["stage_starts"]]
    stage = max(k for k, s in enumerate(starts) if s <= last)
    return motion.meta["task"]["primitives"][motion.meta["inputs"][stage]["primitive"]]


def agree_until_goal(a: list, b: list, depth_max: int) -> bool:
    """Whether two plans of the whole-window search agree but for the last window: the same
    stages up to where the shorter one's last `depth_max + 1` begin. The goal ends a plan at the
    first stage that reaches it, and which is first depends on the order the last window was
    searched in and on what branch and bound set aside (the bound is on the score, not the
    goal)."""
    n = max(min(len(a), len(b)) - depth_max - 1, 0)
    return a[:n] == b[:n]


def experiment(quick: bool = False, seeds: list[int] | None = None, pmap: Callable | None = None) -> dict:
    """The Luxo experiment's rows (docs/luxo.md says what each checks):

    - ``primitives``: each jump measured from a standing start;
    - ``courses``: each built-in course on `seeds` (1-5; 1-2 when quick): crossed, no fall on
      replay, share of trials pruned by falls, trials, planning time (the whole plan, and the
      search alone), wall time per simulated second;
    - ``generated``: the rugged courses of seeds 1-20 (1-6 when quick), planned on seed 1, and
      for any not crossed the paper's remedy of a longer window (depth_max 6);
    - ``branch_and_bound``: every plan above again without the bound: crossings kept, trials,
      plans identical stage for stage;
    - ``gap_takeoff``: the jump that carried the lamp over the `gap` pit, seeds 1-10 (1-3);
    - ``figure5``: every plan above again with Figure 5's commitment rule (`commit = "first"`),
      with and without the bound: crossings, trials, stages.

    `pmap(f, items)` runs the plans (default: one after another; `Context.map` runs them on
    several threads): the rows are the same either way.
    """
    pmap = pmap or (lambda f, items: [f(x) for x in items])
    seeds = seeds or ([1, 2] if quick else [1, 2, 3, 4, 5])
    n_gen = 6 if quick else 20
    out: dict = {"primitives": measure_primitives(), "courses": [], "generated": []}
    plans: list[tuple[_core.Task, str, int, CourseRun]] = []
    for course, name in COURSES.items():
        tk = load_task(name)
        runs = pmap(lambda s, tk=tk, course=course: run(tk, course, s), seeds)
        plans += [(tk, course, r.seed, r) for r in runs]
        out["courses"].append({
            "course": course,
            "task": name,
            "seeds": seeds,
            "crossed": sum(r.crossed for r in runs),
            "replay_ok": all(r.replay_ok for r in runs),
            "fall_share": statistics.median(r.fall_share for r in runs),
            "fall_share_range": (min(r.fall_share for r in runs), max(r.fall_share for r in runs)),
            "trials": statistics.median(r.trials for r in runs),
            "seconds": statistics.median(r.seconds for r in runs),
            "search_seconds": statistics.median(r.search_seconds for r in runs),
            "sim_ratio": statistics.median(r.sim_ratio for r in runs),
            "stages": statistics.median(r.stages for r in runs),
        })
    def rugged(g: int) -> tuple:
        tk = generated_task(g)
        r = run(tk, f"rugged-{g}", 1)
        return tk, r, (None if r.crossed else run(tk, r.course, 1, depth_max=6).crossed)

    for tk, r, remedy in pmap(rugged, list(range(1, n_gen + 1))):
        plans.append((tk, r.course, 1, r))
        out["generated"].append({"course": r.course, "crossed": r.crossed, "status": r.status, "trials": r.trials,
                                 "fall_share": r.fall_share, "seconds": r.seconds, "remedy": remedy})

    def compare(rule: str | None) -> dict:
        """Every plan again, without the bound (and, for `rule`, with that commitment rule)."""
        row = {"plans": len(plans), "crossed_with": 0, "crossed_without": 0, "lost": [], "trials_with": 0,
               "trials_without": 0, "nodes_set_aside": 0, "bound_exceeded": 0, "identical": 0, "same_until_goal": 0,
               "largest_gain": float("-inf"), "stages": []}
        change = {"branch_and_bound": False} if rule is None else {"branch_and_bound": False, "commit": rule}

        def again(p: tuple) -> tuple:
            tk, course, seed, r = p
            if rule is not None:
                r = run(tk, course, seed, replay=False, commit=rule)
            return tk, r, run(tk, course, seed, replay=False, gains=rule is None, **change)

        for tk, r, plain in pmap(again, plans):
            row["trials_with"] += r.trials
            row["trials_without"] += plain.trials
            row["nodes_set_aside"] += r.bound_cuts
            row["bound_exceeded"] += r.bound_exceeded
            row["crossed_with"] += r.crossed
            row["crossed_without"] += plain.crossed
            row["identical"] += r.inputs == plain.inputs
            row["same_until_goal"] += agree_until_goal(r.inputs, plain.inputs, tk.depth_max)
            row["largest_gain"] = max(row["largest_gain"], plain.largest_gain)
            if r.crossed:
                row["stages"].append(r.stages)
            if plain.crossed and not r.crossed:
                row["lost"].append((course, seed))
        row["saved"] = 1 - row["trials_with"] / row["trials_without"] if row["trials_without"] else 0.0
        row["stages"] = statistics.median(row["stages"]) if row["stages"] else 0
        return row

    gap = load_task(COURSES["gap"])
    lip = max(x for x, y in gap.terrain.points if y < -1)  # the pit's far edge
    gap_runs = {seed: r for _, course, seed, r in plans if course == "gap"}  # planned above
    takeoff_seeds = list(range(1, 4 if quick else 11))
    jumps = pmap(lambda s: takeoff_jump((gap_runs.get(s) or run(gap, "gap", s, replay=False)).motion, lip), takeoff_seeds)
    out["gap_takeoff"] = dict(zip(takeoff_seeds, jumps))
    out["branch_and_bound"] = [compare(None)]
    out["figure5"] = [compare("first")]
    return out


__all__ = ["COURSES", "FALLS", "measure_primitives", "primitive_phases", "run", "experiment",
           "generated_task", "takeoff_jump", "agree_until_goal", "CourseRun"]
