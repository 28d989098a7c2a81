"""Luxo across rugged terrain (the paper's Section 5, docs/luxo.md): the figure, the five jump
primitives and their measured table, falls pruned mid-jump, the built-in and generated
courses crossed with no fall on replay, branch and bound, and the terrain command."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import tumble
from tumble import _core, luxo, terrain_gen

SEEDS = [1, 2, 3, 4, 5]
COURSES = ["luxo-steps", "luxo-slopes", "luxo-gap", "luxo-gaps"]


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def course_plans():
    """Every built-in course planned on seeds 1-5 (a few hundred trials each)."""
    return {(name, s): tumble.plan(name, seed=s, trials=luxo.TRIALS) for name in COURSES for s in SEEDS}


# -- the figure and its primitives ---------------------------------------------------------

def test_the_figure_is_three_links_on_two_servo_hinges():
    fig = tumble.load_figure("luxo")
    d = fig.to_dict()
    assert [link["name"] for link in d["links"]] == ["base", "leg", "head"]
    assert fig.joint_names == ["hip", "neck"]
    assert fig.coord_names == ["x", "y", "theta", "hip", "neck"]
    assert fig.contact_names == ["back", "front", "belly", "nape", "lamp"]
    masses = {link["name"]: link["mass"] for link in d["links"]}
    assert masses["base"] > masses["leg"] + masses["head"], "a base heavy enough to land on"


def test_standing_luxo_stays_standing():
    task = tumble.load_task("luxo")
    sim = tumble.Simulator(task.figure)
    hold = np.tile(task.q0[3:], (2000, 1))
    r = sim.rollout(np.array(task.q0), np.zeros(5), hold)
    assert r.ok
    assert not r.contact[:, 2:].any()
    # the base stays level; its penalty contacts chatter at the step's frequency, which with
    # the implicit servo damping creeps the base back about 0.6 mm/s (docs/physics.md)
    assert abs(r.q[-1, 2]) < 1e-3 and abs(r.q[-1, 0]) < 3e-3


def test_five_primitives_of_three_phases_of_0_13_s():
    task = tumble.load_task("luxo")
    assert task.primitives == ["hop", "skip", "jump", "stride", "leap"]
    assert task.stage == pytest.approx(0.39)
    phases = luxo.primitive_phases(task)
    assert all(len(ph) == 3 and all(d == 0.13 for d, _ in ph) for _, ph in phases)
    # replayed, each phase's targets are held for exactly 130 steps of 1 ms
    inputs = [{"primitive": k} for k in range(5)]
    r = _core.replay(task, json.dumps(inputs))
    assert r["stage_starts"] == [0, 390, 780, 1170, 1560]
    for k, (_, ph) in enumerate(phases):
        for i, (_, targets) in enumerate(ph):
            rows = r["targets"][390 * k + 130 * i: 390 * k + 130 * (i + 1)]
            assert (rows == np.array(targets)).all(), (k, i)
        # and nothing else: the row before and after belong to the neighbouring phases
        assert not (r["targets"][390 * k + 130] == np.array(ph[0][1])).all()


def documented_table(source: str) -> dict[str, tuple[float, float, float]]:
    rows = re.findall(r"^# \| (\w+) +\|.*\| ([\d.]+) m +\| ([\d.]+) m \| ([\d.]+) s \|$", source, re.M)
    return {name: (float(d), float(h), float(a)) for name, d, h, a in rows}


def test_the_documented_table_is_what_the_primitives_do():
    rows = luxo.measure_primitives()
    for name in ["luxo"] + COURSES:
        table = documented_table(tumble.load_task(name).source)
        assert list(table) == ["hop", "skip", "jump", "stride", "leap"], name
        for r in rows:
            d, h, a = table[r["primitive"]]
            assert r["clean"], r
            assert r["distance"] == pytest.approx(d, abs=0.006)
            assert r["height"] == pytest.approx(h, abs=0.006)
            assert r["air"] == pytest.approx(a, abs=0.006)
    distances = [r["distance"] for r in rows]
    assert distances == sorted(distances) and distances[0] < 0.15 and distances[-1] > 0.7
    # every luxo task carries the same primitives
    sources = {name: tumble.load_task(name).source.split("[[primitive]]", 1)[1] for name in ["luxo"] + COURSES}
    assert len(set(sources.values())) == 1


def test_from_a_standing_start_only_the_leap_clears_the_pit():
    gap = tumble.load_terrain("gap")
    for x in (1.17, 1.14, 1.1):  # the base's front 3 to 10 cm before the lip
        clean = [r["primitive"] for r in luxo.measure_primitives(terrain=gap, x=x) if r["clean"] and r["distance"] > 0.4]
        assert clean == ["leap"], x


def test_between_the_two_pits_a_shorter_jump_must_come_first():
    gaps = tumble.load_terrain("gaps")
    # where a leap from the first lip lands (front about 0.4 m before the second lip), no leap
    # clears the second pit; a jump brings the base close enough for one
    after = [r["primitive"] for r in luxo.measure_primitives(terrain=gaps, x=1.9) if r["clean"]]
    assert "leap" not in after and "jump" in after
    closer = [r["primitive"] for r in luxo.measure_primitives(terrain=gaps, x=2.25) if r["clean"]]
    assert "leap" in closer


# -- falls ---------------------------------------------------------------------------------

def test_a_fall_in_the_middle_of_a_jump_prunes_it():
    flat = tumble.load_task("luxo")
    leap = json.dumps([{"primitive": 4}])
    r = _core.replay(flat, leap)
    assert r["violation"] is None
    sim = tumble.Simulator(flat.figure)
    lamp = sim.measure(r["q"][200], r["qd"][200]).points["lamp"][0]
    end = sim.measure(r["q"][390], r["qd"][390]).points["lamp"][0]
    # a 1 cm post whose top is 1 cm above where the shade passes 0.2 s into the leap
    x0, x1, top = lamp[0] - 0.005, lamp[0] + 0.005, lamp[1] + 0.01
    post = f'name = "post"\npoints = [[0, 0], [{x0}, 0], [{x0}, {top}], [{x1}, {top}], [{x1}, 0], [3, 0]]\n'
    task = _core.Task.from_toml(flat.source, flat.file, terrain=("post", post))
    r = _core.replay(task, leap)
    row, clause = r["violation"]
    assert clause == "fall" and 150 <= row <= 201, r["violation"]
    # unobstructed, the shade would end the stage past the post and high above the ground
    assert end[0] > x1 + 0.05 and end[1] > 0.3


def test_the_duration_is_a_cap_when_a_task_has_a_goal():
    p = tumble.plan("luxo-gaps", seconds=1.0, seed=1)
    assert p.status == "budget_exhausted" and not p.stats["goal_reached"]


# -- the courses ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", COURSES)
def test_every_builtin_course_is_crossed_on_five_seeds_with_no_fall_on_replay(course_plans, name):
    for s in SEEDS:
        p = course_plans[name, s]
        assert p.status == "complete" and p.stats["goal_reached"], (name, s)
        r = tumble.replay(p.motion)
        assert r["identical"] and r["violation"] is None, (name, s, r)
        end = p.task.terrain.points[-1][0]
        assert p.motion.point("back")[-1, 0] > end


def test_falls_prune_a_large_share_of_the_trials(course_plans):
    # the only prune clauses are falls; the smooth slopes see the fewest (docs/luxo.md)
    shares = {}
    for name in COURSES:
        falls = sum(sum(course_plans[name, s].stats["pruned"][k] for k in luxo.FALLS) for s in SEEDS)
        trials = sum(course_plans[name, s].stats["trials"] for s in SEEDS)
        shares[name] = falls / trials
    assert all(0.2 < v < 0.8 for v in shares.values()), shares
    assert min(shares, key=shares.get) == "luxo-slopes", shares
    assert all(set(course_plans[name, 1].stats["pruned"]) == set(luxo.FALLS) for name in COURSES)


def test_no_stage_moves_the_base_further_than_the_bound_allows(course_plans):
    # the bound's 1 m per stage is conservative: no stage tried in any search beat it, and no
    # planned stage comes near it
    for p in course_plans.values():
        assert p.stats["bound_exceeded"] == 0
        m = p.motion
        base = (m.point("back")[:, 0] + m.point("front")[:, 0]) / 2
        starts = [round(t * m.fps) for t in m.meta["stage_starts"]] + [len(m.t) - 1]
        gains = [base[b] - base[a] for a, b in zip(starts, starts[1:])]
        assert max(gains) < 1.0


def test_the_motion_carries_its_course(course_plans, tmp_path):
    m = course_plans["luxo-gaps", 1].motion
    out = m.save(tmp_path / "gaps.json")
    back = tumble.Motion.load(out)
    assert back.terrain.name == "gaps"
    assert back.terrain.points == tumble.load_terrain("gaps").points
    assert tumble.replay(back)["identical"]


# -- branch and bound ----------------------------------------------------------------------

def test_branch_and_bound_saves_trials_and_never_loses_a_crossing(course_plans):
    plain_trials = bnb_trials = cuts = 0
    tasks = [(tumble.load_task(n), n, s) for n in COURSES for s in SEEDS]
    tasks += [(luxo.generated_task(g), f"rugged-{g}", 1) for g in range(1, 7)]
    for task, name, s in tasks:
        with_bound = course_plans.get((name, s)) or tumble.plan(task, seed=s, trials=luxo.TRIALS)
        without = tumble.plan(task, seed=s, trials=luxo.TRIALS, branch_and_bound=False)
        assert without.stats["bound_cuts"] == 0
        assert with_bound.stats["bound_exceeded"] == 0
        if without.stats["goal_reached"]:
            assert with_bound.stats["goal_reached"], (name, s)
        # the same plan but for the last window, where the goal ends it at whichever stage
        # reaching it the search met first
        a, b = with_bound.inputs, without.inputs
        assert luxo.agree_until_goal(a, b, task.depth_max), (name, s)
        plain_trials += without.stats["trials"]
        bnb_trials += with_bound.stats["trials"]
        cuts += with_bound.stats["bound_cuts"]
        assert with_bound.stats["trials"] < without.stats["trials"], (name, s)
    assert cuts > 0
    assert bnb_trials < 0.85 * plain_trials, (bnb_trials, plain_trials)


def test_agree_until_goal_compares_all_but_the_last_window():
    a = [1, 2, 3, 4, 5, 6, 7, 8]
    assert luxo.agree_until_goal(a, a[:6] + [0, 0, 0], 4)  # differs only in the last 5 stages
    assert not luxo.agree_until_goal(a, [9] + a[1:], 4)
    assert luxo.agree_until_goal([1], [2], 4)


def test_typed_search_settings_change_only_the_search():
    """Search settings are typed overrides of the plan, not edits of the task's text."""
    t = tumble.load_task("luxo-gap")
    p = tumble.plan(t, seed=1, trials=2000, commit="first", depth_max=6, v_retry=-1.0, branch_and_bound=False)
    own = p.motion.meta["plan"]["planner_settings"]
    assert (own["commit"], own["depth_max"], own["v_retry"], own["branch_and_bound"]) == ("first", 6, -1.0, False)
    assert p.task.source == t.source and p.stats["bound_cuts"] == 0


