"""Built-in figures, terrains and tasks, and loading them by name or from a file."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Union

from tumble import _core
from tumble.errors import FigureError, InputError, TerrainError

PathLike = Union[str, os.PathLike]


def builtin_names(kind: str) -> list[str]:
    """Names of the built-in ``"figures"``, ``"terrains"`` or ``"tasks"``."""
    return [name for name, _ in _core.builtins(kind)]


def builtin_source(kind: str, name: str) -> str | None:
    for n, src in _core.builtins(kind):
        if n == name:
            return src
    return None


def read_source(kind: str, name_or_path: PathLike, error: type[Exception]) -> tuple[str, str]:
    """(TOML source, file label) of a built-in name or a path to a ``.toml`` file."""
    s = os.fspath(name_or_path)
    src = None if s.endswith(".toml") or os.sep in s else builtin_source(kind, s)
    if src is not None:
        return src, f"<builtin {kind[:-1]} {s}>"
    path = Path(s)
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8"), str(path)
        except (OSError, UnicodeDecodeError) as e:
            raise error(f"{path}: cannot read: {e}") from None
    known = ", ".join(builtin_names(kind))
    raise error(f"no built-in {kind[:-1]} or file named '{s}' (built-ins: {known})")


def load_figure(name_or_path: PathLike) -> _core.Figure:
    """Load a figure: a built-in name (``"acrobot"``, ``"acrobot-pinned"``) or a TOML path.

    >>> fig = load_figure("acrobot")
    >>> fig.coord_names
    ['x', 'y', 'theta', 'waist']
    """
    src, label = read_source("figures", name_or_path, FigureError)
    return _core.Figure.from_toml(src, label)


def load_terrain(name_or_path: PathLike | None = None) -> _core.Terrain:
    """Load a terrain: a built-in name, a TOML path, or None for flat ground at y = 0."""
    if name_or_path is None:
        return _core.Terrain.flat(0.0)
    src, label = read_source("terrains", name_or_path, TerrainError)
    return _core.Terrain.from_toml(src, label)


def as_figure(figure: _core.Figure | PathLike) -> _core.Figure:
    return figure if isinstance(figure, _core.Figure) else load_figure(figure)


def as_terrain(terrain: _core.Terrain | PathLike | None) -> _core.Terrain:
    return terrain if isinstance(terrain, _core.Terrain) else load_terrain(terrain)


__all__ = ["load_figure", "load_terrain", "builtin_names", "InputError"]
