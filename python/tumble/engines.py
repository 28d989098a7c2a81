"""Which engine simulates a task: the native one (tumble's own, in the core) or MuJoCo
(``tumble.mjcf.engine``, the optional extra ``tumble[mujoco]``)."""

from __future__ import annotations

from tumble import _core

#: The engines a task may name (``engine = ...``; ``--engine``).
ENGINES = ("native", "mujoco")


def engine_for(task: _core.Task):
    """What the core's plan and replay take to run `task` on its engine: None for the native
    engine, else the object that runs its stages."""
    if task.engine == "native":
        return None
    from tumble.mjcf.engine import MujocoEngine

    return MujocoEngine(task)
