"""A motion as BVH (Biovision Hierarchy): the figure's links as the skeleton's joints.

The figure lies in the BVH's x-y plane with y up, z towards the viewer; lengths in metres. The
root joint is the root link, at the root point, with channels `Xposition Yposition Zposition
Zrotation`; every other joint is a link, at the joint that carries it, with one channel,
`Zrotation`: the figure's joint angle in degrees, counter-clockwise about +z. OFFSETs are the
joints' real positions on their parent links (the rest pose has every link along +x); a link
that carries no other ends in an `End Site` at its tip.
"""

from __future__ import annotations

import io

import numpy as np

from tumble.export.kinematics import children, root_coords, root_index


def _num(v: float) -> str:
    return repr(float(v))


def to_bvh(motion) -> str:
    """The BVH text: one frame per motion frame, `Frame Time` the motion's frame interval."""
    fig = motion.figure.to_dict()
    out = io.StringIO()
    order: list[tuple[str, int]] = []  # channel columns: ("root", link) or ("joint", joint)

    def link_block(link: int, depth: int, offset, joint: int | None) -> None:
        pad = "  " * depth
        name = fig["links"][link]["name"]
        out.write(f"{pad}{'ROOT' if joint is None else 'JOINT'} {name}\n{pad}{{\n")
        out.write(f"{pad}  OFFSET {_num(offset[0])} {_num(offset[1])} 0.0\n")
        if joint is None:
            out.write(f"{pad}  CHANNELS 4 Xposition Yposition Zposition Zrotation\n")
            order.append(("root", link))
        else:
            out.write(f"{pad}  CHANNELS 1 Zrotation\n")
            order.append(("joint", joint))
        kids = children(fig, link)
        for j in kids:
            link_block(fig["joints"][j]["child"], depth + 1, fig["joints"][j]["at"], j)
        if not kids:
            length = fig["links"][link]["length"]
            out.write(f"{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {_num(length)} 0.0 0.0\n{pad}  }}\n")
        out.write(f"{pad}}}\n")

    out.write("HIERARCHY\n")
    link_block(root_index(fig), 0, (0.0, 0.0), None)
    root_xy, root_angle = root_coords(fig, motion.q)
    cols = []
    for kind, k in order:
        if kind == "root":
            cols += [root_xy[:, 0], root_xy[:, 1], np.zeros(len(motion.q)), np.degrees(root_angle)]
        else:
            cols.append(np.degrees(motion.q[:, fig["joints"][k]["coord"]]))
    values = np.stack(cols, axis=1)
    out.write(f"MOTION\nFrames: {len(values)}\nFrame Time: {_num(frame_time(motion))}\n")
    for row in values:
        out.write(" ".join(_num(v) for v in row) + "\n")
    return out.getvalue()


def frame_time(motion) -> float:
    """The interval between frames, s: the motion's frame rate's (its steps per frame times
    the time step), or its first interval."""
    every, dt = motion.meta["frames"].get("every"), motion.meta["task"]["settings"].get("dt")
    if every and dt:
        return float(f"{every * dt:.12g}")  # 10 steps of 0.001 s is 0.01, not 0.010000000000000002
    return float(motion.t[1] - motion.t[0]) if len(motion.t) > 1 else 0.0
