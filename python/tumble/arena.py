"""The planner arena: the paper's best-first search against the planners people would otherwise
use (predictive sampling, CEM, MPPI, SAMCON-style elites, SST), on the same problems, over seeds
and budgets of simulated steps.

Every planner runs behind the core's planner seam on the same problem: the same simulator, the
same prune clauses and the same score. The currency is simulated steps: a budget counts every
stage any planner simulates, however it spends them (rollouts, a beam, a tree). A run is
complete when its plan reaches the task's duration (or its goal); the arena records its status,
the planned duration reached, the score of its last stage, the steps and the wall time.

>>> from tumble.arena import run_arena
>>> runs = run_arena(["flip"], ["best_first", "cem"], seeds=[1], budgets=[100_000], out="arena")  # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from tumble import _core
from tumble.errors import InputError

#: The keys of a run in arena.json, in order (a run also has "purpose": what the task is for,
#: from the analysis, where :data:`PURPOSE` names it; else null).
RUN_KEYS = ("task", "planner", "seed", "budget_steps", "status", "seconds", "score", "steps", "wall_seconds")

#: Budgets of the full arena, simulated steps (10^8 and 10^9 are a command-line choice: hours
#: on two cores).
FULL_BUDGETS = [10**5, 10**6, 10**7]
#: Budgets and seeds of --quick.
QUICK_BUDGETS = [3 * 10**4, 3 * 10**5]
QUICK_SEEDS = [1, 2]
FULL_SEEDS = list(range(1, 11))


@dataclass(frozen=True)
class Entry:
    """A contestant: a planner by its registry name with settings, and for best-first search an
    input space."""

    name: str
    planner: str
    about: str
    settings: dict = field(default_factory=dict)
    #: the input space (best-first search's sampler), None: the task's own
    space: str | None = None
    #: only on tasks with a continuous control space (the input spaces are for servo targets)
    continuous_only: bool = False


#: Every contestant, in the order the report lists them. The baselines come with their sources'
#: defaults and with the settings tuned on one task (the flip; docs/arena.md says how).
ENTRIES: dict[str, Entry] = {e.name: e for e in [
    Entry("best_first", "best_first", "the paper's search with each task's own settings and input space"),
    Entry("best_first:paper", "best_first", "the paper's settings (v_retry -4, depth_max 20, Figure 5's commitment), uniform draw",
          {"v_retry": -4.0, "depth_max": 20, "commit": "first"}, "uniform", continuous_only=True),
    Entry("best_first:local", "best_first", "the task's settings, the local input space", space="local", continuous_only=True),
    Entry("best_first:poses", "best_first", "the task's settings, the poses input space", space="poses", continuous_only=True),
    Entry("best_first:adaptive", "best_first", "the task's settings, the adaptive input space", space="adaptive",
          continuous_only=True),
    Entry("predictive_sampling", "predictive_sampling", "MuJoCo MPC's defaults: 10 rollouts, noise 0.1, 5 stages ahead"),
    Entry("predictive_sampling:tuned", "predictive_sampling", "tuned on the flip: noise 1.0",
          {"samples": 10, "noise": 1.0, "horizon": 5}),
    Entry("cem", "cem", "MuJoCo MPC's defaults: 10 rollouts, elites max(N/10, 2), std 0.1, std_min 0.01"),
    Entry("cem:tuned", "cem", "tuned on the flip: std_min 0.1", {"samples": 10, "std_initial": 0.1, "std_min": 0.1,
                                                                "horizon": 5}),
    Entry("mppi", "mppi", "64 rollouts, lambda 0.1, noise 0.1"),
    Entry("mppi:tuned", "mppi", "tuned on the flip: 24 rollouts, lambda 1, noise 0.3",
          {"samples": 24, "lambda": 1.0, "noise": 0.3}),
    Entry("samcon", "samcon", "200 samples a stage, 20 kept, noise 0.1"),
    Entry("samcon:tuned", "samcon", "tuned on the flip: 100 samples, 10 kept, noise 1.0",
          {"samples": 100, "kept": 10, "noise": 1.0}),
    Entry("samcon:space", "samcon", "the tuned beam drawing from the task's input space", {"samples": 100, "kept": 10,
                                                                                         "draw": "space"}),
    Entry("sst", "sst", "OMPL's defaults: goal bias 0.05, selection radius 0.2, pruning radius 0.1"),
    Entry("sst:tuned", "sst", "tuned on the flip: selection radius 0.4, pruning radius 0.02",
          {"goal_bias": 0.05, "selection_radius": 0.4, "pruning_radius": 0.02}),
]}


def _judged(key: str) -> Callable[[dict], float]:
    return lambda a: float(bool(((a.get("gymnastics") or {}).get(key) or {}).get("success")))


#: What a task is for, read from the analysis of a run's motion (a run's "purpose"): a status
#: of complete says only that no prune clause held for the whole duration.
PURPOSE: dict[str, tuple[str, Callable[[dict], float]]] = {
    "flip": ("somersaults", lambda a: a["somersaults"]["count"]),
    "double-flip": ("double somersaults", lambda a: sum(abs(s["turns"]) >= 2 for s in a["somersaults"]["list"])),
    "triple-flip": ("triple somersaults", lambda a: sum(abs(s["turns"]) >= 3 for s in a["somersaults"]["list"])),
    "forward-flip": ("somersaults", lambda a: a["somersaults"]["count"]),
    "cartwheel": ("cartwheel turns", lambda a: abs(a["cartwheel"]["full_turns"]) if a["cartwheel"] else 0),
    "hop": ("hops", lambda a: a["hops"]["count"] if a["hops"] else 0),
    "gymnast-back-tuck": ("judged a back tuck", _judged("back_tuck")),
    "gymnast-back-handspring": ("judged a back handspring", _judged("back_handspring")),
    "gymnast-kip-up": ("judged a kip-up", _judged("kip_up")),
    "gymnast-flips": ("judged back tucks in a row", _judged("flips")),
}


def builtin_tasks() -> list[str]:
    """The built-in tasks, in the order `tumble tasks` lists them."""
    return [name for name, _ in _core.builtins("tasks")]


def _load(task: str, engine: str | None):
    """The task as the arena plans it: a task on an imported MuJoCo model on tumble's engine
    unless `engine` says mujoco (the planners are compared, not the engines)."""
    from tumble.task import load_task

    return load_task(task, engine=None if engine == "mujoco" else "native")


def _key(task: str, planner: str, seed: int, budget: int) -> tuple:
    return (task, planner, int(seed), int(budget))


def _run_key(r: dict) -> tuple:
    return _key(r["task"], r["planner"], r["seed"], r["budget_steps"])


def applies(entry: Entry, task) -> bool:
    """Whether a contestant can run a task: the input spaces need servo targets, poses need
    named poses."""
    if entry.continuous_only and "continuous" not in json.loads(task.control_space):
        return False
    if entry.space == "poses" and not getattr(task, "poses", None):
        return False
    return True


def run_one(task: str, entry: Entry, seed: int, budget: int, *, engine: str | None = None,
            inputs_dir: Path | None = None) -> dict:
    """One run: `entry` on `task` with `seed` and a budget of `budget` simulated steps; its
    plan's inputs go to `inputs_dir/<task>/<planner>-seed<N>-<budget>.json` when given (the
    report's film strips are drawn from them)."""
    out, inputs = _run(task, entry, seed, budget, engine)
    if inputs_dir is not None:
        _save_inputs(inputs_dir, out, inputs)
    return out


