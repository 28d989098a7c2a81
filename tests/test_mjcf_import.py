"""The planar MJCF importer (issue 14): Gymnasium's Hopper, Walker2d and HalfCheetah as tumble
figures whose flight agrees with MuJoCo's own, RK4 in both; armature, damping and stiffness in
the native dynamics; refusals of models that are not planar."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import tumble

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("gymnasium")

from tumble.mjcf import PlanarityError, import_mjcf, resolve  # noqa: E402

MODELS = ["hopper.xml", "walker2d_v5.xml", "half_cheetah.xml"]


def gym(name: str):
    return resolve(f"mjcf:gymnasium:envs/mujoco/assets/{name}")


def native_state(jmap, names, coords, qpos, qvel):
    """The figure's (q, qd) from MuJoCo's (qpos, qvel), by the figure's [mjcf.joints]."""
    q, qd = np.zeros(len(coords)), np.zeros(len(coords))
    for j, n in enumerate(names):
        e = jmap[n]
        c = coords.index(e["coord"])
        q[c] = e["offset"] + e["sign"] * (qpos[j] - e["qpos0"])
        qd[c] = e["sign"] * qvel[j]
    return q, qd


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("seed", [1, 2])
def test_flight_agrees_with_mujoco_to_1e_6(model, seed, tmp_path):
    """From a random state high above the floor, one second of flight under zero controls in
    both engines (RK4, the model's time step, joint limits out of the way: both engines' limit
    laws differ by design) ends within 1e-6 rad and m in every coordinate."""
    path = gym(model)
    src = re.sub(r"\nlimits = .*", "", import_mjcf(path))
    fig = tmp_path / "fig.toml"
    fig.write_text(src)
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    m.jnt_limited[:] = 0
    assert m.dof_armature.any() and m.dof_damping.any()  # the terms under test are there
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    qpos = m.qpos0.copy()
    qpos[3:] = rng.uniform(-0.5, 0.5, m.nq - 3)
    qpos[1] += 10.0
    qvel = rng.normal(0.0, 1.0, m.nv)
    d.qpos[:], d.qvel[:] = qpos, qvel
    sim = tumble.Simulator(str(fig), dt=m.opt.timestep, integrator="rk4", kp=0.0, kd=0.0, implicit=False)
    jmap = tomllib.loads(src)["mjcf"]["joints"]
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    q0, qd0 = native_state(jmap, names, sim.coord_names, qpos, qvel)
    steps = round(1.0 / m.opt.timestep)
    mujoco.mj_step(m, d, steps)
    r = sim.rollout(q0, qd0, np.zeros((steps, len(sim.figure.joint_names))))
    assert r.ok
    expect, _ = native_state(jmap, names, sim.coord_names, d.qpos, d.qvel)
    assert np.abs(r.q[-1] - expect).max() < 1e-6
    assert np.abs(r.q[-1] - q0).max() > 0.1  # it moved


def test_hopper_figure_maps_masses_joints_and_contacts():
    src = import_mjcf(gym("hopper.xml"))
    f = tomllib.loads(src)
    m = mujoco.MjModel.from_xml_path(str(gym("hopper.xml")))
    assert [link["name"] for link in f["link"]] == ["torso", "thigh", "leg", "foot"]
    assert sum(link["mass"] for link in f["link"]) == pytest.approx(float(m.body_mass.sum()))
    joints = {j["name"]: j for j in f["joint"]}
    assert set(joints) == {"thigh_joint", "leg_joint", "foot_joint"}
    assert all(j["torque_limit"] == 200.0 and j["armature"] == 1.0 and j["damping"] == 1.0 for j in joints.values())
    # the hinges turn about -y: the figure's angles are MuJoCo's, offset
    assert all(f["mjcf"]["joints"][n]["sign"] == 1.0 for n in joints)
    assert f["mjcf"]["joints"]["rooty"] == {"coord": "theta", "sign": -1.0, "offset": pytest.approx(np.pi / 2), "qpos0": 0.0}
    # the foot stands: its capsule's lowest points are 6 cm (its radius) below its axis
    foot = f["mjcf"]["geoms"]["foot_geom"]
    assert len(foot) == 6
    fig = tumble.Figure.from_toml(src, "hopper")
    sim = tumble.Simulator(fig)
    q, _ = native_state(f["mjcf"]["joints"], ["rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint"],
                        sim.coord_names, m.qpos0, np.zeros(m.nv))
    pts = sim.measure(q, np.zeros_like(q)).points
    assert min(pts[n][0, 1] for n in foot) == pytest.approx(0.1 - 0.06, abs=1e-9)
    assert pts["torso_origin"][0, 1] == pytest.approx(1.25)


