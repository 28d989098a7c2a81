"""Tasks: what motion is wanted, loaded from TOML and checked once in Rust."""

from __future__ import annotations

import copyreg
import importlib.util
import os
from pathlib import Path

from tumble import _core
from tumble.errors import TaskError
from tumble.resources import PathLike, builtin_source, builtin_names


def load_task(name_or_path: PathLike, *, engine: str | None = None) -> _core.Task:
    """Load a task: a built-in name (``"flip"``, ``"cartwheel"``, ``"forward-flip"``, ``"hop"``,
    ...) or a path to a task TOML file. The figure and terrain it names are resolved as
    built-ins or relative to the task file's folder. ``engine`` ("native" or "mujoco")
    replaces the task's own.

    >>> task = load_task("flip")
    >>> task.name, task.stage, task.gains
    ('flip', 0.2, (200.0, 20.0))
    """
    if isinstance(name_or_path, _core.Task):
        if engine is None or engine == name_or_path.engine:
            return name_or_path
        return rebuild(name_or_path, engine=engine)
    s = os.fspath(name_or_path)
    if not (s.endswith(".toml") or os.sep in s):
        src = builtin_source("tasks", s)
        if src is not None:
            return _from_toml(src, f"<builtin task {s}>", None, engine)
    path = Path(s)
    if path.is_dir():
        raise TaskError(f"{path}: is a directory, not a task file")
    if not path.is_file():
        known = ", ".join(builtin_names("tasks"))
        raise TaskError(f"no built-in task or file named '{s}' (built-ins: {known})")
    try:
        src = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise TaskError(f"{path}: cannot read: {e}") from None
    return _from_toml(src, str(path), str(path.parent), engine)


def _from_toml(src: str, file: str, base_dir: str | None, engine: str | None = None) -> _core.Task:
    """A task from its source; a figure ``"mjcf:..."`` is a MuJoCo model, imported here (the
    figure's source then travels with the task and its motions: tumble.mjcf)."""
    figure = None
    if "mjcf:" in src:
        import tomllib

        try:
            spec = tomllib.loads(src).get("figure")
        except tomllib.TOMLDecodeError:
            spec = None  # the core says what is wrong, with the place
        if isinstance(spec, str) and spec.startswith("mjcf:"):
            from tumble.mjcf import import_mjcf, resolve

            figure = (spec, import_mjcf(resolve(spec, base_dir)))
    return _core.Task.from_toml(src, file, base_dir=base_dir, figure=figure, engine=engine)


def task_from_sources(source: str, file: str, figure: tuple[str, str], terrain: tuple[str, str] | None,
                      engine: str | None = None) -> _core.Task:
    """Rebuild a task from the sources a motion file carries."""
    return _core.Task.from_toml(source, file, figure=figure, terrain=terrain, engine=engine)


def rebuild(task: _core.Task, *, source: str | None = None, terrain: tuple[str, str] | None = None,
            engine: str | None = None) -> _core.Task:
    """`task` read again from `source` (default: its own) with `terrain` ((name, source);
    default: its own) in place of its terrain; the figure's and terrain's sources travel with
    it, so nothing is looked up again."""
    if terrain is None and task.terrain.source:
        terrain = (task.terrain.name, task.terrain.source)
    return task_from_sources(task.source if source is None else source, task.file,
                             (task.figure.name, task.figure.source), terrain, engine or task.engine)


def _reduce_task(task: _core.Task):
    """A task pickles as its sources (the figure's and terrain's travel with it), so that a
    sweep's jobs can carry it to other processes and machines (Ray)."""
    terrain = (task.terrain.name, task.terrain.source) if task.terrain.source else None
    return task_from_sources, (task.source, task.file, (task.figure.name, task.figure.source), terrain, task.engine)


copyreg.pickle(_core.Task, _reduce_task)


def tasks() -> list[tuple[str, str]]:
    """(name, description) of every built-in task (a task on a MuJoCo model is described from
    its file when MuJoCo is not installed)."""
    out = []
    for name in builtin_names("tasks"):
        src = builtin_source("tasks", name) or ""
        if 'figure = "mjcf:' in src and importlib.util.find_spec("mujoco") is None:
            import tomllib

            out.append((name, tomllib.loads(src).get("description", "") + " [needs tumble[mujoco]]"))
        else:
            out.append((name, load_task(name).description))
    return out


def on_terrain(task: _core.Task | PathLike, terrain: PathLike | _core.Terrain) -> _core.Task:
    """`task` with its terrain replaced: a Terrain, a built-in terrain name, a terrain ``.toml``
    file or a text file of "x y" points. The terrain's source goes into the task, so a motion
    planned on it carries the course.

    >>> on_terrain("luxo", "gap").terrain.name
    'gap'
    """
    from tumble import terrain_gen

    if isinstance(terrain, _core.Terrain):
        src = terrain.source or terrain_gen.points_to_toml(terrain.points, terrain.name, terrain.description)
        label = terrain.name
    else:
        label, src = terrain_gen.course_source(terrain)
    terrain_gen.course_terrain(src, label)  # a broken course fails here, with its own file name
    return rebuild(load_task(task), terrain=(label, src))