def _save_inputs(inputs_dir: Path, run: dict, inputs: list) -> None:
    path = inputs_dir / run["task"] / f"{_slug(run['planner'])}-seed{run['seed']}-{run['budget_steps']}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(inputs))
    os.replace(tmp, path)


def _job(job: tuple) -> tuple[dict, list]:
    t, e, s, b, engine = job
    return _run(t, e, s, b, engine)


def _run(task: str, entry: Entry, seed: int, budget: int, engine: str | None) -> tuple[dict, list]:
    from tumble.engines import engine_for
    from tumble.planning import MAX_NODES

    tk = _load(task, engine)
    t0 = time.perf_counter()
    r = _core.plan(tk, tk.duration, seed, max_nodes=MAX_NODES, planner=entry.planner,
                   planner_settings=json.dumps(entry.settings) if entry.settings else None, space=entry.space,
                   engine=engine_for(tk), max_steps=budget)
    wall = time.perf_counter() - t0
    inputs = r["inputs"]
    rep = _core.replay(tk, json.dumps(inputs), engine=engine_for(tk))
    scores = list(rep["stage_scores"])
    purpose = None
    if task in PURPOSE and len(rep["t"]) > 1:
        from tumble.analysis import analyze_samples

        a = analyze_samples(tk, rep["t"], rep["q"], rep["qd"], rep["contact"], rep["targets"])
        purpose = float(PURPOSE[task][1](a))
    out = {
        "task": task,
        "planner": entry.name,
        "seed": int(seed),
        "budget_steps": int(budget),
        "status": r["status"],
        "seconds": float(rep["t"][-1]),
        "score": float(scores[-1]) if scores and math.isfinite(scores[-1]) else None,
        "steps": int(r["stats"]["steps"]),
        "wall_seconds": wall,
        "purpose": purpose,
    }
    return out, inputs


