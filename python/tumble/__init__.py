"""tumble: plan physically simulated dynamic motions for planar figures.

An implementation of Huang & van de Panne, "A Planning Algorithm for Dynamic Motions" (1996):
a best-first decision-tree search over forward simulations, with evaluation and pruning
functions written in a small, safe expression language. The numerical work is in Rust
(``tumble._core``); this package is the face users see.

>>> import tumble
>>> sim = tumble.Simulator(tumble.load_figure("acrobot"))
"""

from tumble._core import Figure, State, Terrain, __version__
from tumble.errors import FigureError, InputError, MotionError, TaskError, TerrainError, TumbleError
from tumble.resources import builtin_names, load_figure, load_terrain
from tumble.simulator import Measures, Rollout, Simulator
from tumble.task import load_task, tasks
from tumble.motion import Motion
from tumble.planning import Plan, plan, plan_many, replay
from tumble.track import Tracked, track
from tumble.analysis import summary as analyze
from tumble._core import Task
from tumble import export

__all__ = [
    "__version__",
    "Figure",
    "Terrain",
    "Simulator",
    "State",
    "Rollout",
    "Measures",
    "Task",
    "load_task",
    "tasks",
    "plan",
    "plan_many",
    "Plan",
    "replay",
    "track",
    "Tracked",
    "Motion",
    "analyze",
    "load_figure",
    "load_terrain",
    "builtin_names",
    "TumbleError",
    "FigureError",
    "TerrainError",
    "TaskError",
    "MotionError",
    "InputError",
    "export",
]
