"""The ``import-mjcf`` subcommand of the ``tumble`` command line."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_import_mjcf(a: argparse.Namespace) -> int:
    from tumble.mjcf import import_mjcf, resolve

    path = resolve(a.model if a.model.startswith("mjcf:") else "mjcf:" + a.model)
    src = import_mjcf(path, name=a.name)
    out = Path(a.output) if a.output else Path(path.stem + ".toml")
    out.write_text(src)
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "import-mjcf", help="turn a planar MuJoCo model (MJCF) into a tumble figure",
        description="Turn a planar MuJoCo model (a root of slide x, slide z and hinge y, one hinge about y per body "
                    "below it) into a tumble figure: masses and inertias from MuJoCo's compiled model, armature, "
                    "damping, stiffness, joint limits, motor torque limits, and contact points at the ends of its "
                    "capsules. Needs the extra tumble[mujoco]. docs/mujoco.md says how names and angles map.")
    p.add_argument("model", help="an MJCF file, or PACKAGE:PATH inside an installed package "
                                 "(gymnasium:envs/mujoco/assets/hopper.xml)")
    p.add_argument("-o", "--output", default=None, help="figure file to write (default: MODEL's name with .toml, here)")
    p.add_argument("--name", default=None, help="the figure's name (default: the model's)")
    p.set_defaults(func=cmd_import_mjcf)
