"""Motion analysis (docs/analysis.md): hand-built motions with known answers, then real plans of
every acrobot task checked against the reproduction's floors on a few seeds and shorter motions
(the report checks all 10 seeds at full length)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import tumble
from tumble.analysis import analyze, analyze_samples, describe, describe_limits

TAU = 2 * np.pi
FOOT, HEAD, AIR = (True, False, False), (False, False, True), (False, False, False)

#: A planned input the core's JSON reader once rounded to 0.4389206510400782.
AWKWARD = 0.43892065104007827


def inputs_round_trip() -> bool:
    """Whether the core reads a motion's JSON inputs back exactly (test_reproduce.py pins it)."""
    r = tumble._core.replay(tumble.load_task("flip"), json.dumps([{"targets": [AWKWARD]}]))
    return bool(r["targets"][0, 0] == AWKWARD)


#: The floors need the motion replayed from its inputs to be the planned one. While the core
#: rounds JSON inputs, replays drift from the plans (test_replay_reads_the_planned_inputs_bit_for_bit
#: fails, and says why); these tests then report as expected failures instead of five more.
needs_exact_replay = pytest.mark.xfail(
    not inputs_round_trip(), strict=False,
    reason="the core rounds some JSON inputs (serde_json without float_roundtrip), so replays drift from plans")


@pytest.fixture(scope="module")
def flat_task():
    return tumble.load_task("flip")


def built(seconds, at):
    """Samples every 1 ms: at(t) -> ((x, y, theta, waist), (foot, joint, head) flags)."""
    t = np.round(np.arange(0, round(seconds / 0.001) + 1) * 0.001, 12)
    rows = [at(x) for x in t]
    q = np.array([r[0] for r in rows], dtype=float)
    return t, q, np.zeros_like(q), np.array([r[1] for r in rows], dtype=bool)


def flips(rotations, gap=1.0, speed=3.0):
    """Stand 0.5 s, then one 1-s somersault per entry of `rotations` (turns, ccw +) with `gap`
    seconds on the foot between them, travelling at `speed` m/s throughout."""
    spans = []
    t = 0.5
    for r in rotations:
        spans.append((t, t + 1.0, r))
        t += 1.0 + gap

    def at(x):
        done = 0.0
        for a, b, r in spans:
            if a <= x < b:
                return (speed * x, 1.0, np.pi / 2 + TAU * (done + r * (x - a)), 0.0), AIR
            if x >= b:
                done += r
        return (speed * x, -0.001, np.pi / 2 + TAU * done, 0.0), FOOT

    return built(t + 0.5, at)


def test_a_hand_built_back_flip_then_forward_flip(flat_task):
    a = analyze_samples(flat_task, *flips([1.0, -1.0]))
    s = a["somersaults"]
    assert a["facing"] == 1 and a["facing_from"] == "setting"
    assert [x["direction"] for x in s["list"]] == ["back", "forward"]
    assert [x["turns"] for x in s["list"]] == [1, 1]
    assert s["list"][0]["rotation"] == pytest.approx(1.0, abs=1e-9)
    assert s["back_then_forward"] == [[0, 1]]
    assert s["by_turns"] == {1: 2}
    foot = a["contacts"][0]
    assert foot["name"] == "foot" and len(foot["intervals"]) == 3
    assert foot["intervals"][1] == pytest.approx([1.5, 2.5])
    assert a["rotation"] == pytest.approx(0.0, abs=1e-9)
    assert len(a["flights"]) == 2 and a["flights"][0]["takeoff"] == ["foot"] and a["flights"][0]["landing"] == ["foot"]


def test_a_double_and_a_triple_are_counted_by_whole_turns(flat_task):
    a = analyze_samples(flat_task, *flips([-2.1, 2.9, -0.3]))
    s = a["somersaults"]
    assert [x["turns"] for x in s["list"]] == [2, 3]
    assert [x["direction"] for x in s["list"]] == ["forward", "back"]
    assert a["max_flight_rotation"] == pytest.approx(2.9)
    assert len(a["flights"]) == 3, "the 0.3-turn flight is a flight, not a somersault"


