"""The HTML player: one self-contained file that plays a motion in a browser.

The page is ``player.html`` with ``player.js`` inlined and the motion embedded as JSON in a
``<script type="application/json">`` data block; nothing is fetched (a Content Security Policy
forbids every fetch, and allows only the player's own script, by its SHA-256 hash). Every string
from the motion or its task reaches the page through ``embed_json`` (which escapes ``<``, ``>``,
``&``, U+2028 and U+2029, so no string can close the data block) and is set with
``textContent``, never parsed as HTML: a task named ``</script><script>alert(1)</script>`` shows
as text and runs nothing.

The embedded data (see ``player_data``): the task's metadata, the frame times, the skeleton's
node positions, centre of mass and contact flags of every frame, the inputs (commanded target
and actual angle of each input joint), the stage starts, the terrain, the view's bounds, and
with a traced plan the ghost branches of :mod:`tumble.render.ghosts`.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import re
from importlib import resources
from pathlib import Path

import numpy as np

from tumble.errors import InputError

from tumble.render.scene import Scene
from tumble.resources import write_atomic

_ESCAPES = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}


def embed_json(obj) -> str:
    """JSON that is safe inside a ``<script>`` element: no ``<``, ``>`` or ``&`` (so no
    ``</script>`` or ``<!--``), and no U+2028/U+2029 line separators. ``JSON.parse`` reads the
    escapes back into the same strings."""
    text = json.dumps(obj, ensure_ascii=False, allow_nan=False, separators=(",", ":"))
    return re.sub("[<>&\u2028\u2029]", lambda m: _ESCAPES[m.group(0)], text)


def _r(a, digits: int = 4) -> list:
    return np.round(np.asarray(a, dtype=np.float64), digits).ravel().tolist()


def tip_nodes(sk) -> list[int]:
    """The nodes whose paths a ghost draws: the free ends of the figure (nodes at the end of
    one segment only), the root point excepted; all nodes when there are none."""
    degree = [0] * len(sk.nodes)
    for a, b in sk.segments:
        degree[a] += 1
        degree[b] += 1
    root = next(i for i, link in enumerate(sk.links) if link["parent_joint"] is None)
    tips = [k for k, d in enumerate(degree) if d == 1 and sk.nodes[k] != (root, (0.0, 0.0))]
    return tips or list(range(len(sk.nodes)))


def _shapes(motion, sk) -> dict | None:
    """A MuJoCo model's geoms for the player: each shape's link and outline in the link's
    frame, and every frame's link frames (x, y, angle), which the player turns them by."""
    from tumble.render.scene import shape_outlines

    shapes = shape_outlines(motion.figure)
    if not shapes:
        return None
    origin, angle = sk.link_frames(motion.q)
    frames = np.concatenate([origin, angle[..., None]], axis=-1)  # (frames, links, 3)
    hidden = sorted(set(sk.contact_nodes))
    return {"links": [link for link, _ in shapes], "outlines": [_r(p) for _, p in shapes],
            "frames": _r(frames), "nlinks": len(sk.links), "hide_nodes": hidden}


