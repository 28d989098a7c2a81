"""tumble's exceptions: one family, raised for every bad input, each with a one-line message.

``TumbleError`` is a ``ValueError``; ``FigureError``, ``TerrainError``, ``TaskError``,
``MotionError`` and ``InputError`` say which kind of input was at fault; ``InternalError`` is
a bug in tumble (a failed internal check in the core), never a panic or a traceback. Messages name the file,
line and column where they are known: ``figures/bad.toml:12:8: link 'leg': mass must be
positive, got -1``.
"""

from tumble._core import (  # noqa: F401  (re-exported)
    FigureError,
    InputError,
    InternalError,
    MotionError,
    TaskError,
    TerrainError,
    TumbleError,
)

__all__ = ["TumbleError", "FigureError", "TerrainError", "TaskError", "MotionError", "InputError", "InternalError"]
