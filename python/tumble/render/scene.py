"""What every drawing shares: a figure's drawable skeleton, its poses from ``q``, the terrain's
outline over a window, and the palette.

A figure is drawn as its links' axes: link ``i`` from its proximal end ``(0, 0)`` to
``(length, 0)`` in its own frame (docs/figures.md), plus a stub to any joint or point off the
axis. The ends of those segments and the named points are the skeleton's *nodes*; nodes that
always coincide (the leg's far end, the body's near end and the point ``joint`` of the acrobot)
are merged, so the acrobot has three nodes: foot, joint, head.

Forward kinematics (the same as the core's, docs/figures.md):

    angle[root] = theta,            origin[root] = (x, y)   (or the pin)
    angle[c]    = angle[p] + phi_j, origin[c]    = origin[p] + R(angle[p]) at_j
    world(link, a) = origin[link] + R(angle[link]) a
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tumble.errors import InputError

#: Colours (RGB hex) shared by the film strips, animations, plots and the player.
PALETTE = {
    "background": "#ffffff",
    "sky": "#f7f9fc",
    "figure": "#1b2a41",
    "figure_light": "#a9b4c4",
    "figure_mid": "#5f6f88",
    "contact": "#e03a2f",
    "com": "#1f9e89",
    "ground_line": "#6b5a48",
    "ground_fill": "#e8e0d2",
    "tick": "#b3a58f",
    "text": "#333333",
    "explored": "#3d7dd8",
    "pruned": "#e4572e",
    "commanded": "#e4572e",
    "actual": "#1b2a41",
}


def rgb(name_or_hex: str) -> tuple[int, int, int]:
    """(r, g, b) 0-255 of a palette name or a ``#rrggbb`` colour."""
    h = PALETTE.get(name_or_hex, name_or_hex).lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


def mix(a: str, b: str, s: float) -> str:
    """The colour a fraction ``s`` of the way from ``a`` to ``b``, as ``#rrggbb``."""
    ca, cb = np.array(rgb(a), float), np.array(rgb(b), float)
    c = np.round(ca + (cb - ca) * float(s)).astype(int)
    return "#%02x%02x%02x" % tuple(c)


