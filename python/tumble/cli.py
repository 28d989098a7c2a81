"""The ``tumble`` command line.

Exit status: 0 success, 1 a check failed (replay), 2 bad input, 3 plan incomplete (the partial
motion is still written), 130 interrupted, 141 the reader of stdout went away (a broken pipe).

Every bad input, an argument or a file, is one line on stderr, ``tumble: error: ...``, naming
what is wrong and where, and exit status 2; never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import os
import signal
import sys
from pathlib import Path
from typing import Callable, Iterator

EXIT_OK, EXIT_CHECK, EXIT_INPUT, EXIT_INCOMPLETE, EXIT_INTERRUPTED, EXIT_PIPE = 0, 1, 2, 3, 130, 141

#: Modules that add subcommands: each has ``register(subparsers)``; a command's function takes
#: the parsed arguments and returns an exit status.
COMMAND_MODULES: list[str] = ["tumble.render.commands", "tumble.experiments.commands", "tumble.terrain_gen", "tumble.bench", "tumble.export.commands", "tumble.mjcf.commands", "tumble.track_cli", "tumble.arena_cli"]

#: The largest seed (seeds are unsigned 64-bit) and trial budget.
U64_MAX = 2**64 - 1
#: The planner's default live-node limit (tumble.planning.MAX_NODES, kept here so that building
#: the parser imports nothing heavy).
MAX_NODES = 2_000_000


def say_error(message: str) -> None:
    """``tumble: error: MESSAGE`` on stderr, one line: control characters (newlines, carriage
    returns, escapes, from a file name or an argument) are shown escaped."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(message))
    print(f"tumble: error: {text}", file=sys.stderr)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit status 2
        say_error(f"{message} (see '{self.prog} --help')")
        raise SystemExit(EXIT_INPUT)


# -- argument types: every numeric argument of every subcommand is parsed by one of these ------

def whole(least: int = 0, most: int = U64_MAX, what: str = "a whole number") -> Callable[[str], int]:
    """An argument type: a whole number in [least, most]."""

    def parse(x: str) -> int:
        try:
            v = int(x, 10)
        except ValueError:
            v = None
        if v is None or not least <= v <= most:
            raise argparse.ArgumentTypeError(f"{what} must be a whole number from {least} to {most}, got '{x}'")
        return v

    parse.__name__ = what
    return parse


#: A seed: an unsigned 64-bit integer.
seed = whole(0, U64_MAX, "a seed")
#: A trial budget: zero or more, unsigned 64-bit.
trials = whole(0, U64_MAX, "a trial budget")
#: A node limit: one or more.
whole_at_least_1 = whole(1, U64_MAX, "a node limit")


def positive(x: str) -> float:
    """An argument type: a positive finite number."""
    try:
        v = float(x)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got '{x}'")
    return v


_positive = positive  # the old name


def _writable(out: Path) -> None:
    """An InputError now if `out` cannot be written (a directory, or a folder not writable)."""
    from tumble.resources import check_writable

    check_writable(out)


def seed_list(x: str) -> list[int]:
    """An argument type: seeds as ``1-20``, ``1,3,5`` or a mix (``1-3,7``), in that order."""
    out: list[int] = []
    try:
        for part in x.split(","):
            lo, dash, hi = part.strip().partition("-")
            a = seed(lo)
            b = seed(hi) if dash else a
            if b < a:
                raise argparse.ArgumentTypeError(f"a seed range runs upwards, got '{part}'")
            if b - a >= 100_000:
                raise argparse.ArgumentTypeError(f"at most 100,000 seeds in a range, got '{part}'")
            out += range(a, b + 1)
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"--seeds: {e}") from None
    if len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"--seeds names a seed twice: '{x}'")
    return out


def cmd_plan(a: argparse.Namespace) -> int:
    import tumble

    task = tumble.load_task(a.task, engine=a.engine)
    if a.terrain is not None:
        task = tumble.task.on_terrain(task, a.terrain)  # a broken course fails here, before planning
    space_settings = None
    if a.space_settings is not None:
        from tumble.errors import InputError

        try:
            space_settings = json.loads(a.space_settings)
        except json.JSONDecodeError as e:
            raise InputError(f"--space-settings must be a JSON object: {e}") from None
    planner_settings = {}
    if a.planner_settings is not None:
        from tumble.errors import InputError

        try:
            planner_settings = json.loads(a.planner_settings)
        except json.JSONDecodeError as e:
            raise InputError(f"--planner-settings must be a JSON object: {e}") from None
        if not isinstance(planner_settings, dict):
            raise InputError(f"--planner-settings must be a JSON object of settings by name, got {a.planner_settings}")
    options = dict(seconds=a.seconds, trials=a.trials, time_limit=a.time_limit, steps=a.steps, trace=a.trace,
                   max_nodes=a.max_nodes, space=a.space, space_settings=space_settings, planner=a.planner,
                   **planner_settings)
    if a.seeds is not None:
        return _plan_seeds(task, a, options)
    if a.ray is not None:
        from tumble.errors import InputError

        raise InputError("--ray runs a sweep's plans on a cluster: give --seeds too")
    out = Path(a.output) if a.output else Path(f"{task.name}-seed{a.seed}.json")
    _writable(out)  # before the planning, not after
    p = tumble.plan(task, seed=a.seed, progress=not a.quiet and sys.stderr.isatty() or a.progress, **options)
    # What was planned is written even if Ctrl-C comes again while it is written.
    from tumble.resources import sigint_deferred

    with sigint_deferred() as interrupted:
        p.motion.save(out)
        print(p.summary())
        print(f"wrote {out}")
    if interrupted or p.ctrl_c:
        return EXIT_INTERRUPTED
    if p.status == "complete":
        return EXIT_OK
    return EXIT_INTERRUPTED if p.status == "interrupted" else EXIT_INCOMPLETE


