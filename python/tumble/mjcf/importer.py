"""The planar importer: a MuJoCo model whose bodies move in the x-z plane, as a tumble figure.

A model is planar when its one moving root body has two slide joints (along x and z) and then a
hinge about y, and every body below it has exactly one hinge about y. Its compiled form (masses,
centres of mass, inertias, armature, damping, stiffness, limits, motors) gives the figure; the
model's x-z plane is the figure's x-y plane (z up becomes y up).

Each body becomes a link whose frame sits at its hinge (the root's at its y hinge) and points,
at the model's reference pose (``qpos0``), along the body's first capsule towards its farther
end, so that the figure draws as a stick figure. A coordinate of the figure is then an affine
function of MuJoCo's: ``native = offset + sign * (qpos - qpos0)``, where ``sign`` is -1 for a
hinge about +y (MuJoCo turns it clockwise in the x-z plane seen from -y, tumble counts
counter-clockwise) and +1 about -y. The figure's ``[mjcf]`` table records this map, so that a
task names MuJoCo's joints, bodies and geoms on either engine (docs/mujoco.md).

Contact points: each capsule that can touch the floor gives six, at each end the tip (the end's
centre pushed out along the axis by the radius) and the two sides (pushed out across it); a
sphere four (its lowest, highest, front and back points); a box its corners in the plane. Other
geoms (cylinders, meshes, ...) give none: the figure's description lists them.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import re
import warnings
from pathlib import Path

import numpy as np

from tumble.errors import InputError

#: How far from +-y a hinge's axis, or from x and z a slide's, may be.
AXIS_TOLERANCE = 1e-9
#: A link's length when its body has nothing to point along, m.
MIN_LENGTH = 0.05
#: What tumble's names may not be (the task language's own).
RESERVED = {"x", "y", "theta", "t", "depth", "L", "KE", "PE", "com", "stage", "terrain", "remaining"}


class PlanarityError(InputError):
    """A model that is not planar in tumble's sense: the message names the joint (or body) that
    breaks it."""


def _mujoco():
    try:
        import mujoco
    except ImportError as e:
        raise InputError("MuJoCo models need the optional extra: pip install 'tumble[mujoco]'") from e
    return mujoco


@contextlib.contextmanager
def quiet(mujoco):
    """MuJoCo's own warnings (a model's deprecated attributes, printed to the terminal and to
    MUJOCO_LOG.TXT) kept to themselves while a model loads: the model is used as it is."""
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: None)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        mujoco.set_mju_user_warning(before)


def floor_geoms(mujoco, m) -> list[int]:
    """A compiled model's floor: the planes on its world body."""
    plane = int(mujoco.mjtGeom.mjGEOM_PLANE)
    return [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and int(m.geom_type[g]) == plane]


def touches(m, g, floors: list[int]) -> bool:
    """Whether geom g can collide with one of the `floors` (by contype and conaffinity); with
    no floor, whether it collides at all."""
    if not floors:
        return bool(m.geom_contype[g] or m.geom_conaffinity[g])
    return any((m.geom_contype[g] & m.geom_conaffinity[f]) or (m.geom_conaffinity[g] & m.geom_contype[f]) for f in floors)


def resolve(spec: str, base_dir: str | Path | None = None) -> Path:
    """The MJCF file a task's ``figure = "mjcf:..."`` names: ``mjcf:PATH`` (relative to the
    task's folder) or ``mjcf:PACKAGE:PATH`` (a file inside an installed package, e.g.
    ``mjcf:gymnasium:envs/mujoco/assets/hopper.xml``)."""
    body = spec[len("mjcf:"):] if spec.startswith("mjcf:") else spec
    if ":" in body and not re.match(r"^[A-Za-z]:[\\/]", body):
        package, rel = body.split(":", 1)
        found = importlib.util.find_spec(package)
        if found is None or not found.submodule_search_locations:
            raise InputError(f"figure {spec!r}: no installed package {package!r} (pip install {package})")
        path = Path(list(found.submodule_search_locations)[0]) / rel
    else:
        path = Path(body)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
    if not path.is_file():
        raise InputError(f"figure {spec!r}: no MJCF file {path}")
    return path


