"""Where each link of a figure is, frame by frame, from the figure's description alone."""

from __future__ import annotations

import numpy as np


def root_index(fig: dict) -> int:
    """The root link: the one no joint carries."""
    return next(i for i, link in enumerate(fig["links"]) if link["parent_joint"] is None)


def joint_order(fig: dict) -> list[int]:
    """The joints, parents before children."""
    placed = {root_index(fig)}
    order: list[int] = []
    pending = list(range(len(fig["joints"])))
    while pending:
        ready = [j for j in pending if fig["joints"][j]["parent"] in placed]
        if not ready:
            raise ValueError(f"figure '{fig['name']}': joints {pending} do not hang from the root")
        for j in ready:
            order.append(j)
            placed.add(fig["joints"][j]["child"])
            pending.remove(j)
    return order


def root_coords(fig: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The root point (frames, 2) and the root link's angle (frames,)."""
    q = np.atleast_2d(q)
    if fig["pinned"] is None:
        return q[:, 0:2], q[:, 2]
    return np.broadcast_to(np.asarray(fig["pinned"], dtype=float), (len(q), 2)), q[:, 0]


def link_poses(fig: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every link's origin (frames, links, 2) and angle from +x (frames, links), rad."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n, nl = len(q), len(fig["links"])
    origin, angle = np.zeros((n, nl, 2)), np.zeros((n, nl))
    r = root_index(fig)
    origin[:, r], angle[:, r] = root_coords(fig, q)
    for j in joint_order(fig):
        joint = fig["joints"][j]
        p, c = joint["parent"], joint["child"]
        origin[:, c] = origin[:, p] + rotate(angle[:, p], joint["at"])
        angle[:, c] = angle[:, p] + q[:, joint["coord"]]
    return origin, angle


def rotate(angle: np.ndarray, v) -> np.ndarray:
    """`v` (2,) turned by each of `angle` (frames,): (frames, 2)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=-1)


def point_positions(fig: dict, q: np.ndarray) -> dict[str, np.ndarray]:
    """Every named point's position (frames, 2)."""
    origin, angle = link_poses(fig, q)
    return {p["name"]: origin[:, p["link"]] + rotate(angle[:, p["link"]], p["at"]) for p in fig["points"]}


def children(fig: dict, link: int) -> list[int]:
    """The joints that hang from `link`, in the figure's order."""
    return [j for j, joint in enumerate(fig["joints"]) if joint["parent"] == link]
