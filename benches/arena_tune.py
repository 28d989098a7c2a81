"""The tuning behind the arena's ``:tuned`` baselines (docs/arena.md): each baseline over a small
grid of its own settings on one task (the flip), on seeds the arena does not use, at one budget;
configurations ranked by complete plans, then by what the task is for (somersaults), then by
steps to success.

    python benches/arena_tune.py [--task flip] [--seeds 101-105] [--budget 1000000] [--planners cem mppi ...]

Every planner gets a grid of about the same size, built around its source's defaults.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
from concurrent.futures import ThreadPoolExecutor

from tumble.arena import Entry, run_one

GRIDS = {
    "predictive_sampling": {"samples": [10, 30], "noise": [0.1, 0.3, 0.6, 1.0], "horizon": [5, 10]},
    "cem": {"samples": [10, 30], "std_initial": [0.1, 0.3, 0.6, 1.0], "std_min": [0.01, 0.1], "horizon": [5]},
    "mppi": {"samples": [24, 64, 256], "noise": [0.1, 0.3, 0.6, 1.0], "lambda": [0.1, 1.0]},
    "samcon": {"samples": [100, 200, 400], "noise": [0.1, 0.3, 0.6, 1.0]},
    "sst": {"selection_radius": [0.05, 0.1, 0.2, 0.4], "pruning_radius": [0.02, 0.05, 0.1]},
}


def seeds(x: str) -> list[int]:
    lo, _, hi = x.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="flip")
    ap.add_argument("--seeds", type=seeds, default=seeds("101-105"))
    ap.add_argument("--budget", type=int, default=1_000_000)
    ap.add_argument("--planners", nargs="+", default=list(GRIDS))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    for planner in a.planners:
        grid = GRIDS[planner]
        rows = []
        for values in itertools.product(*grid.values()):
            settings = dict(zip(grid, values))
            if planner == "samcon":
                settings["kept"] = max(1, settings["samples"] // 10)
            e = Entry(f"{planner}:try", planner, "tuning", settings)
            with ThreadPoolExecutor(a.workers) as pool:
                runs = list(pool.map(lambda s: run_one(a.task, e, s, a.budget), a.seeds))
            complete = [r for r in runs if r["status"] == "complete"]
            purpose = statistics.median([r["purpose"] or 0 for r in complete]) if complete else 0
            steps = statistics.median([r["steps"] for r in complete]) if complete else float("inf")
            seconds = statistics.median([r["seconds"] for r in runs])
            rows.append((len(complete), purpose, -steps, seconds, settings))
        rows.sort(key=lambda r: r[:3], reverse=True)
        print(f"\n{planner} on {a.task}, seeds {a.seeds[0]}-{a.seeds[-1]}, {a.budget:,} steps")
        print("complete | purpose (median of complete) | median steps to success | median planned s | settings")
        for c, p, s, sec, settings in rows:
            print(f"{c}/{len(a.seeds)} | {p:g} | {-s:,.0f} | {sec:.1f} | {settings}")


if __name__ == "__main__":
    main()
