"""Exports (issue 18): every format read back by a reader that is not tumble's writer, for the
acrobot (free and pinned), Luxo on a profile and the gymnast: BVH by bvhio, CSV by pandas, glTF
by pygltflib, MJCF by MuJoCo. Each reader's forward kinematics must put the figure where the
simulator's own measurements do."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import tumble
from tumble.render.scene import Skeleton

PINNED_TASK = """
name = "pinned-swing"
figure = "acrobot-pinned"
score = "depth"
duration = 0.6
[start]
q = [-1.2, 0.3]
[inputs]
waist = [-2.0, 2.0]
"""


@pytest.fixture(scope="module")
def motions(tmp_path_factory) -> dict[str, tumble.Motion]:
    d = tmp_path_factory.mktemp("motions")
    pinned = d / "pinned.toml"
    pinned.write_text(PINNED_TASK)
    out = {
        "flip": tumble.plan("flip", seconds=1.0, seed=1).motion,
        "pinned": tumble.plan(str(pinned), seed=2).motion,
        "luxo": tumble.plan("luxo-gap", seed=1, trials=300).motion,
        "gymnast": tumble.plan("gymnast-back-tuck", seconds=0.6, seed=1, trials=500).motion,
    }
    for name, m in out.items():
        assert len(m.t) > 20, name
    return out


NAMES = ["flip", "pinned", "luxo", "gymnast"]


@pytest.mark.parametrize("name", NAMES)
def test_the_kinematics_the_tests_compare_with_put_every_point_where_the_simulator_does(motions, name):
    m = motions[name]
    sk = Skeleton.from_figure(m.figure)
    mine = sk.nodes_at(m.q)
    for p in m.point_names:
        np.testing.assert_allclose(mine[:, sk.node_of(p)], m.point(p), atol=1e-12, err_msg=p)


def _origins(m):
    fig = m.figure.to_dict()
    origin, angle = Skeleton.from_figure(fig).link_frames(m.q)
    return fig, origin, angle


# -- CSV ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_csv_reads_with_pandas_without_options(motions, name, tmp_path):
    pd = pytest.importorskip("pandas")
    m = motions[name]
    path = m.export(tmp_path / "m.csv")
    df = pd.read_csv(path)
    fig = m.figure.to_dict()
    assert len(df) == len(m.t)
    assert list(df.columns[: 1 + len(fig["coord_names"])]) == ["t", *fig["coord_names"]]
    np.testing.assert_array_equal(df["t"].to_numpy(), m.t)
    for k, c in enumerate(fig["coord_names"]):
        np.testing.assert_array_equal(df[c].to_numpy(), m.q[:, k])
    for p in m.point_names:
        np.testing.assert_array_equal(df[f"{p}.x"].to_numpy(), m.point(p)[:, 0])
        np.testing.assert_array_equal(df[f"{p}.y"].to_numpy(), m.point(p)[:, 1])
    for k, j in enumerate(fig["joints"]):
        np.testing.assert_array_equal(df[f"{j['name']}.target"].to_numpy(), m.targets[:, k])
    for k, c in enumerate(m.contact_names):
        assert df[f"{c}.contact"].dtype.kind == "i"
        np.testing.assert_array_equal(df[f"{c}.contact"].to_numpy(), m.contact[:, k].astype(int))
    assert name == "pinned" or m.contact.any(), "a motion with contacts"


# -- BVH ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_bvh_forward_kinematics_put_every_joint_where_the_motion_does(motions, name, tmp_path):
    bvhio = pytest.importorskip("bvhio")
    m = motions[name]
    path = m.export(tmp_path / "m.bvh")
    text = path.read_text()
    assert f"Frames: {len(m.t)}\n" in text
    assert f"Frame Time: {1 / m.fps!r}\n" in text
    fig, origin, _ = _origins(m)
    root = bvhio.readAsHierarchy(str(path))
    joints = {j.Name: j for j, _, _ in root.layout()}
    assert set(joints) == {link["name"] for link in fig["links"]}
    # the named points at a link's origin are the BVH's joints
    at_origin = [(p["name"], fig["links"][p["link"]]["name"]) for p in fig["points"] if list(p["at"]) == [0.0, 0.0]]
    assert at_origin
    for k in range(len(m.t)):
        root.loadPose(k)
        for i, link in enumerate(fig["links"]):
            pos = joints[link["name"]].PositionWorld
            np.testing.assert_allclose([pos.x, pos.y, pos.z], [*origin[k, i], 0.0], atol=1e-4, err_msg=f"{link['name']} frame {k}")
        for point, link in at_origin:
            pos = joints[link].PositionWorld
            np.testing.assert_allclose([pos.x, pos.y], m.point(point)[k], atol=1e-4, err_msg=f"{point} frame {k}")


def test_bvh_offsets_are_the_links_real_lengths(motions, tmp_path):
    m = motions["gymnast"]
    text = m.export(tmp_path / "g.bvh").read_text()
    fig = m.figure.to_dict()
    # the forearm ends in an End Site at its length; the knee sits at the shank's length
    assert f"OFFSET {fig['links'][5]['length']!r} 0.0 0.0" in text
    assert f"JOINT thigh\n" in text and f"OFFSET {fig['links'][1]['length']!r} 0.0 0.0" in text


# -- glTF --------------------------------------------------------------------------------------

def _accessor(g, data: bytes, k: int) -> np.ndarray:
    acc = g.accessors[k]
    view = g.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    dtype = np.uint16 if acc.componentType == 5123 else np.float32
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    a = np.frombuffer(data, dtype=dtype, count=acc.count * width, offset=start)
    return a.reshape(acc.count, width) if width > 1 else a


def _matrix(t, r) -> np.ndarray:
    x, y, z, w = r
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rot, t
    return out


@pytest.mark.parametrize("name", NAMES)
def test_gltf_node_transforms_match_the_motion_at_its_frames(motions, name, tmp_path):
    pygltflib = pytest.importorskip("pygltflib")
    m = motions[name]
    path = m.export(tmp_path / "m.glb")
    g = pygltflib.GLTF2().load(str(path))
    data = g.binary_blob()
    fig, origin, _ = _origins(m)
    assert g.asset.version == "2.0"
    names = [n.name for n in g.nodes]
    assert sorted(names) == sorted(link["name"] for link in fig["links"])
    (anim,) = g.animations
    times = _accessor(g, data, anim.samplers[0].input)
    np.testing.assert_allclose(times, m.t - m.t[0], atol=1e-5)
    # every node's translation and rotation at each frame: the animated value, else the node's own
    track = {}
    for ch in anim.channels:
        track[(ch.target.node, ch.target.path)] = _accessor(g, data, anim.samplers[ch.sampler].output)
    parent = {c: i for i, n in enumerate(g.nodes) for c in (n.children or [])}
    points_by_link = {}
    for p in fig["points"]:
        points_by_link.setdefault(fig["links"][p["link"]]["name"], []).append(p)
    for k in range(0, len(m.t), 7):
        world = {}

        def world_of(i):
            if i not in world:
                n = g.nodes[i]
                t = track.get((i, "translation"), [n.translation])[k if (i, "translation") in track else 0]
                r = track.get((i, "rotation"), [n.rotation])[k if (i, "rotation") in track else 0]
                local = _matrix(t, r)
                world[i] = local if i not in parent else world_of(parent[i]) @ local
            return world[i]

        for i, n in enumerate(g.nodes):
            w = world_of(i)
            li = [lk["name"] for lk in fig["links"]].index(n.name)
            np.testing.assert_allclose(w[:2, 3], origin[k, li], atol=1e-4, err_msg=f"{n.name} frame {k}")
            for p in points_by_link.get(n.name, []):
                at = w @ np.array([*p["at"], 0.0, 1.0])
                np.testing.assert_allclose(at[:2], m.point(p["name"])[k], atol=1e-4, err_msg=f"{p['name']} frame {k}")


# -- MJCF --------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_mjcf_keyframes_put_every_site_where_the_motion_puts_its_points(motions, name, tmp_path):
    mujoco = pytest.importorskip("mujoco")
    m = motions[name]
    path = m.export(tmp_path / "m.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    fig = m.figure.to_dict()
    assert model.nkey == len(m.t)
    assert model.nq == len(fig["coord_names"])
    assert [model.joint(i).name for i in range(model.njnt)] == (
        fig["coord_names"][: 3 if fig["pinned"] is None else 1] + [j["name"] for j in fig["joints"]])
    for k in range(model.nkey):
        mujoco.mj_resetDataKeyframe(model, data, k)
        mujoco.mj_kinematics(model, data)
        assert data.time == m.t[k]
        for p in m.point_names:
            x, y, z = data.site(p).xpos
            assert y == 0.0
            np.testing.assert_allclose([x, z], m.point(p)[k], atol=1e-9, err_msg=f"{p} frame {k}")
    # the masses and the centre of mass are the figure's
    assert model.body_mass[1:].sum() == pytest.approx(sum(link["mass"] for link in fig["links"]), rel=1e-12)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    com = data.subtree_com[model.body(fig["links"][0]["name"]).id]
    np.testing.assert_allclose([com[0], com[2]], m.point("com")[0], atol=1e-9)


def test_a_figure_exports_as_a_mujoco_model_that_stands_on_its_contact_spheres(tmp_path):
    mujoco = pytest.importorskip("mujoco")
    out = tmp_path / "gymnast.xml"
    r = subprocess.run([sys.executable, "-m", "tumble", "export", "gymnast", "--to", "mjcf", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    model = mujoco.MjModel.from_xml_path(str(out))
    fig = tumble.load_figure("gymnast").to_dict()
    assert model.nu == len(fig["joints"])
    for j in fig["joints"]:
        act = model.actuator(j["name"])
        assert list(act.ctrlrange) == [-j["torque_limit"], j["torque_limit"]]
        np.testing.assert_array_equal(model.joint(j["name"]).range, j["limits"])
    contacts = [p["name"] for p in fig["points"] if p["contact"]]
    assert all(model.geom(f"{c}_contact").size[0] > 0 for c in contacts)
    # dropped from 5 cm lying flat (every link along +x, the feet's spheres below), only the
    # contact spheres touch the ground, never a link's capsule nor one sphere another
    data = mujoco.MjData(model)
    data.qpos[1] = 0.05
    for _ in range(300):
        mujoco.mj_step(model, data)
    touching = {model.geom(c.geom[i]).name for c in data.contact[: data.ncon] for i in (0, 1)}
    assert touching and touching <= {"ground", *(f"{c}_contact" for c in contacts)}


def test_export_refuses_what_it_cannot_write(motions, tmp_path):
    m = motions["flip"]
    with pytest.raises(tumble.InputError, match="cannot tell the format"):
        m.export(tmp_path / "m.txt")
    with pytest.raises(tumble.InputError, match=r"\.glb"):
        m.export(tmp_path / "m.gltf")
    r = subprocess.run([sys.executable, "-m", "tumble", "export", "acrobot", "--to", "bvh", "-o", str(tmp_path / "a.bvh")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "a figure exports only to mjcf" in r.stderr
    r = subprocess.run([sys.executable, "-m", "tumble", "export", str(tmp_path / "missing.json"), "--to", "csv"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "missing.json" in r.stderr and "No such file" in r.stderr, r.stderr
    m.save(tmp_path / "flip.json")
    r = subprocess.run([sys.executable, "-m", "tumble", "export", str(tmp_path / "flip.json"), "--to", "csv"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and (tmp_path / "flip.csv").is_file(), r.stderr
