"""Many servos (issue 13): the input spaces side by side, on the planar gymnast and on the
acrobot.

Every gymnast task is planned with every input space (``uniform``, the paper's draw, ``local``,
``poses`` and ``adaptive``) on every seed, within a fixed trial budget (deterministic: a
wall-clock budget would depend on the machine), and judged by the motion analysis
(docs/analysis.md, "Gymnastics"). The acrobot tasks are planned the same way, so that the new
spaces can be compared with the paper's on the tasks the paper solved. docs/gymnast.md says what
each column means and why.

Smoothness is the mean absolute change of the servo targets from one stage to the next (rad per
stage, over every joint and stage): the paper's uniform draw re-deals every target at every
stage, so it is the most restless.
"""

from __future__ import annotations

import numpy as np

from tumble.task import load_task
from tumble.experiments.registry import Claim, Context, Outcome, Run, Table, experiment

#: The input spaces compared, the paper's first.
SPACES = ("uniform", "local", "poses", "adaptive")

#: gymnast task -> the analysis judgment that decides success (each planned for its duration)
GYMNAST_TASKS = {
    "gymnast-back-tuck": "back_tuck",
    "gymnast-back-handspring": "back_handspring",
    "gymnast-kip-up": "kip_up",
    "gymnast-flips": "flips",
}

#: acrobot task -> (full length s, quick length s, what the task is for, read from the analysis)
ACROBOT_TASKS = {
    "flip": (20.0, 10.0, "somersaults", lambda a: a["somersaults"]["count"]),
    "double-flip": (20.0, 10.0, "double somersaults",
                    lambda a: sum(abs(s["turns"]) >= 2 for s in a["somersaults"]["list"])),
    "cartwheel": (20.0, 10.0, "cartwheel turns", lambda a: abs(a["cartwheel"]["full_turns"]) if a["cartwheel"] else 0),
    "hop": (20.0, 10.0, "hops", lambda a: a["hops"]["count"] if a["hops"] else 0),
}

#: Trials per gymnast plan: (full, quick). A task that names a larger budget of its own
#: (`[search] trials`) is planned with that one, by every space alike.
GYMNAST_TRIALS = (300_000, 15_000)


def gymnast_trials(task: str, quick: bool) -> int:
    """The trial budget each space gets on a gymnast task."""
    if quick:
        return GYMNAST_TRIALS[1]
    return max(GYMNAST_TRIALS[0], int(load_task(task).trials or 0))


def success_floor(task: str) -> int:
    """Issue 13's floor, of 10 seeds: the back tuck in 10, every other gymnast task in 8."""
    return 10 if task == "gymnast-back-tuck" else 8


def smoothness(run: Run) -> float:
    """Mean absolute change of the targets from one stage to the next, rad."""
    x = np.asarray(run.motion.input_array, dtype=float)
    if x.ndim != 2 or len(x) < 2:
        return float("nan")
    return float(np.mean(np.abs(np.diff(x, axis=0))))


def judged(run: Run, key: str) -> bool:
    g = run.analysis.get("gymnastics") or {}
    return bool((g.get(key) or {}).get("success"))


def worst_limits(runs: list[Run]) -> tuple[float, float, int]:
    """The largest joint-limit excess (rad), the largest servo torque over its limit (N m) in
    any of the runs' motions, and how many motions break the floor (0.05 rad, no torque over)."""
    excess, over, bad = 0.0, 0.0, 0
    for r in runs:
        lim = r.analysis.get("limits") or {}
        e = max([float(a.get("max_excess") or 0.0) for a in lim.get("angles") or []], default=0.0)
        o = max([float(t.get("max_torque") or 0.0) - float(t["limit"]) for t in lim.get("torques") or []], default=0.0)
        excess, over, bad = max(excess, e), max(over, o), bad + (e > 0.05 or o > 1e-9)
    return excess, over, bad


def _median(values) -> float:
    v = [x for x in values if np.isfinite(x)]
    return float(np.median(v)) if v else float("nan")


def _fmt(x: float, f: str = "{:.2f}") -> str:
    return "-" if not np.isfinite(x) else f.format(x)


