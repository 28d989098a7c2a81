"""Regressions of the fresh-machine issue in planning, simulation and the binding: each test is
named for the bug it pins, and its docstring states the property."""

from __future__ import annotations

import time
import tomllib

import numpy as np
import pytest

import tumble
from tumble import _core
from tumble.errors import InternalError, TumbleError


# -- Python callables and branch and bound agree ---------------------------------------------

def base_x(v):
    """Luxo's `base_x` let: the middle of its base."""
    return (v["back.x"] + v["front.x"]) / 2


@pytest.fixture(scope="module")
def luxo_plain():
    return tumble.plan("luxo", seconds=6, seed=0)


def test_score_callable_without_bound_turns_branch_and_bound_off(luxo_plain):
    """The task's bound bounds the task's score: with another score it must not cut anything."""
    p = tumble.plan("luxo", seconds=6, seed=0, score=lambda v: 3 * base_x(v))
    assert p.stats["bound_cuts"] == 0 and p.stats["bound_exceeded"] == 0
    assert luxo_plain.stats["bound_cuts"] > 0
    assert p.motion.meta["plan"]["callables"]["score"].endswith("<lambda>")


def test_score_and_bound_callables_written_as_the_task_plan_as_the_task_does(luxo_plain):
    """Score and bound from one evaluator: callables computing the task's own score and bound
    order and cut the same nodes, so the plan is the task's, and no stage beats the bound."""
    p = tumble.plan("luxo", seconds=6, seed=0, score=base_x, bound=lambda v: base_x(v) + 1.0 * v["remaining"])
    assert p.stats["bound_exceeded"] == 0
    assert p.inputs == luxo_plain.inputs
    assert p.stats["bound_cuts"] == luxo_plain.stats["bound_cuts"]


def test_goal_callable_replaces_the_task_goal():
    """A goal callable that holds at once ends the plan at its first surviving stage."""
    p = tumble.plan("luxo", seconds=6, seed=0, goal=lambda v: v["depth"] >= 1)
    assert p.status == "complete" and p.stats["goal_reached"] and len(p.inputs) == 1


def test_replay_of_a_plan_made_with_prune_callables_is_no_false_failure():
    """A plan pruned by callables is replayed with them; without them its clauses are not
    claimed violated, since the task's own clauses were not the plan's."""
    never = [lambda v: False, lambda v: False]
    p = tumble.plan("flip", seconds=1, seed=0, prune=never, trials=2000)
    assert p.motion.meta["plan"]["callables"]["prune"][0].endswith("<lambda>")
    r = tumble.replay(p.motion)
    assert r["identical"] and r["violation"] is None and not r["clauses_checked"]
    r = tumble.replay(p.motion, prune=never)
    assert r["identical"] and r["violation"] is None and r["clauses_checked"]
    always = [lambda v: True, lambda v: False]
    r = tumble.replay(p.motion, prune=always)
    assert r["violation"] is not None and r["violation"][1] == "joint_low"


# -- exceptions in callbacks reach the caller -------------------------------------------------

class Boom(Exception):
    pass


@pytest.mark.parametrize("task", ["flip", "luxo-gaps"])
def test_an_exception_in_a_progress_callback_is_raised(task):
    """Only Ctrl-C means interrupted: a progress callback's exception is the caller's."""
    def progress(p):
        raise Boom("from the callback")

    with pytest.raises(Boom, match="from the callback"):
        tumble.plan(task, seconds=2, seed=0, progress=progress)


def test_an_exception_in_a_score_callable_is_raised():
    def score(v):
        raise Boom("from the score")

    with pytest.raises(Boom):
        tumble.plan("flip", seconds=1, seed=0, score=score)


def test_progress_returning_false_interrupts():
    p = tumble.plan("flip", seconds=3000, seed=0, progress=lambda p: False)
    assert p.status == "interrupted"


# -- time is counted, not accumulated --------------------------------------------------------

