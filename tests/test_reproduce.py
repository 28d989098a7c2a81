"""`tumble reproduce --quick`: the report has one row per claim, Figures 9 and 11 and the
difficulty table; the experiment registry takes new experiments; and the regression the
reproduction's replay floor found."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tumble
from tumble import experiments
from tumble.experiments import Claim, Context, Outcome, Table, experiment, run_all
from tumble.experiments.report import write

TASKS = ["cartwheel", "flip", "forward-flip", "double-flip", "triple-flip", "hop"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path]:
    out = tmp_path_factory.mktemp("reproduction")
    r = subprocess.run([sys.executable, "-m", "tumble", "reproduce", "--quick", "-o", str(out)],
                       capture_output=True, text=True)
    return r, out


def test_quick_writes_the_report_with_a_row_per_claim(quick):
    r, out = quick
    assert r.returncode in (0, 1), r.stderr
    results = json.loads((out / "results.json").read_text())
    claims = results["claims"]
    sections = {c["section"] for c in claims}
    assert {"4.1", "4.2", "4.3"} <= sections and len(claims) >= 16
    # the exit status says whether every claim holds
    assert r.returncode == (0 if all(c["holds"] for c in claims) else 1)
    md = (out / "report.md").read_text()
    assert "| § | claim of the paper | what we measured | test | holds |" in md
    for c in claims:
        assert c["measured"].replace("|", "\\|") in md
        assert "median" in c["measured"] or "/" in c["measured"]
    assert "QUICK" in md and "seeds**: 1, 2, 3" in md
    assert "Difficulty: every task planned for 10 s" in md
    for task in TASKS:
        assert f"| {task} | 10 s |" in md
    html = (out / "report.html").read_text()
    assert html.count("<tr>") >= len(claims) + 1 and "<h2>Claims</h2>" in html


def test_quick_draws_figures_9_and_11(quick):
    from PIL import Image

    _, out = quick
    md, html = (out / "report.md").read_text(), (out / "report.html").read_text()
    for name in ("figure9-cartwheel-joint.png", "figure11-depth-per-trial.png", "higher-order-flips.png"):
        path = out / name
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size[0] >= 600
        assert f"]({name})" in md and f"src='{name}'" in html


def test_quick_keeps_every_run_and_the_first_seeds_motions(quick):
    _, out = quick
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert {r["task"] for r in runs} == set(TASKS) | {"gymnast-back-tuck", "gymnast-back-handspring", "gymnast-kip-up", "gymnast-flips"}
    # the gymnast section plans every gymnast and acrobot task with every input space
    spaces = {r["space"] for r in runs if r["task"] == "gymnast-back-tuck"}
    assert spaces == {"uniform", "local", "poses", "adaptive"}
    # the difficulty comparison plans its 20 s runs on three times the seeds (1-9 for 1-3)
    assert {r["seed"] for r in runs} == set(range(1, 10))
    assert {r["seed"] for r in runs if r["task"] == "triple-flip"} == set(range(1, 10))
    assert {r["seed"] for r in runs if r["task"] == "gymnast-kip-up"} == {1, 2, 3}
    assert {r["space"] for r in runs if r["task"] == "gymnast-flips"} == {"uniform", "local", "poses", "adaptive"}
    assert all(r["trials"] > 0 and r["steps"] > 0 for r in runs)
    motions = sorted((out / "motions").glob("*.json"))
    assert len(motions) >= len(TASKS)
    m = tumble.Motion.load(motions[0])
    assert m.meta["plan"]["seed"] == 1


def test_a_new_experiment_module_plugs_in(tmp_path, monkeypatch):
    """What issue 6 (Luxo) will do: register an experiment; the report carries its rows."""
    experiments.load()

    @experiment("test-plug-in", "A plugged-in experiment")
    def plugged(ctx: Context) -> Outcome:
        return Outcome(claims=[Claim("5", "a claim from elsewhere", f"{len(ctx.seeds)} seeds", True, "none")],
                       tables=[Table("plug-in table", ["a"], [["1"]])])

    try:
        ctx = Context(seeds=[1, 2], quick=True, out=tmp_path, log=lambda s: None)
        done = run_all(ctx, ["test-plug-in"])
        assert [e.name for e, _, _ in done] == ["test-plug-in"]
        paths = write(ctx, done, "test", 0.0)
        md = paths["markdown"].read_text()
        assert "| 5 | a claim from elsewhere | 2 seeds | none | yes |" in md and "plug-in table" in md
    finally:
        from tumble.experiments import registry

        registry._REGISTRY.pop("test-plug-in", None)


def test_a_broken_experiment_is_a_failed_row_not_a_lost_report(tmp_path):
    @experiment("test-broken", "Raises")
    def broken(ctx: Context) -> Outcome:
        raise RuntimeError("boom")

    try:
        done = run_all(Context(seeds=[1], quick=True, out=tmp_path, log=lambda s: None), ["test-broken"])
        (claim,) = done[0][1].claims
        assert claim.holds is False and "RuntimeError: boom" in claim.measured
    finally:
        from tumble.experiments import registry

        registry._REGISTRY.pop("test-broken", None)


def test_an_unknown_experiment_is_bad_input(tmp_path):
    r = subprocess.run([sys.executable, "-m", "tumble", "reproduce", "--quick", "--only", "nope", "-o", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "no experiment nope" in r.stderr


def test_replay_reads_the_planned_inputs_bit_for_bit():
    """Regression: a motion's inputs go to the core as JSON; they must come back as the very
    numbers the planner drew, or the replayed motion drifts from the planned one (the flip task's
    60 s motions then broke prune clauses after about 11 s). Each stage's commanded target in
    the replay is the planned input, bit for bit."""
    one = tumble._core.replay(tumble.load_task("flip"), json.dumps([{"targets": [0.43892065104007827]}]))
    assert one["targets"][0, 0] == 0.43892065104007827, "read back as %r" % one["targets"][0, 0]
    p = tumble.plan("flip", seconds=20, seed=1)
    r = tumble._core.replay(p.task, json.dumps(p.inputs))
    got = np.array([r["targets"][s, 0] for s in r["stage_starts"]])
    want = np.array([i["targets"][0] for i in p.inputs])
    assert np.array_equal(got, want), f"{np.sum(got != want)} of {len(want)} inputs changed on the way in"
    assert r["violation"] is None
