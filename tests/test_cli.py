"""The command line: outputs and exit statuses (0 ok, 1 check failed, 2 bad input,
3 incomplete, 130 interrupted)."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import tumble


def run(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def test_tasks_lists_one_line_per_builtin():
    r = run("tasks")
    assert r.returncode == 0
    names = [line.split()[0] for line in r.stdout.splitlines()]
    assert {"cartwheel", "flip", "forward-flip", "hop"} <= set(names)


def test_plan_writes_a_motion_and_a_summary(tmp_path):
    out = tmp_path / "f.json"
    r = run("plan", "flip", "--seconds", "2", "--seed", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "flip: complete, 2.00 s planned in 10 stages" in r.stdout
    assert f"wrote {out}" in r.stdout
    m = tumble.Motion.load(out)
    assert m.status == "complete" and m.meta["plan"]["seed"] == 1
    r = run("replay", str(out))
    assert r.returncode == 0
    assert "bit for bit" in r.stdout and "no prune clause is violated" in r.stdout
    r = run("analyze", str(out))
    assert r.returncode == 0 and "2.00 s" in r.stdout
    r = run("analyze", str(out), "--json")
    assert json.loads(r.stdout)["duration"] == pytest.approx(2.0)


def test_python_dash_m_and_the_entry_point_agree(tmp_path):
    # the entry point installed beside this Python (the venv's bin/, on PATH or not)
    exe = shutil.which("tumble", path=str(Path(sys.executable).parent)) or "tumble"
    r = subprocess.run([exe, "tasks"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == run("tasks").stdout


def test_an_incomplete_plan_exits_3_and_still_writes_the_partial_motion(tmp_path):
    out = tmp_path / "partial.json"
    r = run("plan", "hop", "--seconds", "30", "--trials", "25", "-o", str(out))
    assert r.returncode == 3, r.stderr
    assert "budget_exhausted" in r.stdout
    m = tumble.Motion.load(out)
    assert m.status == "budget_exhausted" and 0 < len(m.inputs)


def test_bad_input_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nfigure = "acrobot"\nscore = "depth +"\n[start]\nq = [0, 0, 1.5, 0]\n[inputs]\nwaist = [-1, 1]\n')
    r = run("plan", str(bad))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"tumble: error: {bad}:3:"), r.stderr
    for args in (["plan", "nosuchtask"], ["replay", str(tmp_path / "missing.json")], ["plan", "flip", "--seconds", "-1"]):
        r = run(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert "error" in r.stderr


def test_a_tampered_motion_fails_replay_with_exit_1(tmp_path):
    out = tmp_path / "f.json"
    assert run("plan", "flip", "--seconds", "1", "-o", str(out)).returncode == 0
    d = json.loads(out.read_text())
    d["frames"]["qd"][50][1] *= 1.0000001
    out.write_text(json.dumps(d))
    r = run("replay", str(out))
    assert r.returncode == 1 and "differs" in r.stdout


def test_ctrl_c_interrupts_with_130_and_writes_the_partial_motion(tmp_path):
    out = tmp_path / "long.json"
    # Ctrl-C as a terminal sends it, even when the tests run where SIGINT is ignored (nohup, a
    # shell's background job): the child starts with the default disposition, as from a terminal
    p = subprocess.Popen([sys.executable, "-m", "tumble", "plan", "hop", "--seconds", "100000", "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(3.0)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "interrupted" in stdout
    assert tumble.Motion.load(out).status == "interrupted"


def test_bench_reports_rates_and_ratios_as_json():
    # numbers only: speed is never asserted; the shape and the ratios' consistency are
    r = run("bench", "--quick", "--only", "rollout", "--only", "plan", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    tb = out["rollout"]["tumble"]
    assert tb["steps"] == 200_000 and tb["steps_per_s"] > 0 and len(tb["repeats"]) == 3
    mj = out["rollout"]["mujoco"]
    if mj is not None:  # the test extra installs MuJoCo
        assert out["rollout"]["ratio"] == pytest.approx(tb["steps_per_s"] / mj["steps_per_s"])
    plan = out["plan"]
    assert plan["task"] == "flip" and len(plan["runs"]) == 2
    assert all(r["status"] == "complete" and 0 <= r["overhead"] < 1 for r in plan["runs"])
    assert plan["python_callables"]["slowdown"] > 1


def test_bench_measures_the_prune_clauses_on_the_same_steps():
    r = run("bench", "--quick", "--only", "clauses", "--json")
    assert r.returncode == 0, r.stderr
    runs = json.loads(r.stdout)["clauses"]["runs"]
    assert [x["task"] for x in runs] == ["flip", "luxo-gaps", "hop"]
    for x in runs:
        assert x["steps"] > 0 and x["with_clauses"] > 0 and x["without_clauses"] > 0
        assert x["ratio"] == pytest.approx(x["with_clauses"] / x["without_clauses"])


def test_bench_gymnast_plans_each_task_within_its_trials_and_runs_its_path_again():
    r = run("bench", "--quick", "--only", "gymnast", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)["gymnast"]
    assert out["trials"] == 5_000 and out["seeds"] == 1
    assert [t["task"] for t in out["tasks"]] == ["gymnast-back-tuck", "gymnast-back-handspring", "gymnast-kip-up"]
    for t in out["tasks"]:
        (run1,) = t["runs"]
        # none of them is solved in 5,000 trials: each search runs to its budget
        assert run1["status"] == "budget_exhausted" and run1["trials"] == 5_000, t["task"]
        assert run1["steps_per_s"] == pytest.approx(run1["steps"] / run1["plan_wall"])
        assert 0 <= t["median"]["overhead"] < 1
        c = t["stage_runner"]
        # the path's stages again: every one survives, 0.2 s each (the tasks' stages, at 1 ms)
        assert t["stages"] >= 1 and c["steps"] == 200 * t["stages"], t["task"]
        assert c["ratio"] == pytest.approx(c["with_clauses"] / c["without_clauses"])
    text = run("bench", "--quick", "--only", "gymnast")
    assert text.returncode == 0 and "gymnast-kip-up" in text.stdout and "with clauses" in text.stdout


def test_clause_cost_refuses_inputs_that_are_not_a_plan_of_the_task():
    from tumble import _core

    tk = tumble.load_task("flip")
    # the waist held at its limit folds the acrobot onto its head: a clause holds
    with pytest.raises(tumble.InputError, match="pruned by clause"):
        _core.clause_cost(tk, json.dumps([{"targets": [2.5]}] * 20), 1)
    p = tumble.plan(tk, seconds=2.0, seed=1)
    c = _core.clause_cost(tk, json.dumps(p.inputs), 2)
    assert c["steps"] == 2000 and c["repeat"] == 2


def test_bench_cores_runs_the_same_plans_on_one_worker_and_on_every_core():
    r = run("bench", "--quick", "--only", "cores", "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)["cores"]
    assert out["workers"] == 2 and out["same_plans"] is True
    assert out["one_worker_wall"] > 0 and out["speedup"] == pytest.approx(out["one_worker_wall"] / out["workers_wall"])


def test_bench_parallel_plans_each_task_three_ways_and_the_threads_change_no_plan():
    r = run("bench", "--quick", "--only", "parallel", "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)["parallel"]
    assert out["threads"] == 2 and out["batch"] == 16
    assert [row["task"] for row in out["rows"]] == ["flip", "hop"]
    for row in out["rows"]:
        assert row["same_plans"] is True
        assert row["complete"]["sequential"] == 2 and row["complete"]["batch_threads"] == 2
        m = row["median_wall"]
        assert row["threads_speedup"] == pytest.approx(m["batch_one_thread"] / m["batch_threads"])
        assert row["against_sequential"] == pytest.approx(m["sequential"] / m["batch_threads"])
        assert row["realtime_factor"] == pytest.approx(out["seconds"] / m["sequential"])


def test_bench_growth_plans_each_length_in_its_own_process():
    r = run("bench", "--quick", "--only", "growth", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)["growth"]
    assert [row["seconds"] for row in out["rows"]] == [5.0, 10.0, 20.0]
    for row in out["rows"]:
        (one,) = row["runs"]
        # each child planned its own length, and its memory was measured (a Python process
        # with tumble imported holds more than 10 MiB)
        assert one["status"] == "complete" and one["planned"] == pytest.approx(row["seconds"])
        assert one["trials"] > 0 and one["peak_live_nodes"] >= 1 and one["rss_mib"] > 10
    x = np.log([row["seconds"] for row in out["rows"]])
    want = np.polyfit(x, np.log([row["wall"] for row in out["rows"]]), 1)[0]
    assert out["wall_exponent"] == pytest.approx(want)


def test_bench_text_names_each_benchmark():
    r = run("bench", "--quick", "--only", "luxo")
    assert r.returncode == 0, r.stderr
    assert "branch and bound" in r.stdout and "fewer than" in r.stdout and "crossed" in r.stdout
    bad = run("bench", "--only", "nothing")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
