"""The planner arena: the baselines through the Python API, the step budget, and `tumble arena`
(its files, resumption, bad input, the quick form)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import tumble
from tumble.arena import ENTRIES, RUN_KEYS, builtin_tasks, run_arena, run_one

BASELINES = ["predictive_sampling", "cem", "mppi", "samcon", "sst"]


def run(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, timeout=timeout)


def without_wall(r: dict) -> dict:
    return {k: v for k, v in r.items() if k != "wall_seconds"}


@pytest.mark.parametrize("planner", BASELINES + ["best_first"])
def test_every_planner_plans_a_task_within_its_step_budget(planner):
    p = tumble.plan("flip", seconds=4, seed=3, planner=planner, steps=60_000)
    assert p.stats["steps"] <= 60_000
    assert p.motion.meta["plan"]["planner"] == planner
    assert p.motion.meta["plan"]["steps_budget"] == 60_000
    if p.status != "complete":
        assert p.status == "budget_exhausted" and p.stats["limit"] == "steps"
    # whatever it planned replays bit for bit and unpruned
    r = tumble.replay(p.motion)
    assert r["identical"] and r["violation"] is None


def test_a_baseline_completes_a_short_flip_and_is_deterministic():
    a = tumble.plan("flip", seconds=2, seed=5, planner="predictive_sampling", steps=2_000_000)
    b = tumble.plan("flip", seconds=2, seed=5, planner="predictive_sampling", steps=2_000_000)
    assert a.status == "complete" and a.motion.duration == pytest.approx(2.0)
    assert a.inputs == b.inputs
    assert a.motion.meta["plan"]["planner_settings"]["samples"] == 10


def test_a_baseline_plans_primitives():
    p = tumble.plan("luxo", seconds=2, seed=1, planner="samcon", steps=300_000)
    assert all("primitive" in i for i in p.inputs)
    assert tumble.replay(p.motion)["identical"]


def test_a_baseline_setting_misspelt_is_an_input_error():
    with pytest.raises(tumble.InputError, match="samplez"):
        tumble.plan("flip", seconds=1, planner="cem", steps=10_000, samplez=4)
    with pytest.raises(tumble.InputError, match="no planner named"):
        tumble.plan("flip", seconds=1, planner="cme", steps=10_000)


def test_a_task_file_may_name_a_baseline_and_its_settings(tmp_path):
    from tumble.resources import builtin_source

    src = tmp_path / "t.toml"
    flip = builtin_source("tasks", "flip")
    src.write_text(flip.replace("[search]\n", '[search]\nplanner = "mppi"\n')
                   + "\n[search.settings]\nsamples = 20\nhorizon = 3\n")
    p = tumble.plan(src, seconds=1, seed=1, steps=100_000)
    assert p.motion.meta["plan"]["planner"] == "mppi"
    assert p.motion.meta["plan"]["planner_settings"]["samples"] == 20
    # the caller's settings go over the file's
    q = tumble.plan(src, seconds=1, seed=1, steps=100_000, samples=12)
    assert q.motion.meta["plan"]["planner_settings"] == {**p.motion.meta["plan"]["planner_settings"], "samples": 12}
    src.write_text(flip.replace("[search]\n", '[search]\nplanner = "mppi"\n') + "\n[search.settings]\nsamplez = 20\n")
    with pytest.raises(tumble.TaskError, match="samplez"):
        tumble.load_task(src)


def test_run_one_records_a_run_and_is_a_pure_function_of_its_seed():
    e = ENTRIES["cem"]
    a = run_one("flip", e, 2, 50_000)
    assert list(a)[: len(RUN_KEYS)] == list(RUN_KEYS)
    assert a["steps"] <= 50_000 and a["planner"] == "cem" and a["budget_steps"] == 50_000
    assert a["purpose"] is not None  # somersaults, read from the analysis
    assert without_wall(run_one("flip", e, 2, 50_000)) == without_wall(a)


def test_plan_takes_a_planner_its_settings_and_a_step_budget(tmp_path):
    out = tmp_path / "m.json"
    r = run("plan", "flip", "--seconds", "2", "--planner", "mppi", "--planner-settings", '{"samples": 16}',
            "--steps", "400000", "-o", str(out), "--quiet")
    assert r.returncode in (0, 3), r.stderr
    m = tumble.Motion.load(out)
    assert m.meta["plan"]["planner"] == "mppi" and m.meta["plan"]["planner_settings"]["samples"] == 16
    assert m.meta["stats"]["steps"] <= 400_000 and m.meta["plan"]["steps_budget"] == 400_000
    for args, what in [(["--planner", "cme"], 'no planner named "cme"'),
                       (["--planner", "cem", "--planner-settings", '{"samplez": 3}'], "samplez"),
                       (["--planner-settings", "[1]"], "--planner-settings"),
                       (["--steps", "0"], "--steps")]:
        r = run("plan", "flip", "--seconds", "1", *args, "-o", str(out), "--quiet")
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and what in r.stderr, r.stderr


def test_arena_writes_its_files_and_resumes(tmp_path):
    out = tmp_path / "arena"
    r = run("arena", "--tasks", "flip", "hop", "--planners", "best_first", "samcon", "--seeds", "1",
            "--budgets", "2e4,1e5", "-o", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "arena.json").read_text())
    runs = data["runs"]
    assert len(runs) == 2 * 2 * 2
    for x in runs:
        assert set(RUN_KEYS) <= set(x)
        assert x["steps"] <= x["budget_steps"]
        assert x["status"] in ("complete", "budget_exhausted", "infeasible")
    md = (out / "arena.md").read_text()
    assert "## flip" in md and "## hop" in md and "curve-flip.png" in md and "| `samcon` |" in md
    assert (out / "curve-hop.png").stat().st_size > 1000
    assert "<table>" in (out / "arena.html").read_text()
    assert list((out / "films").glob("flip-*.png"))
    # a second seed: only its runs are new; the old ones are kept as they were
    r = run("arena", "--tasks", "flip", "hop", "--planners", "best_first", "samcon", "--seeds", "2",
            "--budgets", "2e4,1e5", "-o", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    again = json.loads((out / "arena.json").read_text())["runs"]
    assert len(again) == 8 + 8
    old = {(x["task"], x["planner"], x["seed"], x["budget_steps"]): x for x in again}
    for x in runs:
        assert old[(x["task"], x["planner"], x["seed"], x["budget_steps"])] == x  # wall time too: not re-run


def test_arena_refuses_bad_input(tmp_path):
    for args, what in [(["--planners", "cme"], "no planner named 'cme'"),
                       (["--tasks", "flipp"], "no built-in task or file named 'flipp'"),
                       (["--budgets", "1e5,x"], "--budgets"),
                       (["--budgets", "0"], "--budgets")]:
        r = run("arena", *args, "--seeds", "1", "-o", str(tmp_path / "a"))
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and what in lines[0], r.stderr
    bad = tmp_path / "b"
    bad.mkdir()
    (bad / "arena.json").write_text('{"runs": [{"task": "flip"}]}')
    r = run("arena", "--tasks", "flip", "--planners", "cem", "--seeds", "1", "--budgets", "1e4", "-o", str(bad))
    assert r.returncode == 2 and "not an arena's results" in r.stderr


def test_the_input_spaces_run_only_where_they_apply(tmp_path):
    runs = run_arena(["luxo"], ["best_first", "best_first:poses"], seeds=[1], budgets=[20_000], out=tmp_path)
    assert {x["planner"] for x in runs} == {"best_first"}


def test_every_contestant_has_a_registered_planner():
    from tumble import _core

    names = set(_core.planner_names()) if hasattr(_core, "planner_names") else None
    for e in ENTRIES.values():
        if names is not None:
            assert e.planner in names
        p = tumble.plan("flip", seconds=0.4, seed=1, planner=e.planner, steps=5_000, **e.settings,
                        **({"space": e.space} if e.space else {}))
        assert p.stats["steps"] <= 5_000
    assert "gymnast-back-tuck" in builtin_tasks()


# -- the quick form, as CI runs it ----------------------------------------------------------------

@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("arena-quick")
    r = run("arena", "--quick", "-o", str(out), "--quiet", timeout=1200)
    return r, out


def test_quick_runs_every_planner_on_every_built_in_task(quick):
    r, out = quick
    assert r.returncode == 0, r.stderr
    runs = json.loads((out / "arena.json").read_text())["runs"]
    assert {x["task"] for x in runs} == set(builtin_tasks())
    assert {x["planner"] for x in runs} == set(ENTRIES)
    assert {x["seed"] for x in runs} == {1, 2} and {x["budget_steps"] for x in runs} == {30_000, 300_000}
    for x in runs:
        assert x["steps"] <= x["budget_steps"], x
    # the input spaces run on servo targets only: not on Luxo's primitives
    assert not [x for x in runs if x["task"].startswith("luxo") and x["planner"] == "best_first:poses"]
    # every baseline runs on Luxo's primitives
    assert {x["planner"] for x in runs if x["task"] == "luxo"} >= set(BASELINES)


def test_quick_report_has_a_curve_a_table_and_film_strips(quick):
    r, out = quick
    md = (out / "arena.md").read_text()
    for task in builtin_tasks():
        assert f"## {task}" in md and (out / f"curve-{task}.png").exists()
    runs = json.loads((out / "arena.json").read_text())["runs"]
    drawn = {(x["task"], x["planner"]) for x in runs if x["seconds"] > 0}
    films = list((out / "films").glob("*.png"))
    assert len(films) == len(drawn)
    html = (out / "arena.html").read_text()
    assert html.count("<img") == len(builtin_tasks()) + len(films)