def test_rollout_time_is_step_times_dt():
    """t = k dt exactly: 2000 steps end at 2.0, not 1.9999999999998905."""
    sim = tumble.Simulator(tumble.load_figure("acrobot"), terrain=tumble.Terrain.flat(-1e6), dt=0.001)
    r = sim.rollout(np.array([0.0, 0.0, np.pi / 2, 0.0]), np.zeros(4), np.zeros((2000, 1)))
    assert r.t[-1] == 2.0
    np.testing.assert_array_equal(r.t, np.arange(2001) * 0.001)


def test_motion_stage_starts_are_multiples_of_the_stage():
    p = tumble.plan("flip", seconds=4, seed=2)
    steps = round(p.task.stage / p.task.dt)
    assert p.motion.meta["stage_starts"] == [k * steps * p.task.dt for k in range(20)]


def test_a_clause_on_stage_t_fires_on_its_step():
    """`stage.t >= 0.1` holds from the 100th step of a stage exactly: the plan can never get
    past the first stage."""
    src = tumble.load_task("flip").source.replace('head_low = "head.y < 0.4"',
                                                 'head_low = "head.y < 0.4"\nlate = "stage.t >= 0.1"')
    tk = tumble.Task.from_toml(src, "<late>")
    p = tumble.plan(tk, seconds=1, seed=0, trials=50, trace=True)
    assert p.stats["pruned"]["late"] == 50


# -- numerical trouble is a failed stage, never an exception ----------------------------------

@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_an_absurd_gain_on_a_slope_is_a_fault_not_a_panic(integrator):
    """kp = 1e300: the first step blows up; RK4 checks its sub-steps, so no NaN reaches the
    terrain, and the rollout reports a fault."""
    slope = tumble.Terrain.from_points("slope", [(-10.0, -5.0), (10.0, 5.0)])
    sim = tumble.Simulator(tumble.load_figure("acrobot"), terrain=slope, integrator=integrator, kp=1e300)
    r = sim.rollout(np.array([0.0, 0.02, 1.2, 0.3]), np.zeros(4), np.full((50, 1), 2.0))
    assert r.fault is not None
    assert np.isfinite(r.q).all() and np.isfinite(r.qd).all()


def test_terrain_queries_at_nan_do_not_panic():
    t = tumble.Terrain.from_points("t", [(0.0, 0.0), (1.0, 1.0)])
    h = t.height(float("nan"))
    assert h != h or np.isfinite(h)
    assert t.height(float("inf")) == 1.0 and t.height(float("-inf")) == 0.0


# -- no panic crosses into Python ------------------------------------------------------------

def test_a_panic_in_the_core_becomes_an_internal_error():
    """The guard every entry point runs in turns a panic into a TumbleError with its message."""
    with pytest.raises(InternalError, match="forced for the test") as e:
        _core._force_internal_error("forced for the test")
    assert isinstance(e.value, TumbleError)
    assert "a bug in tumble" in str(e.value)


# -- budgets bound time and memory -----------------------------------------------------------

def test_a_day_long_plan_with_a_small_trial_budget_ends_at_once():
    """`--seconds 86400 --trials 1000` ends after 1000 trials with a clear status."""
    t0 = time.perf_counter()
    p = tumble.plan("flip", seconds=86400, seed=0, trials=1000)
    assert time.perf_counter() - t0 < 60  # generous: a hang, not a speed, is what this catches
    assert p.status == "budget_exhausted" and p.stats["limit"] == "trials"
    assert p.stats["trials"] == 1000
    assert p.stats["peak_live_nodes"] <= 1001


def test_the_node_limit_bounds_live_nodes():
    p = tumble.plan("flip", seconds=60, seed=0, max_nodes=40)
    assert p.status == "budget_exhausted" and p.stats["limit"] == "live_nodes"
    assert p.stats["peak_live_nodes"] <= 41


# -- motion files do not grow with the trial count --------------------------------------------