def _slug(name: str) -> str:
    return name.replace(":", "-")


def _write_json(path: Path, obj) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    os.replace(tmp, path)


def load_runs(out: Path) -> list[dict]:
    """The runs an earlier arena wrote to `out/arena.json`; none when there is no file."""
    path = Path(out) / "arena.json"
    if not path.exists():
        return []
    try:
        data = json.loads(path.read_text())
        runs = data["runs"]
        if not isinstance(runs, list) or not all(isinstance(r, dict) and set(RUN_KEYS) <= set(r) for r in runs):
            raise ValueError("runs must be a list of runs")
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f"{path}: not an arena's results ({e}); move it away to start afresh") from None
    return runs


def run_arena(tasks: Iterable[str], planners: Iterable[str], *, seeds: Iterable[int], budgets: Iterable[int],
              out: os.PathLike | str, workers: int | None = None, engine: str | None = None,
              ray: str | None = None, progress: Callable[[dict, int, int], None] | None = None) -> list[dict]:
    """Every planner on every task with every seed and budget; the runs already in
    `out/arena.json` are kept and not run again. Writes arena.json after every run. The runs go
    on `workers` threads (default: every core), or with `ray` as Ray tasks on that cluster
    (:mod:`tumble.sweep`). Returns every run, the old ones included, in the arena's order."""
    from tumble.sweep import completed

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks, planners = list(tasks), list(planners)
    for p in planners:
        if p not in ENTRIES:
            import difflib

            close = difflib.get_close_matches(p, list(ENTRIES), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise InputError(f"no planner named '{p}' in the arena (known: {', '.join(ENTRIES)}){hint}")
    known = set(builtin_tasks())
    for t in tasks:
        if t not in known and not Path(t).is_file():
            raise InputError(f"no built-in task or file named '{t}' (built-ins: {', '.join(sorted(known))})")
    seeds, budgets = [int(s) for s in seeds], sorted({int(b) for b in budgets})
    runs = load_runs(out)
    done = {_run_key(r) for r in runs}
    loaded = {t: _load(t, engine) for t in tasks}
    order = [(t, ENTRIES[p], s, b) for t in tasks for p in planners for b in budgets for s in seeds
             if applies(ENTRIES[p], loaded[t])]
    todo = [job for job in order if _key(job[0], job[1].name, job[2], job[3]) not in done]
    inputs_dir = out / "inputs"
    jobs = [(t, e, s, b, engine) for t, e, s, b in todo]
    for finished, (_, (r, inputs)) in enumerate(completed(_job, jobs, workers=workers, ray=ray), start=1):
        _save_inputs(inputs_dir, r, inputs)
        runs.append(r)
        _write_json(out / "arena.json", {"runs": _ordered(runs, order)})
        if progress is not None:
            progress(r, finished, len(todo))
    runs = _ordered(runs, order)
    _write_json(out / "arena.json", {"runs": runs})
    return runs


def _ordered(runs: list[dict], order: list) -> list[dict]:
    """Runs in the arena's order (task, planner, budget, seed); runs of an earlier arena that
    this one does not name come last, as they were."""
    rank = {_key(t, e.name, s, b): k for k, (t, e, s, b) in enumerate(order)}
    return sorted(runs, key=lambda r: rank.get(_run_key(r), len(rank)))


# -- the report ----------------------------------------------------------------------------------

def _success(r: dict) -> bool:
    return r["status"] == "complete"


def summarise(runs: list[dict]) -> dict:
    """Per task and planner: success counts per budget, and the steps of the successes. Tasks
    in the order `tumble tasks` lists them, planners in the arena's."""
    tasks = {t: k for k, t in enumerate(builtin_tasks())}
    planners = {p: k for k, p in enumerate(ENTRIES)}
    runs = sorted(runs, key=lambda r: (tasks.get(r["task"], len(tasks)), r["task"],
                                       planners.get(r["planner"], len(planners)), r["planner"], r["budget_steps"]))
    table: dict = {}
    for r in runs:
        cell = table.setdefault(r["task"], {}).setdefault(r["planner"], {})
        b = cell.setdefault(r["budget_steps"], {"runs": 0, "complete": 0, "steps": [], "seconds": [], "wall": [],
                                                "purpose": []})
        b["runs"] += 1
        b["seconds"].append(r["seconds"])
        b["wall"].append(r["wall_seconds"])
        if _success(r):
            b["complete"] += 1
            b["steps"].append(r["steps"])
            if r.get("purpose") is not None:
                b["purpose"].append(r["purpose"])
    return table


def _median(xs: list[float]) -> float:
    s = sorted(xs)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def _fmt_steps(x: float) -> str:
    if x >= 1e6:
        return f"{x / 1e6:.3g} M"
    if x >= 1e3:
        return f"{x / 1e3:.3g} k"
    return f"{x:.0f}"


def best_runs(runs: list[dict]) -> dict:
    """Per task and planner, its best run: complete before not, then the longer planned
    duration, then fewer steps, then the higher score."""
    best: dict = {}
    for r in runs:
        k = (r["task"], r["planner"])
        rank = (_success(r), r["seconds"], -r["steps"], r["score"] if r["score"] is not None else -math.inf)
        if k not in best or rank > best[k][0]:
            best[k] = (rank, r)
    return {k: v[1] for k, v in best.items()}


def write_report(runs: list[dict], out: os.PathLike | str, *, command: str = "", strips: bool = True,
                 workers: int | None = None) -> dict:
    """arena.md and arena.html beside arena.json: success against budget per task (a curve and
    a table), steps to success (median and range), and a film strip of each planner's best
    motion. Returns the paths written."""
    out = Path(out)
    table = summarise(runs)
    curves = _curves(table, out)
    from tumble.planning import default_workers

    films = _films(runs, out, workers or default_workers()) if strips else {}
    md = _markdown(table, runs, curves, films, command)
    (out / "arena.md").write_text(md)
    (out / "arena.html").write_text(_html(md))
    return {"markdown": out / "arena.md", "html": out / "arena.html", "json": out / "arena.json"}


def _curves(table: dict, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = {}
    for task, planners in table.items():
        fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=110)
        for k, (name, cells) in enumerate(planners.items()):
            bs = sorted(cells)
            ys = [cells[b]["complete"] / cells[b]["runs"] for b in bs]
            style = "-" if name.startswith("best_first") else "--"
            ax.plot(bs, ys, style, marker="o", ms=3.5, lw=1.4, label=name, color=plt.cm.tab20(k % 20))
        ax.set_xscale("log")
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("budget, simulated steps")
        ax.set_ylabel("share of seeds complete")
        ax.set_title(f"{task}: success against budget")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6.5, ncol=2, loc="center left", bbox_to_anchor=(1.01, 0.5))
        fig.tight_layout()
        path = out / f"curve-{task}.png"
        fig.savefig(path)
        plt.close(fig)
        paths[task] = path.name
    return paths