def _name(m, kind, i: int, fallback: str) -> str:
    import mujoco
    raw = mujoco.mj_id2name(m, kind, i) or fallback
    n = re.sub(r"[^A-Za-z0-9_]", "_", raw)
    if not re.match(r"^[A-Za-z_]", n):
        n = "_" + n
    return n + "_" if n in RESERVED else n


def _plane(v) -> np.ndarray:
    """MuJoCo's (x, y, z) as tumble's (x, y): the x-z plane."""
    return np.array([float(v[0]), float(v[2])])


class _Frames:
    """Each link's frame at the reference pose: origin and angle in the plane."""

    def __init__(self):
        self.origin: dict[int, np.ndarray] = {}
        self.angle: dict[int, float] = {}

    def local(self, body: int, world) -> list[float]:
        d = _plane(world) - self.origin[body]
        c, s = math.cos(self.angle[body]), math.sin(self.angle[body])
        return [c * d[0] + s * d[1], -s * d[0] + c * d[1]]


def import_mjcf(model: str | Path, *, name: str | None = None) -> str:
    """The figure (TOML source) of a planar MuJoCo model; ``PlanarityError`` if it is not one."""
    mujoco = _mujoco()
    path = Path(model)
    try:
        with quiet(mujoco):
            m = mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, FileNotFoundError) as e:
        raise InputError(f"{path}: MuJoCo cannot load it: {str(e).strip().splitlines()[0] if str(e).strip() else e}") from e
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)
    obj = mujoco.mjtObj
    SPHERE, CAPSULE, BOX = (int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                                             mujoco.mjtGeom.mjGEOM_BOX))
    jt = mujoco.mjtJoint
    jtype = {int(jt.mjJNT_FREE): "free joint", int(jt.mjJNT_BALL): "ball joint", int(jt.mjJNT_SLIDE): "slide",
             int(jt.mjJNT_HINGE): "hinge"}

    def joint_name(j):
        return _name(m, obj.mjOBJ_JOINT, j, f"joint{j}")

    def body_name(b):
        return _name(m, obj.mjOBJ_BODY, b, f"body{b}")

    def refuse(j, why):
        raise PlanarityError(f"{path.name} is not planar: joint '{joint_name(j)}' of body '{body_name(m.jnt_bodyid[j])}' "
                             f"{why}; tumble imports a root of slide x, slide z and hinge y, and one hinge about y "
                             f"per body below it")

    moving = [b for b in range(1, m.nbody) if m.body_jntnum[b] > 0 or m.body_parentid[b] != 0]
    roots = [b for b in moving if m.body_parentid[b] == 0]
    if len(roots) != 1:
        raise PlanarityError(f"{path.name} is not planar: it has {len(roots)} moving bodies on the world, not one")
    root = roots[0]

    def axis(j):
        return np.asarray(d.xaxis[j], dtype=float)

    # the root: slides along x and z, then the hinge about y
    rj = list(range(m.body_jntadr[root], m.body_jntadr[root] + m.body_jntnum[root]))
    slides: dict[str, tuple[int, float]] = {}
    hinge = None
    for j in rj:
        a = axis(j)
        if m.jnt_type[j] == jt.mjJNT_SLIDE and hinge is None:
            for k, key in ((0, "x"), (2, "z")):
                if abs(abs(a[k]) - 1) < AXIS_TOLERANCE and key not in slides:
                    slides[key] = (j, float(np.sign(a[k])))
                    break
            else:
                refuse(j, f"is a slide along ({a[0]:.3g}, {a[1]:.3g}, {a[2]:.3g}), not a second one along x or z")
        elif m.jnt_type[j] == jt.mjJNT_HINGE and hinge is None and abs(abs(a[1]) - 1) < AXIS_TOLERANCE:
            hinge = (j, -float(np.sign(a[1])))
        else:
            refuse(j, f"is a {jtype.get(int(m.jnt_type[j]), 'joint')} about ({a[0]:.3g}, {a[1]:.3g}, {a[2]:.3g})"
                      + (" after the root's hinge" if hinge is not None else ""))
    if len(slides) != 2 or hinge is None:
        raise PlanarityError(f"{path.name} is not planar: the root body '{body_name(root)}' needs slides along x and z "
                             f"and a hinge about y, it has {len(rj)} joints")
    for j in rj:
        for what, v in (("armature", m.dof_armature[m.jnt_dofadr[j]]), ("damping", m.dof_damping[m.jnt_dofadr[j]]),
                        ("stiffness", m.jnt_stiffness[j])):
            if v != 0:
                refuse(j, f"has {what} {v:g} (a root joint's must be 0)")
    for b in moving:
        if b == root:
            continue
        if m.body_jntnum[b] == 0:
            raise PlanarityError(f"{path.name}: body '{body_name(b)}' has no joint (welded bodies are not imported)")
        if m.body_jntnum[b] != 1:
            refuse(m.body_jntadr[b] + 1, "is a second joint of its body")
        j = m.body_jntadr[b]
        a = axis(j)
        if m.jnt_type[j] != jt.mjJNT_HINGE or abs(abs(a[1]) - 1) >= AXIS_TOLERANCE:
            refuse(j, f"is a {jtype.get(int(m.jnt_type[j]), 'joint')} about ({a[0]:.3g}, {a[1]:.3g}, {a[2]:.3g})")

    if m.neq or m.ntendon:
        raise PlanarityError(f"{path.name}: equality constraints and tendons are not imported")

    floors = floor_geoms(mujoco, m)

    def touches_floor(g):
        return touches(m, g, floors)

    # link frames at the reference pose
    frames = _Frames()
    lengths: dict[int, float] = {}
    for b in moving:
        j = hinge[0] if b == root else m.body_jntadr[b]
        o = _plane(d.xanchor[j])
        frames.origin[b] = o
        far = None
        for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
            if int(m.geom_type[g]) != CAPSULE:
                continue
            c, ax, h = _plane(d.geom_xpos[g]), np.asarray(d.geom_xmat[g]).reshape(3, 3)[:, 2], float(m.geom_size[g][1])
            ends = [c + h * _plane(ax), c - h * _plane(ax)]
            dist = [float(np.linalg.norm(e - o)) for e in ends]
            if abs(dist[0] - dist[1]) < 1e-9:
                far = max(ends, key=lambda e: (round(float(e[1]), 9), round(float(e[0]), 9)))
            else:
                far = ends[int(np.argmax(dist))]
            break
        if far is None or np.linalg.norm(far - o) < 1e-9:
            com = _plane(d.xipos[b])
            far = com if np.linalg.norm(com - o) > 1e-9 else o + np.array([MIN_LENGTH, 0.0])
        v = far - o
        frames.angle[b] = math.atan2(v[1], v[0])
        lengths[b] = max(float(np.linalg.norm(v)), MIN_LENGTH)

    names_used: set[str] = set()

    def unique(n: str) -> str:
        base, k = n, 2
        while n in names_used:
            n = f"{base}_{k}"
            k += 1
        names_used.add(n)
        return n

    # the joints keep MuJoCo's names, the links take their bodies' unless a joint has it
    joint_names = {b: unique(joint_name(m.body_jntadr[b]) if joint_name(m.body_jntadr[b]) not in RESERVED
                             else joint_name(m.body_jntadr[b]) + "_joint") for b in moving if b != root}
    link_names = {b: unique(body_name(b) if body_name(b) not in names_used else body_name(b) + "_body") for b in moving}
    # each body's origin is a point ([mjcf.points] maps the body's name to it)
    origin_points = {b: unique(body_name(b) + "_origin") for b in moving}
    mj_points: list[tuple[str, str]] = []  # (MuJoCo body or site, figure point)

    # motors: one per joint, on the joint
    motors: dict[int, float | None] = {}
    notes: list[str] = []
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            raise PlanarityError(f"{path.name}: actuator {a} does not drive a joint (only joint motors are imported)")
        if (m.actuator_gaintype[a] != mujoco.mjtGain.mjGAIN_FIXED or m.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_NONE
                or m.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE):
            raise PlanarityError(f"{path.name}: actuator {a} is not a motor (gain fixed, no bias, no dynamics)")
        j = int(m.actuator_trnid[a][0])
        if j in rj:
            refuse(j, "has a motor (tumble's root is unactuated)")
        if j in motors:
            refuse(j, "has two motors")
        gear = abs(float(m.actuator_gear[a][0])) * float(m.actuator_gainprm[a][0])
        lim = None
        if m.actuator_ctrllimited[a]:
            lo, hi = (float(v) for v in m.actuator_ctrlrange[a])
            lim = gear * max(abs(lo), abs(hi))
            if lo != -hi:
                notes.append(f"{joint_name(j)}'s control range [{lo:g}, {hi:g}] is not symmetric: its torque limit is the larger side")
        if m.actuator_forcelimited[a]:
            lo, hi = (float(v) for v in m.actuator_forcerange[a])
            f = abs(float(m.actuator_gear[a][0])) * max(abs(lo), abs(hi))
            lim = f if lim is None else min(lim, f)
        motors[j] = lim

    out: list[str] = []
    w = out.append

    def num(v: float) -> str:
        return repr(float(v)) if v != 0 else "0.0"

    def pair(p) -> str:
        return f"[{num(p[0])}, {num(p[1])}]"

    gravity = np.asarray(m.opt.gravity, dtype=float)
    if abs(gravity[0]) > 0 or abs(gravity[1]) > 0 or abs(gravity[2] + 9.81) > 1e-12:
        notes.append(f"the model's gravity is ({gravity[0]:g}, {gravity[1]:g}, {gravity[2]:g}); tumble's is 9.81 m/s^2 down")
    skipped = sorted({mujoco.mjtGeom(int(m.geom_type[g])).name[len("mjGEOM_"):].lower() for b in moving
                      for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])
                      if int(m.geom_type[g]) not in (CAPSULE, SPHERE,
                                                BOX) and touches_floor(g)})
    if skipped:
        notes.append("geoms of type " + ", ".join(skipped) + " give no contact points")

    fig_name = name or re.sub(r"[^A-Za-z0-9_-]", "-", m.names[:m.names.index(b"\0")].decode() or path.stem) or path.stem
    w(f"# Imported from {path.name} by `tumble import-mjcf` (MuJoCo {mujoco.__version__}): docs/mujoco.md.")
    w("# MuJoCo's x-z plane is the figure's x-y plane; every link's frame is at its hinge and points,")
    w("# at the model's reference pose, along its first capsule. [mjcf] maps MuJoCo's joints to the")
    w("# figure's coordinates: qpos = qpos0 + sign * (coordinate - offset).")
    for n in notes:
        w(f"# Note: {n}.")
    w("")
    w(f"name = {fig_name!r}".replace("'", '"'))
    w(f'description = "{path.name} (MuJoCo), imported: {len(moving)} links, {len(moving) - 1} hinges"')
    w("")
    w("[root]")
    w(f'link = "{link_names[root]}"')
    w('kind = "free"')
    w("")
    order = [root] + [b for b in moving if b != root]
    for b in order:
        I = np.asarray(d.ximat[b]).reshape(3, 3) @ np.diag(m.body_inertia[b]) @ np.asarray(d.ximat[b]).reshape(3, 3).T
        if not m.body_mass[b] > 0:
            raise PlanarityError(f"{path.name}: body '{body_name(b)}' has no mass")
        w("[[link]]")
        w(f'name = "{link_names[b]}"')
        w(f"length = {num(lengths[b])}")
        w(f"mass = {num(m.body_mass[b])}")
        w(f"com = {pair(frames.local(b, d.xipos[b]))}")
        w(f"inertia = {num(I[1, 1])}")
        w("")

    # the map from MuJoCo's coordinates to the figure's
    jmap: list[tuple[str, str, float, float, float]] = []  # (mujoco joint, coordinate, sign, offset, qpos0)
    (jx, sx), (jz, sz) = slides["x"], slides["z"]
    o = frames.origin[root]
    jmap.append((joint_name(jx), "x", sx, float(o[0]), float(m.qpos0[m.jnt_qposadr[jx]])))
    jmap.append((joint_name(jz), "y", sz, float(o[1]), float(m.qpos0[m.jnt_qposadr[jz]])))
    jmap.append((joint_name(hinge[0]), "theta", hinge[1], frames.angle[root], float(m.qpos0[m.jnt_qposadr[hinge[0]]])))
    for b in order[1:]:
        j = m.body_jntadr[b]
        jn = joint_names[b]
        sign = -float(np.sign(axis(j)[1]))
        parent = int(m.body_parentid[b])
        offset = frames.angle[b] - frames.angle[parent]
        q0 = float(m.qpos0[m.jnt_qposadr[j]])

        def native(v, sign=sign, offset=offset, q0=q0):
            return offset + sign * (float(v) - q0)

        jmap.append((joint_name(j), jn, sign, offset, q0))
        w("[[joint]]")
        w(f'name = "{jn}"')
        w(f'parent = "{link_names[parent]}"')
        w(f'child = "{link_names[b]}"')
        w(f"at = {pair(frames.local(parent, d.xanchor[j]))}")
        if j in motors and motors[j] is not None:
            w(f"torque_limit = {num(motors[j])}")
        if m.jnt_limited[j]:
            lo, hi = sorted((native(m.jnt_range[j][0]), native(m.jnt_range[j][1])))
            w(f"limits = [{num(lo)}, {num(hi)}]")
        dof = m.jnt_dofadr[j]
        if m.dof_armature[dof]:
            w(f"armature = {num(m.dof_armature[dof])}")
        if m.dof_damping[dof]:
            w(f"damping = {num(m.dof_damping[dof])}")
        if m.jnt_stiffness[j]:
            w(f"stiffness = {num(m.jnt_stiffness[j])}")
            w(f"spring_angle = {num(native(m.qpos_spring[m.jnt_qposadr[j]]))}")
        w("")

    # points: every body's origin, every site, the contact points of the geoms that touch the floor
    geoms: list[tuple[str, list[str]]] = []

    def point(n: str, b: int, world, contact: bool, named: bool = False) -> str:
        n = n if named else unique(n)
        w("[[point]]")
        w(f'name = "{n}"')
        w(f'link = "{link_names[b]}"')
        w(f"at = {pair(frames.local(b, world))}")
        if contact:
            w("contact = true")
        w("")
        return n

    for b in order:
        mj_points.append((body_name(b), point(origin_points[b], b, d.xpos[b], False, named=True)))
    for s in range(m.nsite):
        b = int(m.site_bodyid[s])
        if b in frames.origin:
            site = _name(m, obj.mjOBJ_SITE, s, f"site{s}")
            mj_points.append((site, point(site, b, d.site_xpos[s], False)))
    # every capsule, sphere and box in the plane, for drawing (the figure's [mjcf] shapes)
    shapes: list[str] = []
    for b in order:
        for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
            c3, R, size, t = np.asarray(d.geom_xpos[g]), np.asarray(d.geom_xmat[g]).reshape(3, 3), m.geom_size[g], int(m.geom_type[g])
            if t in (CAPSULE, SPHERE):
                h = float(size[1]) if t == CAPSULE else 0.0
                ends = [frames.local(b, c3 + s * h * R[:, 2]) for s in (1.0, -1.0)]
                shapes.append(f'{{ link = "{link_names[b]}", a = {pair(ends[0])}, b = {pair(ends[1])}, r = {num(size[0])} }}')
            elif t == BOX:
                corners = [frames.local(b, c3 + R @ (np.array(k) * size)) for k in ((1, 0, 1), (1, 0, -1), (-1, 0, -1), (-1, 0, 1))]
                shapes.append(f'{{ link = "{link_names[b]}", poly = [' + ", ".join(pair(p) for p in corners) + "] }")
    for b in order:
        for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
            if not touches_floor(g):
                continue
            gname = _name(m, obj.mjOBJ_GEOM, g, f"geom{g}")
            c3, R = np.asarray(d.geom_xpos[g]), np.asarray(d.geom_xmat[g]).reshape(3, 3)
            c, size = _plane(c3), m.geom_size[g]
            pts: list[tuple[str, np.ndarray]] = []
            t = int(m.geom_type[g])
            if t == CAPSULE and np.linalg.norm(_plane(R[:, 2])) * size[1] > 1e-9:
                r, h = float(size[0]), float(size[1])
                for k, sgn in ((1, 1.0), (2, -1.0)):
                    e = c + sgn * h * _plane(R[:, 2])
                    u = (e - c) / np.linalg.norm(e - c)
                    n = np.array([-u[1], u[0]])
                    pts += [(f"{gname}_tip{k}", e + r * u), (f"{gname}_tip{k}_l", e + r * n), (f"{gname}_tip{k}_r", e - r * n)]
            elif t in (CAPSULE, SPHERE):
                r = float(size[0])
                pts += [(f"{gname}_{k}", c + r * np.array(v)) for k, v in
                        (("low", (0, -1)), ("high", (0, 1)), ("front", (1, 0)), ("back", (-1, 0)))]
            elif t == BOX:
                seen: list[np.ndarray] = []
                for corner in ((sx_, sy_, sz_) for sx_ in (-1, 1) for sy_ in (-1, 1) for sz_ in (-1, 1)):
                    p = _plane(c3 + R @ (np.array(corner) * size))
                    if not any(np.allclose(p, q, atol=1e-9) for q in seen):
                        seen.append(p)
                pts += [(f"{gname}_corner{k + 1}", p) for k, p in enumerate(seen)]
            if pts:
                names = [point(n, b, np.array([p[0], 0.0, p[1]]), True) for n, p in pts]
                geoms.append((gname, names))

    w("[mjcf]")
    w(f'model = "{path.name}"')
    w(f"timestep = {num(m.opt.timestep)}")
    w("# the geoms in each link's frame, for drawing: capsules (a sphere's ends coincide) and boxes")
    w("shapes = [")
    for sh in shapes:
        w(f"  {sh},")
    w("]")
    w("")
    w("# qpos = qpos0 + sign * (coordinate - offset)")
    w("[mjcf.joints]")
    for mj, coord, sign, offset, q0 in jmap:
        w(f'{mj} = {{ coord = "{coord}", sign = {num(sign)}, offset = {num(offset)}, qpos0 = {num(q0)} }}')
    w("")
    w("# each body's origin and each site as a point of the figure")
    w("[mjcf.points]")
    for mj, pname in mj_points:
        w(f'{mj} = "{pname}"')
    w("")
    w("# each geom's contact points")
    w("[mjcf.geoms]")
    for gname, names in geoms:
        w(f"{gname} = [" + ", ".join(f'"{n}"' for n in names) + "]")
    return "\n".join(out) + "\n"