def test_motion_files_keep_a_depth_histogram_not_every_trial():
    p = tumble.plan("flip", seconds=4, seed=1)
    saved = p.motion.meta["stats"]
    assert "trial_depths" not in saved
    assert sum(saved["depth_histogram"]) == p.stats["trials"]
    counts = np.bincount(p.stats["trial_depths"], minlength=len(saved["depth_histogram"]))
    assert list(counts) == saved["depth_histogram"]
    traced = tumble.plan("flip", seconds=4, seed=1, trace=True)
    assert len(traced.motion.meta["stats"]["trial_depths"]) == traced.stats["trials"]


# -- settings Python needs come from the core ------------------------------------------------

def test_primitive_phases_come_from_the_core():
    """The core's parse of the primitives matches the task file's text."""
    tk = tumble.load_task("luxo-gaps")
    doc = tomllib.loads(tk.source)
    joints = tk.figure.joint_names
    hold = dict(zip(joints, tk.q0[len(tk.q0) - len(joints):]))
    phases = tk.primitive_phases
    assert [name for name, _ in phases] == [p["name"] for p in doc["primitive"]]
    for (_, got), p in zip(phases, doc["primitive"]):
        want = [(ph["duration"], [{**hold, **ph["targets"]}[j] for j in joints]) for ph in p["phases"]]
        assert [(d, list(t)) for d, t in got] == want
    assert tumble.load_task("flip").primitive_phases == []


def test_plan_takes_a_terrain_directly():
    p = tumble.plan("luxo", seconds=2, seed=0, terrain="gap")
    assert p.task.terrain.name == "gap"
    assert p.motion.task.terrain.name == "gap"
    flat = tumble.Terrain.from_points("drawn", [(-5.0, 0.0), (0.5, 0.0), (0.6, -0.05), (20.0, -0.05)])
    p = tumble.plan("luxo", seconds=2, seed=0, terrain=flat)
    assert p.motion.task.terrain.points == flat.points


# -- arguments of the Python API -------------------------------------------------------------

@pytest.mark.parametrize("kw", [{"seed": -5}, {"seed": 10**23}, {"seed": 1.5}, {"trials": -1}, {"trials": 2**64},
                                {"max_nodes": 0}, {"time_limit": float("nan")}, {"time_limit": -1.0}])
def test_plan_refuses_arguments_out_of_range_with_an_input_error(kw):
    """Seeds and budgets are unsigned 64-bit: anything else is an InputError, not an
    OverflowError from the binding."""
    with pytest.raises(tumble.InputError):
        tumble.plan("flip", seconds=1, **kw)


def test_load_task_of_a_directory_says_so(tmp_path):
    with pytest.raises(tumble.TaskError, match="is a directory"):
        tumble.load_task(tmp_path)


def test_plan_terrain_option_on_the_command_line(tmp_path):
    """`tumble plan --terrain` is declared by the plan command itself and takes a course."""
    from tumble.cli import main

    out = tmp_path / "gap.json"
    assert main(["plan", "luxo", "--terrain", "gap", "--seconds", "1", "--quiet", "-o", str(out)]) in (0, 3)
    assert tumble.Motion.load(out).task.terrain.name == "gap"


# -- the whole state ------------------------------------------------------------------------

def test_a_rollout_resumed_from_its_final_state_is_the_whole_rollout_bit_for_bit():
    """300 steps, then 1700 from `.final`, equal 2000 steps: the anchors (a foot is down) and the
    step count travel in the state."""
    sim = tumble.Simulator("acrobot", kp=200, kd=20)
    rng = np.random.default_rng(0)
    targets = np.repeat(rng.uniform(-2, 2, (10, 1)), 200, axis=0)
    targets[:400] = 0.0  # standing on its foot through the seam
    whole = sim.rollout(sim.start([0.0, 0.0, np.pi / 2 + 0.05, 0.0]), targets)
    a = sim.rollout(sim.start([0.0, 0.0, np.pi / 2 + 0.05, 0.0]), targets[:300])
    assert any(active for active, _, _ in a.final.anchors)  # the foot is down at the seam
    b = sim.rollout(a.final, targets[300:])
    assert a.final.step == 300 and a.final.t == 0.3
    np.testing.assert_array_equal(np.vstack([a.q, b.q[1:]]), whole.q)
    np.testing.assert_array_equal(np.concatenate([a.t, b.t[1:]]), whole.t)
    assert b.final == whole.final
    # the old form starts afresh
    old = sim.rollout(np.array([0.0, 0.0, np.pi / 2 + 0.05, 0.0]), np.zeros(4), targets)
    np.testing.assert_array_equal(old.q, whole.q)


