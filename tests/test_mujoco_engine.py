"""The MuJoCo engine (issue 14): a task on an imported model simulated by MuJoCo itself, one
``mujoco.rollout`` per stage, its variables MuJoCo's own, deterministic for a seed, replayed bit
for bit, and the same stages in plain MuJoCo give the same states."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import tumble

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("gymnasium")

from tumble.mjcf.engine import MujocoEngine, prepared_spec  # noqa: E402

TASK = """
name = "hopper-stand-mj"
figure = "mjcf:gymnasium:envs/mujoco/assets/hopper.xml"
terrain = "flat"
duration = 0.6
score = "torso.z + depth"
[servo]
kp = 300.0
kd = 30.0
[start]
qpos = { rootz = 1.23, thigh_joint = -0.2 }
[search]
stage = 0.1
[inputs]
thigh_joint = [-0.6, 0.0]
leg_joint = [-0.6, 0.0]
foot_joint = [-0.4, 0.4]
[prune]
fell = "torso_geom.contact or thigh_geom.contact or torso.z < 1.0"
"""


@pytest.fixture
def task(tmp_path):
    f = tmp_path / "stand.toml"
    f.write_text(TASK)
    return tumble.load_task(f)


def test_an_imported_figures_task_runs_on_mujoco_at_the_models_step(task):
    assert task.engine == "mujoco" and task.dt == 0.002
    native = tumble.load_task(task.file, engine="native")
    assert native.engine == "native" and native.dt == 0.001


def test_a_plan_is_deterministic_and_replays_bit_for_bit(task, tmp_path):
    a = tumble.plan(task, seed=4)
    b = tumble.plan(task, seed=4)
    assert a.status == "complete" and a.inputs == b.inputs
    assert a.motion.meta["task"]["engine"] == "mujoco"
    out = tmp_path / "m.json"
    a.motion.save(out)
    r = subprocess.run([sys.executable, "-m", "tumble", "replay", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_variables_are_mujocos_and_plain_mujoco_gives_the_same_states(task):
    """Every step the search checked: its MuJoCo-named variables equal what plain MuJoCo
    computes at that state, and stepping the plan's controls in plain MuJoCo from the start
    reproduces the motion's coordinates."""
    seen = []
    p = tumble.plan(task, seed=2, prune=[lambda v: seen.append(dict(v)) or False])
    assert p.status == "complete" and seen
    eng = MujocoEngine(task)
    m = eng.model
    d = mujoco.MjData(m)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    for v in seen[::17]:
        d.qpos[:] = [v[n] for n in names]
        d.qvel[:] = [v[n + ".v"] for n in names]
        mujoco.mj_forward(m, d)
        assert v["torso.z"] == d.xpos[torso][2]
        assert v["com.x"] == pytest.approx(d.subtree_com[1][0], abs=1e-12)
    # the controls each step held: the targets as MuJoCo's angles (the servo's ctrl)
    r = tumble._core.replay(task, json.dumps(p.inputs), engine=eng)
    steps = len(r["t"]) - 1
    targets = r["targets"][:steps]
    import tomllib

    jm = tomllib.loads(task.figure.source)["mjcf"]["joints"]
    ctrl = np.array([[jm[n]["qpos0"] + jm[n]["sign"] * (row[k] - jm[n]["offset"]) for k, n in
                      enumerate(["thigh_joint", "leg_joint", "foot_joint"])] for row in targets])
    state0, _ = eng.start(_qpos0(task, names, jm), np.zeros(m.nv))
    d2 = mujoco.MjData(m)
    mujoco.mj_setState(m, d2, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    qpos = []
    for row in ctrl:
        d2.ctrl[:] = row
        mujoco.mj_step(m, d2)
        qpos.append(d2.qpos.copy())
    coords = task.figure.coord_names
    got = np.array([[jm[n]["qpos0"] + jm[n]["sign"] * (q[coords.index(jm[n]["coord"])] - jm[n]["offset"]) for n in names]
                    for q in r["q"][1:]])
    # (the motion keeps the figure's coordinates: MuJoCo's, mapped there and back, to rounding)
    assert np.abs(np.array(qpos) - got).max() < 1e-12


def _qpos0(task, names, jm):
    coords = task.figure.coord_names
    q0 = task.q0
    return np.array([jm[n]["qpos0"] + jm[n]["sign"] * (q0[coords.index(jm[n]["coord"])] - jm[n]["offset"]) for n in names])


def test_a_variable_mujoco_cannot_give_is_refused_by_name(tmp_path):
    f = tmp_path / "ke.toml"
    f.write_text(TASK.replace('score = "torso.z + depth"', 'score = "KE + depth"'))
    with pytest.raises(tumble.InputError, match="'KE' is not available on the mujoco engine"):
        tumble.plan(tumble.load_task(f), seed=1, trials=5)


def test_the_same_task_plans_on_the_native_engine(task):
    p = tumble.plan(tumble.load_task(task.file, engine="native"), seed=1)
    assert p.status == "complete" and p.motion.meta["task"]["engine"] == "native"


def test_the_servos_are_tumbles_pd_law_clipped_at_the_motors_range(task):
    """The prepared model's actuators apply kp (target - q) - kd qdot at each joint, the
    target being the control, clipped to the motor's torque (gear x its control range)."""
    spec, _ = prepared_spec(task)
    m = spec.compile()
    d = mujoco.MjData(m)
    kp, kd = task.gains
    rng = np.random.default_rng(5)
    clipped = 0
    for _ in range(20):
        d.qpos[:] = m.qpos0 + rng.uniform(-0.3, 0.3, m.nq)
        d.qvel[:] = rng.normal(0, 2, m.nv)
        d.ctrl[:] = rng.uniform(-0.5, 0.5, m.nu)
        mujoco.mj_forward(m, d)
        for a in range(m.nu):
            j = m.actuator_trnid[a][0]
            q, qd = d.qpos[m.jnt_qposadr[j]], d.qvel[m.jnt_dofadr[j]]
            raw = kp * (d.ctrl[a] - q) - kd * qd
            clipped += abs(raw) > 200.0
            want = np.clip(raw, -200.0, 200.0)
            assert d.qfrc_actuator[m.jnt_dofadr[j]] == pytest.approx(want, rel=1e-12, abs=1e-9)
    assert 0 < clipped < 60  # both sides of the clip were tried


REPLAY_IN_PLAIN_MUJOCO = """
import sys
import mujoco
import numpy as np
d = sys.argv[1]
m = mujoco.MjModel.from_xml_path(d + "/model.xml")
data = mujoco.MjData(m)
qpos, qvel, ctrl = (np.load(f"{d}/{n}.npy") for n in ("qpos", "qvel", "ctrl"))
data.qpos[:], data.qvel[:] = qpos[0], qvel[0]
rows = [data.qpos.copy()]
for c in ctrl:
    data.ctrl[:] = c
    mujoco.mj_step(m, data)
    rows.append(data.qpos.copy())
assert "tumble" not in sys.modules
print("identical" if np.array_equal(np.array(rows), qpos) else "differs")
"""


def test_export_to_mujoco_replays_in_plain_mujoco_bit_for_bit(task, tmp_path):
    p = tumble.plan(task, seed=3)
    motion = tmp_path / "m.json"
    p.motion.save(motion)
    out = tmp_path / "mj"
    r = subprocess.run([sys.executable, "-m", "tumble", "export", str(motion), "--to", "mujoco", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    info = json.loads((out / "export.json").read_text())
    assert info["kind"] == "dynamic" and info["steps"] == round(0.6 / 0.002)
    assert np.load(out / "qpos.npy").shape == (info["steps"] + 1, 6)
    r = subprocess.run([sys.executable, "-c", REPLAY_IN_PLAIN_MUJOCO, str(out)], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.stdout.strip() == "identical", r.stdout + r.stderr


def test_export_of_a_native_plan_is_kinematic_and_says_so(task, tmp_path):
    p = tumble.plan(tumble.load_task(task.file, engine="native"), seed=1)
    out = p.motion.export(tmp_path / "mj", to="mujoco")
    info = json.loads((out / "export.json").read_text())
    assert info["kind"] == "kinematic" and not (out / "ctrl.npy").exists()
    assert np.load(out / "qpos.npy").shape == (len(p.motion.t), 6)


@pytest.mark.parametrize("name", ["hopper-hop", "hopper-backflip", "walker-backflip", "cheetah-backflip"])
def test_every_builtin_mujoco_task_plans_on_both_engines(name):
    """Each loads on MuJoCo by default and on the native import, and every variable its
    expressions read is one the MuJoCo engine gives (a plan would refuse to start otherwise)."""
    t = tumble.load_task(name)
    assert t.engine == "mujoco" and dict(tumble.tasks())[name]
    for task in (t, tumble.load_task(name, engine="native")):
        p = tumble.plan(task, seed=1, trials=30)
        assert p.stats["trials"] == 30 and p.motion.meta["task"]["engine"] == task.engine


def test_hopper_hop_is_judged_as_hopping(tmp_path):
    p = tumble.plan("hopper-hop", engine="native", seconds=3.0, seed=1)
    assert p.status == "complete"
    a = tumble.analyze(p.motion)
    assert a["models"]["feet"] == ["foot_geom"] and a["models"]["hopping"]["off_feet"] is None
    assert a["models"]["hopping"]["flights"] >= 3 and not a["models"]["backflip"]["done"]


def test_a_replay_on_another_mujoco_version_is_refused_in_one_line(task, tmp_path):
    p = tumble.plan(task, seed=1)
    assert p.motion.meta["plan"]["mujoco"] == mujoco.__version__
    f = tmp_path / "old.json"
    p.motion.save(f)
    import json as _json

    data = _json.loads(f.read_text())
    data["plan"]["mujoco"] = "1.0.0"
    f.write_text(_json.dumps(data))
    r = subprocess.run([sys.executable, "-m", "tumble", "replay", str(f)], capture_output=True, text=True)
    assert r.returncode == 1 and "planned with MuJoCo 1.0.0" in r.stderr and len(r.stderr.strip().splitlines()) == 1


CHEETAH = """
name = "cheetah-stand"
figure = "mjcf:gymnasium:envs/mujoco/assets/half_cheetah.xml"
terrain = "flat"
duration = 0.5
score = "torso.z + depth"
[servo]
kp = 200.0
kd = 10.0
[start]
qpos = { rootz = -0.13 }
[search]
stage = 0.1
[inputs]
bthigh = [-0.52, 1.05]
bshin = [-0.785, 0.785]
fthigh = [-1.0, 0.7]
"""


def test_a_feedback_on_an_imported_model_is_in_mujocos_angles(tmp_path):
    """Natively, a `[feedback]` offset on an imported model's joint is in MuJoCo's angle, as its
    `[inputs]` are: HalfCheetah's hinges turn the other way from the figure's coordinates
    (sign -1), so a feedback of -0.05 must lower MuJoCo's bthigh by 0.05. MuJoCo's own engine
    takes a whole stage's controls at once and refuses a feedback."""
    plain = tmp_path / "plain.toml"
    plain.write_text(CHEETAH)
    fed = tmp_path / "fed.toml"
    fed.write_text(CHEETAH + '[feedback]\nbthigh = "-0.05"\nfthigh = "if(t > 0.25, 0.05, 0)"\n')
    a = tumble.load_task(plain, engine="native")
    b = tumble.load_task(fed, engine="native")
    p = tumble.plan(a, seed=1)
    assert p.status == "complete"
    import tomllib

    jm = tomllib.loads(a.figure.source)["mjcf"]["joints"]
    assert jm["bthigh"]["sign"] == -1.0

    def held(task):
        """Each step's start time and the targets it held (the figure's joints, in order)."""
        r = tumble._core.replay(task, json.dumps(p.inputs))
        steps = len(r["t"]) - 1
        return np.asarray(r["t"][:steps]), np.asarray(r["targets"][:steps], float)

    t, nominal = held(a)
    _, moved = held(b)
    k = {n: a.figure.joint_names.index(n) for n in ("bthigh", "bshin", "fthigh")}

    def angle(rows, n):
        return jm[n]["qpos0"] + jm[n]["sign"] * (rows[:, k[n]] - jm[n]["offset"])

    d = angle(moved, "bthigh") - angle(nominal, "bthigh")
    free = angle(nominal, "bthigh") - 0.05 >= -0.52     # where the moved target is not clipped
    assert free.sum() > 100 and np.allclose(d[free], -0.05, atol=1e-12)
    assert np.all(angle(moved, "bthigh") >= -0.52 - 1e-12)
    assert np.array_equal(angle(moved, "bshin"), angle(nominal, "bshin"))
    late = (t > 0.25 + 1e-9) & (angle(nominal, "fthigh") + 0.05 <= 0.7)
    df = angle(moved, "fthigh") - angle(nominal, "fthigh")
    assert late.sum() > 100 and np.allclose(df[late], 0.05, atol=1e-12)
    assert np.all(df[t < 0.25 - 1e-9] == 0.0)
    with pytest.raises(tumble.TumbleError, match=r"\[feedback\] needs an engine that takes its targets step by step"):
        tumble.plan(tumble.load_task(fed), seed=1)
