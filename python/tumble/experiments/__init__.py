"""The paper's experiments and the reproduction report (``tumble reproduce``).

An experiment is a function registered with :func:`experiment`: given a :class:`Context` it
plans what it needs (``ctx.runs(task, seconds)``, planned once and shared between experiments)
and returns an :class:`Outcome`: claim rows (one per claim of the paper: the claim, what we
measured, whether it holds), tables, figures and notes. The report (``report.py``) puts every
experiment's outcome on one page.

Experiments live in modules listed in :data:`MODULES`; importing a module registers its
experiments. A new family of experiments (the Luxo terrain runs of issue 6) is a new module
here plus one entry in :data:`MODULES`; nothing else changes.

>>> from tumble import experiments
>>> experiments.load()
>>> [e.name for e in experiments.registered()][:2]
['cartwheel', 'flip']
"""

from tumble.experiments.registry import (
    Claim,
    Context,
    Experiment,
    FigureFile,
    Outcome,
    Run,
    Table,
    experiment,
    load,
    registered,
    run_all,
)

#: Modules that register experiments, in report order.
MODULES: list[str] = ["tumble.experiments.acrobot", "tumble.experiments.luxo", "tumble.experiments.gymnast"]

__all__ = [
    "MODULES",
    "Claim",
    "Context",
    "Experiment",
    "FigureFile",
    "Outcome",
    "Run",
    "Table",
    "experiment",
    "load",
    "registered",
    "run_all",
]