def _plan_seeds(task, a: argparse.Namespace, options: dict) -> int:
    """`tumble plan TASK --seeds ...`: one plan per seed on `--workers` threads, each written to
    DIR/<task>-seed<N>.json (the same file `tumble plan TASK --seed N` writes)."""
    import tumble
    from tumble.resources import sigint_deferred

    folder = Path(a.output) if a.output else Path(".")
    if folder.suffix.lower() in (".json", ".npz"):
        from tumble.errors import InputError

        raise InputError(f"with --seeds, -o is a folder for the files <task>-seed<N>.json, not '{folder}'")
    outs = [folder / f"{task.name}-seed{s}.json" for s in a.seeds]
    for out in outs:
        _writable(out)
    plans = tumble.plan_many(a.seeds, task=task, workers=a.workers, ray=a.ray, **options)
    with sigint_deferred() as interrupted:
        for p, out in zip(plans, outs):
            p.motion.save(out)
            print(p.summary())
            print(f"wrote {out}")
    if interrupted or any(p.ctrl_c or p.status == "interrupted" for p in plans):
        return EXIT_INTERRUPTED
    return EXIT_OK if all(p.status == "complete" for p in plans) else EXIT_INCOMPLETE


def cmd_replay(a: argparse.Namespace) -> int:
    import tumble

    from tumble.planning import OtherMujoco

    m = tumble.Motion.load(a.motion)
    try:
        r = tumble.replay(m)
    except OtherMujoco as e:  # it cannot be checked here: a failed check, not bad input
        say_error(str(e))
        return EXIT_CHECK
    ok = r["identical"] and r["violation"] is None
    if r["identical"]:
        print(f"{a.motion}: {r['frames']} frames re-simulated bit for bit from {len(m.inputs)} inputs")
    elif r["fault"] is not None:
        print(f"{a.motion}: replay failed at row {r['fault'][0]}: {r['fault'][1]}")
    else:
        k, t, what = r["mismatch"]
        print(f"{a.motion}: replay differs from the stored states at frame {k} (t = {t}) in {what}")
    tracked = m.meta.get("track")
    if r["violation"] is None:
        print("no prune clause is violated at any step")
    else:
        t, clause = r["violation"]
        print(f"prune clause '{clause}' holds at t = {t:.3f} s")
        # a tracked motion that fell records its fall: reproducing it is the check
        recorded = (tracked or {}).get(f"{tracked['loop']}_loop" if tracked else "", {}) or {}
        if tracked and recorded.get("clause") == clause and abs(recorded.get("seconds", -1) - t) < 1e-9:
            print(f"as the tracked run recorded: the world's {tracked['loop']}-loop run ended there")
            ok = r["identical"]
    return EXIT_OK if ok else EXIT_CHECK


def cmd_tasks(a: argparse.Namespace) -> int:
    import tumble

    rows = tumble.tasks()
    width = max(len(n) for n, _ in rows)
    for name, desc in rows:
        # the input space, where it is not the paper's draw
        space = tumble.load_task(name).space
        note = f"  [inputs: {space}]" if space not in ("uniform", "primitives") else ""
        print(f"{name:<{width}}  {desc}{note}")
    return EXIT_OK


def cmd_analyze(a: argparse.Namespace) -> int:
    import tumble
    from tumble.analysis import analyze, describe

    m = tumble.Motion.load(a.motion)
    s = analyze(m, full_rate=not a.frames)
    if a.json:
        print(json.dumps(s, indent=2))
    else:
        print(describe(s))
    return EXIT_OK


def cmd_check_figure(a: argparse.Namespace) -> int:
    from tumble.errors import InputError
    from tumble.figure_check import check_figure, describe

    q0 = None
    if a.q is not None:
        try:
            q0 = [float(v) for v in a.q.split(",")]
        except ValueError:
            raise InputError(f"--q must be numbers separated by commas, got '{a.q}'") from None
    r = check_figure(a.figure, dt=a.dt, integrator=a.integrator, seconds=a.seconds, drop=a.drop, q0=q0)
    print(json.dumps(r, indent=2) if a.json else describe(r))
    return EXIT_OK


