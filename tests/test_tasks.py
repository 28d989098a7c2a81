"""Task files: the built-ins, the schema, and errors that name the file, line and column."""

from __future__ import annotations

import math
import textwrap

import pytest

import tumble

GOOD = textwrap.dedent(
    """\
    name = "mine"
    description = "a test task"
    figure = "acrobot"
    duration = 3.0
    score = "-10 * abs(cm_offset) + depth"

    [servo]
    kp = 200.0
    kd = 20.0

    [start]
    q = [0.0, 0.0, "pi / 2", 0.0]

    [search]
    stage = 0.2

    [inputs]
    waist = [-2.5, 2.5]

    [let]
    cm_offset = "com.x - foot.x"

    [prune]
    joint_low = "joint.y < 0.2"
    head_low = "head.y < 0.4"
    """
)


def write(tmp_path, text, name="task.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("name", ["cartwheel", "flip", "forward-flip", "hop"])
def test_builtin_tasks_carry_the_papers_functions_and_gains(name):
    t = tumble.load_task(name)
    assert t.figure.name == "acrobot"
    assert t.stage == 0.2 and t.depth_max == 20 and t.v_retry == -4.0
    assert t.q0[2] == pytest.approx(math.pi / 2)
    assert t.input_joints == ["waist"]
    assert '"continuous"' in t.control_space and "-2.5" in t.control_space
    gains = {"cartwheel": (50.0, 5.0)}.get(name, (200.0, 20.0))
    assert t.gains == gains
    clauses = dict(t.prune)
    assert clauses["joint_low"] == "joint.y < 0.2"
    if name == "cartwheel":
        assert t.score == "-L - 10 * abs(cm_offset) + depth / 10"
        assert clauses["two_ends_down"] == "foot.y < 0 and head.y < 0"
    elif name == "hop":
        assert t.score == "depth"
        assert clauses["backward_in_air"] == "foot.y > 0 and foot.vx < -0.1"
        assert clauses["foot_high"] == "foot.y > 0.4"
    else:
        assert t.score == "-10 * abs(cm_offset) + depth"
        assert clauses["head_low"] == "head.y < 0.4"
    if name == "forward-flip":
        assert clauses["spins_back"] == "foot.y > 0.5 and L > 0"


def test_tasks_lists_every_builtin_with_a_description():
    rows = dict(tumble.tasks())
    for name in ("cartwheel", "flip", "forward-flip", "hop"):
        assert rows[name]


def test_a_task_file_loads_with_relative_figure_paths(tmp_path):
    fig = tumble.load_figure("acrobot").source
    (tmp_path / "figs").mkdir()
    (tmp_path / "figs" / "mybot.toml").write_text(fig.replace('name = "acrobot"', 'name = "mybot"'))
    p = write(tmp_path, GOOD.replace('figure = "acrobot"', 'figure = "figs/mybot.toml"'))
    t = tumble.load_task(p)
    assert t.figure.name == "mybot"
    assert t.name == "mine" and t.duration == 3.0
    assert "com.x" in t.variables and "waist.v" in t.variables and "head.vy" in t.variables
    assert t.lets == [("cm_offset", "com.x - foot.x")]


def line_col(text, needle):
    i = text.index(needle)
    line = text[:i].count("\n") + 1
    col = i - (text.rfind("\n", 0, i) + 1) + 1
    return line, col


@pytest.mark.parametrize(
    "old, new, needle, words",
    [
        # an unknown name inside an expression: the column points at the name
        ('joint_low = "joint.y < 0.2"', 'joint_low = "jiont.y < 0.2"', "jiont.y", "unknown name"),
        # a type error: a prune clause must be a boolean
        ('head_low = "head.y < 0.4"', 'head_low = "head.y + 0.4"', 'head.y + 0.4"', "boolean"),
        # the score must be a number
        ('score = "-10 * abs(cm_offset) + depth"', 'score = "depth > 3"', "depth > 3", "number"),
        # an unknown function
        ('cm_offset = "com.x - foot.x"', 'cm_offset = "absx(com.x) - foot.x"', "absx", "function"),
        # a let that uses a later let
        ('cm_offset = "com.x - foot.x"', 'cm_offset = "com.x - late"\nlate = "1"', "late\"", "late"),
        # an input for a joint the figure does not have
        ("waist = [-2.5, 2.5]", "hip = [-2.5, 2.5]", "[-2.5, 2.5]", "not a joint"),
        # a stage that is not a whole number of steps
        ("stage = 0.2", "stage = 0.2005", "0.2005", "whole number"),
        # a start state of the wrong length
        ('q = [0.0, 0.0, "pi / 2", 0.0]', "q = [0.0, 0.0]", "[0.0, 0.0]", "4 entries"),
        # an unknown key
        ("duration = 3.0", "duraton = 3.0", "duraton", "unknown field"),
        # a figure that does not exist
        ('figure = "acrobot"', 'figure = "acrobat"', '"acrobat"', "no built-in figure"),
        # a default budget of no trials
        ("stage = 0.2", "stage = 0.2\ntrials = 0  # none", "0  # none", "at least 1"),
    ],
)
def test_a_broken_task_is_refused_with_file_line_and_column(tmp_path, old, new, needle, words):
    text = GOOD.replace(old, new)
    assert text != GOOD
    p = write(tmp_path, text)
    with pytest.raises(tumble.TaskError) as e:
        tumble.load_task(p)
    msg = str(e.value)
    assert "\n" not in msg
    line, col = line_col(text, needle)
    assert msg.startswith(f"{p}:{line}:"), msg
    if needle not in ("[-2.5, 2.5]", "[0.0, 0.0]", "duraton", '"acrobat"', "0.2005"):
        assert msg.startswith(f"{p}:{line}:{col}:"), msg
    assert words in msg, msg


def test_a_task_can_carry_the_budget_of_a_plan_that_names_none(tmp_path):
    p = write(tmp_path, GOOD.replace("stage = 0.2", "stage = 0.2\ntrials = 700"))
    tk = tumble.load_task(p)
    assert tk.trials == 700 and tumble.load_task("flip").trials is None
    # a 60 s flip needs far more than 700 trials: the task's budget ends it
    plan = tumble.plan(tk, seconds=60.0, seed=1)
    assert plan.status == "budget_exhausted" and plan.stats["trials"] == 700 and plan.stats["limit"] == "trials"
    assert plan.motion.meta["plan"]["trials_budget"] == 700
    # the caller's budget replaces it
    assert tumble.plan(tk, seconds=60.0, seed=1, trials=300).stats["trials"] == 300
    # a caller's time limit alone replaces it too
    timed = tumble.plan(tk, seconds=3000.0, seed=1, time_limit=0.2)
    assert timed.stats["limit"] == "seconds" and timed.stats["trials"] > 700
    assert tumble.load_task("gymnast-back-tuck").trials == 3_000_000


def test_an_unknown_task_name_lists_the_builtins():
    with pytest.raises(tumble.TaskError, match="flip"):
        tumble.load_task("backflip")


def test_a_task_file_can_never_run_code(tmp_path):
    text = GOOD.replace('joint_low = "joint.y < 0.2"', 'joint_low = "__import__(\'os\').system(\'false\')"')
    with pytest.raises(tumble.TaskError):
        tumble.load_task(write(tmp_path, text))


def test_a_feedback_moves_the_targets_and_its_plan_replays_bit_for_bit(tmp_path):
    import subprocess
    import sys

    import numpy as np

    p = write(tmp_path, GOOD + '\n[feedback]\nwaist = "if(foot.y < 0.001, com.x - foot.x, 0)"\n')
    plan = tumble.plan(tumble.load_task(p), seed=2, seconds=2.0)
    assert plan.status == "complete"
    out = tmp_path / "m.json"
    plan.motion.save(out)
    r = subprocess.run([sys.executable, "-m", "tumble", "replay", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    # the targets the steps held are the stages' inputs moved by the feedback
    m = tumble.Motion.load(out)
    held = np.repeat(m.input_array[:, 0], len(m.t) // len(m.input_array))[: len(m.t) - 1]
    moved = np.abs(m.targets[: len(held), 0] - held) > 1e-9
    assert 0.2 < moved.mean() < 1.0
    # gated off, it plans what the task without it plans
    off = write(tmp_path, GOOD + '\n[feedback]\nwaist = "if(t < 0, 1, 0)"\n', name="off.toml")
    a = tumble.plan(tumble.load_task(off), seed=2, seconds=2.0)
    b = tumble.plan(tumble.load_task(write(tmp_path, GOOD, name="plain.toml")), seed=2, seconds=2.0)
    assert a.inputs == b.inputs


def test_a_feedback_on_an_unknown_joint_is_refused_at_its_line(tmp_path):
    text = GOOD + '\n[feedback]\nknee = "0.1"\n'
    p = write(tmp_path, text)
    with pytest.raises(tumble.TaskError, match="'knee' is not a joint") as e:
        tumble.load_task(p)
    line, _ = line_col(text, '"0.1"')
    assert str(e.value).startswith(f"{p}:{line}:"), str(e.value)
