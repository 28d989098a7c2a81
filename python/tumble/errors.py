"""tumble's exceptions: one family, raised for every bad input, each with a one-line message.

``TumbleError`` is a ``ValueError``; ``FigureError``, ``TerrainError``, ``TaskError``,
``MotionError`` and ``InputError`` say which kind of input was at fault. Messages name the file,
line and column where they are known: ``figures/bad.toml:12:8: link 'leg': mass must be
positive, got -1``.
"""

from tumble._core import (  # noqa: F401  (re-exported)
    FigureError,
    InputError,
    MotionError,
    TaskError,
    TerrainError,
    TumbleError,
)

__all__ = ["TumbleError", "FigureError", "TerrainError", "TaskError", "MotionError", "InputError"]
