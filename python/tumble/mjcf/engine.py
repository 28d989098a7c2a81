"""The MuJoCo engine: a task's stages simulated by MuJoCo itself, one ``mujoco.rollout`` per
stage, its prune clauses checked at every step in the core (docs/mujoco.md).

A copy of the task's model is prepared once (``prepared_spec``): the servos of the task's
``[servo]`` become MuJoCo position servos over the model's motors (the target is what the
search draws, the torque is clipped to the motor's range), warm starts are disabled (a
state alone then decides the next, so a plan replays bit for bit from its states), and
sensors are added for what a task's variables read: every body's and site's position and
velocity, the model's centre of mass, its velocity and angular momentum, each actuated joint's
actuator torque, and, for every geom that can touch the floor, whether it does. A state's
observation is ``[qpos | qvel | sensors]``; ``sources`` says which column each task variable
reads.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np

from tumble.errors import InputError
from tumble.mjcf.importer import _mujoco, floor_geoms, quiet, resolve, touches

#: Names the task language gives stage and search quantities, and their sources.
GENERIC = {"depth": "depth", "t": "time", "stage.t": "stage_t", "stage.last": "stage_last", "remaining": "remaining"}
#: A joint without limits, for `.beyond`.
UNLIMITED = 1e300


def model_path(task) -> Path:
    """The MJCF file a task's figure names (``figure = "mjcf:..."``)."""
    spec = tomllib.loads(task.source).get("figure", "")
    if not (isinstance(spec, str) and spec.startswith("mjcf:")):
        raise InputError(f"task '{task.name}': the MuJoCo engine needs figure = \"mjcf:MODEL.xml\", not {spec!r}")
    base = None if task.file.startswith("<") else Path(task.file).parent
    return resolve(spec, base)


def prepared_spec(task):
    """The task's model with tumble's servos and sensors (an ``mujoco.MjSpec``), and the
    layout of what the sensors give: {kind: {name: first column of sensordata}}."""
    mujoco = _mujoco()
    with quiet(mujoco):  # a model's deprecated attributes: used as they are
        spec = mujoco.MjSpec.from_file(str(model_path(task)))
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_WARMSTART)
    kp, kd = task.gains
    if kp is None:
        raise InputError(f"task '{task.name}': the MuJoCo engine draws servo targets: give [servo] kp and kd")
    kd = kd or 0.0
    with quiet(mujoco):
        model = spec.compile()
    for a, act in enumerate(spec.actuators):
        g = float(model.actuator_gear[a][0]) * float(model.actuator_gainprm[a][0])
        if g == 0:
            raise InputError(f"task '{task.name}': actuator {a} has no gear")
        lo, hi = (float(v) for v in model.actuator_ctrlrange[a]) if model.actuator_ctrllimited[a] else (-math.inf, math.inf)
        # force = kp/g (ctrl - g q) - kd/g^2 (g qdot): the joint torque g force = kp (target - q) - kd qdot
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        gain = np.zeros(10)
        gain[0] = kp / g
        bias = np.zeros(10)
        bias[1], bias[2] = -kp / g**2, -kd / g**2
        act.gainprm = gain
        act.biasprm = bias
        if math.isfinite(lo):
            # the motor's force range, which the old gain of 1 made its control range
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = np.array([lo, hi]) * float(model.actuator_gainprm[a][0])
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    layout: dict[str, dict[str, int]] = {"pos": {}, "vel": {}, "com": {}, "comvel": {}, "angmom": {}, "torque": {}, "contact": {}}
    col = 0

    def add(kind, name, type_, objtype, objname, dim, **kw):
        nonlocal col
        s = spec.add_sensor(type=type_, objtype=objtype, objname=objname, name=f"tumble.{kind}.{name}", **kw)
        layout[kind][name] = col
        col += dim
        return s

    for b in range(1, model.nbody):
        name = mujoco.mj_id2name(model, O.mjOBJ_BODY, b)
        if name:
            add("pos", name, S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, name, 3)
            add("vel", name, S.mjSENS_FRAMELINVEL, O.mjOBJ_XBODY, name, 3)
    for s in range(model.nsite):
        name = mujoco.mj_id2name(model, O.mjOBJ_SITE, s)
        if name:
            add("pos", name, S.mjSENS_FRAMEPOS, O.mjOBJ_SITE, name, 3)
            add("vel", name, S.mjSENS_FRAMELINVEL, O.mjOBJ_SITE, name, 3)
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0 and model.body_jntnum[b] > 0]
    root = mujoco.mj_id2name(model, O.mjOBJ_BODY, roots[0]) if len(roots) == 1 else None
    if root:
        add("com", "com", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, root, 3)
        add("comvel", "com", S.mjSENS_SUBTREELINVEL, O.mjOBJ_BODY, root, 3)
        add("angmom", "L", S.mjSENS_SUBTREEANGMOM, O.mjOBJ_BODY, root, 3)
    for a in range(model.nu):
        j = int(model.actuator_trnid[a][0])
        name = mujoco.mj_id2name(model, O.mjOBJ_JOINT, j)
        if name and name not in layout["torque"]:
            add("torque", name, S.mjSENS_JOINTACTFRC, O.mjOBJ_JOINT, name, 1)
    floors = floor_geoms(mujoco, model)[:1]  # the contact sensors are against the first floor
    if floors:
        floor = mujoco.mj_id2name(model, O.mjOBJ_GEOM, floors[0])
        for g in range(model.ngeom):
            name = mujoco.mj_id2name(model, O.mjOBJ_GEOM, g)
            if model.geom_bodyid[g] == 0 or not name or not floor:
                continue
            if touches(model, g, floors):
                s = add("contact", name, S.mjSENS_CONTACT, O.mjOBJ_GEOM, name, 1, reftype=O.mjOBJ_GEOM, refname=floor)
                s.intprm[0] = 1  # the number of contacts found
                s.intprm[2] = 1
    return spec, layout