def _film(out: Path, task: str, planner: str, r: dict) -> str | None:
    """The film strip of one run, rebuilt from its inputs: six panels over its planned motion.
    Returns its path relative to `out`, or None when it cannot be drawn."""
    from tumble.motion import build_motion, motion_header
    from tumble.render import film_strip

    src = out / "inputs" / task / f"{_slug(planner)}-seed{r['seed']}-{r['budget_steps']}.json"
    if not src.exists() or r["seconds"] <= 0:
        return None
    tk = _load(task, None)
    inputs = src.read_text()
    meta = {**motion_header(tk), "plan": {"planner": planner, "seed": r["seed"], "status": r["status"]},
            "inputs": json.loads(inputs)}
    try:
        motion = build_motion(tk, inputs, meta)
    except Exception as e:  # a film is a picture: the table stands without it
        print(f"tumble arena: no film strip of {planner} on {task}: {e}")
        return None
    path = out / "films" / f"{task}-{_slug(planner)}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    group = 5
    every = max(0.02, r["seconds"] / (6 * group - 1))  # 6 panels of `group` poses, the last at the end
    film_strip(motion, path, every=every, group=group, columns=3 if r["seconds"] > 6 else 6,
               title=f"{task}, {planner} (seed {r['seed']}, {_fmt_steps(r['budget_steps'])} steps): {r['status']}, "
                     f"{r['seconds']:.1f} s")
    return f"films/{path.name}"


