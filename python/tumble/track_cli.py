"""The ``tumble track`` and ``tumble learn`` commands (closed loop; docs/closed-loop.md)."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub) -> None:
    from tumble.cli import positive, seed, whole

    def nonneg(x: str) -> float:
        import math

        try:
            v = float(x)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v >= 0):
            raise argparse.ArgumentTypeError(f"must be a finite number at least 0, got '{x}'")
        return v

    p = sub.add_parser("track", help="closed loop: replan every stage in a disturbed world, against open-loop replay",
                       description="Run a task in a world the planner does not know (pushes, mass error, terrain noise, "
                                   "servo delay), replanning every stage from the world's state (closed loop), and replay "
                                   "the nominal plan in the same world (open loop).")
    p.add_argument("task", help="a built-in task name or a task .toml file")
    p.add_argument("--seconds", type=positive, default=None, help="how long the world runs, s (default: the task's duration)")
    p.add_argument("--seed", type=seed, default=0, help="draws the world and the replans (default 0)")
    p.add_argument("--push", type=nonneg, default=0.0, metavar="IMPULSE",
                   help="each push's impulse, N s, horizontal at the centre of mass, random sign, over 0.05 s (default 0: none)")
    p.add_argument("--every", type=positive, default=2.0, metavar="SECONDS", help="mean interval between pushes, s (exponential; default 2)")
    p.add_argument("--mass-error", type=nonneg, default=0.0, metavar="FRACTION",
                   help="every link's mass scaled by a factor drawn in 1 +- FRACTION, unknown to the planner")
    p.add_argument("--terrain-noise", type=nonneg, default=0.0, metavar="METRES", help="the world's ground perturbed smoothly by up to METRES")
    p.add_argument("--delay", type=nonneg, default=0.0, metavar="SECONDS", help="the servo targets arrive SECONDS late")
    p.add_argument("--horizon", type=positive, default=None, metavar="SECONDS",
                   help="each replan's look-ahead, s (default: the task's window, depth_max + 1 stages)")
    p.add_argument("--replan-trials", type=whole(1, 2**64 - 1, "a trial budget"), default=None,
                   help="each replan's trial budget (default 2000)")
    p.add_argument("--replan-ms", type=positive, default=None, help="each replan's wall-clock budget, ms (not deterministic)")
    p.add_argument("--nominal-trials", type=whole(1, 2**64 - 1, "a trial budget"), default=None,
                   help="the nominal (open-loop) plan's trial budget (default: the task's)")
    p.add_argument("--planner-task", default=None, metavar="TASK",
                   help="plan with this task instead (the same figure and inputs; other clauses, score or model)")
    p.add_argument("--policy", default=None, metavar="POLICY.npz", help="a learned policy (tumble learn) instead of replanning")
    p.add_argument("--no-robust", action="store_true",
                   help="replan in the model alone, not against the disturbances' worst cases too")
    p.add_argument("--engine", choices=["native"], default=None,
                   help="track a task on a MuJoCo model on tumble's import of it (closed loop runs on tumble's engine)")
    p.add_argument("-o", "--output", default=None, help="the world's closed-loop motion file to write (.json or .npz)")
    p.add_argument("--open-output", default=None, metavar="FILE", help="the world's open-loop motion file to write")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("learn", help="fit a feed-forward policy to planned motions (state -> committed input)",
                       description="Plan a task for every seed, gather (state at each stage start, the stage's input) "
                                   "pairs, and fit a small feed-forward network (numpy) that maps the one to the other.")
    p.add_argument("task", help="a built-in task name or a task .toml file")
    from tumble.cli import seed_list

    p.add_argument("--seeds", type=seed_list, default=None, metavar="LIST", help="seeds of the plans to learn from (default 1-200)")
    p.add_argument("--seconds", type=positive, default=None, help="length of each plan, s (default: the task's duration)")
    p.add_argument("--hidden", type=whole(1, 4096, "a layer width"), default=64, help="hidden units per layer (default 64)")
    p.add_argument("--epochs", type=whole(1, 100_000, "an epoch count"), default=300, help="training passes (default 300)")
    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None, help="plans at once (default: every core)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the plans as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto)")
    p.add_argument("--bins", type=whole(0, 1000, "a bin count"), default=11,
                   help="bins of each input joint's range the policy chooses among (default 11; 0: a squared-error regression)")
    p.add_argument("--dagger", type=whole(0, 100, "a round count"), default=0,
                   help="rounds of DAgger: run the policy, label the states it reaches by replanning, fit again (default 0)")
    p.add_argument("--dagger-runs", type=whole(1, 10_000, "a run count"), default=10,
                   help="closed-loop runs of the policy per DAgger round (default 10)")
    p.add_argument("-o", "--output", required=True, help="the policy file to write (.npz)")
    p.add_argument("--json", action="store_true", help="print the fit's summary as JSON")
    p.set_defaults(func=cmd_learn)
    register_sweep(sub)


def cmd_track(a: argparse.Namespace) -> int:
    from tumble.cli import EXIT_INCOMPLETE, EXIT_OK, _writable
    from tumble.track import track

    for out in (a.output, a.open_output):
        if out:
            from pathlib import Path

            _writable(Path(out))
    r = track(a.task, seconds=a.seconds, seed=a.seed, push=a.push, every=a.every, mass_error=a.mass_error,
              terrain_noise=a.terrain_noise, delay=a.delay, horizon=a.horizon, replan_trials=a.replan_trials,
              replan_ms=a.replan_ms, nominal_trials=a.nominal_trials, policy=a.policy, planner_task=a.planner_task,
              engine=a.engine, robust=not a.no_robust, open_loop=True)
    if a.output:
        r.motion.save(a.output)
    if a.open_output and r.open_motion is not None:
        r.open_motion.save(a.open_output)
    s = r.summary()
    if a.json:
        print(json.dumps(s))
    else:
        def line(name, run):
            clause = f" ({run['clause']})" if run.get("clause") else ""
            return f"{name}: {run['status']}{clause} for {run['seconds']:.2f} s"

        print(f"{s['task']}, seed {a.seed}, {s['pushes']} pushes: " + line("closed loop", s["closed_loop"])
              + "; " + line("open loop", s["open_loop"]))
        print(f"{s['controller']}: {s['realtime_factor']:.1f} x real time, choice per stage median {s['replan_ms']['median']:.1f} ms, "
              f"p99 {s['replan_ms']['p99']:.1f} ms")
        for out in (a.output, a.open_output):
            if out:
                print(f"wrote {out}", file=sys.stderr)
    return EXIT_OK if s["closed_loop"]["status"] == "complete" else EXIT_INCOMPLETE


def cmd_learn(a: argparse.Namespace) -> int:
    from pathlib import Path

    from tumble.cli import EXIT_OK, _writable
    from tumble.learn import learn

    _writable(Path(a.output))
    seeds = a.seeds if a.seeds is not None else list(range(1, 201))
    pol = learn(a.task, seeds=seeds, seconds=a.seconds, hidden=a.hidden, epochs=a.epochs, workers=a.workers, ray=a.ray,
                dagger=a.dagger, dagger_runs=a.dagger_runs, bins=a.bins)
    pol.save(a.output)
    s = pol.meta["fit"]
    if a.json:
        print(json.dumps(pol.meta))
    else:
        print(f"{pol.meta['task']}: {s['pairs']} (state, input) pairs from {s['plans']} plans and {len(s['dagger'])} DAgger rounds; "
              f"fit error {s['train_error']:.4f} (train), {s['test_error']:.4f} (held out), {s['error_is']}")
        for k, r in enumerate(s["dagger"]):
            print(f"  DAgger round {k + 1}: the policy lasted a median {r['policy_seconds_median']:.1f} s; {r['states']} states labelled")
        print(f"wrote {a.output}", file=sys.stderr)
    return EXIT_OK


def register_sweep(sub) -> None:
    from tumble.cli import positive, seed_list, whole

    p = sub.add_parser("track-sweep", help="closed loop, open loop and a learned policy against push size, over seeds",
                       description="Track a task for every push size and seed: closed loop (replanning), open loop (the "
                                   "nominal plan replayed) and, with --policy, the learned policy; write the success table "
                                   "(sweep.md), the runs (sweep.json) and a plot of success against push size (sweep.png).")
    p.add_argument("task")
    p.add_argument("--pushes", default="0,15,30,45,60", help="push sizes, N s, comma-separated (default 0,15,30,45,60)")
    p.add_argument("--seeds", type=seed_list, default=list(range(1, 11)), metavar="LIST", help="seeds (default 1-10)")
    p.add_argument("--seconds", type=positive, default=30.0, help="how long each run lasts, s (default 30)")
    p.add_argument("--every", type=positive, default=2.0, help="mean interval between pushes, s (default 2)")
    p.add_argument("--mass-error", type=float, default=0.0, metavar="FRACTION")
    p.add_argument("--policy", default=None, metavar="POLICY.npz", help="a learned policy to sweep too")
    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None, help="runs at once (default: every core)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run the plans as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto)")
    p.add_argument("--quick", action="store_true", help="pushes 0,15,30, seeds 1-2, 10 s: a first look")
    p.add_argument("-o", "--output", required=True, help="folder to write into")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(a: argparse.Namespace) -> int:
    from pathlib import Path

    from tumble.cli import EXIT_OK
    from tumble.errors import InputError
    from tumble.track import sweep

    try:
        pushes = [float(x) for x in a.pushes.split(",")]
    except ValueError:
        raise InputError(f"--pushes: push sizes are numbers separated by commas, got '{a.pushes}'") from None
    seeds, seconds = a.seeds, a.seconds
    if a.quick:
        pushes, seeds, seconds = [0.0, 15.0, 30.0], [1, 2], 10.0
    out = Path(a.output)
    res = sweep(a.task, pushes=pushes, seeds=seeds, seconds=seconds, every=a.every, mass_error=a.mass_error,
                policy=a.policy, workers=a.workers, out=out, ray=a.ray)
    print(res["table"])
    print(f"wrote {out / 'sweep.md'}, {out / 'sweep.json'} and {out / 'sweep.png'}", file=sys.stderr)
    return EXIT_OK