class MujocoEngine:
    """A task's stages run by MuJoCo: what the core's foreign engine calls (``start``,
    ``rollout_flat``) and how it reads the results (``sources``, ``controls``, ``contacts``,
    ``nstate``, ``nobs``)."""

    def __init__(self, task):
        mujoco = _mujoco()
        from mujoco import rollout

        self._mujoco, self._rollout = mujoco, rollout
        self.task = task
        self.spec, layout = prepared_spec(task)
        # the model as its XML says it, so that what `tumble export --to mujoco` writes is the
        # very model the plan was made with (XML prints numbers to its own precision)
        with quiet(mujoco):
            self.xml = self.spec.to_xml()
            try:
                self.model = mujoco.MjModel.from_xml_string(self.xml)
            except ValueError:  # assets beside the model file (meshes): its compiled form
                self.model, self.xml = self.spec.compile(), None
        self.data = mujoco.MjData(self.model)
        m = self.model
        if m.nq != m.nv:
            raise InputError(f"task '{task.name}': the MuJoCo engine runs planar imported models (nq = nv), got nq {m.nq}, nv {m.nv}")
        self._full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.nstate = mujoco.mj_stateSize(m, self._full)
        nq, nv = m.nq, m.nv
        off = nq + nv  # sensors start here in an observation
        self.nobs = off + m.nsensordata
        fig = tomllib.loads(task.figure.source)["mjcf"]
        O = mujoco.mjtObj
        joint_ids = {mujoco.mj_id2name(m, O.mjOBJ_JOINT, j): j for j in range(m.njnt)}
        coord_names = task.figure.coord_names
        base = len(coord_names) - len(task.figure.joint_names)
        native_joint = {name: coord_names.index(e["coord"]) - base for name, e in fig["joints"].items()
                        if coord_names.index(e["coord"]) >= base}
        sources: list = []
        for var in task.variables:
            sources.append(self._source(var, layout, joint_ids, native_joint, off))
        self.sources = json.dumps(sources)
        actuated = [mujoco.mj_id2name(m, O.mjOBJ_JOINT, int(m.actuator_trnid[a][0])) for a in range(m.nu)]
        self.controls = [native_joint[n] for n in actuated]
        # per control, how the core turns the figure's target into it: qpos0 + sign (t - offset)
        self._ctrl_map = [(fig["joints"][n]["qpos0"], fig["joints"][n]["sign"], fig["joints"][n]["offset"]) for n in actuated]
        point_geom = {p: g for g, pts in fig.get("geoms", {}).items() for p in pts}
        self.contacts = [off + layout["contact"][point_geom[p]] if point_geom.get(p) in layout["contact"] else None
                         for p in task.figure.contact_names]

    def _source(self, var: str, layout, joint_ids, native_joint, off):
        m = self.model
        if var in GENERIC:
            return GENERIC[var]
        name, _, field = var.rpartition(".")
        if field == "contact":  # a geom's (a joint or body may share its name)
            return {"positive": off + layout["contact"][name]} if name in layout["contact"] else None
        if var in joint_ids:
            return {"col": int(m.jnt_qposadr[joint_ids[var]])}
        if name in joint_ids:
            j = joint_ids[name]
            qa, da = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
            if field == "v":
                return {"col": m.nq + da}
            if field == "target" and name in native_joint:
                return {"target": native_joint[name]}
            if field == "dtarget" and name in native_joint:
                return {"dtarget": native_joint[name]}
            if field == "torque" and name in layout["torque"]:
                return {"col": off + layout["torque"][name]}
            if field == "beyond":
                lo, hi = (float(v) for v in m.jnt_range[j]) if m.jnt_limited[j] else (-UNLIMITED, UNLIMITED)
                return {"beyond": {"col": qa, "lo": lo, "hi": hi}}
            return None
        axis = {"x": 0, "y": 1, "z": 2}
        if name == "com" and "com" in layout["com"]:
            if field in axis:
                return {"col": off + layout["com"]["com"] + axis[field]}
            if field in ("vx", "vy", "vz"):
                return {"col": off + layout["comvel"]["com"] + axis[field[1]]}
            if field in ("dx", "dy", "dz"):
                return {"delta": off + layout["com"]["com"] + axis[field[1]]}
            return None
        if name == "L" and field in axis and "L" in layout["angmom"]:
            return {"col": off + layout["angmom"]["L"] + axis[field]}
        if name in layout["pos"]:
            if field in axis:
                return {"col": off + layout["pos"][name] + axis[field]}
            if field == "clearance":  # above the floor plane, z = 0
                return {"col": off + layout["pos"][name] + 2}
            if field in ("vx", "vy", "vz"):
                return {"col": off + layout["vel"][name] + axis[field[1]]}
            if field in ("dx", "dy", "dz"):
                return {"delta": off + layout["pos"][name] + axis[field[1]]}
            return None
        return None

    def ctrl(self, targets) -> np.ndarray:
        """The controls of a row of the figure's servo targets, as the core computes them."""
        return np.array([q0 + sign * (targets[n] - off) for n, (q0, sign, off) in zip(self.controls, self._ctrl_map)])

    def start(self, qpos, qvel):
        mj, m, d = self._mujoco, self.model, self.data
        mj.mj_resetData(m, d)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        mj.mj_forward(m, d)
        state = np.empty(self.nstate)
        mj.mj_getState(m, d, state, self._full)
        return state, np.concatenate([d.qpos, d.qvel, d.sensordata])

    def rollout(self, state, ctrl):
        """``steps`` states after the steps holding each row of ``ctrl`` (steps x nu), and the
        observation of each: one ``mujoco.rollout`` of steps + 1 steps (a step's sensors are
        of the state it starts from, so the last state's come from one step more)."""
        m = self.model
        ctrl = np.asarray(ctrl, dtype=np.float64).reshape(-1, m.nu)
        steps = len(ctrl)
        ctrl = np.vstack([ctrl, ctrl[-1:]]) if steps else ctrl
        states, sensors = self._rollout.rollout(m, self.data, state[None, :], ctrl[None, :, :], nstep=steps + 1)
        states, sensors = states[0, :steps], sensors[0, 1:steps + 1]
        nq, nv = m.nq, m.nv
        obs = np.concatenate([states[:, 1:1 + nq], states[:, 1 + nq:1 + nq + nv], sensors], axis=1)
        # a step MuJoCo found unstable resets the state: make it a fault
        t = np.concatenate([[state[0]], states[:, 0]])
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if len(bad):
            obs[bad[0]:] = np.nan
        return states, obs

    def rollout_flat(self, state, ctrl, steps):
        states, obs = self.rollout(np.asarray(state), np.asarray(ctrl).reshape(steps, self.model.nu))
        return np.ascontiguousarray(states).ravel(), np.ascontiguousarray(obs).ravel()


