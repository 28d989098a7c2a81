"""The experiment registry, the shared runs an experiment draws on, and what it returns."""

from __future__ import annotations

import functools

import importlib
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

#: Trial budget of every plan: deterministic (a wall-clock budget would depend on the machine)
#: and far above what any built-in task needs on the report's seeds.
TRIAL_BUDGET = 10_000_000


@dataclass
class Claim:
    """One row of the report's claim table."""

    #: where the paper says it, e.g. "4.1"
    section: str
    #: the claim, in the paper's words where it has them
    claim: str
    #: what we measured (median and range over seeds)
    measured: str
    #: True holds, False does not, None not checked
    holds: bool | None
    #: the test applied (the floor)
    floor: str = ""
    note: str = ""


@dataclass
class Table:
    title: str
    header: list[str]
    rows: list[list[str]]
    note: str = ""


@dataclass
class FigureFile:
    """A picture the experiment wrote into the report folder."""

    path: Path
    title: str
    caption: str = ""


@dataclass
class Outcome:
    claims: list[Claim] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[FigureFile] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass
class Run:
    """One task planned on one seed: the plan's statistics, its motion, the motion's analysis
    and its replay check."""

    task: str
    seed: int
    seconds: float
    status: str
    #: the plan's statistics, wall time included
    stats: dict
    motion: object
    analysis: dict
    replay: dict
    #: the input space the plan drew from (None: the task's own)
    space: str | None = None

    @property
    def complete(self) -> bool:
        return self.status == "complete"

    def per_second(self, key: str) -> float:
        """A statistic per planned second of motion."""
        return self.stats[key] / self.seconds


@dataclass
class Context:
    """What every experiment shares: the seeds, quick or full, the report folder, and the runs
    already planned."""

    seeds: list[int]
    quick: bool
    out: Path
    log: Callable[[str], None] = field(default=lambda s: print(s, file=sys.stderr, flush=True))
    #: plans at once (threads; a plan runs without Python's lock), 1: one after another. The
    #: runs are the same either way; only the wall times are measured under load.
    workers: int = 1
    #: a Ray cluster's address (or "auto"): plans run as Ray tasks there instead (tumble.sweep)
    ray: str | None = None
    _runs: dict = field(default_factory=dict, repr=False)

    def length(self, full: float, quick: float) -> float:
        """The motion length to plan: `full` for the report, `quick` with --quick."""
        return quick if self.quick else full

    def runs(self, task: str, seconds: float, space: str | None = None, trials: int = TRIAL_BUDGET,
             seeds: list[int] | None = None) -> list[Run]:
        """`task` planned for `seconds` on every seed (planned once, then shared), drawing from
        the input space `space` (None: the task's own) within `trials` trials. `seeds`: other
        seeds than the run's (a comparison that needs more samples); a seed planned already
        with the same settings is not planned again."""
        seeds = list(self.seeds if seeds is None else seeds)
        key = (task, float(seconds), space, trials, tuple(seeds))
        if key not in self._runs:
            done = {r.seed: r for k, rs in self._runs.items() if k[:4] == key[:4] for r in rs}
            todo = [seed for seed in seeds if seed not in done]
            new = self.map(functools.partial(plan_run, task, float(seconds), space=space, trials=trials), todo)
            for r in new:
                self.log(f"  {task}{f' ({space})' if space else ''} {r.seconds:g} s seed {r.seed}: {r.status}, "
                         f"{r.stats['trials']:,} trials, {r.stats['wall_seconds']:.2f} s; "
                         f"{r.analysis['somersaults']['count']} somersaults, "
                         f"{r.analysis['hops']['count'] if r.analysis['hops'] else 0} hops")
            done.update(zip(todo, new))
            self._runs[key] = [done[seed] for seed in seeds]
        return self._runs[key]

    def map(self, f: Callable, items: list) -> list:
        """`f` over `items` on `workers` threads, or as Ray tasks with `ray`; the results in the
        order of `items` (`f` must not log: its caller logs the results in order)."""
        from tumble.sweep import pmap

        return pmap(f, items, workers=self.workers, ray=self.ray)

    def more_seeds(self, factor: int) -> list[int]:
        """The run's seeds and as many again `factor - 1` times over, continuing after the
        largest (for a comparison of medians that 10 seeds leave to chance)."""
        top = max(self.seeds)
        return list(self.seeds) + [top + i for i in range(1, (factor - 1) * len(self.seeds) + 1)]

    def all_runs(self) -> list[Run]:
        """Every motion planned, each once (a run shared by two seed sets counts once)."""
        seen, out = set(), []
        for rs in self._runs.values():
            for r in rs:
                if id(r) not in seen:
                    seen.add(id(r))
                    out.append(r)
        return out

    def figure(self, name: str) -> Path:
        """Where to write a picture named `name` (a PNG in the report folder)."""
        self.out.mkdir(parents=True, exist_ok=True)
        return self.out / f"{name}.png"


def plan_run(task: str, seconds: float, seed: int, space: str | None = None, trials: int = TRIAL_BUDGET) -> Run:
    """One run of an experiment: `task` planned, analysed and replayed."""
    import tumble
    from tumble.analysis import analyze

    kw = {"space": space} if space else {}
    p = tumble.plan(task, seconds=seconds, seed=seed, trials=trials, **kw)
    a = analyze(p.motion)
    r = tumble.replay(p.motion)
    return Run(task, seed, seconds, p.status, p.stats, p.motion, a, r, space)


@dataclass
class Experiment:
    name: str
    title: str
    fn: Callable[[Context], Outcome]


_REGISTRY: dict[str, Experiment] = {}


def experiment(name: str, title: str) -> Callable[[Callable[[Context], Outcome]], Callable[[Context], Outcome]]:
    """Register ``fn(ctx) -> Outcome`` as the experiment `name`; report order is registration
    order."""

    def register(fn: Callable[[Context], Outcome]) -> Callable[[Context], Outcome]:
        if name in _REGISTRY and _REGISTRY[name].fn is not fn:
            raise ValueError(f"experiment '{name}' is registered twice")
        _REGISTRY[name] = Experiment(name, title, fn)
        return fn

    return register


def load() -> None:
    """Import every module in ``tumble.experiments.MODULES`` (each registers its experiments)."""
    from tumble.experiments import MODULES

    for m in MODULES:
        importlib.import_module(m)


def registered() -> list[Experiment]:
    return list(_REGISTRY.values())


def run_all(ctx: Context, only: list[str] | None = None) -> list[tuple[Experiment, Outcome, float]]:
    """Run the registered experiments (or those named in `only`), in order. An experiment that
    raises becomes a failed claim row; the others still run. Returns (experiment, outcome,
    seconds) triples."""
    load()
    chosen = registered()
    if only:
        known = {e.name for e in chosen}
        unknown = [n for n in only if n not in known]
        if unknown:
            from tumble.errors import InputError

            raise InputError(f"no experiment {', '.join(unknown)} (experiments: {', '.join(sorted(known))})")
        chosen = [e for e in chosen if e.name in only]
    done = []
    for e in chosen:
        ctx.log(f"{e.name}: {e.title}")
        t0 = time.perf_counter()
        try:
            out = e.fn(ctx)
        except Exception as exc:  # noqa: BLE001 - one broken experiment must not lose the report
            tb = traceback.format_exc(limit=3)
            out = Outcome(claims=[Claim("", f"experiment '{e.name}' ran", f"it raised {type(exc).__name__}: {exc}", False)],
                          notes=[f"{e.name} raised:\n\n```\n{tb}\n```"])
        done.append((e, out, time.perf_counter() - t0))
    return done
