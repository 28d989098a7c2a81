"""Sweeps as Ray tasks: a local Ray head on the loopback address with two CPUs (its own token),
a sweep through it, and the same files as a local run."""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

RAY = str(Path(sys.executable).with_name("ray"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    env = {**os.environ, "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": secrets.token_hex(16),
           "RAY_BACKEND_LOG_LEVEL": "error"}
    port = free_port()
    temp = tmp_path_factory.mktemp("ray")
    start = subprocess.run([RAY, "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=2",
                            "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp}"],
                           env=env, capture_output=True, text=True, timeout=180)
    assert start.returncode == 0, start.stderr
    try:
        yield f"127.0.0.1:{port}", env
    finally:
        subprocess.run([RAY, "stop", "--force"], env=env, capture_output=True, timeout=120)
        shutil.rmtree(temp, ignore_errors=True)


def tumble(*args, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, timeout=timeout,
                          env=env)


def test_plan_seeds_on_ray_writes_the_files_a_local_run_writes(cluster, tmp_path):
    address, env = cluster
    r = tumble("plan", "flip", "--seeds", "1-4", "--seconds", "4", "--ray", address, "-o", str(tmp_path / "ray"), env=env)
    assert r.returncode == 0, r.stderr
    r = tumble("plan", "flip", "--seeds", "1-4", "--seconds", "4", "--workers", "1", "-o", str(tmp_path / "local"))
    assert r.returncode == 0, r.stderr
    for seed in range(1, 5):
        name = f"flip-seed{seed}.json"
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name


def test_arena_on_ray_is_the_arena_run_here(cluster, tmp_path):
    address, env = cluster
    args = ["arena", "--tasks", "flip", "luxo", "--planners", "best_first", "cem", "samcon", "--seeds", "2",
            "--budgets", "3e4", "--no-films", "--quiet"]
    r = tumble(*args, "--ray", address, "-o", str(tmp_path / "ray"), env=env)
    assert r.returncode == 0, r.stderr
    r = tumble(*args, "-o", str(tmp_path / "local"))
    assert r.returncode == 0, r.stderr

    def runs(d):
        return [{k: v for k, v in x.items() if k != "wall_seconds"} for x in json.loads((d / "arena.json").read_text())["runs"]]

    assert runs(tmp_path / "ray") == runs(tmp_path / "local")
    for f in (tmp_path / "local" / "inputs").rglob("*.json"):
        assert (tmp_path / "ray" / f.relative_to(tmp_path / "local")).read_bytes() == f.read_bytes()


def test_plan_many_and_a_track_sweep_on_ray(cluster, monkeypatch):
    address, env = cluster
    for k in ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN"):
        monkeypatch.setenv(k, env[k])
    import tumble as t
    from tumble.track import sweep

    a = t.plan_many([1, 2, 3], task="hop", seconds=2, ray=address)
    b = t.plan_many([1, 2, 3], task="hop", seconds=2, workers=1)
    assert [p.inputs for p in a] == [p.inputs for p in b]
    assert [p.status for p in a] == [p.status for p in b]
    s_ray = sweep("flip", pushes=[0.0, 10.0], seeds=[1, 2], seconds=3, ray=address)
    s_here = sweep("flip", pushes=[0.0, 10.0], seeds=[1, 2], seconds=3, workers=1)
    strip = lambda s: [{k: v for k, v in r.items() if k not in ("realtime_factor", "replan_ms")} for r in s["runs"]]
    assert strip(s_ray) == strip(s_here)
    # tumble reproduce's runs: planned there, analysed and checked the same
    from tumble.experiments.registry import Context

    there = Context(seeds=[1, 2], quick=True, out=Path("unused"), ray=address).runs("hop", 2.0)
    here = Context(seeds=[1, 2], quick=True, out=Path("unused"), workers=1).runs("hop", 2.0)
    assert [r.motion.inputs for r in there] == [r.motion.inputs for r in here]
    assert [r.analysis["hops"] for r in there] == [r.analysis["hops"] for r in here]
    import ray

    ray.shutdown()


def test_a_ray_address_where_no_cluster_answers_is_one_line(tmp_path):
    r = tumble("plan", "flip", "--seeds", "1-2", "--seconds", "1", "--ray", f"127.0.0.1:{free_port()}",
               "-o", str(tmp_path / "x"))
    assert r.returncode == 2
    assert r.stderr.strip().startswith("tumble: error: --ray") and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = tumble("plan", "flip", "--seconds", "1", "--ray", "auto", "-o", str(tmp_path / "y.json"))
    assert r.returncode == 2 and "--seeds" in r.stderr
