"""Planning throughput for a task (default: flip): trials per second and the share of wall time
spent outside simulation (search overhead: heap, nodes, input draws, expression evaluation is
counted as simulation since it runs inside each stage).

    python benches/bench_plan.py [--task flip] [--seconds 30] [--seeds 5] [--json]

Reports medians over seeds. Also times the same planning with the prune clauses and score as
Python callables, to show what the expression language saves.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import tumble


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="flip")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    task = tumble.load_task(a.task)
    rows = [one(task, a.seconds, seed) for seed in range(1, a.seeds + 1)]
    med = {k: statistics.median(r[k] for r in rows) for k in ("trials", "trials_per_s", "steps_per_s", "overhead", "plan_wall")}
    # Python callables for the same functions (flip only: its functions are known here)
    py = None
    if a.task == "flip":
        def score(v):
            return -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"]

        prune = [lambda v: v["joint.y"] < 0.2, lambda v: v["head.y"] < 0.4]
        secs = min(a.seconds, 2.0)
        e = one(task, secs, 1)
        c = one(task, secs, 1, score=score, prune=prune)
        py = {"seconds": secs, "expr_trials_per_s": e["trials_per_s"], "callable_trials_per_s": c["trials_per_s"],
              "slowdown": e["trials_per_s"] / c["trials_per_s"]}
    out = {"task": a.task, "seconds": a.seconds, "runs": rows, "median": med, "python_callables": py}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{a.task}, {a.seconds:g} s motions, {a.seeds} seeds (medians):")
    print(f"  trials per plan      {med['trials']:>12,.0f}")
    print(f"  trials per second    {med['trials_per_s']:>12,.0f}")
    print(f"  sim steps per second {med['steps_per_s']:>12,.0f}")
    print(f"  plan wall time       {med['plan_wall']:>12.3f} s")
    print(f"  search overhead      {100 * med['overhead']:>11.2f} %  (wall time outside stage simulation)")
    if py:
        print(f"  Python callables: {py['callable_trials_per_s']:,.0f} trials/s vs {py['expr_trials_per_s']:,.0f} "
              f"with expressions ({py['slowdown']:.0f}x slower), {py['seconds']:g} s motion")


if __name__ == "__main__":
    main()