def _film_job(args: tuple) -> tuple:
    out, task, planner, r = args
    return (task, planner), _film(out, task, planner, r)


def _films(runs: list[dict], out: Path, workers: int = 1) -> dict:
    """A film strip of each planner's best motion on each task, drawn on `workers` processes."""
    jobs = [(out, task, planner, r) for (task, planner), r in best_runs(runs).items()]
    if workers > 1 and len(jobs) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            done = list(pool.map(_film_job, jobs, chunksize=4))
    else:
        done = [_film_job(j) for j in jobs]
    return {k: v for k, v in done if v is not None}


def _markdown(table: dict, runs: list[dict], curves: dict, films: dict, command: str) -> str:
    lines = ["# Planner arena", ""]
    if command:
        lines += [f"Made with `{command}`.", ""]
    n_seeds = len({r["seed"] for r in runs})
    lines += [f"{len(runs)} runs on {len(table)} tasks, {n_seeds} seeds. A run is complete when its plan reaches the "
              "task's duration (or its goal); the budget is simulated steps, every stage any planner simulates "
              "counted. Planners: " + ", ".join(f"`{e.name}` ({e.about})" for e in ENTRIES.values()
                                                 if any(r["planner"] == e.name for r in runs)) + ".", ""]
    lines += ["## Summary", "", "Each family's best variant at the largest budget: seeds complete, and the median "
              "steps to success over every budget (the variant in brackets; none: the source's defaults).", ""]
    lines += summary_lines(table) + [""]
    verdicts = _verdicts(table)
    if verdicts:
        lines += ["## Where a baseline beats the paper's planner", ""] + [f"- {v}" for v in verdicts] + [""]
    else:
        lines += ["No baseline beats the paper's planner (`best_first`) on any task here: at no budget does one "
                  "complete more seeds.", ""]
    for task, planners in table.items():
        budgets = sorted({b for cells in planners.values() for b in cells})
        lines += [f"## {task}", ""]
        if task in curves:
            lines += [f"![{task}: success against budget]({curves[task]})", ""]
        purpose = PURPOSE.get(task, (None,))[0]
        extra = f" {purpose}: median of complete runs at {_fmt_steps(budgets[-1])} |" if purpose else ""
        lines += ["| planner | " + " | ".join(_fmt_steps(b) for b in budgets) + " | steps to success: median (range) |"
                  + extra, "|---|" + "---|" * len(budgets) + "---|" + ("---|" if purpose else "")]
        for name, cells in planners.items():
            row = []
            for b in budgets:
                c = cells.get(b)
                row.append(f"{c['complete']}/{c['runs']}" if c else "")
            steps = [s for c in cells.values() for s in c["steps"]]
            to_success = (f"{_fmt_steps(_median(steps))} ({_fmt_steps(min(steps))} to {_fmt_steps(max(steps))})"
                          if steps else "none")
            line = f"| `{name}` | " + " | ".join(row) + f" | {to_success} |"
            if purpose:
                got = (cells.get(budgets[-1]) or {}).get("purpose") or []
                line += f" {_median(got):.3g} |" if got else " |"
            lines.append(line)
        lines += [""]
        strips = [(name, films[(task, name)]) for name in planners if (task, name) in films]
        for name, path in strips:
            lines += [f"![{task}, {name}]({path})", ""]
    return "\n".join(lines) + "\n"