def test_motion_files_keep_the_whole_state_at_each_stage_start(tmp_path):
    """A stage's start state from the file resumes the motion exactly: simulating the stage's
    targets from it gives the stored frames."""
    p = tumble.plan("hop", seconds=2, seed=1)
    m = tumble.Motion.load(p.motion.save(tmp_path / "hop.json"))
    k = 4
    st = m.stage_state(k)
    assert st.step == k * 200 and st.t == m.meta["stage_starts"][k]
    sim = m.simulator()
    tg = np.tile(m.inputs[k]["targets"], (200, 1))
    r = sim.rollout(st, tg)
    assert r.final == m.stage_state(k + 1)


# -- planners by name, typed settings --------------------------------------------------------

def test_a_planner_by_name_with_typed_settings_is_recorded_in_the_motion(tmp_path):
    p = tumble.plan("luxo-gaps", seconds=2, seed=1, planner="best_first", depth_max=2)
    plan_meta = p.motion.meta["plan"]
    assert plan_meta["planner"] == "best_first"
    assert plan_meta["planner_settings"]["depth_max"] == 2 and plan_meta["planner_settings"]["commit"] == "best"
    assert plan_meta["sampler"]["name"] == "primitives"
    again = tumble.Motion.load(p.motion.save(tmp_path / "m.json"))
    assert again.meta["plan"]["planner_settings"] == plan_meta["planner_settings"]
    default = tumble.plan("luxo-gaps", seconds=2, seed=1)
    assert default.motion.meta["plan"]["planner_settings"]["depth_max"] == tumble.load_task("luxo-gaps").depth_max


def test_unknown_planners_and_misspelt_settings_are_input_errors():
    with pytest.raises(tumble.InputError, match="no_such"):
        tumble.plan("flip", seconds=1, planner="no_such")
    with pytest.raises(tumble.InputError, match="v_retyr"):
        tumble.plan("flip", seconds=1, v_retyr=-2.0)


def test_a_guarded_panic_prints_nothing_but_the_error():
    """The panic hook is silent inside a guarded call (its message is the InternalError's), so
    the command line shows one line, never a Rust panic report."""
    import subprocess
    import sys

    code = ("from tumble import _core\n"
            "try:\n    _core._force_internal_error('quiet please')\n"
            "except Exception as e:\n    print(type(e).__name__, e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == ""
    assert r.stdout.startswith("InternalError") and "quiet please" in r.stdout


def test_ctrl_c_inside_a_progress_callback_is_an_interruption_not_an_error():
    """Only Ctrl-C means interrupted: a KeyboardInterrupt that lands while the callback runs
    ends the plan "interrupted", with its partial motion, as one between callbacks does."""
    def progress(p):
        raise KeyboardInterrupt

    p = tumble.plan("flip", seconds=3000, seed=0, progress=progress)
    assert p.status == "interrupted" and len(p.inputs) > 0


def test_a_task_names_its_planner_and_a_misspelt_one_is_located():
    src = tumble.load_task("flip").source.replace("[search]\n", '[search]\nplanner = "best_first"\n', 1)
    tk = tumble.Task.from_toml(src, "named.toml")
    assert tk.planner == "best_first" and tumble.load_task("flip").planner == "best_first"
    assert tumble.plan(tk, seconds=1, seed=1).motion.meta["plan"]["planner"] == "best_first"
    bad = src.replace('planner = "best_first"', 'planner = "best_frist"')
    with pytest.raises(tumble.TaskError, match=r"named\.toml:\d+:\d+: .*best_frist.*did you mean 'best_first'"):
        tumble.Task.from_toml(bad, "named.toml")
