"""Closed loop: tumble track, the Gymnasium environments and the learned policy."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import tumble
from tumble.learn import Policy, learn


def run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, timeout=timeout)


# -- tumble track ---------------------------------------------------------------------------------

def test_undisturbed_closed_loop_is_the_nominal_plan():
    r = tumble.track("hop", seconds=4, seed=2)
    assert r.closed_loop == {"status": "complete", "seconds": 4.0}
    assert r.open_loop == {"status": "complete", "seconds": 4.0}
    p = tumble.plan("hop", seconds=4, seed=2)
    assert r.motion.inputs == p.inputs
    assert np.array_equal(r.motion.q, p.motion.q)


def test_pushes_are_recorded_drawn_from_the_seed_and_replayed_bit_for_bit(tmp_path):
    r = tumble.track("flip", seconds=6, seed=3, push=3, every=1.0)
    assert r.pushes and all(abs(p["impulse"]) == 3 and p["seconds"] == 0.05 for p in r.pushes)
    assert [p["t"] for p in r.pushes] == sorted(p["t"] for p in r.pushes)
    again = tumble.track("flip", seconds=6, seed=3, push=3, every=1.0)
    assert again.pushes == r.pushes and np.array_equal(again.motion.q, r.motion.q)
    assert tumble.track("flip", seconds=6, seed=4, push=3, every=1.0).pushes != r.pushes
    out = tmp_path / "tracked.json"
    r.motion.save(out)
    m = tumble.Motion.load(out)
    assert m.meta["track"]["world"]["pushes"] == r.pushes
    rep = tumble.replay(m)
    assert rep["identical"], rep
    # the planner's model, not the world, replays differently: the pushes are in the motion
    p = tumble.replay(tumble.Motion.from_dict({**m.to_dict(), "track": None}))
    assert not p["identical"]


def test_closed_loop_outlasts_open_loop_under_pushes():
    closed = open_ = 0
    for seed in (1, 2, 3):
        r = tumble.track("flip", seconds=10, seed=seed, push=3)
        closed += r.closed_loop["status"] == "complete"
        open_ += r.open_loop["status"] == "complete"
        assert r.closed_loop["seconds"] >= r.open_loop["seconds"]
        assert r.realtime_factor > 0 and r.replan_ms["p99"] >= r.replan_ms["median"] > 0
    assert (closed, open_) == (3, 0)


def test_a_fall_ends_the_run_and_names_the_clause():
    r = tumble.track("flip", seconds=30, seed=2, push=15, open_loop=True)
    assert r.open_loop["status"] == "pruned" and r.open_loop["clause"] in ("joint_low", "head_low")
    assert r.open_motion.duration == pytest.approx(r.open_loop["seconds"], abs=0.25)


def test_the_world_s_terrain_is_drawn_and_shown():
    r = tumble.track("luxo-gaps", seconds=2, seed=1, terrain_noise=0.03)
    world = r.motion.terrain
    plain = tumble.load_task("luxo-gaps").terrain
    xs = np.linspace(-1, 1.4, 200)
    diff = np.array([world.height(float(x)) - plain.height(float(x)) for x in xs])
    assert 0 < np.abs(diff).max() <= 0.03 + 1e-12
    assert r.motion.meta["track"]["world"]["terrain_noise"] == 0.03


def test_mass_error_and_delay_change_the_world_not_the_plan():
    base = tumble.track("hop", seconds=2, seed=5)
    heavy = tumble.track("hop", seconds=2, seed=5, mass_error=0.1)
    late = tumble.track("hop", seconds=2, seed=5, delay=0.02)
    assert len(heavy.world["mass_factors"]) == 2 and all(0.9 <= f <= 1.1 for f in heavy.world["mass_factors"])
    # the same nominal plan (open loop replays it until the world's figure falls), another world
    for r in (heavy, late):
        n = len(r.open_motion.inputs)
        assert r.open_motion.inputs == base.open_motion.inputs[:n]
        assert not np.array_equal(r.open_motion.q[:20], base.open_motion.q[:20])


def test_track_prune_margins_are_the_planner_s(tmp_path):
    src = tumble.load_task("flip").source + '\n[track.prune]\nhead_low = "head.y < 0.7"\n'
    f = tmp_path / "flip-margin.toml"
    f.write_text(src)
    r = tumble.track(f, seconds=4, seed=1)
    assert r.closed_loop["status"] == "complete"
    # the world's clause is head.y < 0.4; undisturbed, the world is the planner's model, whose
    # clause kept the head above 0.7 at every step
    assert r.motion.point("head")[:, 1].min() >= 0.7
    assert tumble.track("flip", seconds=4, seed=1).motion.point("head")[:, 1].min() < 0.7


def test_track_cli_json_and_files(tmp_path):
    out, opened = tmp_path / "closed.json", tmp_path / "open.json"
    r = run("track", "flip", "--seconds", "3", "--seed", "1", "--push", "3", "--every", "1", "--json",
            "-o", str(out), "--open-output", str(opened))
    assert r.returncode in (0, 3), r.stderr
    s = json.loads(r.stdout)
    assert set(s) >= {"closed_loop", "open_loop", "pushes", "realtime_factor", "replan_ms"}
    assert set(s["closed_loop"]) >= {"status", "seconds"} and set(s["replan_ms"]) == {"median", "p99"}
    assert (r.returncode == 0) == (s["closed_loop"]["status"] == "complete")
    assert tumble.Motion.load(out).meta["track"]["loop"] == "closed"
    assert tumble.Motion.load(opened).meta["track"]["loop"] == "open"
    rep = run("replay", str(out))
    assert rep.returncode == 0, rep.stdout + rep.stderr
    view = run("view", str(out), "-o", str(tmp_path / "v.html"))
    assert view.returncode == 0, view.stderr


@pytest.mark.parametrize("args, what", [
    (["--push", "-1"], "--push"),
    (["--every", "0"], "--every"),
    (["--mass-error", "nan"], "--mass-error"),
    (["--mass-error", "1.5"], "mass_error"),
    (["--terrain-noise", "2"], "terrain_noise"),
    (["--replan-trials", "0"], "--replan-trials"),
])
def test_track_refuses_bad_input_in_one_line(args, what):
    r = run("track", "flip", "--seconds", "1", *args)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and what in r.stderr, r.stderr


def test_a_planner_task_of_another_figure_is_refused():
    with pytest.raises(tumble.InputError, match="another figure"):
        tumble.track("flip", seconds=1, planner_task="luxo")


# -- tumble.gym -----------------------------------------------------------------------------------

gym = pytest.importorskip("gymnasium")


def test_every_builtin_native_task_is_registered_and_passes_the_env_checker():
    import tumble.gym as tg
    from gymnasium.utils.env_checker import check_env

    assert {"tumble/Flip-v0", "tumble/LuxoGaps-v0", "tumble/Hop-v0", "tumble/Cartwheel-v0"} <= set(tg.IDS)
    for eid in ("tumble/Flip-v0", "tumble/LuxoGaps-v0", "tumble/GymnastBackTuck-v0"):
        env = gym.make(eid)
        check_env(env.unwrapped, skip_render_check=True)


def test_an_env_step_is_a_planned_stage():
    import tumble.gym as tg

    p = tumble.plan("flip", seconds=3, seed=1)
    env = tg.make_env("flip", seconds=3)
    obs, _ = env.reset(seed=0)
    total = 0.0
    for k, inp in enumerate(p.inputs):
        obs, reward, term, trunc, info = env.step(np.array(inp["targets"]))
        total += reward
        assert not term and trunc == (k == len(p.inputs) - 1)
        state = p.motion.stage_state(k + 1) if k + 1 < len(p.inputs) else None
        if state is not None:
            assert np.array_equal(obs[:4], state.q)
    assert np.array_equal(obs[:4], p.motion.q[-1])
    # the rewards sum to the change of the score, -10 |com.x - foot.x| + depth: 0 upright at
    # the start, and at the end of 15 stages
    offset = p.motion.point("com")[-1, 0] - p.motion.point("foot")[-1, 0]
    assert total == pytest.approx(-10 * abs(offset) + 15, abs=1e-9)


def test_a_pruned_stage_terminates_and_names_its_clause():
    import tumble.gym as tg

    env = tg.make_env("flip")
    env.reset()
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([2.5]))
        if term:
            break
    assert term and info["clause"] in ("joint_low", "head_low") and r == 0.0


def test_the_vector_env_steps_many_figures_and_autoresets():
    import tumble.gym as tg

    venv = gym.make_vec("tumble/Hop-v0", num_envs=6, vectorization_mode="vector_entry_point")
    assert isinstance(venv, tg.TumbleVectorEnv)
    single = [tg.make_env("hop") for _ in range(6)]
    obs, _ = venv.reset(seed=0)
    for e in single:
        e.reset()
    rng = np.random.default_rng(0)
    done = np.zeros(6, dtype=bool)
    for _ in range(30):
        a = rng.uniform(-2.5, 2.5, size=(6, 1))
        obs, rew, term, trunc, info = venv.step(a)
        for i, e in enumerate(single):
            if done[i]:  # the vector env resets it on this step
                o, _ = e.reset()
                r, t, u = 0.0, False, False
            else:
                o, r, t, u, _ = e.step(a[i])
            assert np.array_equal(o, obs[i]) and r == rew[i] and t == term[i] and u == trunc[i]
        done = term | trunc


def test_render_draws_the_figure():
    import tumble.gym as tg

    env = tg.make_env("flip", render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.shape == (320, 480, 3) and img.dtype == np.uint8
    # the figure is drawn in its colour: dark pixels in the picture's middle
    assert (img[40:280].sum(axis=2) < 200).sum() > 100


# -- tumble learn ---------------------------------------------------------------------------------

def test_learn_fits_saves_and_runs_closed_loop(tmp_path):
    pol = learn("hop", seeds=range(1, 11), seconds=4, epochs=60, hidden=32)
    fit = pol.meta["fit"]
    assert fit["plans"] == 10 and fit["pairs"] == 200
    # 11 bins of the waist's range: far better than the 10/11 a guess misses
    assert pol.meta["kind"] == "binned" and fit["train_error"] < 0.75
    f = tmp_path / "policy.npz"
    pol.save(f)
    back = Policy.load(f)
    tk = tumble.load_task("hop")
    q, qd = np.array(tk.q0), np.zeros(4)
    assert back.act(tk, q, qd) == pol.act(tk, q, qd)
    a = back.act(tk, q, qd)
    assert len(a) == 1 and -2.5 <= a[0] <= 2.5
    r = tumble.track("hop", seconds=3, seed=1, policy=f, open_loop=False)
    assert r.motion.meta["track"]["controller"] == "policy" and r.open_loop is None
    assert r.closed_loop["seconds"] > 0.2
    # the same policy, the same world: the same run
    assert np.array_equal(tumble.track("hop", seconds=3, seed=1, policy=back, open_loop=False).motion.q, r.motion.q)


def test_learn_cli_and_track_with_a_policy(tmp_path):
    f = tmp_path / "p.npz"
    r = run("learn", "hop", "--seeds", "1-4", "--seconds", "2", "--epochs", "20", "-o", str(f), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["fit"]["plans"] == 4
    r = run("track", "hop", "--seconds", "2", "--policy", str(f), "--json")
    assert r.returncode in (0, 3), r.stderr
    assert json.loads(r.stdout)["controller"] == "policy"
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a policy")
    r = run("track", "hop", "--seconds", "1", "--policy", str(bad))
    assert r.returncode == 2 and "not a tumble policy file" in r.stderr


def test_the_player_draws_a_tracked_motion_s_pushes():
    from tumble.render.player import player_data

    r = tumble.track("flip", seconds=4, seed=3, push=5, every=1.0)
    assert r.pushes
    assert player_data(r.motion)["pushes"] == r.pushes
    assert player_data(tumble.plan("flip", seconds=1, seed=1).motion)["pushes"] == []


def test_learn_regresses_with_no_bins_and_runs_dagger_rounds():
    pol = learn("hop", seeds=range(1, 5), seconds=2, epochs=20, hidden=16, bins=0, dagger=1, dagger_runs=2)
    fit = pol.meta["fit"]
    assert pol.meta["kind"] == "continuous" and fit["train_error"] < 0.5
    (rnd,) = fit["dagger"]
    # the round labelled states the policy reached (by replanning from them) and fitted again
    assert rnd["states"] > 0 and fit["pairs"] == 40 + rnd["states"]
    tk = tumble.load_task("hop")
    a = pol.act(tk, np.array(tk.q0), np.zeros(4))
    assert -2.5 <= a[0] <= 2.5


def test_a_discrete_task_learns_primitives():
    pol = learn("luxo-gaps", seeds=[1, 2], epochs=20, hidden=16)
    tk = tumble.load_task("luxo-gaps")
    assert pol.meta["kind"] == "discrete"
    assert pol.act(tk, np.array(tk.q0), np.zeros(5)) in range(len(tk.primitives))


def test_a_task_on_a_mujoco_model_tracks_on_its_import():
    pytest.importorskip("mujoco")
    with pytest.raises(tumble.TumbleError, match="--engine native"):
        tumble.track("hopper-hop", seconds=0.4)
    r = tumble.track("hopper-hop", seconds=0.4, engine="native", nominal_trials=20000, replan_trials=200)
    assert r.motion.meta["task"]["engine"] == "native"
    assert r.closed_loop["seconds"] > 0


def test_robust_replans_check_the_disturbances_worst_cases():
    plain = tumble.track("flip", seconds=10, seed=3, push=10, robust=False, open_loop=False)
    robust = tumble.track("flip", seconds=10, seed=3, push=10, open_loop=False)
    assert plain.motion.meta["track"]["robust"] is False and robust.motion.meta["track"]["robust"] is True
    # the same world, other choices: stages the model keeps, a scenario rejects
    assert plain.pushes == robust.pushes
    assert plain.motion.inputs != robust.motion.inputs
    assert plain.motion.meta["stats"]["replan_trials"] != robust.motion.meta["stats"]["replan_trials"]