def test_ant_is_refused_naming_the_joint():
    with pytest.raises(PlanarityError) as e:
        import_mjcf(gym("ant.xml"))
    msg = str(e.value)
    assert "\n" not in msg and "not planar" in msg and "joint '" in msg


def test_import_mjcf_cli_writes_a_figure_tumble_loads(tmp_path):
    out = tmp_path / "cheetah.toml"
    r = subprocess.run([sys.executable, "-m", "tumble", "import-mjcf", "gymnasium:envs/mujoco/assets/half_cheetah.xml",
                        "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    fig = tumble.Figure.from_toml(out.read_text(), str(out))
    assert sorted(fig.joint_names) == sorted(["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"])
    r = subprocess.run([sys.executable, "-m", "tumble", "import-mjcf", "gymnasium:envs/mujoco/assets/humanoid.xml",
                        "-o", str(tmp_path / "h.toml")], capture_output=True, text=True)
    assert r.returncode != 0 and "not planar" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_armature_adds_rotor_energy_and_flight_conserves_it():
    """With armature and no damping, a figure's energy (the rotors' counted) is conserved in
    flight by RK4 at a small step: an energy without the rotor term would not be."""
    src = """
name = "rotor"
[[link]]
name = "a"
length = 1.0
mass = 1.0
[[link]]
name = "b"
length = 1.0
mass = 1.0
[[joint]]
name = "j"
parent = "a"
child = "b"
armature = 0.5
"""
    sim = tumble.Simulator(tumble.Figure.from_toml(src, "rotor"), dt=1e-4, integrator="rk4")
    q0, qd0 = np.array([0.0, 50.0, 0.0, 0.5]), np.array([0.3, 0.0, 1.0, -4.0])
    r = sim.rollout(q0, qd0, np.full((20_000, 1), 0.5))
    e = [sim.measure(r.q[i], r.qd[i]) for i in (0, -1)]
    total = [float(x.kinetic_energy[0] + x.potential_energy[0]) for x in e]
    assert abs(total[1] - total[0]) < 1e-6 * abs(total[0])
    # the rotor's share: 0.5 armature (relative rate)^2
    bare = tumble.Simulator(tumble.Figure.from_toml(src.replace("armature = 0.5", ""), "bare"))
    assert float(e[0].kinetic_energy[0] - bare.measure(q0, qd0).kinetic_energy[0]) == pytest.approx(0.5 * 0.5 * 16.0, rel=1e-12)


HOPPER_TASK = """
name = "hopper-names"
figure = "mjcf:gymnasium:envs/mujoco/assets/hopper.xml"
engine = "native"
terrain = "flat"
duration = 0.6
score = "torso.z + depth"
[servo]
kp = 300.0
kd = 30.0
[start]
qpos = { rootz = 1.21, thigh_joint = -0.3 }
qvel = { rootx = 0.5 }
[search]
stage = 0.1
[inputs]
thigh_joint = [-1.0, 0.0]
leg_joint = [-1.0, 0.0]
foot_joint = [-0.5, 0.5]
[prune]
fell = "torso_geom.contact or thigh_geom.contact"
"""


def test_a_task_names_mujocos_joints_bodies_and_geoms_on_the_native_engine(tmp_path):
    """Every state's MuJoCo-named variables are MuJoCo's own quantities: the joints' qpos and
    qvel, each body's position (z up) as MuJoCo's forward kinematics puts it, the inputs' targets
    in MuJoCo's angles; the start is set by qpos and qvel."""
    task_file = tmp_path / "hopper.toml"
    task_file.write_text(HOPPER_TASK)
    task = tumble.load_task(task_file)
    assert {"torso.z", "foot.vz", "rooty", "thigh_joint.target", "foot_geom.contact", "com.z", "L.y"} <= set(task.variables)
    seen = []

    def record(v):
        seen.append(dict(v))
        return False

    plan = tumble.plan(task, seed=3, prune=[record])
    assert plan.status == "complete" and len(seen) > 100
    m = mujoco.MjModel.from_xml_path(str(gym("hopper.xml")))
    d = mujoco.MjData(m)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    torso, foot = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in ("torso", "foot"))
    for v in seen[::7]:
        d.qpos[:] = [v[n] for n in names]
        d.qvel[:] = [v[n + ".v"] for n in names]
        mujoco.mj_forward(m, d)
        assert v["torso.x"] == pytest.approx(d.xpos[torso][0], abs=1e-9)
        assert v["torso.z"] == pytest.approx(d.xpos[torso][2], abs=1e-9)
        assert v["foot.z"] == pytest.approx(d.xpos[foot][2], abs=1e-9)
        assert v["com.z"] == pytest.approx(d.subtree_com[0][2], abs=1e-9)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, foot, vel, 0)  # at the body frame
        assert v["foot.vz"] == pytest.approx(vel[5], abs=1e-9)
        assert -1.0 - 1e-12 <= v["thigh_joint.target"] <= 1e-12
    first = seen[0]
    assert first["rootz"] == pytest.approx(1.21) and first["thigh_joint"] == pytest.approx(-0.3, abs=0.05)