def cmd_demo(a: argparse.Namespace) -> int:
    from tumble.demo import run

    return run(Path(a.output))


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="tumble", description="Plan physically simulated dynamic motions (Huang & van de Panne 1996).")
    from tumble import __version__

    ap.add_argument("--version", action="version", version=f"tumble {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan a motion for a task and write it")
    p.add_argument("task", help="a built-in task name (see `tumble tasks`) or a task .toml file")
    p.add_argument("--seconds", type=positive, default=None, help="motion length to plan, s (default: the task's)")
    p.add_argument("--seed", type=seed, default=0, help=f"random seed, 0 to {U64_MAX} (default 0)")
    p.add_argument("--seeds", type=seed_list, default=None, metavar="LIST",
                   help="plan every seed of LIST (1-20, 1,3,5) instead, -o a folder for <task>-seed<N>.json")
    p.add_argument("--workers", type=whole(1, 4096, "a worker count"), default=None,
                   help="plans at once with --seeds, each on its own thread (default: every core)")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="with --seeds, plan as Ray tasks on the Ray cluster at ADDRESS (host:port, or auto); the same files")
    p.add_argument("--trials", type=trials, default=None,
                   help="trial budget (default: the task's [search] trials, if it names one and no --time-limit is given)")
    p.add_argument("--time-limit", type=positive, default=None, help="wall-clock budget, s")
    p.add_argument("--steps", type=whole(1, U64_MAX, "a step budget"), default=None,
                   help="budget of simulated steps, over every stage the planner simulates")
    p.add_argument("--planner", metavar="NAME", default=None,
                   help="the planner instead of the task's: best_first (the paper's), predictive_sampling, cem, mppi, "
                        "samcon or sst (docs/arena.md)")
    p.add_argument("--planner-settings", metavar="JSON", default=None,
                   help='the planner\'s own settings as a JSON object, e.g. \'{"samples": 30}\'')
    p.add_argument("--max-nodes", type=whole_at_least_1, default=MAX_NODES,
                   help=f"most nodes alive in the search tree at once, a memory bound (default {MAX_NODES:,})")
    p.add_argument("--terrain", metavar="COURSE", default=None,
                   help="replace the task's terrain: a built-in terrain, a .toml file or a text file of 'x y' points")
    p.add_argument("--space", metavar="NAME", default=None,
                   help="the input space instead of the task's: uniform (the paper's), local, poses or adaptive")
    p.add_argument("--space-settings", metavar="JSON", default=None,
                   help='the space\'s settings as a JSON object, e.g. \'{"spread": 0.3}\'')
    p.add_argument("--engine", choices=["native", "mujoco"], default=None,
                   help="what simulates it (default: the task's; a task on an imported MuJoCo model runs on either)")
    p.add_argument("--trace", action="store_true", help="record every trial (for the viewer)")
    p.add_argument("-o", "--output", help="motion file to write (.json or .npz); with --seeds, a folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--progress", action="store_true", help="a progress bar even when stderr is not a terminal")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("replay", help="re-simulate a motion and verify it bit for bit")
    p.add_argument("motion")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("tasks", help="list the built-in tasks")
    p.set_defaults(func=cmd_tasks)

    p = sub.add_parser("analyze", help="contacts, flights, somersaults, cartwheels and hops of a motion")
    p.add_argument("motion")
    p.add_argument("--json", action="store_true", help="the whole analysis as JSON")
    p.add_argument("--frames", action="store_true", help="analyse the stored frames, not the full-rate replay")
    p.set_defaults(func=cmd_analyze)

    for module in COMMAND_MODULES:
        importlib.import_module(module).register(sub)

    p = sub.add_parser("check-figure", help="is the time step small enough for a figure's servos? (a convergence check)",
                       description="Simulate a figure holding its start pose, standing and dropped, at DT and at DT / 20, "
                                   "and report whether they agree, each joint's kd dt / I and kp dt^2 / I, and advice.")
    p.add_argument("figure", help="a built-in figure or task, or a figure or task .toml file (a task gives its start and gains)")
    p.add_argument("--dt", type=positive, default=0.001, help="the time step to check, s (default 0.001)")
    p.add_argument("--integrator", choices=["euler", "rk4"], default="euler")
    p.add_argument("--seconds", type=positive, default=1.5, help="how long to hold the start pose, s (default 1.5)")
    p.add_argument("--drop", type=positive, default=0.3, help="the drop's height, m (default 0.3)")
    p.add_argument("--q", default=None, help="the start pose, comma-separated coordinates (default: the task's, or upright)")
    p.add_argument("--json", action="store_true", help="the report as JSON")
    p.set_defaults(func=cmd_check_figure)

    p = sub.add_parser("demo", help="the main job: plan a back-flip motion and write it")
    p.add_argument("-o", "--output", default="out", help="folder to write into (default out/)")
    p.set_defaults(func=cmd_demo)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from tumble.errors import TumbleError

    try:
        status = args.func(args)
        sys.stdout.flush()  # a broken pipe shows here, not at exit
        return status
    except TumbleError as e:
        say_error(str(e))
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("tumble: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # `tumble ... | head`: the reader left; say nothing more (stdout now goes nowhere)
        with contextlib.suppress(OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_PIPE
    except OSError as e:  # a file that cannot be read or written, not caught nearer
        where = f"{e.filename}: " if e.filename else ""
        say_error(f"{where}{e.strerror or e}")
        return EXIT_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
