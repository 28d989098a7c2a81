"""`tumble check-figure`: the convergence check of a figure against its time step."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tumble.cli import main
from tumble.figure_check import check_figure

STIFF = Path(__file__).parent / "data" / "stiff-gymnast.toml"
STAND = [0.0, 0.0, 0.0, 1.45, 0.0, 0.0, -math.pi, 0.0]


def test_the_acrobot_agrees_at_the_papers_step():
    r = check_figure("acrobot")
    assert r["agree"] and all(run["agree"] for run in r["runs"])
    assert [run["start"] for run in r["runs"]] == ["standing", "dropped 0.3 m"]
    assert r["joints"][0]["joint"] == "waist" and r["worst_kd_dt_over_i"] < 0.1


def test_the_stiff_gymnast_stands_at_one_millisecond_and_reports_its_stiff_ankle():
    """The stiff foot: kd dt / I about 15 at the ankle, which an explicit step could not damp;
    standing agrees with dt / 20 (the implicit damping)."""
    r = check_figure(STIFF, q0=STAND)
    standing = r["runs"][0]
    assert standing["agree"] and standing["max_angle_difference"] < 0.01
    ankle = next(j for j in r["joints"] if j["joint"] == "ankle")
    assert ankle["kd_dt_over_i"] > 10 and r["worst_kd_dt_over_i"] == ankle["kd_dt_over_i"]
    assert any("implicit damping" in a for a in r["advice"])


def test_a_figure_too_stiff_for_the_step_is_told_so(write_toml):
    """Refusing nothing, telling the user: an ankle of kp 1e6 at 1 ms disagrees (or faults),
    and the advice names the joint and a smaller step."""
    src = STIFF.read_text().replace("kp = 2500.0", "kp = 1000000.0", 1)
    r = check_figure(write_toml(src, "stiffer.toml"), q0=STAND)
    assert not r["agree"]
    assert any("ankle" in a and "dt <=" in a for a in r["advice"])


def test_the_command_prints_the_report_and_json(capsys):
    assert main(["check-figure", "luxo-gaps", "--seconds", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "standing: agree" in out and "kd dt / I" in out
    assert main(["check-figure", "acrobot", "--json", "--dt", "0.002", "--seconds", "0.5"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["dt"] == 0.002 and r["figure"] == "acrobot"


def test_bad_arguments_are_one_line_errors(capsys):
    with pytest.raises(SystemExit) as e:
        main(["check-figure", "acrobot", "--dt", "-1"])
    assert e.value.code == 2
    assert main(["check-figure", "acrobot", "--q", "1,x"]) == 2
    assert main(["check-figure", "no-such-figure"]) == 2
