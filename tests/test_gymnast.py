"""The planar gymnast (issue 13): its anthropometry, its servos' speed-dependent limits, standing
still, and its back-tuck, kip-up and flips tasks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import tumble
from tumble.analysis import analyze_samples

DATA = Path(__file__).parent / "data"
STAND = np.array([0.0, -0.002, 0.0, 1.54, 0.0, 0.0, -np.pi, 0.0])
CROUCH = np.array([1.1, 1.6, -1.4, -np.pi, 0.0])
EXTEND = np.array([2.3, 0.0, 0.0, -np.pi, 0.0])


@pytest.fixture(scope="module")
def gymnast():
    return tumble.load_figure("gymnast")


def test_a_155_kg_human_of_1_60_m(gymnast):
    d = gymnast.to_dict()
    masses = {link["name"]: link["mass"] for link in d["links"]}
    assert list(masses) == ["foot", "shank", "thigh", "trunk", "upper_arm", "forearm"]
    assert sum(masses.values()) == pytest.approx(55.0, abs=0.05)
    # de Leva's (1996) women: the trunk with the head is about half the body, the thighs 30 %
    assert masses["trunk"] / 55.0 == pytest.approx(0.4925, abs=0.005)
    assert masses["thigh"] / 55.0 == pytest.approx(0.2956, abs=0.005)
    assert gymnast.joint_names == ["ankle", "knee", "hip", "shoulder", "elbow"]
    for p in ("toe", "heel", "pelvis", "head", "hand", "kneecap", "shoulder_pt", "elbow_pt"):
        assert p in gymnast.point_names
    assert d["body"] == "trunk"
    sim = tumble.Simulator("gymnast")
    m = sim.measure(STAND, np.zeros(8))
    assert m.points["head"][0, 1] == pytest.approx(1.60, abs=0.02)


def test_it_stands_still_on_its_feet(gymnast):
    sim = tumble.Simulator("gymnast")
    r = sim.rollout(STAND, np.zeros(8), np.tile(STAND[3:], (2500, 1)))
    assert r.ok
    a = analyze_samples(tumble.load_task("gymnast-back-tuck"), r.t, r.q, r.qd, r.contact)
    g = a["gymnastics"]
    assert g["standing"]["success"], g["standing"]["reason"]
    assert not g["back_tuck"]["success"]
    m = sim.measure(r.q, r.qd)
    assert m.points["head"][:, 1].min() > 1.5


def takeoff_speed(figure) -> float:
    """Upward speed of the centre of mass when the feet leave the ground in a squat jump."""
    sim = tumble.Simulator(figure)
    targets = np.vstack([np.tile(CROUCH, (600, 1)), np.tile(EXTEND, (600, 1))])
    r = sim.rollout(STAND, np.zeros(8), targets)
    m = sim.measure(r.q, r.qd)
    off = np.flatnonzero(~r.contact.any(axis=1) & (np.arange(len(r.t)) > 600))
    assert off.size, "the jump never left the ground"
    return float(m.com[off[0], 3])


def test_servos_push_less_the_faster_they_turn(tmp_path):
    # the same jump with the speed dependence removed: a servo's power is then unbounded
    src = (Path(__file__).resolve().parents[1] / "figures" / "gymnast.toml").read_text()
    unbounded = "\n".join(line for line in src.splitlines() if not line.startswith("max_speed"))
    path = tmp_path / "unbounded.toml"
    path.write_text(unbounded)
    bounded, free = takeoff_speed("gymnast"), takeoff_speed(str(path))
    # a strong human's squat jump leaves the ground at 2 to 3 m/s
    assert 2.0 < bounded < 3.0
    assert free > bounded + 0.2


def test_the_back_tuck_task_draws_from_poses():
    task = tumble.load_task("gymnast-back-tuck")
    assert task.space == "poses"
    names = [name for name, _ in task.poses]
    for pose in ("stand", "crouch", "tuck", "pike", "layout", "arch", "reach_up", "reach_forward", "takeoff"):
        assert pose in names


def test_a_back_tuck_plan_is_deterministic_and_keeps_within_the_limits():
    a = tumble.plan("gymnast-back-tuck", seed=3, trials=3000)
    b = tumble.plan("gymnast-back-tuck", seed=3, trials=3000)
    assert a.inputs == b.inputs and a.stats["trials"] == b.stats["trials"]
    from tumble.analysis import analyze

    lim = analyze(a.motion)["limits"]
    assert all(x["max_excess"] <= 0.05 for x in lim["angles"])
    assert all(t["max_torque"] <= t["limit"] + 1e-9 for t in lim["torques"])


def test_the_back_tuck_lands_on_its_feet_and_stands_still():
    # seed 2 plans it in 59,229 trials (10 of seeds 1-10 succeed within the task's 3,000,000:
    # docs/gymnast.md): one flight of at least 0.9 turns, landing on the feet alone, then
    # standing still upright for a second, within the joints' limits
    p = tumble.plan("gymnast-back-tuck", seed=2, trials=70_000)
    assert p.status == "complete"
    a = tumble.analyze(p.motion)
    bt = a["gymnastics"]["back_tuck"]
    assert bt["success"], bt
    assert a["gymnastics"]["standing"]["success"]
    assert all(x["max_excess"] <= 0.05 for x in a["limits"]["angles"])
    assert all(t["max_torque"] <= t["limit"] + 1e-9 for t in a["limits"]["torques"])
    # the task's `hold`: the stand found after the landing is held, not re-dealt every stage
    x = np.asarray(p.motion.input_array, dtype=float)
    assert (x[-5:] == x[-1]).all(), x[-5:]


def test_a_prune_clause_reads_how_far_a_joint_is_past_its_limits(tmp_path):
    # the knee's limits are [0, 2.6]: started 0.1 rad over-straightened, j.beyond reads 0.1
    def task(knee: float):
        path = tmp_path / f"knee{knee}.toml"
        path.write_text(f"""
