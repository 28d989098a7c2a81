"""The figure's tree as the writers walk it: the root link, its coordinates, each link's joints.
Where a link is in a pose is `tumble.render.scene.Skeleton.link_frames`, the drawings' own
forward kinematics."""

from __future__ import annotations

import numpy as np


def root_index(fig: dict) -> int:
    """The root link: the one no joint carries."""
    return next(i for i, link in enumerate(fig["links"]) if link["parent_joint"] is None)


def root_coords(fig: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The root point (frames, 2) and the root link's angle (frames,)."""
    q = np.atleast_2d(q)
    if fig["pinned"] is None:
        return q[:, 0:2], q[:, 2]
    return np.broadcast_to(np.asarray(fig["pinned"], dtype=float), (len(q), 2)), q[:, 0]


def children(fig: dict, link: int) -> list[int]:
    """The joints that hang from `link`, in the figure's order."""
    return [j for j, joint in enumerate(fig["joints"]) if joint["parent"] == link]
