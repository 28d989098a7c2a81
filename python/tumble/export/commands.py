"""The ``export`` subcommand of the ``tumble`` command line."""

from __future__ import annotations

import argparse
from pathlib import Path

from tumble.export import SUFFIX


def _is_motion(arg: str) -> bool:
    """A motion file by its suffix (a figure is a name or a .toml): a missing one is an error
    about the motion, not about a figure."""
    return Path(arg).suffix.lower() in (".json", ".npz")


def cmd_export(a: argparse.Namespace) -> int:
    import tumble
    from tumble.export import export, export_figure, format_for

    fmt = format_for(a.output, a.to) if (a.to or a.output) else None
    if _is_motion(a.source):
        m = tumble.Motion.load(a.source)
        if fmt is None:
            raise tumble.InputError("give --to (bvh, csv, gltf, mjcf, mujoco) or -o FILE with one of their suffixes")
        src = Path(a.source)
        out = Path(a.output) if a.output else src.with_suffix(SUFFIX[fmt]) if SUFFIX[fmt] else src.with_name(src.stem + "-mujoco")
        export(m, out, fmt)
    else:
        fmt = fmt or "mjcf"
        if fmt == "mujoco":
            raise tumble.InputError("--to mujoco writes a motion planned on an imported MuJoCo model; a figure exports --to mjcf")
        out = Path(a.output) if a.output else Path(Path(a.source).stem + SUFFIX[fmt])
        export_figure(a.source, out, fmt)
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "export", help="write a motion as BVH, CSV, glTF or MJCF, or a figure as MJCF",
        description="Write a motion (.json or .npz) as BVH, CSV, glTF 2.0 (.glb) or a MuJoCo model with a keyframe per "
                    "frame (.xml), or a figure (a built-in name or a .toml file) as a MuJoCo model. docs/exports.md "
                    "says which axes each uses and how to bring it into Blender.")
    p.add_argument("source", help="a motion file, or a figure: a built-in name (acrobot, gymnast, luxo ...) or a .toml file")
    p.add_argument("--to", choices=list(SUFFIX), default=None, help="the format (default: from the suffix of -o)")
    p.add_argument("-o", "--output", default=None,
                   help="file to write (default: the motion's name with the format's suffix, or FIGURE.xml here)")
    p.set_defaults(func=cmd_export)
