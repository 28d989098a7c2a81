"""Planning throughput for a task (default: flip): trials per second and the share of wall time
spent outside simulation (search overhead: heap, nodes, input draws; expression evaluation is
counted as simulation since it runs inside each stage).

    python benches/bench_plan.py [--task flip] [--seconds 30] [--seeds 5] [--json]

Reports medians over seeds. For flip, also times the same planning with the prune clauses and
score as Python callables, to show what the expression language saves. The code is
`tumble.bench.plan` (also `tumble bench --only plan`).
"""

from __future__ import annotations

import argparse
import json

from tumble import bench


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="flip")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    out = bench.plan(a.task, a.seconds, a.seeds)
    print(json.dumps(out, indent=2) if a.json else bench.plan_text(out))


if __name__ == "__main__":
    main()