@experiment("gymnast", "Many servos: the input spaces side by side on the planar gymnast and the acrobot")
def gymnast(ctx: Context) -> Outcome:
    out = Outcome()
    n = len(ctx.seeds)
    rows = []
    best: dict[str, tuple[int, str, float, float]] = {}
    smooth: dict[tuple[str, str], float] = {}
    succeeded: dict[tuple[str, str], int] = {}
    every: list[Run] = []
    for task, key in GYMNAST_TASKS.items():
        seconds = load_task(task).duration
        trials = gymnast_trials(task, ctx.quick)
        for space in SPACES:
            runs = ctx.runs(task, seconds, space, trials)
            every += runs
            ok = [judged(r, key) for r in runs]
            wall = _median(r.stats["wall_seconds"] for r in runs)
            sm = _median(smoothness(r) for r in runs)
            smooth[(task, space)] = sm
            succeeded[(task, space)] = sum(ok)
            rows.append([task, space, f"{trials:,}", f"{sum(ok)}/{n}", f"{sum(r.complete for r in runs)}/{n}",
                         f"{_median(r.stats['trials'] for r in runs):,.0f}", _fmt(wall), _fmt(sm, "{:.3f}")])
            if task not in best or (sum(ok), -wall) > (best[task][0], -best[task][2]):
                best[task] = (sum(ok), space, wall, sm)
    out.tables.append(Table(
        "The gymnast: every input space on every seed",
        ["task", "space", "trials per plan", "judged success", "plan complete", "median trials", "median planning s",
         "smoothness rad/stage"],
        rows,
        "Every space gets the same budget on a task (the report's, or the task's own when larger); success is the "
        "analysis's judgment of the task (docs/analysis.md); complete means the search reached the planned length."))

    for task in GYMNAST_TASKS:
        ok, space, wall, sm = best[task]
        floor = success_floor(task)
        need = int(np.ceil(floor * n / 10 - 1e-9))
        out.claims.append(Claim(
            "13", f"{task} is judged successful in at least {floor} of 10 seeds with the best input space",
            f"{ok}/{n} with {space}, median planning {_fmt(wall)} s",
            ok >= need, f">= {floor} of 10 seeds"))
        # the space chosen for smoothness: the smoothest of those that meet the success floor (a
        # space that fails the task is no choice), else the most successful
        able = [sp for sp in SPACES if succeeded[(task, sp)] >= need and np.isfinite(smooth[(task, sp)])]
        chosen = min(able, key=lambda sp: smooth[(task, sp)]) if able else space
        sm = smooth[(task, chosen)]
        uni = smooth.get((task, "uniform"), float("nan"))
        out.claims.append(Claim(
            "13", f"{task}: the chosen space's smoothness is at most half of uniform's",
            f"{chosen} {_fmt(sm, '{:.3f}')} rad/stage ({succeeded[(task, chosen)]}/{n} judged successful), "
            f"uniform {_fmt(uni, '{:.3f}')}",
            bool(np.isfinite(sm) and np.isfinite(uni) and sm <= 0.5 * uni),
            "<= 0.5 x uniform, by a space that meets the success floor"))
    excess, over, bad = worst_limits(every)
    out.claims.append(Claim(
        "13", "No joint limit is exceeded by more than 0.05 rad and no servo torque exceeds its limit, in any "
              "planned gymnast motion",
        f"{bad}/{len(every)} motions past the floor; largest excess {excess:.3f} rad, largest torque over its "
        f"limit {max(over, 0.0):.3g} N m",
        excess <= 0.05 and over <= 1e-9, "<= 0.05 rad, no torque over its limit"))

    arows = []
    worse = []
    for task, (full, quick, what, measure) in ACROBOT_TASKS.items():
        done, got = {}, {}
        for space in SPACES:
            runs = ctx.runs(task, ctx.length(full, quick), space)
            done[space] = sum(r.complete for r in runs)
            got[space] = _median(measure(r.analysis) for r in runs)
            arows.append([task, space, f"{done[space]}/{n}", f"{_fmt(got[space], '{:.1f}')} {what}",
                          f"{_median(r.stats['trials'] for r in runs):,.0f}",
                          _fmt(_median(r.stats["wall_seconds"] for r in runs)),
                          _fmt(_median(smoothness(r) for r in runs), "{:.3f}")])
        worse += [f"{task} {s}: {done[s]}/{n} complete, median {got[s]:.1f} {what} against uniform's "
                  f"{done['uniform']}/{n}, {got['uniform']:.1f}"
                  for s in SPACES[1:] if done[s] < done["uniform"] or got[s] < got["uniform"]]
    out.tables.append(Table(
        "The acrobot: every input space on the paper's tasks",
        ["task", "space", "plan complete", "median of what the task is for", "median trials", "median planning s",
         "smoothness rad/stage"],
        arows, "The acrobot's poses are the figure's fold, straight and arch (figures/acrobot.toml)."))
    out.claims.append(Claim(
        "13", "On the acrobot's tasks the new spaces are no worse than uniform (as many seeds complete, and as "
              "many somersaults, cartwheel turns or hops)",
        "; ".join(worse) if worse else f"every space completes as many seeds as uniform on {', '.join(ACROBOT_TASKS)}",
        not worse, "complete seeds and median measure >= uniform's"))
    return out
