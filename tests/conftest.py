"""Shared fixtures for the Python test suites. No global state: every fixture builds fresh objects."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pytest

import tumble


@pytest.fixture
def acrobot():
    """The paper's free acrobot (built-in)."""
    return tumble.load_figure("acrobot")


@pytest.fixture
def pinned():
    """The acrobot with its foot pinned at the origin (built-in)."""
    return tumble.load_figure("acrobot-pinned")


@pytest.fixture
def sky():
    """Ground a million metres down: nothing in these tests ever touches it (pure flight)."""
    return tumble.Terrain.flat(-1e6)


@pytest.fixture
def write_toml(tmp_path: Path) -> Callable[[str, str], Path]:
    """write_toml(text, name="f.toml") -> path of a file in tmp_path holding text."""

    def write(text: str, name: str = "f.toml") -> Path:
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        return p

    return write


@pytest.fixture
def line_of() -> Callable[[str, str], int]:
    """line_of(text, needle) -> 1-based number of the one line of text that contains needle."""

    def find(text: str, needle: str) -> int:
        hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
        assert len(hits) == 1, f"{needle!r} must occur on exactly one line, found {hits}"
        return hits[0]

    return find


@pytest.fixture
def flight_start() -> tuple[np.ndarray, np.ndarray]:
    """(q0, qd0) of the free acrobot tumbling in the air: 2 m up, moving and spinning."""
    return np.array([0.3, 2.0, 1.2, 0.4]), np.array([1.5, 4.0, 3.0, -2.0])


def traced_plan_with_a_pruned_trial(task: str, seconds: float) -> tumble.Plan:
    """The traced plan of the first seed from 1 whose search pruned a trial: fixtures about
    pruned branches need one, whichever seed's stream gives it."""
    for seed in range(1, 50):
        p = tumble.plan(task, seconds=seconds, seed=seed, trace=True)
        if any(t["outcome"]["kind"] == "pruned" for t in p.trace["trials"]):
            return p
    raise AssertionError(f"no seed of 1-49 prunes a trial of {task} in {seconds} s")