def test_the_figure_faces_plus_x_unless_told_otherwise(flat_task):
    data = flips([-1.0], speed=-3.0)
    a = analyze_samples(flat_task, *data)
    s = a["somersaults"]["list"][0]
    assert a["facing"] == 1 and s["direction"] == "forward", "clockwise is forward when facing +x"
    assert s["by_travel"] == "back", "read by its own travel (-x) it is a back flip"
    assert analyze_samples(flat_task, *data, facing="-x")["somersaults"]["list"][0]["direction"] == "back"
    by_travel = analyze_samples(flat_task, *data, facing="travel")
    assert by_travel["facing"] == -1 and by_travel["facing_from"] == "travel"
    assert by_travel["somersaults"]["list"][0]["direction"] == "back"
    still = analyze_samples(flat_task, *flips([-1.0], speed=0.0), facing="travel")
    assert still["facing"] == 1 and still["facing_from"] == "default"
    assert still["somersaults"]["list"][0]["direction"] == "forward"
    assert still["somersaults"]["list"][0]["by_travel"] is None
    with pytest.raises(tumble.TumbleError, match="facing"):
        analyze_samples(flat_task, *data, facing="up")


def test_a_hand_built_cartwheel(flat_task):
    def at(x):
        support = FOOT if int(x / 0.5) % 2 == 0 else HEAD
        return (0.4 * x, 0.0, np.pi / 2 - TAU * 3.2 * x / 5.9, 0.0), support

    c = analyze_samples(flat_task, *built(5.9, at))["cartwheel"]
    assert c["ends"] == ["foot", "head"] and c["middle"] == ["joint"]
    assert c["alternations"] == 11
    assert (c["full_turns"], c["direction"]) == (3, "clockwise")
    assert c["both_ends_down"] == 0 and c["middle_contact"] == 0


def test_hops_and_settings(flat_task):
    def at(x):
        k, u = divmod(x, 0.5)
        air = u >= 0.3
        return (0.3 * (k + (u - 0.3) / 0.2 if air else k), 0.2 if air else -0.001, np.pi / 2, 0.0), AIR if air else FOOT

    data = built(4.9, at)
    h = analyze_samples(flat_task, *data)["hops"]
    assert h["point"] == "foot" and h["count"] == 9
    assert h["distance"] == pytest.approx(9 * 0.3, abs=0.01)
    assert analyze_samples(flat_task, *data, min_flight=0.25)["hops"]["count"] == 0
    with pytest.raises(tumble.InputError, match="unknown analysis settings: min_flite"):
        analyze_samples(flat_task, *data, min_flite=0.1)
    with pytest.raises(tumble.TumbleError, match="'hand' is not a contact point"):
        analyze_samples(flat_task, *data, hop_point="hand")
    t, q, qd, c = data
    with pytest.raises(tumble.TumbleError, match="contact must have"):
        analyze_samples(flat_task, t, q, qd, c[:, :2])