def test_figure_5s_rule_commits_to_the_first_path_through_the_window():
    # the same course with Figure 5's rule: crossed, in far fewer trials and more jumps, and
    # branch and bound has almost nothing to cut
    t = tumble.load_task("luxo-gap")
    best = tumble.plan(t, seed=1, trials=luxo.TRIALS)
    first = tumble.plan(t, seed=1, trials=luxo.TRIALS, commit="first")
    assert first.stats["goal_reached"] and best.stats["goal_reached"]
    assert first.stats["trials"] * 5 < best.stats["trials"]
    assert len(first.inputs) > len(best.inputs)


def test_commit_is_checked_when_a_task_is_read():
    t = tumble.load_task("luxo-gap")
    with pytest.raises(tumble.TaskError, match="first.*best"):
        tumble.Task.from_toml(t.source.replace('commit = "best"', 'commit = "last"'), "<last>")
    with pytest.raises(tumble.InputError, match="last"):
        tumble.plan(t, seed=1, trials=10, commit="last")
    flip = tumble.load_task("flip")
    assert flip.commit == "first"
    src = flip.source.replace("[search]\n", '[search]\ncommit = "best"\n')
    with pytest.raises(tumble.TaskError, match="primitive"):
        _core.Task.from_toml(src, "flip-best.toml")