#: The families of the summary table: the paper's search, and each baseline with its variants.
FAMILIES = ["best_first", "predictive_sampling", "cem", "mppi", "samcon", "sst"]


def summary_lines(table: dict) -> list[str]:
    """One row per task: for each family (a planner with its variants), its best variant at the
    largest budget: seeds complete, the median steps to success, and which variant."""
    lines = ["| task | budget | " + " | ".join(f"`{f}`" for f in FAMILIES) + " |",
             "|---|---|" + "---|" * len(FAMILIES)]
    for task, planners in table.items():
        budget = max(b for cells in planners.values() for b in cells)
        row = []
        for fam in FAMILIES:
            best = None
            for name, cells in planners.items():
                if name.split(":")[0] != fam or budget not in cells:
                    continue
                c = cells[budget]
                steps = [s for cc in cells.values() for s in cc["steps"]]
                rank = (c["complete"], -_median(steps) if steps else -math.inf)
                if best is None or rank > best[0]:
                    best = (rank, name, c, steps)
            if best is None:
                row.append("")
                continue
            _, name, c, steps = best
            variant = name.partition(":")[2]
            cell = f"{c['complete']}/{c['runs']}"
            if c["complete"]:
                cell += f", {_fmt_steps(_median(steps))}"
            if variant and c["complete"]:
                cell += f" ({variant})"
            row.append(cell)
        lines.append(f"| {task} | {_fmt_steps(budget)} | " + " | ".join(row) + " |")
    return lines


def _verdicts(table: dict) -> list[str]:
    """Plain sentences, one per baseline: the tasks and budgets at which it completes more seeds
    than every best-first variant."""
    wins: dict[str, list[str]] = {}
    for task, planners in table.items():
        bf = {n: c for n, c in planners.items() if n.startswith("best_first")}
        for name, cells in planners.items():
            if name.startswith("best_first"):
                continue
            at = []
            for b, c in sorted(cells.items()):
                best_bf = max((bc[b]["complete"] for bc in bf.values() if b in bc), default=None)
                if best_bf is not None and c["complete"] > best_bf:
                    at.append(f"{_fmt_steps(b)} ({c['complete']}/{c['runs']} against {best_bf})")
            if at:
                wins.setdefault(name, []).append(f"{task} at " + ", ".join(at))
    return [f"`{name}` completes more seeds than every best-first variant on " + "; ".join(where) + "."
            for name, where in wins.items()]


def _html(md: str) -> str:
    import html

    body = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            tag = "th" if not in_table else "td"
            if not in_table:
                body.append("<table>")
                in_table = True
            body.append("<tr>" + "".join(f"<{tag}>{_inline(c)}</{tag}>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.startswith("!["):
            alt, _, rest = line[2:].partition("](")
            body.append(f'<p><img src="{html.escape(rest.rstrip(")"))}" alt="{html.escape(alt)}"></p>')
        elif line.startswith("- "):
            body.append(f"<p>&bull; {_inline(line[2:])}</p>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    style = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
             "font-size:13px;text-align:right}td:first-child,th:first-child{text-align:left}"
             "img{max-width:100%}code{background:#f3f3f3;padding:0 3px}")
    return ("<!doctype html><html><head><meta charset='utf-8'><title>tumble: planner arena</title>"
            f"<style>{style}</style></head><body>" + "\n".join(body) + "</body></html>\n")


def _inline(text: str) -> str:
    import html
    import re

    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(text))
