"""Acrobot simulation speed: steps per second through `tumble.Simulator.rollout`, and the same
model in MuJoCo through its native batched loop `mujoco.rollout.rollout`, in one run.

    python benches/bench_rollout.py [--steps N] [--mujoco-steps M] [--repeat K] [--json]

The scenario and the MuJoCo model are in `tumble.bench` (also `tumble bench --only rollout`).
Prints the median steps per second over the repeats for each, by the wall clock and per second
of the calling thread's CPU time, and the ratios tumble / MuJoCo. MuJoCo is optional (`pip
install 'tumble[bench]'`, or `pip install mujoco`); without it the script says so and prints
tumble's numbers alone. Single-threaded by construction: numpy's BLAS threads are pinned to one
before numpy loads so that they do not compete for cores.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

from tumble import bench  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2_000_000, help="steps per tumble rollout (default 2e6)")
    ap.add_argument(
        "--mujoco-steps", type=int, default=None, help="steps per MuJoCo rollout (default: --steps, at most 200000)"
    )
    ap.add_argument("--repeat", type=int, default=5, help="rollouts timed per simulator; medians are reported")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    a = ap.parse_args()
    if a.steps < 1 or a.repeat < 1 or (a.mujoco_steps is not None and a.mujoco_steps < 1):
        print("bench_rollout: --steps, --mujoco-steps and --repeat must be positive", file=sys.stderr)
        raise SystemExit(2)
    out = bench.rollout(a.steps, a.mujoco_steps, a.repeat)
    print(json.dumps(out, indent=2) if a.json else bench.rollout_text(out))


if __name__ == "__main__":
    main()