# -- generated and drawn courses -----------------------------------------------------------

def test_a_generated_course_is_a_function_of_its_seed():
    a, b, c = terrain_gen.generate(4), terrain_gen.generate(4), terrain_gen.generate(5)
    assert a == b and a != c
    t = terrain_gen.course_terrain(a)
    ys = [y for _, y in t.points]
    walk = [y for y in ys if y > -1]
    assert min(walk) >= terrain_gen.LOW and max(walk) <= terrain_gen.HIGH
    assert all(y == terrain_gen.PIT_FLOOR for y in ys if y <= -1)
    assert t.points[0] == (0.0, 0.0) and t.points[-1][0] > 6.0


def test_at_least_18_of_20_generated_courses_are_crossed():
    crossed = [g for g in range(1, 21) if tumble.plan(luxo.generated_task(g), seed=1, trials=luxo.TRIALS).stats["goal_reached"]]
    assert len(crossed) >= 18, crossed


def test_points_files_read_as_courses(tmp_path):
    f = tmp_path / "drawn.csv"
    f.write_text("x,y\n0, 0\n1.2, 0  # a step up\n1.2, 0.08\n2.5, 0.08\n", encoding="utf-8")
    label, src = terrain_gen.course_source(f)
    t = terrain_gen.course_terrain(src, label)
    assert t.points == [(0.0, 0.0), (1.2, 0.0), (1.2, 0.08), (2.5, 0.08)]
    task = tumble.task.on_terrain("luxo", f)
    assert task.terrain.points == t.points and task.terrain.source == src
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0\n1 2 3\n", encoding="utf-8")
    with pytest.raises(tumble.TerrainError, match=r"bad.txt:2: expected two numbers"):
        terrain_gen.course_source(bad)
    back = tmp_path / "back.txt"
    back.write_text("0 0\n-1 0\n", encoding="utf-8")
    with pytest.raises(tumble.TerrainError, match="goes back"):
        terrain_gen.course_terrain(terrain_gen.course_source(back)[1])


