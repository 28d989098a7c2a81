"""Independent plans on several threads (issue 16: both cores): `tumble.plan_many`, `tumble plan
--seeds --workers` and `tumble reproduce --workers` give exactly what planning one by one gives."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import tumble
from tumble.experiments.registry import Context


def _same(a: tumble.Plan, b: tumble.Plan) -> None:
    assert a.inputs == b.inputs
    assert a.status == b.status and a.stats["trials"] == b.stats["trials"]
    assert (a.motion.q == b.motion.q).all()


def test_plan_many_gives_the_plans_planned_one_by_one(tmp_path):
    seeds = [1, 2, 3, 4]
    many = tumble.plan_many(seeds, task="flip", seconds=3, workers=2)
    for s, p in zip(seeds, many):
        one = tumble.plan("flip", seconds=3, seed=s)
        _same(p, one)
        # and the files written from them are the same bytes
        p.motion.save(tmp_path / f"many{s}.json")
        one.motion.save(tmp_path / f"one{s}.json")
        assert (tmp_path / f"many{s}.json").read_bytes() == (tmp_path / f"one{s}.json").read_bytes()


def test_plan_many_takes_tasks_pairs_and_dicts_in_order():
    jobs = ["hop", ("flip", 5), {"task": "cartwheel", "seed": 2, "seconds": 1.0}]
    many = tumble.plan_many(jobs, seconds=2, workers=3)
    assert [p.motion.name for p in many] == ["hop", "flip", "cartwheel"]
    _same(many[0], tumble.plan("hop", seconds=2, seed=0))
    _same(many[1], tumble.plan("flip", seconds=2, seed=5))
    _same(many[2], tumble.plan("cartwheel", seconds=1.0, seed=2))
    with pytest.raises(tumble.InputError, match="needs task="):
        tumble.plan_many([1, 2])
    with pytest.raises(tumble.InputError, match="workers"):
        tumble.plan_many([1], task="flip", workers=0)
    with pytest.raises(tumble.InputError, match="progress"):
        tumble.plan_many([1], task="flip", progress=True)
    # an error in one plan is raised, not lost
    with pytest.raises(tumble.InputError, match="seconds"):
        tumble.plan_many([1, 2], task="flip", seconds=-1.0, workers=2)


def _cli(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, cwd=cwd)


def test_plan_seeds_writes_the_files_one_plan_at_a_time_writes(tmp_path):
    r = _cli("plan", "flip", "--seconds", "2", "--seeds", "1-3,7", "--workers", "2", "-o", str(tmp_path / "many"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("wrote ") == 4
    for s in (1, 2, 3, 7):
        r = _cli("plan", "flip", "--seconds", "2", "--seed", str(s), "--quiet", "-o", str(tmp_path / f"one{s}.json"))
        assert r.returncode == 0, r.stderr
        assert (tmp_path / "many" / f"flip-seed{s}.json").read_bytes() == (tmp_path / f"one{s}.json").read_bytes()


@pytest.mark.parametrize("bad", ["3-1", "1,1", "x", "1-", "-2"])
def test_a_bad_seed_list_is_one_line_and_status_2(bad, tmp_path):
    r = _cli("plan", "flip", "--seconds", "1", "--seeds", bad, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--seeds" in r.stderr, r.stderr


def test_plan_seeds_wants_a_folder(tmp_path):
    r = _cli("plan", "flip", "--seconds", "1", "--seeds", "1-2", "-o", str(tmp_path / "x.json"))
    assert r.returncode == 2 and "folder" in r.stderr


def test_the_experiments_runs_are_the_same_on_one_worker_or_two(tmp_path):
    runs = {}
    for workers in (1, 2):
        lines: list[str] = []
        ctx = Context(seeds=[1, 2, 3], quick=True, out=tmp_path / str(workers), log=lines.append, workers=workers)
        rs = ctx.runs("flip", 2.0, trials=20_000)
        runs[workers] = ([r.motion.inputs for r in rs], [r.seed for r in rs], [line.split(":")[0] for line in lines])
    assert runs[1] == runs[2]
    assert runs[2][1] == [1, 2, 3] and runs[2][2] == [f"  flip 2 s seed {s}" for s in (1, 2, 3)]


def test_the_parallel_search_plans_the_same_on_one_thread_and_two():
    a = tumble.plan("hop", seconds=4, seed=2, batch=8, threads=1)
    b = tumble.plan("hop", seconds=4, seed=2, batch=8, threads=2)
    assert a.status == b.status == "complete"
    assert a.inputs == b.inputs and a.stats["trials"] == b.stats["trials"]
    assert a.motion.meta["plan"]["planner_settings"]["batch"] == 8
    # a batch of one is the paper's sequential search
    assert tumble.plan("hop", seconds=4, seed=2, batch=1, threads=2).inputs == tumble.plan("hop", seconds=4, seed=2).inputs
    # Python callables cannot be copied to other threads: the batch runs on this one, the same plan
    c = tumble.plan("flip", seconds=2, seed=1, batch=4, threads=2, score=lambda v: -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"])
    d = tumble.plan("flip", seconds=2, seed=1, batch=4, threads=1, score=lambda v: -10 * abs(v["com.x"] - v["foot.x"]) + v["depth"])
    assert c.inputs == d.inputs
    with pytest.raises(tumble.InputError, match="batch"):
        tumble.plan("hop", seconds=1, batch=0)


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts the process's threads in /proc")
def test_the_parallel_search_from_python_runs_on_threads_of_its_own():
    """`tumble.plan(..., threads=2)` copies the task's evaluator for a crew of the calling thread
    and one helper thread (the Python API's evaluator used to refuse to be copied, and every
    batch ran on the calling thread alone); with a Python callable it still runs on the caller's
    thread alone. Counted as the process's threads while the plan runs (its progress callback,
    about every 0.1 s)."""

    def threads_during(**kw):
        seen = []

        def progress(_):
            seen.append(len(os.listdir("/proc/self/task")))

        tumble.plan("gymnast-back-tuck", seed=1, trials=20000, batch=16, progress=progress, **kw)
        assert seen, "the plan ended before its first progress report"
        return max(seen)

    one = threads_during(threads=1)
    assert threads_during(threads=2) >= one + 1
    assert threads_during(threads=2, score=lambda v: v["depth"]) < one + 1