name = "knee-beyond"
figure = "gymnast"
score = "depth"
duration = 0.2
[start]
q = [0.0, 0.5, 0.0, 1.54, {knee}, 0.0, "-pi", 0.0]
[search]
stage = 0.1
[inputs]
hip = [-0.1, 0.1]
[prune]
over = "knee.beyond > 0.05 or hip.beyond > 0"
""")
        return tumble.plan(str(path), seed=1, trials=50)
    assert task(-0.1).infeasible is not None
    assert task(-0.03).infeasible is None


def test_the_kip_up_starts_lying_still_with_the_hands_off_the_floor():
    tk = tumble.load_task("gymnast-kip-up")
    sim = tumble.Simulator("gymnast")
    q0 = np.asarray(tk.q0)
    r = sim.rollout(q0, np.zeros(len(q0)), np.tile(q0[3:], (1000, 1)))
    down = {n for n, c in zip(tk.figure.contact_names, r.contact[-1]) if c}
    assert {"pelvis", "back", "head"} <= down and not down & {"hand", "elbow_pt", "kneecap"}
    # it stays where it lies
    assert np.abs(r.q[-1] - q0).max() < 0.02 and np.abs(r.qd[-1]).max() < 1e-3


def test_a_kip_up_plan_starts_lying_and_keeps_its_hands_off_the_floor():
    # what any plan of it must do, solved or not: start lying on its back, never put a hand
    # down (a prune clause), keep within the joints' limits, and be the same plan for the same
    # seed and budget
    a = tumble.plan("gymnast-kip-up", seed=1, trials=20_000)
    b = tumble.plan("gymnast-kip-up", seed=1, trials=20_000)
    assert a.inputs == b.inputs
    k = tumble.analyze(a.motion)["gymnastics"]["kip_up"]
    assert k["starts_lying"] and k["hand_contact"] is None
    assert a.motion.duration > 1.0
    lim = tumble.analyze(a.motion)["limits"]
    assert all(x["max_excess"] <= 0.05 for x in lim["angles"])


def test_the_kip_up_gets_up_and_stands_still():
    # the task's limits and feedback, drawn by `poses` (seed 5 plans it in 3,883 trials; the
    # task's own space, local, needs a median of 91,119 over seeds 1-10: docs/gymnast.md
    # measures every space): the plan is complete, judged a kip-up, within the joints' limits,
    # and ends standing still
    p = tumble.plan("gymnast-kip-up", seed=5, trials=10_000, space="poses")
    assert p.status == "complete"
    a = tumble.analyze(p.motion)
    k = a["gymnastics"]["kip_up"]
    assert k["success"], k
    assert k["starts_lying"] and k["hand_contact"] is None and k["rise"] < 3.0
    assert a["gymnastics"]["standing"]["success"]
    assert all(x["max_excess"] <= 0.05 for x in a["limits"]["angles"])


def _replay_stored(name: str, stored: str) -> dict:
    """Replay a stored plan's inputs (tests/data) through the built-in task: check that no
    prune clause holds for the task's whole length, and return the motion's analysis."""
    import json

    from tumble import _core
    from tumble.engines import engine_for
    from tumble.motion import motion_from_replay, motion_header

    data = json.loads((DATA / stored).read_text())
    task = tumble.load_task(name)
    r = _core.replay(task, json.dumps(data["inputs"]), engine=engine_for(task))
    assert r["fault"] is None and r["violation"] is None
    assert float(r["t"][-1]) == pytest.approx(task.duration)
    meta = {**motion_header(task), "inputs": data["inputs"], "plan": {"seconds": task.duration, "status": "complete"}}
    a = tumble.analyze(motion_from_replay(task, r, meta))
    assert all(x["max_excess"] <= 0.05 for x in a["limits"]["angles"])
    assert all(t["max_torque"] <= t["limit"] + 1e-9 for t in a["limits"]["torques"])
    return a


def test_a_back_handspring_replays_unpruned_and_is_judged_so():
    # seed 8's plan (47,417 trials, 16 s of planning: long for a test; 9 of seeds 1-10
    # succeed within the task's 1,000,000, docs/gymnast.md): its inputs, replayed through the
    # built-in task, meet no prune clause for the task's 5 s, and the analysis judges feet,
    # hands, feet with one backward turn, ending standing still, within the joints' limits
    task = tumble.load_task("gymnast-back-handspring")
    assert task.space == "poses" and task.duration == 5.0
    a = _replay_stored("gymnast-back-handspring", "gymnast-back-handspring-seed8.json")
    hs = a["gymnastics"]["back_handspring"]
    assert hs["success"], hs
    assert hs["sequence"] == ["feet", "hands", "feet"]
    assert 0.9 <= hs["back_turns"] <= 1.2
    assert not a["gymnastics"]["back_tuck"]["success"]  # the hands touched: not a somersault
    assert a["gymnastics"]["standing"]["success"]


def test_a_back_handspring_plan_is_deterministic_and_keeps_within_the_limits():
    a = tumble.plan("gymnast-back-handspring", seed=4, trials=3000)
    b = tumble.plan("gymnast-back-handspring", seed=4, trials=3000)
    assert a.inputs == b.inputs and a.stats["trials"] == b.stats["trials"] == 3000
    lim = tumble.analyze(a.motion)["limits"]
    assert all(x["max_excess"] <= 0.05 for x in lim["angles"])
    assert all(t["max_torque"] <= t["limit"] + 1e-9 for t in lim["torques"])


def test_the_report_gives_every_space_a_gymnast_tasks_own_larger_budget():
    from tumble.experiments.gymnast import GYMNAST_TRIALS, gymnast_trials

    # both tasks name budgets of their own, more than the report's 300,000
    for task, trials in (("gymnast-kip-up", 1_000_000), ("gymnast-back-tuck", 3_000_000)):
        assert gymnast_trials(task, quick=False) == tumble.load_task(task).trials == trials
    assert GYMNAST_TRIALS[0] == 300_000
    assert gymnast_trials("gymnast-kip-up", quick=True) == GYMNAST_TRIALS[1]


def test_three_back_tucks_in_a_row_replay_unpruned_and_are_judged_so():
    # seed 2's plan (2,187,440 trials, minutes of planning: too long for a test): its
    # inputs, replayed through the built-in task, meet no prune clause for 20 s, and the
    # analysis judges three back somersaults landed on the feet alone, within the joints' limits
    assert tumble.load_task("gymnast-flips").duration == 20.0
    a = _replay_stored("gymnast-flips", "gymnast-flips-seed2.json")
    f = a["gymnastics"]["flips"]
    assert f["success"], f
    assert f["landed"] == 3 and f["clean"] and f["planned_duration"] == 20.0
    assert a["somersaults"]["count"] == 3


def test_a_flips_plan_is_deterministic():
    task = tumble.load_task("gymnast-flips")
    assert task.duration == 20.0 and task.space == "poses" and task.trials == 6_000_000
    a = tumble.plan("gymnast-flips", seed=3, trials=3000)
    b = tumble.plan("gymnast-flips", seed=3, trials=3000)
    assert a.inputs == b.inputs and a.stats["trials"] == b.stats["trials"] == 3000