def test_inputs_of_a_joint_turning_about_plus_y_are_mujocos_angles(tmp_path):
    """HalfCheetah's hinges turn about +y, against the figure's counter-clockwise: an input
    range in MuJoCo's angles becomes the mirrored range of the figure's, and every target a
    plan draws reads back, as `bthigh.target`, inside the range given."""
    src = f"""
name = "cheetah-names"
figure = "mjcf:gymnasium:envs/mujoco/assets/half_cheetah.xml"
engine = "native"
terrain = "flat"
duration = 0.4
score = "torso.x + depth"
[servo]
kp = 100.0
kd = 5.0
[search]
stage = 0.1
[inputs]
bthigh = [-0.5, 0.9]
fthigh = [-0.9, 0.6]
[prune]
flipped = "abs(rooty) > 2"
"""
    task_file = tmp_path / "cheetah.toml"
    task_file.write_text(src)
    task = tumble.load_task(task_file)
    import json

    space = json.loads(task.control_space)["continuous"]
    lo, hi = space["lo"], space["hi"]
    j = tomllib.loads(task.figure.source)["mjcf"]["joints"]["bthigh"]
    assert j["sign"] == -1.0
    ends = sorted(j["offset"] - (v - j["qpos0"]) for v in (-0.5, 0.9))
    assert (lo[0], hi[0]) == (pytest.approx(ends[0], abs=1e-12), pytest.approx(ends[1], abs=1e-12))
    targets = []
    tumble.plan(task, seed=1, prune=[lambda v: targets.append(v["bthigh.target"]) or False])
    assert targets and min(targets) >= -0.5 - 1e-12 and max(targets) <= 0.9 + 1e-12 and max(targets) > 0.5


def test_a_task_on_an_imported_figure_file_runs_natively_with_mujocos_names(tmp_path):
    """`tumble import-mjcf` then a task on the written file: tumble's engine by default (the
    MuJoCo engine needs the model itself), MuJoCo's names still readable."""
    (tmp_path / "hopper.toml").write_text(import_mjcf(gym("hopper.xml")))
    task_file = tmp_path / "t.toml"
    task_file.write_text(HOPPER_TASK.replace('figure = "mjcf:gymnasium:envs/mujoco/assets/hopper.xml"\nengine = "native"',
                                             'figure = "hopper.toml"'))
    task = tumble.load_task(task_file)
    assert task.engine == "native" and "torso.z" in task.variables
    assert tumble.plan(task, seed=1).status == "complete"
    bad = tmp_path / "bad.toml"
    bad.write_text(task_file.read_text().replace('figure = "hopper.toml"', 'figure = "hopper.toml"\nengine = "mujoco"'))
    with pytest.raises(tumble.TaskError, match="needs a MuJoCo model"):
        tumble.load_task(bad)
