"""`tumble reproduce`: run the paper's experiments over the seeds and write the report."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: Seeds of the report, and of --quick.
FULL_SEEDS = list(range(1, 11))
QUICK_SEEDS = [1, 2, 3]


def cmd_reproduce(a: argparse.Namespace) -> int:
    from tumble.experiments import Context, run_all
    from tumble.experiments.report import VERDICT, claims_of, write

    seeds = list(range(1, a.seeds + 1)) if a.seeds else (QUICK_SEEDS if a.quick else FULL_SEEDS)
    from tumble.planning import default_workers

    ctx = Context(seeds=seeds, quick=a.quick, out=Path(a.output), workers=a.workers or default_workers(), ray=a.ray)
    command = "tumble reproduce" + (" --quick" if a.quick else "") + f" -o {a.output}" + (f" --seeds {a.seeds}" if a.seeds else "")
    command += "".join(f" --only {n}" for n in a.only or [])
    t0 = time.perf_counter()
    done = run_all(ctx, a.only)
    paths = write(ctx, done, command, time.perf_counter() - t0)
    claims = claims_of(done)
    for c in claims:
        print(f"[{VERDICT[c.holds]:>3}] {c.claim}\n       {c.measured}")
    held = sum(c.holds is True for c in claims)
    print(f"{held} of {len(claims)} claims hold; wrote {paths['markdown']} and {paths['html']}")
    return 0 if held == len(claims) else 1


def register(sub) -> None:
    from tumble.cli import whole

    p = sub.add_parser("reproduce", help="run the paper's experiments over 10 seeds and write a report",
                       description="Plan every experiment of the paper's Section 4 on 10 seeds, analyse the motions and "
                                   "write report.md and report.html (one row per claim, Figures 9 and 11, the "
                                   "difficulty table) with the pictures beside them. Exit status 1 when a claim "
                                   "does not hold.")
    p.add_argument("--quick", action="store_true", help="3 seeds and shorter motions (about a minute); for tests")
    p.add_argument("-o", "--output", default="reproduction", help="folder to write into (default reproduction/)")
    p.add_argument("--seeds", type=whole(1, 10_000, "a number of seeds"), default=None, help="use seeds 1..N instead")
    p.add_argument("--only", action="append", metavar="EXPERIMENT", help="run only this experiment (repeatable)")
    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None,
                   help="plans at once, each on its own thread (default: every core); the report is the same")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the plans as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto); the same report")
    p.set_defaults(func=cmd_reproduce)
