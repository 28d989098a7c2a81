"""Input spaces (docs/tasks.md, [inputs] space): the acrobot's flips planned with each variant
of the paper's draw, the same inputs for the same seed, the space recorded in the motion, and
the refusals of a bad space."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import tumble
from tumble.errors import InputError, TaskError

DATA = Path(__file__).parent / "data"
#: poses for the acrobot's waist, by joint name: folded forward, straight, arched back
WAIST_POSES = {"fold": {"waist": 2.4}, "straight": {}, "arch": {"waist": -2.4}}
SPACES = {
    "uniform": None,
    "local": {"spread": 0.75},
    "poses": {"poses": WAIST_POSES},
    "adaptive": None,
}


def _plan(space: str, seed: int = 2, seconds: float = 20.0):
    return tumble.plan("flip", seconds=seconds, seed=seed, trials=200_000, space=space,
                       space_settings=SPACES[space])


@pytest.fixture(scope="module")
def plans():
    return {space: _plan(space) for space in SPACES}


@pytest.mark.parametrize("space", list(SPACES))
def test_the_flip_task_plans_20_s_with_every_space(plans, space):
    p = plans[space]
    assert p.status == "complete", p.summary()
    assert p.motion.duration == pytest.approx(20.0)
    assert len(p.inputs) == 100
    lo, hi = -2.5, 2.5
    assert all(lo <= i["targets"][0] <= hi for i in p.inputs)


@pytest.mark.parametrize("space", list(SPACES))
def test_the_same_seed_draws_the_same_inputs(plans, space):
    again = _plan(space, seconds=4.0)
    first = _plan(space, seconds=4.0)
    assert again.inputs == first.inputs
    assert _plan(space, seed=3, seconds=4.0).inputs != first.inputs


def test_the_motion_records_the_space_and_its_settings(plans):
    for space, p in plans.items():
        sampler = p.motion.meta["plan"]["sampler"]
        assert sampler["name"] == space
    assert plans["local"].motion.meta["plan"]["sampler"]["settings"] == {"spread": [0.75], "start": [0.0]}
    assert plans["poses"].motion.meta["plan"]["sampler"]["settings"] == {
        "poses": {"arch": [-2.4], "fold": [2.4], "straight": [0.0]}, "hold": False}
    adaptive = plans["adaptive"].motion.meta["plan"]["sampler"]["settings"]
    assert adaptive["elite"] == 3 and adaptive["batch"] == 4 and adaptive["smoothing"] == 0.7
    assert adaptive["patience"] == 2
    # the default spread: half the waist's range of 5 rad, over sqrt(1) (one input); its floor
    # 0.4 of it
    assert adaptive["spread"] == pytest.approx([2.5]) and adaptive["min_spread"] == pytest.approx([1.0])


def test_poses_draws_lie_between_the_poses(plans):
    # one waist joint: every blend of the three poses lies in [-2.4, 2.4]
    assert all(-2.4 <= i["targets"][0] <= 2.4 for i in plans["poses"].inputs)


def test_a_motion_planned_in_another_space_replays_bit_for_bit(plans):
    r = tumble.replay(plans["adaptive"].motion)
    assert r["identical"] and r["violation"] is None


def test_a_task_file_chooses_its_space_and_poses():
    t = tumble.load_task(DATA / "flip-poses.toml")
    assert t.space == "poses"
    assert t.poses == [("fold", [2.4]), ("straight", [0.0]), ("arch", [-2.4])]
    assert tumble.load_task("flip").space == "uniform"
    assert tumble.load_task("luxo").space == "primitives"
    p = tumble.plan(t, seconds=4, seed=1)
    assert p.status == "complete"
    assert p.motion.meta["plan"]["sampler"]["name"] == "poses"
    # the override wins over the task's space
    q = tumble.plan(t, seconds=4, seed=1, space="uniform")
    assert q.motion.meta["plan"]["sampler"] == {"name": "uniform", "settings": {}}


def test_a_bad_space_name_gives_a_did_you_mean():
    with pytest.raises(InputError, match=r'no sampler named "lokal".*did you mean "local"\?'):
        tumble.plan("flip", seconds=1, space="lokal")
    with pytest.raises(InputError, match="spred"):
        tumble.plan("flip", seconds=1, space="local", space_settings={"spred": 0.3})
    with pytest.raises(InputError, match="'neck' is not an input joint"):
        tumble.plan("flip", seconds=1, space="local", space_settings={"spread": {"neck": 0.3}})
    with pytest.raises(InputError, match="at least two poses"):
        tumble.plan("flip", seconds=1, space="poses", space_settings={"poses": {"only": {"waist": 0.0}}})
    with pytest.raises(InputError, match="continuous"):
        tumble.plan("luxo", seconds=1, space="local")


def test_a_bad_space_in_a_task_file_is_located(tmp_path):
    src = (DATA / "flip-poses.toml").read_text().replace('\nspace = "poses"', '\nspace = "pozes"')
    f = tmp_path / "bad.toml"
    f.write_text(src)
    line = src[: src.index('space = "pozes"')].count("\n") + 1
    with pytest.raises(TaskError, match=rf"bad.toml:{line}:\d+: .*did you mean 'poses'\?"):
        tumble.load_task(f)


def test_the_cli_plans_with_another_space(tmp_path):
    out = tmp_path / "m.json"
    r = subprocess.run([sys.executable, "-m", "tumble", "plan", "flip", "--seconds", "2", "--space", "local",
                        "--space-settings", '{"spread": 0.5}', "--quiet", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = tumble.Motion.load(out)
    assert m.meta["plan"]["sampler"]["name"] == "local"
    assert m.meta["plan"]["sampler"]["settings"]["spread"] == [0.5]
    r = subprocess.run([sys.executable, "-m", "tumble", "plan", "flip", "--space", "lokal", "--quiet",
                        "-o", str(tmp_path / "x.json")], capture_output=True, text=True)
    assert r.returncode != 0 and "did you mean" in r.stderr
