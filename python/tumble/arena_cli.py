"""`tumble arena`: every planner on every task over seeds and budgets of simulated steps."""

from __future__ import annotations

import argparse
import sys
import time


def _budgets(x: str) -> list[int]:
    out = []
    for part in x.split(","):
        part = part.strip().lower().replace("_", "")
        try:
            v = int(float(part)) if ("e" in part or "." in part) else int(part, 10)
        except ValueError:
            v = 0
        if not 1 <= v <= 10**12:
            raise argparse.ArgumentTypeError(f"--budgets: a budget is a whole number of steps from 1 to 1e12, got '{part}'")
        out.append(v)
    return out


def _loadable(tasks: list[str], engine: str | None) -> list[str]:
    """The built-in tasks this install can load: those on Gymnasium's models need
    `tumble[mujoco]`; each one left out is said on stderr."""
    from tumble.arena import _load
    from tumble.errors import TumbleError

    out = []
    for t in tasks:
        try:
            _load(t, engine)
            out.append(t)
        except TumbleError as e:
            print(f"tumble arena: leaving out {t}: {e}", file=sys.stderr)
    return out


def cmd_arena(a: argparse.Namespace) -> int:
    from tumble.arena import (ENTRIES, FULL_BUDGETS, FULL_SEEDS, QUICK_BUDGETS, QUICK_SEEDS, builtin_tasks,
                              run_arena, write_report)

    tasks = a.tasks or _loadable(builtin_tasks(), a.engine)
    planners = a.planners or list(ENTRIES)
    seeds = list(range(1, a.seeds + 1)) if a.seeds else (QUICK_SEEDS if a.quick else FULL_SEEDS)
    budgets = a.budgets or (QUICK_BUDGETS if a.quick else FULL_BUDGETS)
    command = "tumble arena" + (" --quick" if a.quick else "")
    if a.tasks:
        command += " --tasks " + " ".join(a.tasks)
    if a.planners:
        command += " --planners " + " ".join(a.planners)
    if a.seeds:
        command += f" --seeds {a.seeds}"
    if a.budgets:
        command += " --budgets " + ",".join(str(b) for b in a.budgets)
    command += f" -o {a.output}"
    t0 = time.perf_counter()
    last = [0.0]

    def progress(r: dict, done: int, total: int) -> None:
        now = time.perf_counter()
        if a.quiet or (now - last[0] < 1.0 and done < total):
            return
        last[0] = now
        print(f"[{done}/{total}] {r['task']} {r['planner']} seed {r['seed']} budget {r['budget_steps']:,}: "
              f"{r['status']}, {r['seconds']:.1f} s planned, {r['wall_seconds']:.1f} s", file=sys.stderr)

    runs = run_arena(tasks, planners, seeds=seeds, budgets=budgets, out=a.output, workers=a.workers,
                     engine=a.engine, ray=a.ray, progress=progress)
    paths = write_report(runs, a.output, command=command, strips=not a.no_films, workers=a.workers)
    complete = sum(r["status"] == "complete" for r in runs)
    print(f"{len(runs)} runs ({complete} complete) in {time.perf_counter() - t0:.0f} s; "
          f"wrote {paths['json']}, {paths['markdown']} and {paths['html']}")
    return 0


def register(sub) -> None:
    from tumble.cli import whole

    p = sub.add_parser("arena", help="every planner on every task over seeds and step budgets, with a report",
                       description="Run the paper's best-first search (with its input spaces and the paper's "
                                   "settings) and the baselines (predictive sampling, CEM, MPPI, SAMCON-style "
                                   "elites, SST, each with its source's defaults and tuned) on the tasks, each "
                                   "with budgets of simulated steps over seeds. Writes arena.json (every run), "
                                   "arena.md and arena.html (success against budget, steps to success, a film "
                                   "strip of each planner's best motion). A re-run skips runs already in arena.json.")
    p.add_argument("--tasks", nargs="+", metavar="TASK", default=None, help="tasks (default: every built-in task)")
    p.add_argument("--planners", nargs="+", metavar="PLANNER", default=None,
                   help="contestants (default: all; see docs/arena.md): best_first, best_first:paper, "
                        "best_first:local ..., predictive_sampling, cem, mppi, samcon, sst and their :tuned forms")
    p.add_argument("--seeds", type=whole(1, 10_000, "a number of seeds"), default=None,
                   help="seeds 1..N (default 10; 2 with --quick)")
    p.add_argument("--budgets", type=_budgets, default=None, metavar="STEPS,...",
                   help="budgets in simulated steps, e.g. 1e5,1e6,1e7 (default 1e5,1e6,1e7; 3e4,3e5 with --quick)")
    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None,
                   help="runs at once, each on its own thread (default: every core)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the plans as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto); the same files")
    p.add_argument("--engine", choices=["native", "mujoco"], default=None,
                   help="tasks on imported MuJoCo models plan on tumble's engine unless this says mujoco")
    p.add_argument("--quick", action="store_true", help="2 seeds and budgets 3e4 and 3e5: a first look in a few minutes, and CI's")
    p.add_argument("--no-films", action="store_true", help="no film strips in the report")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("-o", "--output", default="arena", help="folder to write into (default arena/)")
    p.set_defaults(func=cmd_arena)
