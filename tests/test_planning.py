"""Planning from Python: plans, motion files, replay, callables, budgets and statuses."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tumble


@pytest.fixture(scope="module")
def flip():
    return tumble.plan("flip", seconds=6, seed=3)


def test_a_complete_plan_has_the_requested_duration(flip):
    assert flip.status == "complete" and flip.complete
    m = flip.motion
    assert len(flip.inputs) == 30
    assert m.duration == pytest.approx(6.0)
    assert m.fps == 100.0 and len(m.t) == 601
    assert m.q.shape == (601, 4) and m.qd.shape == (601, 4)
    assert m.targets.shape == (601, 1) and m.contact.shape == (601, 3)
    # the commanded targets are the plan's inputs, held for 0.2 s stages (the paper's Figure 9)
    stage_targets = [i["targets"][0] for i in flip.inputs]
    assert m.targets[0, 0] == stage_targets[0]
    assert m.targets[25, 0] == stage_targets[1]
    assert m.meta["stage_starts"][:3] == pytest.approx([0.0, 0.2, 0.4])
    assert m.input_array.shape == (30, 1)


def test_statistics(flip):
    s = flip.stats
    assert s["trials"] == s["survived"] + s["pruned_total"] + s["failed"]
    assert set(s["pruned"]) == {"joint_low", "head_low"}
    assert len(s["trial_depths"]) == s["trials"]
    assert s["committed"] == 30 - 20
    assert s["peak_live_nodes"] >= s["live_nodes"] > 0
    assert s["steps"] > 30 * 200
    assert 0.0 < s["sim_share"] <= 1.0
    assert "trials" in flip.summary() and "complete" in flip.summary()


def test_the_plan_replays_bit_for_bit_without_violation(flip):
    r = tumble.replay(flip.motion)
    assert r["identical"] and r["violation"] is None and r["fault"] is None
    assert r["frames"] == 601


def test_points_follow_the_figure(flip):
    m = flip.motion
    foot = m.point("foot")
    assert np.allclose(foot, m.q[:, :2])
    head = m.point("head")
    # the head is 2 m from the foot when the waist is straight, less when bent
    d = np.linalg.norm(head - foot, axis=1)
    assert np.all(d <= 2.0 + 1e-9) and np.all(d > 0.0)
    com = m.point("com")
    assert com.shape == (601, 2)
    with pytest.raises(tumble.MotionError, match="no point 'nose'"):
        m.point("nose")


def test_same_task_and_seed_give_a_byte_identical_motion_file(tmp_path, flip):
    again = tumble.plan("flip", seconds=6, seed=3)
    a = flip.motion.save(tmp_path / "a.json").read_bytes()
    b = again.motion.save(tmp_path / "b.json").read_bytes()
    assert a == b
    other = tumble.plan("flip", seconds=6, seed=4).motion.save(tmp_path / "c.json").read_bytes()
    assert other != a


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_motion_files_round_trip(tmp_path, flip, suffix):
    m = flip.motion
    p = m.save(tmp_path / f"m{suffix}")
    back = tumble.Motion.load(p)
    for name in ("t", "q", "qd", "targets", "contact"):
        assert np.array_equal(getattr(back, name), getattr(m, name)), name
    assert back.inputs == m.inputs and back.meta["task"] == m.meta["task"]
    assert back.stats == m.stats
    # a motion file alone is enough: it carries the task, figure and gains
    assert back.task.name == "flip" and back.task.gains == (200.0, 20.0)
    assert tumble.replay(back)["identical"]


def test_json_motion_files_never_hold_nan(tmp_path, flip):
    text = flip.motion.save(tmp_path / "m.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    d = json.loads(text)
    assert d["format"] == "tumble-motion" and d["version"] == 1
    assert "wall_seconds" not in d["stats"]


def test_an_unknown_motion_version_is_refused(tmp_path, flip):
    d = json.loads(flip.motion.to_json())
    d["version"] = 99
    p = tmp_path / "future.json"
    p.write_text(json.dumps(d))
    with pytest.raises(tumble.MotionError, match="version 99 is not supported"):
        tumble.Motion.load(p)
    p.write_text('{"hello": 1}')
    with pytest.raises(tumble.MotionError, match="not a tumble motion"):
        tumble.Motion.load(p)
    p.write_text("not json")
    with pytest.raises(tumble.MotionError):
        tumble.Motion.load(p)


def test_a_tampered_motion_fails_replay(tmp_path, flip):
    d = json.loads(flip.motion.to_json())
    d["frames"]["q"][300][0] += 1e-12
    p = tmp_path / "t.json"
    p.write_text(json.dumps(d))
    r = tumble.replay(tumble.Motion.load(p))
    assert not r["identical"] and r["mismatch"][0] == 300


def test_python_callables_give_the_same_plan_as_the_expressions():
    task = tumble.load_task("flip")

    def score(v):
        return -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"]

    prune = [lambda v: v["joint.y"] < 0.2, lambda v: v["head.y"] < 0.4]
    a = tumble.plan(task, seconds=1.2, seed=5)
    b = tumble.plan(task, seconds=1.2, seed=5, score=score, prune=prune)
    assert a.inputs == b.inputs
    assert a.stats["trials"] == b.stats["trials"]
    assert a.stats["pruned"] == b.stats["pruned"]
    assert np.array_equal(a.motion.q, b.motion.q)


def test_an_exception_in_a_callable_stops_the_plan_and_is_raised():
    def bad(v):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        tumble.plan("flip", seconds=1, seed=1, score=bad)
    with pytest.raises(tumble.InputError, match="2 callables"):
        tumble.plan("flip", seconds=1, prune=[lambda v: False])


def test_a_trial_budget_ends_with_the_partial_motion():
    p = tumble.plan("hop", seconds=20, seed=1, trials=30)
    assert p.status == "budget_exhausted"
    assert p.stats["trials"] == 30
    assert 0 < len(p.inputs) < 100
    assert p.motion.duration == pytest.approx(0.2 * len(p.inputs))
    r = tumble.replay(p.motion)
    assert r["identical"] and r["violation"] is None


def test_a_progress_callback_returning_false_interrupts():
    calls = []

    def progress(p):
        calls.append(p)
        return False

    p = tumble.plan("hop", seconds=600, seed=1, progress=progress)
    assert p.status == "interrupted"
    assert calls and {"trials", "best_depth", "target_depth", "elapsed"} <= set(calls[0])
    assert calls[0]["target_depth"] == 3000


def test_a_pruned_start_is_infeasible(tmp_path):
    src = tumble.load_task("flip").source.replace('head_low = "head.y < 0.4"', 'head_low = "head.y < 5"')
    p = tmp_path / "t.toml"
    p.write_text(src)
    plan = tumble.plan(tumble.load_task(p), seconds=1)
    assert plan.status == "infeasible"
    assert plan.infeasible == {"reason": "start_pruned", "clause": 1}
    assert plan.inputs == [] and plan.motion.duration == 0.0


def test_a_trace_records_every_trial():
    p = tumble.plan("flip", seconds=1, seed=2, trace=True)
    tr = p.trace
    assert len(tr["trials"]) == p.stats["trials"]
    kinds = {t["outcome"]["kind"] for t in tr["trials"]}
    assert "survived" in kinds
    assert p.motion.meta["trace"] == tr


def test_bad_arguments_are_input_errors():
    with pytest.raises(tumble.InputError):
        tumble.plan("flip", seconds=0)
    with pytest.raises(tumble.InputError):
        tumble.plan("flip", seconds=1, trials=-1)


def test_a_motion_keeps_only_its_frames_states_and_they_are_the_full_replays():
    """build_motion asks the core for the frames' states alone (`_core.replay(..., every=)`): the
    same frames, stage starts and counts as sampling a replay of every step, with a tenth of the
    rows at 100 fps and 1 ms steps; the odd last frame included."""
    import json as _json

    from tumble import _core
    from tumble.motion import build_motion, motion_from_replay

    tk = tumble.load_task("flip")
    p = tumble.plan(tk, seconds=2.35, seed=3)
    inputs = _json.dumps(p.inputs)
    full = _core.replay(tk, inputs)
    thin = _core.replay(tk, inputs, every=10)
    assert full["every"] == 1 and thin["every"] == 10 and full["steps"] == thin["steps"] == len(full["t"]) - 1
    assert len(thin["t"]) == len(range(0, full["steps"] + 1, 10)) + (full["steps"] % 10 != 0)
    assert thin["stage_starts"] == full["stage_starts"]
    for key in ("t", "q", "qd", "targets", "torque", "contact"):
        assert np.array_equal(thin[key][:-1], full[key][::10][: len(thin[key]) - 1]), key
        # the last row is the end state (its torque repeats the row before it, as documented)
        if key != "torque":
            assert np.array_equal(thin[key][-1], full[key][-1]), key
    meta = {"plan": {}, "inputs": p.inputs}
    a, b = build_motion(tk, inputs, meta, fps=100.0), motion_from_replay(tk, full, meta, fps=100.0)
    for key in ("t", "q", "qd", "targets", "contact"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert a.meta["stage_starts"] == b.meta["stage_starts"] and a.meta["frames"] == b.meta["frames"]
    with pytest.raises(tumble.InputError, match="every"):
        _core.replay(tk, inputs, every=0)