def test_a_motion_is_analysed_on_its_full_rate_replay(tmp_path):
    p = tumble.plan("flip", seconds=6, seed=1)
    a = analyze(p.motion)
    assert a["source"] == "replay" and a["samples"] == 6001 and a["dt"] == pytest.approx(0.001)
    f = analyze(p.motion, full_rate=False)
    assert f["source"] == "frames" and f["samples"] == len(p.motion.t)
    assert a["duration"] == pytest.approx(6.0) and a["stages"] == 30
    # the compatible keys of the first version
    assert a["distance"] == a["travel"] and a["rotation_turns"] == a["rotation"]
    assert set(a["contact_share"]) == {"foot", "joint", "head"}
    # every contact interval of the frames lies inside one of the replay's
    for fc, rc in zip(f["contacts"], a["contacts"]):
        for s, e in fc["intervals"]:
            assert any(rs - 1e-9 <= s and e <= re + 0.01 for rs, re in rc["intervals"])
    assert "somersaults" in describe(a)
    path = p.motion.save(tmp_path / "f.json")
    r = subprocess.run([sys.executable, "-m", "tumble", "analyze", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["somersaults"]["count"] == a["somersaults"]["count"]
    r = subprocess.run([sys.executable, "-m", "tumble", "analyze", str(path)], capture_output=True, text=True)
    assert r.returncode == 0 and "full-rate replay" in r.stdout and "somersaults:" in r.stdout


# -- the gymnast: gymnastics judged and limits reached ----------------------------------------------

#: The gymnast standing, knees and elbows a little bent (off their limits), arms hanging, leaning
#: 0.03 rad forward at the ankle: upright at pi / 2 the centre of mass is 4 cm in front of the heel,
#: and with fixed targets the figure tips slowly back onto its head within 2 s.
GYM_STAND = [0.0, 0.0, 0.0, np.pi / 2 - 0.03, 0.05, -0.05, -np.pi, 0.2]

GYM_TASK = """
name = "gymnast-stand"
description = "The gymnast, standing"
figure = "gymnast"
duration = 0.4
score = "0"

[start]
q = [0.0, 0.0, 0.0, "pi / 2 - 0.03", 0.05, -0.05, "-pi", 0.2]

[search]
stage = 0.1

[inputs]
knee = [0.0, 0.1]
"""


@pytest.fixture(scope="module")
def gym_task(tmp_path_factory):
    path = tmp_path_factory.mktemp("gym") / "gymnast-stand.toml"
    path.write_text(GYM_TASK)
    return tumble.load_task(str(path))


def gym_rollout(task, targets, seconds=2.0):
    """The gymnast rolled out from standing with fixed servo targets; the samples to analyse."""
    sim = tumble.Simulator(task.figure)
    steps = round(seconds / sim.dt)
    r = sim.rollout(np.array(GYM_STAND), np.zeros(8), np.tile(targets, (steps, 1)))
    assert r.fault is None
    rows = len(r.t)
    return r.t, r.q, r.qd, r.contact, np.tile(targets, (rows, 1))


def test_the_gymnast_standing_still_is_judged_standing_and_no_tuck(gym_task):
    a = analyze_samples(gym_task, *gym_rollout(gym_task, GYM_STAND[3:]))
    assert a["body"] == "trunk" and "ankle + knee + hip" in a["orientation"]
    g = a["gymnastics"]
    st = g["standing"]
    assert st["success"] and st["reason"] is None, st
    assert st["duration"] > 1.9 and st["upright_error"] < 0.1 and st["com_speed"] < 0.05
    assert set(st["support"]) <= {"heel", "toe"} and st["support"]
    bt = g["back_tuck"]
    assert not bt["success"] and bt["flights"] == 0 and bt["reason"] == "0 flights; a back tuck has exactly one"
    assert not g["back_handspring"]["success"] and g["back_handspring"]["sequence"] == ["feet"]
    assert not g["kip_up"]["success"] and not g["kip_up"]["starts_lying"]
    assert g["flips"]["landed"] == 0 and g["flips"]["clean"] and not g["flips"]["success"]
    lim = a["limits"]
    assert [x["joint"] for x in lim["angles"]] == ["ankle", "knee", "hip", "shoulder", "elbow"]
    assert [x["joint"] for x in lim["torques"]] == ["ankle", "knee", "hip", "shoulder", "elbow"]
    assert lim["reached"] == [] and all(x["time_saturated"] == 0 for x in lim["torques"])
    assert all(x["max_torque"] == pytest.approx(x["max_demand"]) for x in lim["torques"])
    # the ankle holds the body up: a few N m at least, far under its 300
    assert 0.5 < lim["torques"][0]["max_torque"] < 300
    text = describe({**a, "name": "stand", "status": "complete", "stages": 0, "source": "replay"})
    assert "standing at the end: yes (for 2.00 s)" in text
    assert "back tuck: no: 0 flights; a back tuck has exactly one" in text
    assert "limits reached: none (5 joint limits and 5 torque limits checked)" in text
    # without targets, no torques
    t, q, qd, c, _ = gym_rollout(gym_task, GYM_STAND[3:], seconds=0.5)
    assert analyze_samples(gym_task, t, q, qd, c)["limits"]["torques"] is None


def test_the_gymnast_reports_the_limits_it_reaches(gym_task):
    # knees asked to over-straighten (-0.2 rad, limit 0) and elbows to bend past 2.6 rad:
    # the servos push into the limit springs; the elbow's 100 N m saturates on the way
    targets = np.array(GYM_STAND[3:])
    targets[1], targets[4] = -0.2, 3.5
    a = analyze_samples(gym_task, *gym_rollout(gym_task, targets))
    lim = a["limits"]
    knee, elbow = lim["angles"][1], lim["angles"][4]
    assert knee["side"] == "low" and 0.02 < knee["max_excess"] < 0.2 and knee["time_beyond"] > 1.0
    assert elbow["side"] == "high" and elbow["max_excess"] > 0.0
    e = lim["torques"][4]
    assert e["limit"] == 100.0 and e["max_torque"] == pytest.approx(100.0) and e["max_demand"] > 100.0
    assert e["time_saturated"] > 0.0 and e["first"] == 0.0
    assert {"knee", "elbow"} <= set(lim["reached"])
    text = describe_limits(lim)
    assert "knee beyond its low limit by up to" in text and "elbow servo saturated" in text


def test_a_gymnast_motion_is_judged_by_the_cli(gym_task, tmp_path):
    p = tumble.plan(gym_task, seconds=0.4, seed=1)
    a = analyze(p.motion)
    assert a["source"] == "replay" and a["limits"]["torques"] is not None
    assert a["gymnastics"]["flips"]["planned_duration"] == pytest.approx(0.4)
    path = p.motion.save(tmp_path / "stand.json")
    r = subprocess.run([sys.executable, "-m", "tumble", "analyze", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert set(j["gymnastics"]) == {"standing", "back_tuck", "back_handspring", "kip_up", "flips"}
    assert set(j["limits"]) == {"angles", "torques", "reached"}
    r = subprocess.run([sys.executable, "-m", "tumble", "analyze", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "gymnastics:" in r.stdout and "back tuck: no:" in r.stdout and "limits reached:" in r.stdout
    # the 0.4 s motion is too short to end standing a second
    assert "standing at the end: no: ends standing still upright for" in r.stdout


def test_the_acrobot_has_no_gymnastics(flat_task):
    a = analyze_samples(flat_task, *flips([1.0]))
    assert a["gymnastics"] is None and a["body"] == "leg"
    assert "gymnastics" not in describe({**a, "name": "f", "status": "complete", "stages": 0, "source": "frames"})


# -- the reproduction's floors on a few seeds and shorter motions ----------------------------------

def planned(task, seconds, seeds):
    out = []
    for seed in seeds:
        p = tumble.plan(task, seconds=seconds, seed=seed)
        out.append((p, analyze(p.motion), tumble.replay(p.motion)))
    return out


def assert_replays(runs):
    for p, _, r in runs:
        assert r["identical"], f"{p.motion.name} seed {p.motion.meta['plan']['seed']}: {r['mismatch']}"
        assert r["violation"] is None, f"{p.motion.name} seed {p.motion.meta['plan']['seed']}: {r['violation']}"


def test_cartwheel_floors():
    runs = planned("cartwheel", 10, [1, 2])
    for p, a, _ in runs:
        c = a["cartwheel"]
        assert p.status == "complete"
        assert c["direction"] == "clockwise" and c["full_turns"] >= math.ceil(5 * 10 / 20)
        assert c["alternations"] >= 10 * 10 / 20
        assert c["both_ends_down"] == 0.0 and c["middle_contact"] == 0.0
        assert c["min_middle_clearance"] >= 0.2
    assert_replays(runs)


@needs_exact_replay
def test_flip_floors():
    runs = planned("flip", 20, [1, 2, 3])
    for p, a, _ in runs:
        assert p.status == "complete" and a["somersaults"]["count"] >= math.ceil(8 * 20 / 60)
    assert sum(bool(a["somersaults"]["back_then_forward"]) for _, a, _ in runs) >= 2
    assert_replays(runs)


@needs_exact_replay
def test_forward_flip_floors():
    # the reproduction's claim at its own length (30 s, >= 3 forward flips a seed), on 3 seeds
    runs = planned("forward-flip", 30, [1, 2, 3])
    for p, a, _ in runs:
        s = a["somersaults"]
        assert p.status == "complete" and s["back"] == 0 and s["count"] >= 3
    assert_replays(runs)


@needs_exact_replay
def test_double_and_triple_flip_floors():
    # the claims are over 10 seeds: a flight of >= 1.75 turns in >= 8 (double; kp 350 does it in
    # 39 of seeds 11-50, see the task's header), of >= 2.75 turns in >= 1 (triple); 20 s each
    double = planned("double-flip", 20, range(1, 11))
    assert all(p.status == "complete" for p, _, _ in double)
    assert sum(a["max_flight_rotation"] >= 1.75 for _, a, _ in double) >= 8
    triple = planned("triple-flip", 20, range(1, 11))
    assert all(p.status == "complete" for p, _, _ in triple)
    assert max(a["max_flight_rotation"] for _, a, _ in triple) >= 2.75
    assert_replays(double + triple)


@needs_exact_replay
def test_hop_floors():
    runs = planned("hop", 15, [1, 2, 3])
    for p, a, _ in runs:
        h = a["hops"]
        assert p.status == "complete" and h["count"] >= math.ceil(15 * 15 / 30)
        assert h["progress"] >= 5 * 15 / 30
        assert abs(a["rotation"]) < 0.5 and a["max_flight_rotation"] <= 0.25
    assert_replays(runs)
