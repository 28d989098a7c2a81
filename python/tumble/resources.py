"""Built-in figures, terrains and tasks, and loading them by name or from a file; and the two
helpers every part that touches files uses: :func:`atomic_write` (every file tumble writes goes
to a temporary name beside it, then is renamed into place) and :func:`require` (an optional
package, or a one-line error naming the extra that installs it)."""

from __future__ import annotations

import importlib
import itertools
import os
import re
import signal
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Iterator, Union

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
        except UnicodeDecodeError:
            raise error(f"{path}: not a text file (not UTF-8)") from None
        except OSError as e:
            raise error(f"{path}: cannot read: {e.strerror or e}") from None
    if path.is_dir():
        raise error(f"{path}: is a directory, not a {kind[:-1]} file")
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


# -- optional packages ---------------------------------------------------------------------

#: Distribution names of the optional modules tumble imports, for the install hint.
DISTRIBUTIONS = {"PIL": "Pillow", "imageio_ffmpeg": "imageio-ffmpeg"}


class MissingDependency(InputError):
    """An optional package is not installed (or cannot be imported)."""


def require(module: str, extra: str = "render", purpose: str | None = None) -> ModuleType:
    """Import `module` (e.g. ``"matplotlib.figure"``), or raise :class:`MissingDependency`
    with one line naming the extra to install: ``pip install 'tumble[render]'``.

    >>> require("json").__name__
    'json'
    """
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.split(".")[0]
        dist = DISTRIBUTIONS.get(top, top)
        why = "is not installed" if (e.name or top).split(".")[0] == top else f"cannot be imported ({e})"
        need = f"{purpose} needs {dist}, which" if purpose else dist
        raise MissingDependency(f"{need} {why}: pip install 'tumble[{extra}]'") from None


# -- atomic writes -------------------------------------------------------------------------

_serial = itertools.count()
_TEMP = re.compile(r"^\.(?P<name>.+)\.tmp-(?P<pid>\d+)(-\d+)?$")


def temp_path(path: PathLike) -> Path:
    """The temporary name `path` is written under: ``.NAME.tmp-PID`` in the same folder (a
    serial number is added after the first in a process)."""
    p = Path(path)
    n = next(_serial)
    return p.with_name(f".{p.name}.tmp-{os.getpid()}" + (f"-{n}" if n else ""))


def _alive(pid: int) -> bool:
    if os.name != "posix":  # os.kill(pid, 0) would end the process on Windows
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def stale_temps(path: PathLike) -> list[Path]:
    """Temporary files of `path` left by writers that died (killed mid-write)."""
    p = Path(path)
    out = []
    try:
        entries = list(p.parent.iterdir())
    except OSError:
        return out
    for f in entries:
        m = _TEMP.match(f.name)
        if m and m["name"] == p.name and int(m["pid"]) != os.getpid() and not _alive(int(m["pid"])):
            out.append(f)
    return out


@contextmanager
def sigint_deferred() -> Iterator[list]:
    """Hold Ctrl-C while the block runs (the block's work, a motion being built or a file being
    written, is not lost); the list it yields is non-empty when one arrived. Outside the main
    thread there is nothing to hold."""
    got: list = []
    try:
        old = signal.signal(signal.SIGINT, lambda *_: got.append(True))
    except ValueError:
        yield got
        return
    try:
        yield got
    finally:
        signal.signal(signal.SIGINT, old)


def check_writable(p: Path) -> None:
    """An InputError now if `p` cannot be written: a directory, or a folder that cannot be made
    or written to (its parent folders are made)."""
    if p.is_dir():
        raise InputError(f"{p}: is a directory, not a file to write")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{p}: cannot write: {e.strerror or e}") from None
    if not os.access(p.parent, os.W_OK):
        raise InputError(f"{p}: cannot write: the folder is not writable")


@contextmanager
def atomic_write(path: PathLike) -> Iterator[Path]:
    """Write a file atomically: yields a temporary path in the same folder to write; when the
    block ends it is flushed to disk and renamed over `path` (``os.replace``), so `path` always
    holds either its previous content or the complete new one. If the block raises (or the
    process is interrupted) the temporary file is removed; one left by a killed process is
    removed by the next write of the same path. Writers that pick a format by extension must
    be told the format: the temporary name does not end in it. The folder is created. A file
    that cannot be written is an :class:`InputError` naming it.

    >>> import tempfile
    >>> with atomic_write(Path(tempfile.mkdtemp()) / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    """
    p = Path(path)
    check_writable(p)
    for f in stale_temps(p):
        try:
            f.unlink()
        except OSError:
            pass
    tmp = temp_path(p)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, p)
    except OSError as e:
        _remove(tmp)
        if e.filename is not None and Path(e.filename) not in (tmp, p):
            raise  # about some other file
        raise InputError(f"{p}: cannot write: {e.strerror or e}") from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(p: Path) -> None:
    try:
        p.unlink()
    except OSError:
        pass


def write_atomic(path: PathLike, data: str | bytes) -> Path:
    """Write `data` (text as UTF-8, or bytes) to `path` atomically (see :func:`atomic_write`)."""
    with atomic_write(path) as tmp:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)
    return Path(path)


def save_figure(fig, path: PathLike, **options) -> Path:
    """``fig.savefig`` (a matplotlib Figure) to `path` atomically, the format taken from the
    extension of `path`."""
    p = Path(path)
    options.setdefault("format", p.suffix.lstrip(".").lower() or "png")
    with atomic_write(p) as tmp:
        fig.savefig(tmp, **options)
    return p


__all__ = ["load_figure", "load_terrain", "builtin_names", "InputError", "MissingDependency", "require",
           "atomic_write", "write_atomic", "save_figure", "temp_path", "stale_temps"]
