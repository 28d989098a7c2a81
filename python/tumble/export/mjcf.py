"""Figures and motions as MuJoCo models (MJCF).

The figure's x-y plane is MuJoCo's x-z plane (z up): a point (x, y) of the figure is (x, 0, y)
in MuJoCo's world, and the figure's counter-clockwise turn is a turn about MuJoCo's -y axis. A
free root is two slide joints and a hinge, named as the figure's coordinates (`x` along x, `y`
along z, `theta` about -y), so that the model's qpos is the figure's q, coordinate for
coordinate; a pinned root is one hinge at the pin. Every link is a body with its own hinge
(named as the figure's joint, with its limits as the range), its mass, centre of mass and
inertia given explicitly (the figure's planar inertia about -y; the same about the other two
axes, which a planar motion never turns about), and a capsule along the link that does not
collide. Each contact point is a small sphere that collides with the ground, and each named
point a site of its name. A motor per joint has the joint's torque limit as its range. The
ground is a plane for level terrain and a row of thin boxes along a profile.

A motion's model adds a keyframe per frame (`<key time qpos qvel>`), so that it plays in
MuJoCo's viewer (`python -m mujoco.viewer`, then the keyframes).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from tumble.export.kinematics import children, root_index

#: The radius of a contact sphere and of a link's capsule, m.
CONTACT_RADIUS = 0.01
AXIS = "0 -1 0"


def _f(v: float) -> str:
    return repr(float(v))


def _vec(*v: float) -> str:
    return " ".join(_f(x) for x in v)


def _plane(x: float, y: float) -> str:
    """The figure's (x, y) as MuJoCo's (x, 0, z)."""
    return _vec(x, 0.0, y)


def _ground(world: ET.Element, terrain) -> None:
    g = terrain.ground
    friction = _vec(g.get("friction", 1.0), 0.005, 0.0001)
    pts = terrain.points
    level = len(pts) < 2 or all(abs(p[1] - pts[0][1]) < 1e-12 for p in pts)
    if level:
        y = pts[0][1] if pts else terrain.height(0.0)
        ET.SubElement(world, "geom", name="ground", type="plane", size="0 0 1", pos=_plane(0.0, y), friction=friction)
        return
    for k, ((x0, y0), (x1, y1)) in enumerate(zip(pts, pts[1:])):
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0:
            continue
        angle = math.atan2(y1 - y0, x1 - x0)
        # a box 1 cm thick whose top face is the segment
        cx, cy = (x0 + x1) / 2 + 0.005 * math.sin(angle), (y0 + y1) / 2 - 0.005 * math.cos(angle)
        ET.SubElement(world, "geom", name=f"ground{k}", type="box", size=_vec(length / 2, 1.0, 0.005),
                      pos=_plane(cx, cy), euler=_vec(0.0, -math.degrees(angle), 0.0), friction=friction)


def _model(fig: dict, name: str, terrain=None) -> ET.Element:
    """The model's tree."""
    mj = ET.Element("mujoco", model=name)
    ET.SubElement(mj, "compiler", angle="radian", autolimits="true")
    ET.SubElement(mj, "option", timestep="0.001", gravity="0 0 -9.81")
    default = ET.SubElement(mj, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0")
    world = ET.SubElement(mj, "worldbody")
    ET.SubElement(world, "light", pos="0 -4 4", dir="0 1 -1")
    if terrain is not None:
        _ground(world, terrain)
    else:
        ET.SubElement(world, "geom", name="ground", type="plane", size="0 0 1", friction="1 0.005 0.0001")
    # the ground collides with the contact spheres, and they with nothing else
    for g in world.findall("geom"):
        g.set("contype", "0")
        g.set("conaffinity", "1")
    points = {}
    for p in fig["points"]:
        points.setdefault(p["link"], []).append(p)
    by_link = {j["child"]: j for j in fig["joints"]}
    actuators = ET.SubElement(mj, "actuator")

    root = root_index(fig)

    def body(parent: ET.Element, link: int, pos) -> None:
        spec = fig["links"][link]
        b = ET.SubElement(parent, "body", name=spec["name"], pos=_plane(*pos))
        if link == root:
            if fig["pinned"] is None:
                ET.SubElement(b, "joint", name=fig["coord_names"][0], type="slide", axis="1 0 0")
                ET.SubElement(b, "joint", name=fig["coord_names"][1], type="slide", axis="0 0 1")
                ET.SubElement(b, "joint", name=fig["coord_names"][2], type="hinge", axis=AXIS)
            else:
                ET.SubElement(b, "joint", name=fig["coord_names"][0], type="hinge", axis=AXIS)
        else:
            joint = by_link[link]
            attrs = {"name": joint["name"], "type": "hinge", "axis": AXIS}
            if joint["limits"] is not None:
                attrs["range"] = _vec(*joint["limits"])
            for key in ("armature", "damping", "stiffness"):
                if joint.get(key):
                    attrs[key] = repr(joint[key])
            if joint.get("stiffness"):
                attrs["springref"] = repr(joint["spring_angle"])
            ET.SubElement(b, "joint", **attrs)
            motor = {"name": joint["name"], "joint": joint["name"]}
            if joint["torque_limit"] is not None:
                motor["ctrlrange"] = _vec(-joint["torque_limit"], joint["torque_limit"])
            ET.SubElement(actuators, "motor", **motor)
        inertia = max(spec["inertia"], 1e-9)
        ET.SubElement(b, "inertial", pos=_plane(*spec["com"]), mass=_f(spec["mass"]), diaginertia=_vec(inertia, inertia, inertia))
        if spec["length"] > 0:
            ET.SubElement(b, "geom", name=f"{spec['name']}_link", type="capsule", size=_f(2 * CONTACT_RADIUS),
                          fromto=f"0 0 0 {_plane(spec['length'], 0.0)}", rgba="0.16 0.21 0.30 1")
        for p in points.get(link, []):
            if p["contact"]:
                ET.SubElement(b, "geom", name=f"{p['name']}_contact", type="sphere", size=_f(CONTACT_RADIUS),
                              pos=_plane(*p["at"]), contype="1", conaffinity="0", rgba="0.86 0.24 0.20 1")
            ET.SubElement(b, "site", name=p["name"], pos=_plane(*p["at"]), size=_f(CONTACT_RADIUS / 2))
        for j in children(fig, link):
            body(b, fig["joints"][j]["child"], fig["joints"][j]["at"])

    body(world, root, fig["pinned"] if fig["pinned"] is not None else (0.0, 0.0))
    if not len(actuators):
        mj.remove(actuators)
    return mj


def _text(mj: ET.Element) -> str:
    ET.indent(mj)
    return ET.tostring(mj, encoding="unicode") + "\n"


def figure_to_mjcf(figure, terrain=None) -> str:
    """A figure's MuJoCo model (the ground a plane at 0 unless a terrain is given)."""
    fig = figure.to_dict()
    mj = _model(fig, fig["name"], terrain)
    return _text(mj)


def to_mjcf(motion) -> str:
    """The model of the motion's figure on its terrain, with one keyframe per frame."""
    fig = motion.figure.to_dict()
    mj = _model(fig, motion.name, motion.terrain)
    mj.find("option").set("timestep", _f(motion.meta["task"]["settings"]["dt"]))
    keys = ET.SubElement(mj, "keyframe")
    for t, q, qd in zip(motion.t, motion.q, motion.qd):
        ET.SubElement(keys, "key", time=_f(t), qpos=" ".join(_f(v) for v in np.asarray(q)), qvel=" ".join(_f(v) for v in np.asarray(qd)))
    return _text(mj)