@dataclass(frozen=True)
class Skeleton:
    """The drawable structure of a figure.

    Attributes:
        nodes: (link index, local position) of each node.
        segments: node index pairs to draw as lines (one per link axis, plus off-axis stubs).
        segment_links: the link each segment belongs to.
        names: the named point of each node, or None.
        contact_nodes: the node of each contact point, in the order of ``Motion.contact``'s
            columns.
    """

    links: tuple
    joints: tuple
    pin: tuple[float, float] | None
    nodes: tuple[tuple[int, tuple[float, float]], ...]
    segments: tuple[tuple[int, int], ...]
    segment_links: tuple[int, ...]
    names: tuple[str | None, ...]
    contact_nodes: tuple[int, ...]

    @classmethod
    def from_figure(cls, figure) -> "Skeleton":
        d = figure.to_dict() if hasattr(figure, "to_dict") else figure
        links = tuple(d["links"])
        joints = tuple(d["joints"])
        pin = tuple(d["pinned"]) if d.get("pinned") is not None else None
        raw: list[tuple[int, tuple[float, float]]] = []
        raw_names: list[str | None] = []
        raw_segments: list[tuple[int, int, int]] = []  # node, node, link

        def add(link: int, at, name: str | None = None) -> int:
            raw.append((link, (float(at[0]), float(at[1]))))
            raw_names.append(name)
            return len(raw) - 1

        for i, link in enumerate(links):
            a, b = add(i, (0.0, 0.0)), add(i, (link["length"], 0.0))
            raw_segments.append((a, b, i))
        for j in joints:
            at = j["at"]
            if abs(at[1]) > 1e-12:
                s = min(max(at[0], 0.0), links[j["parent"]]["length"])
                raw_segments.append((add(j["parent"], (s, 0.0)), add(j["parent"], at), j["parent"]))
        point_raw = []
        for p in d["points"]:
            k = add(p["link"], p["at"], p["name"])
            point_raw.append((p, k))
            at = p["at"]
            if abs(at[1]) > 1e-12:
                s = min(max(at[0], 0.0), links[p["link"]]["length"])
                raw_segments.append((add(p["link"], (s, 0.0)), k, p["link"]))

        # Merge nodes that coincide in two unrelated poses: they coincide in every pose.
        proto = cls(links, joints, pin, tuple(raw), (), (), tuple(raw_names), ())
        rng = np.random.default_rng(7)
        probe = proto.nodes_at(rng.uniform(-2.0, 2.0, size=(2, len(d["coord_names"]))))
        keep: list[int] = []  # raw index of each merged node
        to_node: list[int] = []  # merged node of each raw node
        names: list[str | None] = []
        for k in range(len(raw)):
            same = [n for n, r in enumerate(keep) if np.all(np.abs(probe[:, k] - probe[:, r]) < 1e-9)]
            if same:
                n = same[0]
                names[n] = names[n] or raw_names[k]
            else:
                keep.append(k)
                names.append(raw_names[k])
                n = len(keep) - 1
            to_node.append(n)
        segments: list[tuple[int, int]] = []
        seg_links: list[int] = []
        for a, b, link in raw_segments:
            seg = (to_node[a], to_node[b])
            if seg[0] != seg[1] and seg not in segments:
                segments.append(seg)
                seg_links.append(link)
        contact = tuple(to_node[k] for p, k in point_raw if p["contact"])
        return cls(links, joints, pin, tuple(raw[k] for k in keep), tuple(segments), tuple(seg_links),
                   tuple(names), contact)

    @property
    def link_names(self) -> list[str]:
        return [link["name"] for link in self.links]

    def link_frames(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Origins (frames, links, 2) and absolute angles (frames, links) of every link."""
        q = np.atleast_2d(np.asarray(q, dtype=np.float64))
        f, n = len(q), len(self.links)
        origin = np.zeros((f, n, 2))
        angle = np.zeros((f, n))
        root = next(i for i, link in enumerate(self.links) if link["parent_joint"] is None)
        if self.pin is None:
            origin[:, root] = q[:, 0:2]
            angle[:, root] = q[:, 2]
        else:
            origin[:, root] = self.pin
            angle[:, root] = q[:, 0]
        done = {root}
        while len(done) < n:
            progressed = False
            for j in self.joints:
                p, c = j["parent"], j["child"]
                if p in done and c not in done:
                    ca, sa = np.cos(angle[:, p]), np.sin(angle[:, p])
                    ax, ay = j["at"]
                    origin[:, c, 0] = origin[:, p, 0] + ca * ax - sa * ay
                    origin[:, c, 1] = origin[:, p, 1] + sa * ax + ca * ay
                    angle[:, c] = angle[:, p] + q[:, j["coord"]]
                    done.add(c)
                    progressed = True
            if not progressed:
                raise ValueError("the figure's links are not a tree hanging from the root")
        return origin, angle

    def nodes_at(self, q) -> np.ndarray:
        """World positions (frames, nodes, 2) of the nodes in the poses ``q`` (frames, nq)."""
        origin, angle = self.link_frames(q)
        out = np.zeros((len(origin), len(self.nodes), 2))
        for k, (link, (ax, ay)) in enumerate(self.nodes):
            ca, sa = np.cos(angle[:, link]), np.sin(angle[:, link])
            out[:, k, 0] = origin[:, link, 0] + ca * ax - sa * ay
            out[:, k, 1] = origin[:, link, 1] + sa * ax + ca * ay
        return out

    def node_of(self, point: str) -> int:
        """The node of a named point."""
        return self.names.index(point)


#: Length of the cosmetic foot, m.
FOOT = 0.14


def cosmetic_foot(sk: Skeleton, q) -> np.ndarray | None:
    """A short foot at a free figure's root point when that point is the root link's only contact
    point (a point foot at the end of a leg, like the acrobot's): drawn square to the root link,
    pointing forward (+x when the link stands up). Like the paper's Figure 1, it is cosmetic:
    the simulated foot is a single point. None when there is none (a base that lands on both
    its ends, like Luxo's, gets no foot)."""
    root = next(i for i, link in enumerate(sk.links) if link["parent_joint"] is None)
    base = [n for n, (link, at) in enumerate(sk.nodes) if link == root and at == (0.0, 0.0)]
    root_contacts = [n for n in sk.contact_nodes if sk.nodes[n][0] == root]
    if sk.pin is not None or not base or root_contacts != [base[0]]:
        return None
    origin, angle = sk.link_frames(q)
    heel = origin[:, root]
    a = angle[:, root]
    toe = heel + FOOT * np.stack([np.sin(a), -np.cos(a)], axis=1)
    return np.stack([heel, toe], axis=1)


#: Radius of the cosmetic head, a share of the body link's length (the gymnast's trunk carries
#: the head and neck: de Leva's head is about an eighth of that length in radius).
HEAD = 0.125


def cosmetic_head(sk: Skeleton, figure, q) -> np.ndarray | None:
    """A circle for the head, per frame (frames, 3: centre x, y and radius), when the figure's body
    link (the figure key ``body``) carries a named point ``head`` on its axis, as the gymnast's
    trunk does: the circle of radius ``HEAD`` x the link's length just inside the link's end at
    that point. Cosmetic, like the foot: what touches the ground is the point ``head``. None for
    other figures (the acrobot's and Luxo's body links carry no head)."""
    d = figure.to_dict() if hasattr(figure, "to_dict") else figure
    names = [link["name"] for link in d["links"]]
    if d.get("body") not in names:
        return None
    body = names.index(d["body"])
    head = next((p for p in d["points"] if p["name"] == "head" and p["link"] == body), None)
    if head is None or abs(head["at"][1]) > 1e-12 or not head["at"][0] > 0:
        return None
    r = HEAD * float(d["links"][body]["length"])
    origin, angle = sk.link_frames(q)
    a = angle[:, body]
    along = float(head["at"][0]) - r
    centre = origin[:, body] + along * np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.column_stack([centre, np.full(len(a), r)])


def shape_outlines(figure) -> list[tuple[int, np.ndarray]]:
    """A figure imported from MuJoCo: its geoms as (link, outline in the link's frame): a
    capsule's (a sphere's, when its ends coincide) and a box's, from the figure's ``[mjcf]
    shapes`` (docs/mujoco.md). Empty for another figure."""
    import tomllib

    source = getattr(figure, "source", "") or ""
    if "[mjcf]" not in source:
        return []
    names = [link["name"] for link in (figure.to_dict() if hasattr(figure, "to_dict") else figure)["links"]]
    out = []
    for sh in tomllib.loads(source).get("mjcf", {}).get("shapes", []):
        link = names.index(sh["link"])
        if "poly" in sh:
            out.append((link, np.asarray(sh["poly"], dtype=float)))
            continue
        a, b, r = np.asarray(sh["a"], float), np.asarray(sh["b"], float), float(sh["r"])
        d = b - a
        u = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-12 else np.array([1.0, 0.0])
        base = np.arctan2(u[1], u[0])
        cap_b = [b + r * np.array([np.cos(base + s), np.sin(base + s)]) for s in np.linspace(-np.pi / 2, np.pi / 2, 9)]
        cap_a = [a + r * np.array([np.cos(base + s), np.sin(base + s)]) for s in np.linspace(np.pi / 2, 3 * np.pi / 2, 9)]
        out.append((link, np.array(cap_b + cap_a)))
    return out


def model_shapes(sk: Skeleton, figure, q) -> list | None:
    """The outlines of a MuJoCo model's geoms in every pose: per shape (frames, points, 2),
    in drawing order; None for a figure that has none."""
    shapes = shape_outlines(figure)
    if not shapes:
        return None
    origin, angle = sk.link_frames(q)
    out = []
    for link, poly in shapes:
        ca, sa = np.cos(angle[:, link])[:, None], np.sin(angle[:, link])[:, None]
        x = origin[:, link, 0][:, None] + ca * poly[None, :, 0] - sa * poly[None, :, 1]
        y = origin[:, link, 1][:, None] + sa * poly[None, :, 0] + ca * poly[None, :, 1]
        out.append(np.stack([x, y], axis=-1))
    return out


def terrain_outline(terrain, x0: float, x1: float) -> np.ndarray:
    """The terrain's surface over [x0, x1] as a polyline (n, 2): the vertices inside the window
    and the surface heights at its two ends (walls keep both of their vertices)."""
    pts = [(float(x), float(y)) for x, y in terrain.points]
    inner = [p for p in pts if x0 < p[0] < x1]
    return np.array([(x0, terrain.height(x0)), *inner, (x1, terrain.height(x1))], dtype=np.float64)


#: The most poses one picture draws.
MAX_POSES = 20_000


def sample_times(t: np.ndarray, every: float) -> np.ndarray:
    """Frame indices nearest to t[0], t[0] + every, ... up to the last frame (at most
    MAX_POSES of them, else an InputError)."""
    t = np.asarray(t, dtype=np.float64)
    if len(t) == 0:
        return np.zeros(0, dtype=np.int64)
    span = float(t[-1] - t[0]) / every
    if not span + 1 <= MAX_POSES:
        raise InputError(f"a pose every {every:g} s over {t[-1] - t[0]:g} s is {span + 1:.3g} poses, "
                         f"more than {MAX_POSES}: draw them less often")
    n = int(np.floor(span + 1e-9)) + 1
    return nearest_frames(t, t[0] + every * np.arange(n))


def nearest_frames(t: np.ndarray, want: np.ndarray) -> np.ndarray:
    """Index of the frame nearest to each time in `want` (ties: the earlier frame)."""
    t = np.asarray(t, dtype=np.float64)
    want = np.asarray(want, dtype=np.float64)
    if len(t) == 0:
        return np.zeros(0, dtype=np.int64)
    idx = np.searchsorted(t, want)
    idx = np.clip(idx, 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    better = np.abs(t[prev] - want) <= np.abs(t[idx] - want)
    return np.where(better, prev, idx).astype(np.int64)


def ground_below(terrain, nodes: np.ndarray) -> float:
    """The lowest terrain height under any of the nodes (..., 2)."""
    xs = np.unique(np.round(nodes[..., 0].ravel(), 3))
    if len(xs) > 400:
        xs = np.linspace(xs.min(), xs.max(), 400)
    return float(min(terrain.height(float(x)) for x in xs))


@dataclass
class Scene:
    """A motion ready to draw: its skeleton, the nodes and centre of mass of every frame, the
    contact flags and the terrain."""

    name: str
    t: np.ndarray
    skeleton: Skeleton
    nodes: np.ndarray  # (frames, nodes, 2), m
    com: np.ndarray  # (frames, 2), m
    contact: np.ndarray  # (frames, contact points), bool
    terrain: object
    foot: np.ndarray | None = None  # (frames, 2, 2): the cosmetic foot's heel and toe, m
    stage_starts: tuple[float, ...] = ()  # s: when each planned stage began
    head: np.ndarray | None = None  # (frames, 3): the cosmetic head's centre and radius, m
    shapes: list | None = None  # a MuJoCo model's geoms: per shape, (frames, points, 2) outlines, m

    @classmethod
    def of(cls, motion) -> "Scene":
        sk = Skeleton.from_figure(motion.figure)
        contact = np.asarray(motion.contact, dtype=bool).reshape(len(motion.t), -1)
        starts = tuple(float(x) for x in (motion.meta or {}).get("stage_starts", ()))
        return cls(motion.name, np.asarray(motion.t), sk, sk.nodes_at(motion.q), motion.point("com"), contact,
                   motion.terrain, cosmetic_foot(sk, motion.q), starts, cosmetic_head(sk, motion.figure, motion.q),
                   model_shapes(sk, motion.figure, motion.q))

    @property
    def grounded(self) -> bool:
        """Whether the figure can touch the terrain (it has contact points). A figure that
        cannot is drawn without it: the ground would only mislead."""
        return len(self.skeleton.contact_nodes) > 0

    @property
    def pin(self) -> tuple[float, float] | None:
        return self.skeleton.pin

    @cached_property
    def size(self) -> float:
        """The figure's height: the largest vertical extent of its nodes in any frame, m."""
        y = self.nodes[..., 1]
        return float((y.max(axis=1) - y.min(axis=1)).max()) if y.size else 0.0

    def floor(self, nodes: np.ndarray, drop: float | None = None) -> float:
        """The bottom of a view of these nodes: the lowest node or the terrain under them,
        whichever is lower, but never more than ``drop`` metres below the lowest node (default:
        half the figure's height, at least 0.25 m: a pit is cut off, not drawn whole, so the
        figure keeps the picture). Without contact points, the lowest node."""
        low = float(nodes[..., 1].min())
        if not self.grounded:
            return low
        if drop is None:
            drop = max(0.25, 0.5 * self.size)
        return min(low, max(ground_below(self.terrain, nodes), low - drop))
