"""A motion for MuJoCo alone: ``tumble export MOTION --to mujoco -o DIR`` (docs/mujoco.md).

DIR gets ``model.xml`` (for a motion planned on the MuJoCo engine: the model it was planned
with, tumble's servos and sensors included), ``qpos.npy`` and ``qvel.npy`` (one row per MuJoCo
step, the first the start) and, for a MuJoCo-planned motion, ``ctrl.npy`` (one row per step:
what each step held). Loading model.xml with plain ``mujoco``, setting qpos and qvel from the
first rows and stepping with the rows of ctrl gives qpos.npy again, bit for bit. A motion planned
on the native engine has no MuJoCo steps: its export is kinematic (qpos and qvel per frame, in
the imported model's joints, and the model) and ``export.json`` says so.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np

from tumble.errors import InputError


def _joint_map(task):
    src = tomllib.loads(task.figure.source)
    if "mjcf" not in src:
        raise InputError(f"motion of figure '{task.figure.name}': --to mujoco is for a figure imported from a "
                         f"MuJoCo model (figure = \"mjcf:...\"); --to mjcf writes any figure as a model")
    return src["mjcf"]["joints"]


def to_mujoco_dir(motion, out: Path) -> Path:
    from tumble import _core
    from tumble.mjcf.engine import MujocoEngine
    from tumble.task import rebuild

    import mujoco

    task = motion.task
    jm = _joint_map(task)
    coords = task.figure.coord_names
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    eng = MujocoEngine(task if task.engine == "mujoco" else rebuild(task, engine="mujoco"))
    m = eng.model
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]

    def qpos_of(q, qd):
        qpos = np.array([jm[n]["qpos0"] + jm[n]["sign"] * (q[coords.index(jm[n]["coord"])] - jm[n]["offset"]) for n in names])
        qvel = np.array([jm[n]["sign"] * qd[coords.index(jm[n]["coord"])] for n in names])
        return qpos, qvel

    info = {"format": "tumble-mujoco-export", "mujoco": mujoco.__version__, "timestep": float(m.opt.timestep),
            "task": task.name, "engine": task.engine, "joints": names}
    if eng.xml is None:
        raise InputError(f"{task.name}: the model has assets beside its file; its XML cannot be written alone")
    (out / "model.xml").write_text(eng.xml)
    if task.engine == "mujoco":
        # the plan's stages again, on the model written: each step's control from its targets
        r = _core.replay(task, json.dumps(motion.inputs), engine=eng)
        steps = len(r["t"]) - 1
        ctrl = np.array([eng.ctrl(row) for row in r["targets"][:steps]]).reshape(steps, m.nu)
        d = mujoco.MjData(m)
        state, _ = eng.start(*qpos_of(r["q"][0], r["qd"][0]))
        mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        qpos, qvel = [d.qpos.copy()], [d.qvel.copy()]
        for row in ctrl:
            d.ctrl[:] = row
            mujoco.mj_step(m, d)
            qpos.append(d.qpos.copy())
            qvel.append(d.qvel.copy())
        qpos, qvel = np.array(qpos), np.array(qvel)
        # the export is the plan: the motion's own states, to the rounding of its coordinates
        planned = np.array([qpos_of(q, qd)[0] for q, qd in zip(r["q"], r["qd"])])
        if np.abs(planned - qpos).max() > 1e-9:
            raise InputError(f"{task.name}: plain MuJoCo {mujoco.__version__} does not reproduce the plan "
                             f"(off by {np.abs(planned - qpos).max():.3g}): was it planned with another MuJoCo?")
        np.save(out / "ctrl.npy", ctrl)
        info.update(kind="dynamic", steps=steps)
    else:
        rows = [qpos_of(q, qd) for q, qd in zip(motion.q, motion.qd)]
        qpos, qvel = np.array([a for a, _ in rows]), np.array([b for _, b in rows])
        info.update(kind="kinematic", frames=len(rows), fps=motion.fps,
                    note="planned on the native engine: qpos and qvel per frame, no controls MuJoCo could step")
    np.save(out / "qpos.npy", qpos)
    np.save(out / "qvel.npy", qvel)
    (out / "export.json").write_text(json.dumps(info, indent=1) + "\n")
    return out
