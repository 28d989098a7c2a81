"""Luxo across rugged terrain (Huang & van de Panne 1996, Section 5): measuring the jump
primitives, planning the courses, and the experiment's rows (docs/luxo.md).

>>> rows = measure_primitives()
>>> [r["primitive"] for r in rows]
['hop', 'skip', 'jump', 'stride', 'leap']
"""

from __future__ import annotations

import re
import statistics
import time
import tomllib
from dataclasses import dataclass, field

import numpy as np

from tumble import _core
from tumble.task import load_task

#: The built-in courses and their tasks.
COURSES = {"steps": "luxo-steps", "slopes": "luxo-slopes", "gap": "luxo-gap", "gaps": "luxo-gaps"}
#: Prune clauses that are falls (the paper's pruning); the others (`stalled`) are ours.
FALLS = ("fall", "tilted", "pit")
#: Trial budget of a plan: far above what a course needs (a few hundred).
TRIALS = 200_000


def primitive_phases(task: _core.Task) -> list[tuple[str, list[tuple[float, list[float]]]]]:
    """(name, [(duration, targets for every joint), ...]) of each of the task's primitives, read
    from its source; a joint a phase leaves out holds its start angle."""
    doc = tomllib.loads(task.source)
    joints = task.figure.joint_names
    hold = dict(zip(joints, task.q0[len(task.q0) - len(joints):]))
    out = []
    for p in doc.get("primitive", []):
        phases = []
        for ph in p["phases"]:
            tg = {**hold, **{k: float(v) for k, v in ph["targets"].items()}}
            phases.append((float(ph["duration"]), [tg[j] for j in joints]))
        out.append((p["name"], phases))
    return out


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


def without_bound(task: _core.Task) -> _core.Task:
    """The same task without its `[search] bound` line: the search without branch and bound."""
    src = re.sub(r"(?m)^bound\s*=.*\n", "", task.source)
    return _core.Task.from_toml(src, task.file, figure=(task.figure.name, task.figure.source),
                                terrain=(task.terrain.name, task.terrain.source) if task.terrain.source else None)


def with_depth_max(task: _core.Task, depth_max: int) -> _core.Task:
    """The same task planning `depth_max` stages ahead (the paper's remedy: a longer window)."""
    src = re.sub(r"(?m)^depth_max\s*=.*$", f"depth_max = {depth_max}", task.source)
    return _core.Task.from_toml(src, task.file, figure=(task.figure.name, task.figure.source),
                                terrain=(task.terrain.name, task.terrain.source) if task.terrain.source else None)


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
    #: the search alone (the plan's wall_seconds), s
    search_seconds: float = 0.0
    #: wall time spent simulating per simulated second
    sim_ratio: float = 0.0
    motion: object = field(default=None, repr=False)

    @property
    def fall_share(self) -> float:
        return self.falls / self.trials if self.trials else 0.0


def run(task: _core.Task, course: str, seed: int, *, replay: bool = True) -> CourseRun:
    """Plan `task` on `seed`; crossed means the plan ended at the task's goal and, when
    `replay`, that re-simulating it step by step reproduces it with no prune clause holding."""
    import tumble

    t0 = time.perf_counter()
    p = tumble.plan(task, seed=seed, trials=TRIALS)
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
                     st.get("bound_cuts", 0), len(p.inputs), st["wall_seconds"], ratio, p.motion)


def generated_task(seed: int, base: str = "luxo") -> _core.Task:
    """The task `base` on the rugged course generated from `seed`."""
    from tumble.terrain_gen import generate

    tk = load_task(base)
    return _core.Task.from_toml(tk.source, tk.file, figure=(tk.figure.name, tk.figure.source),
                                terrain=(f"rugged-{seed}", generate(seed)))


def experiment(quick: bool = False, seeds: list[int] | None = None) -> dict:
    """The Luxo experiment's rows (docs/luxo.md says what each checks):

    - ``primitives``: each jump measured from a standing start;
    - ``courses``: each built-in course on `seeds` (1-5; 1-2 when quick): crossed, no fall on
      replay, share of trials pruned by falls, trials, planning time (the whole plan, and the
      search alone), wall time per simulated second;
    - ``generated``: the rugged courses of seeds 1-20 (1-6 when quick), planned on seed 1, and
      for any not crossed the paper's remedy of a longer window (depth_max 6);
    - ``branch_and_bound``: every plan above again without the bound: crossings kept, trials.
    """
    seeds = seeds or ([1, 2] if quick else [1, 2, 3, 4, 5])
    n_gen = 6 if quick else 20
    out: dict = {"primitives": measure_primitives(), "courses": [], "generated": [], "branch_and_bound": []}
    plans: list[tuple[_core.Task, str, int, CourseRun]] = []
    for course, name in COURSES.items():
        tk = load_task(name)
        runs = [run(tk, course, s) for s in seeds]
        plans += [(tk, course, r.seed, r) for r in runs]
        out["courses"].append({
            "course": course,
            "task": name,
            "seeds": seeds,
            "crossed": sum(r.crossed for r in runs),
            "replay_ok": all(r.replay_ok for r in runs),
            "fall_share": statistics.median(r.fall_share for r in runs),
            "fall_share_range": (min(r.fall_share for r in runs), max(r.fall_share for r in runs)),
            "stalled_share": statistics.median(r.pruned.get("stalled", 0) / r.trials for r in runs),
            "trials": statistics.median(r.trials for r in runs),
            "seconds": statistics.median(r.seconds for r in runs),
            "search_seconds": statistics.median(r.search_seconds for r in runs),
            "sim_ratio": statistics.median(r.sim_ratio for r in runs),
            "stages": statistics.median(r.stages for r in runs),
        })
    for g in range(1, n_gen + 1):
        tk = generated_task(g)
        r = run(tk, f"rugged-{g}", 1)
        plans.append((tk, r.course, 1, r))
        row = {"course": r.course, "crossed": r.crossed, "status": r.status, "trials": r.trials,
               "fall_share": r.fall_share, "seconds": r.seconds, "remedy": None}
        if not r.crossed:
            row["remedy"] = run(with_depth_max(tk, 6), r.course, 1).crossed
        out["generated"].append(row)
    lost, crossed_with, crossed_without, trials_with, trials_without, cuts = [], 0, 0, 0, 0, 0
    for tk, course, seed, r in plans:
        plain = run(without_bound(tk), course, seed)
        trials_with += r.trials
        trials_without += plain.trials
        cuts += r.bound_cuts
        crossed_with += r.crossed
        crossed_without += plain.crossed
        if plain.crossed and not r.crossed:
            lost.append((course, seed))
    out["branch_and_bound"] = [{
        "plans": len(plans),
        "crossed_with": crossed_with,
        "crossed_without": crossed_without,
        "lost": lost,
        "trials_with": trials_with,
        "trials_without": trials_without,
        "nodes_set_aside": cuts,
    }]
    return out


__all__ = ["COURSES", "FALLS", "measure_primitives", "primitive_phases", "run", "experiment", "without_bound",
           "with_depth_max", "generated_task", "CourseRun"]
