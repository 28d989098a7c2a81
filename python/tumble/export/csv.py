"""A motion as CSV: one row per frame, columns named as in the task language."""

from __future__ import annotations

import io

import numpy as np


def columns(motion) -> tuple[list[str], np.ndarray]:
    """The CSV's header and its values (frames, columns): `t`, every coordinate by name, every
    named point's `p.x` and `p.y`, every joint's `j.target` and every contact point's
    `c.contact` (1 in contact, else 0)."""
    fig = motion.figure.to_dict()
    names = ["t", *fig["coord_names"]]
    cols = [motion.t[:, None], motion.q]
    for p in fig["points"]:
        names += [f"{p['name']}.x", f"{p['name']}.y"]
        cols.append(motion.point(p["name"]))  # the simulator's own measurement
    joints = [j["name"] for j in fig["joints"]]
    names += [f"{j}.target" for j in joints]
    cols.append(motion.targets)
    names += [f"{c}.contact" for c in motion.contact_names]
    cols.append(motion.contact.astype(float))
    return names, np.hstack(cols)


def to_csv(motion) -> str:
    """The CSV text (full precision: every number reads back as the same float)."""
    names, values = columns(motion)
    flags = {i for i, n in enumerate(names) if n.endswith(".contact")}
    out = io.StringIO()
    out.write(",".join(names) + "\n")
    for row in values:
        out.write(",".join(str(int(v)) if i in flags else repr(float(v)) for i, v in enumerate(row)) + "\n")
    return out.getvalue()
