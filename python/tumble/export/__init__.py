"""Motions and figures in the formats other tools load: BVH, CSV, glTF 2.0 (.glb) and MuJoCo's
MJCF (docs/exports.md).

>>> import tumble
>>> m = tumble.plan("flip", seconds=0.4, seed=1).motion
>>> text = tumble.export.to_csv(m)
>>> text.splitlines()[0].split(",")[:5]
['t', 'x', 'y', 'theta', 'waist']

Every writer reads the figure's own description (``Figure.to_dict()``): the links' lengths and
frames, the joints' offsets, the named points. A link's frame has its origin at the joint that
carries it (the root link's at the root point) and its x axis along the link; a joint turns its
child counter-clockwise about the axis normal to the figure's plane.
"""

from __future__ import annotations

from pathlib import Path

from tumble.errors import InputError
from tumble.export.bvh import to_bvh
from tumble.export.csv import to_csv
from tumble.export.gltf import to_glb
from tumble.export.mjcf import figure_to_mjcf, to_mjcf
from tumble.resources import PathLike, write_atomic

#: Format name to file suffix.
SUFFIX = {"bvh": ".bvh", "csv": ".csv", "gltf": ".glb", "mjcf": ".xml", "mujoco": ""}
#: File suffix to format name.
FORMAT_OF = {".bvh": "bvh", ".csv": "csv", ".glb": "gltf", ".gltf": "gltf", ".xml": "mjcf", ".mjcf": "mjcf"}


def format_for(path: PathLike | None, to: str | None) -> str:
    """The format `to` names, or the one `path`'s suffix implies."""
    if to is not None:
        if to not in SUFFIX:
            raise InputError(f"no export format '{to}' (formats: {', '.join(SUFFIX)})")
        return to
    suffix = Path(path).suffix.lower() if path is not None else ""
    if suffix not in FORMAT_OF:
        raise InputError(f"cannot tell the format from '{path}': give --to ({', '.join(SUFFIX)}) or a file ending "
                         f"{', '.join(FORMAT_OF)}")
    return FORMAT_OF[suffix]


def export(motion, path: PathLike, to: str | None = None) -> Path:
    """Write `motion` to `path` as `to` ("bvh", "csv", "gltf" or "mjcf"; default: from the
    suffix of `path`; "mujoco": a folder for MuJoCo alone, export/mujoco.py). Returns the path."""
    fmt = format_for(path, to)
    if fmt == "mujoco":
        from tumble.export.mujoco import to_mujoco_dir

        return to_mujoco_dir(motion, Path(path))
    if fmt == "gltf" and Path(path).suffix.lower() == ".gltf":
        raise InputError(f"{path}: tumble writes glTF as one binary file: name it .glb")
    data = {"bvh": to_bvh, "csv": to_csv, "gltf": to_glb, "mjcf": to_mjcf}[fmt](motion)
    return write_atomic(path, data)


def export_figure(figure, path: PathLike, to: str | None = None) -> Path:
    """Write a figure (a ``Figure``, a built-in name or a .toml file) to `path` as a MuJoCo
    model (the only figure format)."""
    from tumble.resources import as_figure

    fmt = format_for(path, to)
    if fmt != "mjcf":
        raise InputError(f"a figure exports only to mjcf; {fmt} is a format for motions")
    return write_atomic(path, figure_to_mjcf(as_figure(figure)))


__all__ = ["export", "export_figure", "format_for", "to_bvh", "to_csv", "to_glb", "to_mjcf", "figure_to_mjcf"]