def test_terrain_command_and_plan_across_a_drawn_course(tmp_path):
    out = tmp_path / "r7.toml"
    r = cli("terrain", "--seed", "7", "-o", str(out))
    assert r.returncode == 0 and "rugged-7" in r.stdout
    assert out.read_text() == terrain_gen.generate(7)
    r = cli("terrain", "--seed", "7")
    assert r.returncode == 0 and r.stdout == terrain_gen.generate(7)
    drawn = tmp_path / "drawn.txt"
    drawn.write_text("0 0\n1.0 0\n1.0 0.06\n2.0 0.06\n2.6 0\n3.4 0\n", encoding="utf-8")
    motion = tmp_path / "m.json"
    r = cli("plan", "luxo", "--terrain", str(drawn), "--seed", "1", "-o", str(motion), "--quiet")
    assert r.returncode == 0, r.stderr
    m = tumble.Motion.load(motion)
    assert m.terrain.points[-1] == (3.4, 0.0)
    assert m.point("back")[-1, 0] > 3.4
    r = cli("replay", str(motion))
    assert r.returncode == 0 and "no prune clause is violated" in r.stdout
    r = cli("terrain")
    assert r.returncode == 2 and "--seed" in r.stderr
    r = cli("plan", "luxo", "--terrain", str(tmp_path / "missing.txt"))
    assert r.returncode == 2 and "missing.txt" in r.stderr


def test_a_bound_that_stages_beat_is_reported():
    # 0.2 m a stage is far below a leap: stages beat it, and the summary warns
    t = tumble.load_task("luxo-gap")
    p = tumble.plan(t, seed=1, trials=20_000, score=lambda v: (v["back.x"] + v["front.x"]) / 2,
                    bound=lambda v: (v["back.x"] + v["front.x"]) / 2 + 0.2 * v["remaining"])
    assert p.stats["bound_exceeded"] > 0
    assert "WARNING" in p.summary() and "not conservative" in p.summary()
    ok = tumble.plan("luxo-gap", seed=1, trials=20_000)
    assert ok.stats["bound_exceeded"] == 0 and "WARNING" not in ok.summary()
    assert f"set aside {ok.stats['bound_cuts']} nodes" in ok.summary()


def test_the_jump_over_the_pit_is_found_in_the_motion():
    m = tumble.plan("luxo-gap", seed=1, trials=luxo.TRIALS).motion
    lip = max(x for x, y in m.terrain.points if y < -1)
    assert lip == 1.82
    jump = luxo.takeoff_jump(m, lip)
    assert jump in m.meta["task"]["primitives"]
    with pytest.raises(ValueError, match="never passes"):
        luxo.takeoff_jump(m, 100.0)