def player_data(motion, *, ghosts: int = 12) -> dict:
    """Everything the player draws, as plain JSON-ready data. ``ghosts``: at most this many
    search branches per stage (0: none)."""
    scene = Scene.of(motion)
    sk = scene.skeleton
    tk = motion.meta["task"]
    plan = motion.meta.get("plan", {})
    stats = motion.meta.get("stats", {})
    try:
        prune = [list(p) for p in motion.task.prune]
    except Exception:  # noqa: BLE001 - a motion whose task no longer builds still plays
        prune = [[name, ""] for name in tk.get("prune", [])]
    joints = motion.meta["figure"]["joint_names"]
    input_joints = tk.get("input_joints") or joints
    coords = motion.coord_names
    terrain = tk.get("terrain")
    nodes = scene.nodes
    meta = {
        "name": tk.get("name", ""),
        "description": tk.get("description", ""),
        "file": tk.get("file", ""),
        "source": tk.get("source", ""),
        "score": tk.get("score", ""),
        "prune": prune,
        "settings": tk.get("settings", {}),
        "figure": tk.get("figure", {}).get("name", ""),
        "terrain": terrain["name"] if terrain else "flat ground",
        "status": plan.get("status", ""),
        "seed": plan.get("seed"),
        "planner": plan.get("planner", ""),
        "trials": stats.get("trials"),
        "pruned": stats.get("pruned", {}),
        "bound_cuts": stats.get("bound_cuts", 0),
        "version": motion.meta.get("tumble_version", ""),
    }
    data = {
        "meta": meta,
        "fps": motion.fps,
        "t": _r(motion.t, 6),
        "skeleton": {
            "n": len(sk.nodes),
            "segments": [list(s) for s in sk.segments],
            "names": list(sk.names),
            "contact": list(sk.contact_nodes),
            "contact_names": list(motion.contact_names),
            "tips": tip_nodes(sk),
        },
        "nodes": _r(nodes),
        "com": _r(scene.com),
        "contact": scene.contact.astype(int).ravel().tolist(),
        "foot": _r(scene.foot) if scene.foot is not None else None,
        "shapes": _shapes(motion, sk),
        "head": _r(scene.head) if scene.head is not None else None,
        "inputs": {
            "names": list(input_joints),
            "targets": [_r(motion.targets[:, joints.index(j)]) for j in input_joints],
            "actual": [_r(motion.q[:, coords.index(j)]) for j in input_joints],
        },
        "stage_starts": _r(motion.meta.get("stage_starts", [float(motion.t[0])]), 6),
        "terrain": {"points": [[float(x), float(y)] for x, y in scene.terrain.points]} if scene.grounded else None,
        "pin": list(scene.pin) if scene.pin is not None else None,
        "view": {
            "xlo": float(nodes[..., 0].min()) - 0.5,
            "xhi": float(nodes[..., 0].max()) + 0.5,
            "ylo": scene.floor(nodes) - 0.25,
            "yhi": float(nodes[..., 1].max()) + 0.35,
        },
        "ghosts": None,
        # a tracked motion's pushes: drawn as arrows at the centre of mass when they hit
        "pushes": ((motion.meta.get("track") or {}).get("world") or {}).get("pushes") or [],
    }
    if ghosts > 0:
        from tumble.render.ghosts import ghost_branches

        data["ghosts"] = ghost_branches(motion, per_stage=ghosts, skeleton=sk)
    return data


def _asset(name: str) -> str:
    return resources.files("tumble.render").joinpath(name).read_text(encoding="utf-8")


def render_html(data: dict) -> str:
    """The player page for ``player_data``'s output."""
    script = _asset("player.js")
    if "</script" in script.lower():
        raise ValueError("player.js must not contain '</script'")
    digest = base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode("ascii")
    csp = (f"default-src 'none'; script-src 'sha256-{digest}'; style-src 'unsafe-inline'; img-src data:; "
           "base-uri 'none'; form-action 'none'")
    values = {
        "CSP": csp,
        "VERSION": html.escape(str(data["meta"].get("version", "")), quote=True),
        "DATA": embed_json(data),
        "SCRIPT": script,
    }
    # One pass, so nothing substituted is ever searched for placeholders again.
    return re.sub(r"\{\{(CSP|VERSION|DATA|SCRIPT)\}\}", lambda m: values[m.group(1)], _asset("player.html"))


def write_player(motion, path, *, ghosts: int = 12) -> Path:
    """Write the player for ``motion`` to ``path`` (an .html file) and return the path.

    >>> import tumble
    >>> from tumble.render import write_player
    >>> m = tumble.plan("flip", seconds=2, seed=1, trace=True).motion
    >>> write_player(m, "/tmp/flip.html").name
    'flip.html'
    """
    path = Path(path)
    if ghosts < 0:
        raise InputError(f"ghosts must be zero or more, got {ghosts}")
    write_atomic(path, render_html(player_data(motion, ghosts=ghosts)))
    return path
