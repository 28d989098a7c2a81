"""A motion as glTF 2.0, one binary file (.glb): the figure as a hierarchy of nodes, one per
link, each with a box of the link's length, and one animation of the links' rotations and the
root's translation, sampled at the motion's frames (linear interpolation).

Axes: glTF's y is up, as the figure's; the figure lies in the x-y plane, facing the viewer down
-z, and turns about +z. A link's node sits at the joint that carries it, its x axis along the
link. Units are metres, glTF's own.
"""

from __future__ import annotations

import json
import struct

import numpy as np

from tumble.export.kinematics import children, root_coords, root_index

# glTF constants
_FLOAT, _USHORT = 5126, 5123
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def _box(length: float, width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box from x = 0 to `length`, `width` across in y and z: positions, normals (24, 3) and
    indices (36,), one face at a time so that each has its own normal."""
    x0, x1, h = 0.0, length, width / 2
    pos, nor, idx = [], [], []
    faces = [
        ((1, 0, 0), [(x1, -h, -h), (x1, h, -h), (x1, h, h), (x1, -h, h)]),
        ((-1, 0, 0), [(x0, -h, h), (x0, h, h), (x0, h, -h), (x0, -h, -h)]),
        ((0, 1, 0), [(x0, h, -h), (x0, h, h), (x1, h, h), (x1, h, -h)]),
        ((0, -1, 0), [(x0, -h, h), (x0, -h, -h), (x1, -h, -h), (x1, -h, h)]),
        ((0, 0, 1), [(x0, -h, h), (x1, -h, h), (x1, h, h), (x0, h, h)]),
        ((0, 0, -1), [(x1, -h, -h), (x0, -h, -h), (x0, h, -h), (x1, h, -h)]),
    ]
    for n, corners in faces:
        base = len(pos)
        pos += corners
        nor += [n] * 4
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return np.array(pos, np.float32), np.array(nor, np.float32), np.array(idx, np.uint16)


def _quat_z(angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) turning by `angle` about +z, consecutive ones on the same
    side so that linear interpolation takes the short way."""
    qt = np.stack([np.zeros_like(angle), np.zeros_like(angle), np.sin(angle / 2), np.cos(angle / 2)], axis=1)
    for k in range(1, len(qt)):
        if np.dot(qt[k], qt[k - 1]) < 0:
            qt[k] = -qt[k]
    return qt


class _Buffer:
    """The binary chunk and the bufferViews and accessors that read it."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, a: np.ndarray, kind: str, target: int | None = None, bounds: bool = False) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        raw = np.ascontiguousarray(a).tobytes()
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        self.data += raw
        acc = {"bufferView": len(self.views) - 1, "componentType": _USHORT if a.dtype == np.uint16 else _FLOAT,
               "count": len(a), "type": kind}
        if bounds:
            flat = a.reshape(len(a), -1)
            acc["min"], acc["max"] = flat.min(axis=0).tolist(), flat.max(axis=0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1


def to_glb(motion) -> bytes:
    """The .glb file's bytes."""
    fig = motion.figure.to_dict()
    buf = _Buffer()
    nodes: list[dict] = []
    meshes: list[dict] = []
    link_node: dict[int, int] = {}
    material = [{"name": "figure", "pbrMetallicRoughness": {"baseColorFactor": [0.16, 0.21, 0.30, 1.0],
                                                              "metallicFactor": 0.0, "roughnessFactor": 0.8}}]
    longest = max(link["length"] for link in fig["links"])

    def add_link(link: int, at) -> int:
        spec = fig["links"][link]
        pos, nor, idx = _box(max(spec["length"], 1e-3), max(0.05, 0.08 * longest, 0.1 * spec["length"]))
        prim = {"attributes": {"POSITION": buf.add(pos, "VEC3", _ARRAY_BUFFER, bounds=True),
                               "NORMAL": buf.add(nor, "VEC3", _ARRAY_BUFFER)},
                "indices": buf.add(idx, "SCALAR", _ELEMENT_ARRAY_BUFFER), "material": 0}
        meshes.append({"name": spec["name"], "primitives": [prim]})
        k = len(nodes)
        nodes.append({"name": spec["name"], "mesh": len(meshes) - 1, "translation": [float(at[0]), float(at[1]), 0.0]})
        link_node[link] = k
        kids = [add_link(fig["joints"][j]["child"], fig["joints"][j]["at"]) for j in children(fig, link)]
        if kids:
            nodes[k]["children"] = kids
        return k

    root = root_index(fig)
    add_link(root, (0.0, 0.0))
    # the animation: times, the root's translation, every link's rotation relative to its parent
    times = buf.add(np.asarray(motion.t - motion.t[0], np.float32), "SCALAR", bounds=True)
    root_xy, root_angle = root_coords(fig, motion.q)
    channels, samplers = [], []

    def animate(node: int, path: str, values: np.ndarray, kind: str) -> None:
        """An animation channel of `node`, whose rest value is the motion's first frame's."""
        samplers.append({"input": times, "output": buf.add(values.astype(np.float32), kind), "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
        nodes[node][path] = values[0].tolist()

    animate(link_node[root], "translation", np.column_stack([root_xy, np.zeros(len(root_xy))]), "VEC3")
    animate(link_node[root], "rotation", _quat_z(root_angle), "VEC4")
    for joint in fig["joints"]:
        animate(link_node[joint["child"]], "rotation", _quat_z(motion.q[:, joint["coord"]]), "VEC4")

    doc = {
        "asset": {"version": "2.0", "generator": "tumble"},
        "scene": 0,
        "scenes": [{"name": motion.name, "nodes": [link_node[root]]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": material,
        "animations": [{"name": motion.name, "channels": channels, "samplers": samplers}],
        "buffers": [{"byteLength": 0}],  # set below, once the chunk is padded
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    }
    while len(buf.data) % 4:
        buf.data.append(0)
    doc["buffers"][0]["byteLength"] = len(buf.data)
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(buf.data)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(text), b"JSON") + text
            + struct.pack("<I4s", len(buf.data), b"BIN\x00") + bytes(buf.data))
