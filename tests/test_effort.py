"""The effort variables (j.torque, j.power, j.dtarget, stage.power, stage.work, stage.effort)
seen from Python: callables get them, with the values the expressions read, and a replay
records the applied servo torques."""

from __future__ import annotations

import json

import numpy as np

import tumble
from tumble import _core

EFFORT = ("waist.torque", "waist.power", "waist.dtarget", "stage.power", "stage.work", "stage.effort")


def _flip_with(tmp_path, score):
    src = tumble.load_task("flip").source.replace('score = "-10 * abs(cm_offset) + depth"', f'score = "{score}"')
    p = tmp_path / "flip-effort.toml"
    p.write_text(src)
    return tumble.load_task(p)


def test_a_callable_sees_the_effort_variables_with_the_expressions_values(tmp_path):
    expr = "-10 * abs(cm_offset) + depth - 0.2 * stage.work - 0.5 * abs(waist.dtarget)"
    seen = set()

    def score(v):
        seen.update(k for k in EFFORT if k in v)
        return -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"] - 0.2 * v["stage.work"] - 0.5 * abs(v["waist.dtarget"])

    a = tumble.plan(_flip_with(tmp_path, expr), seconds=1.2, seed=5)
    b = tumble.plan(tumble.load_task("flip"), seconds=1.2, seed=5, score=score)
    assert seen == set(EFFORT)
    assert a.inputs == b.inputs
    assert np.array_equal(a.motion.q, b.motion.q)
    # and the term changes the plans (on some seeds: a short plan may choose the same either way)
    frugal, plain = _flip_with(tmp_path, expr), tumble.load_task("flip")
    assert any(tumble.plan(plain, seconds=1.2, seed=s).inputs != tumble.plan(frugal, seconds=1.2, seed=s).inputs
               for s in range(1, 9))


def test_a_replay_records_the_applied_servo_torques_within_their_limits(tmp_path):
    src = """
name = "gymnast-hip"
figure = "gymnast"
score = "depth"
[start]
q = [0.0, 0.0, 0.0, "pi / 2", 0.0, 0.0, "-pi", 0.0]
[search]
stage = 0.2
[inputs]
hip = [-2.0, 1.0]
"""
    p = tmp_path / "g.toml"
    p.write_text(src)
    task = tumble.load_task(p)
    r = _core.replay(task, json.dumps([{"targets": [-1.8]}, {"targets": [0.9]}]))
    torque = r["torque"]
    assert torque.shape == r["targets"].shape == (401, 5)
    limits = np.array([360.0, 600.0, 600.0, 150.0, 100.0])
    # within the limits, up to the implicit step's carry-over (docs/tasks.md, j.torque): a
    # saturated servo's bound falls with the speed and is taken at the step's end rate
    assert np.all(np.abs(torque) <= 1.02 * limits)
    hip = 2
    assert np.abs(torque[:, hip]).max() >= 0.99 * limits[hip]  # the 1.8 rad step saturates the hip
