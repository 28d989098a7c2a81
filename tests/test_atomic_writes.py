"""Every file tumble writes is written atomically (tumble.resources.atomic_write): the path holds
its old content or the complete new file, never part of one, whatever kills the writer."""

from __future__ import annotations

import json
import os
import random
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tumble
from tumble import cli
from tumble.resources import atomic_write, save_figure, stale_temps, temp_path, write_atomic

# Runs the CLI with a slow disk: every file is written in 4 kB pieces, 10 ms apart, and the
# first piece of each file announces itself on stderr ("writing NAME"), so a test can strike
# while a file is half written.
SLOW_DISK = r"""
import pathlib, sys, time

def _pieces(self, data, mode, **kw):
    print(f"writing {self.name}", file=sys.stderr, flush=True)
    with open(self, mode, **kw) as f:
        for i in range(0, len(data), 4096):
            f.write(data[i:i + 4096])
            f.flush()
            time.sleep(0.01)
    return len(data)

pathlib.Path.write_text = lambda self, data, encoding=None, errors=None, newline=None: _pieces(self, data, "w", encoding=encoding)
pathlib.Path.write_bytes = lambda self, data: _pieces(self, data, "wb")
from tumble.cli import main
sys.exit(main(sys.argv[1:]))
"""


def slow(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", SLOW_DISK, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)


def wait_for(p: subprocess.Popen, marker: bytes, timeout: float = 60.0) -> bool:
    """Read p's stderr until `marker` appears (True) or p ends (False)."""
    seen = b""
    end = time.monotonic() + timeout
    while marker not in seen:
        if time.monotonic() > end:
            raise AssertionError(f"no {marker!r} on stderr: {seen[-500:]!r}")
        r, _, _ = select.select([p.stderr], [], [], 0.05)
        if r:
            chunk = os.read(p.stderr.fileno(), 4096)
            if not chunk:
                return False
            seen += chunk
    return True


def temps(folder: Path) -> list[str]:
    return sorted(f.name for f in folder.iterdir() if ".tmp-" in f.name)


def test_a_write_goes_to_a_hidden_temporary_name_and_is_renamed(tmp_path, monkeypatch):
    out = tmp_path / "sub" / "m.json"
    seen = []
    real = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (seen.append((Path(a), Path(b))), real(a, b)))
    write_atomic(out, "new")
    (src, dst), = seen
    assert dst == out and src.parent == out.parent
    assert re.fullmatch(rf"\.m\.json\.tmp-{os.getpid()}(-\d+)?", src.name), src.name
    assert out.read_text() == "new" and temps(out.parent) == []


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "m.json"
    out.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_write(out) as tmp:
            tmp.write_text("half of a new fi")
            raise RuntimeError("the writer fails")
    assert out.read_text() == "old" and temps(tmp_path) == []
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(out) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert out.read_text() == "old" and temps(tmp_path) == []


def test_a_path_that_cannot_be_written_is_an_input_error_naming_it(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(tumble.InputError, match=r"d: is a directory"):
        write_atomic(tmp_path / "d", "x")
    (tmp_path / "f").write_text("a file")
    with pytest.raises(tumble.InputError, match=r"f/x.json: cannot write"):
        write_atomic(tmp_path / "f" / "x.json", "x")


def test_leftovers_of_a_dead_writer_are_removed_by_the_next_write(tmp_path):
    out = tmp_path / "m.json"
    p = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = int(p.stdout)  # a process that has ended
    stale = tmp_path / f".m.json.tmp-{dead}"
    stale.write_text("half")
    live = tmp_path / f".m.json.tmp-{os.getppid()}"  # a writer still running: left alone
    live.write_text("busy")
    other = tmp_path / f".n.json.tmp-{dead}"  # another file's: left alone
    other.write_text("half")
    assert stale_temps(out) == [stale]
    write_atomic(out, "new")
    assert not stale.exists() and live.exists() and other.exists()


def test_motions_pictures_and_players_are_written_atomically(tmp_path, monkeypatch):
    m = tumble.plan("flip", seconds=1, seed=1).motion
    from tumble import render

    names = []
    real = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (names.append(Path(b).name), real(a, b)))
    m.save(tmp_path / "m.json")
    m.save(tmp_path / "m.npz")
    render.film_strip(m, tmp_path / "film.png")
    render.strobe(m, tmp_path / "strobe.svg")
    render.plot(m, "energy", tmp_path / "energy.pdf")
    render.animate(m, tmp_path / "a.gif")
    render.write_player(m, tmp_path / "p.html")
    assert names == ["m.json", "m.npz", "film.png", "strobe.svg", "energy.pdf", "a.gif", "p.html"]
    # the formats come from the real names, not the temporary ones
    assert (tmp_path / "film.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "strobe.svg").read_bytes()[:500]
    assert (tmp_path / "energy.pdf").read_bytes()[:5] == b"%PDF-"
    assert (tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"
    assert tumble.Motion.load(tmp_path / "m.npz").q.tolist() == tumble.Motion.load(tmp_path / "m.json").q.tolist()
    assert temps(tmp_path) == []


def test_an_mp4_is_written_atomically(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from tumble import render

    m = tumble.plan("flip", seconds=1, seed=1).motion
    render.animate(m, tmp_path / "a.mp4")
    assert (tmp_path / "a.mp4").read_bytes()[4:8] == b"ftyp" and temps(tmp_path) == []


def test_save_figure_takes_the_format_from_the_real_name(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.add_subplot().plot([0, 1])
    save_figure(fig, tmp_path / "f.svg")
    assert b"<svg" in (tmp_path / "f.svg").read_bytes()[:500]
    assert temp_path(tmp_path / "f.svg").name.startswith(".f.svg.tmp-")


def test_sigkill_at_any_moment_leaves_the_old_motion_or_the_whole_new_one(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    out = folder / "out.json"
    # the previous file, and the new one as a run that is not killed writes it
    args = ["plan", "flip", "--seconds", "4", "-o", str(out), "--quiet"]
    assert subprocess.run([sys.executable, "-m", "tumble", *args, "--seed", "1"], capture_output=True).returncode == 0
    old = out.read_bytes()
    ref = tmp_path / "ref.json"
    assert subprocess.run([sys.executable, "-m", "tumble", *args[:-3], "-o", str(ref), "--seed", "2"],
                          capture_output=True).returncode == 0
    new = ref.read_bytes()
    assert old != new and len(new) > 40_000  # ten 4 kB pieces or more: 100 ms of slow writing

    rng = random.Random(20240611)
    outcomes = []
    for k in range(10):
        p = slow(*args, "--seed", "2")
        if k % 2 == 0:
            # strike while out.json is being written
            if wait_for(p, b"writing"):
                time.sleep(rng.uniform(0.0, 0.1))
        else:
            time.sleep(rng.uniform(0.0, 0.6))  # at any moment: starting, planning or writing
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=60)
        outcomes.append(p.returncode)
        data = out.read_bytes()
        assert data in (old, new), f"kill {k}: out.json holds {len(data)} bytes, neither file"
        assert tumble.Motion.load(out).meta["plan"]["seed"] in (1, 2)
        # nothing but out.json and, at most, the killed writer's recognisable temporary
        others = sorted(f.name for f in folder.iterdir() if f.name != "out.json")
        assert all(n.startswith(".out.json.tmp-") for n in others), others
        out.write_bytes(old)
    assert -signal.SIGKILL in outcomes
    # a later run finishes the job and clears the dead writers' temporaries
    r = subprocess.run([sys.executable, "-m", "tumble", *args, "--seed", "2"], capture_output=True)
    assert r.returncode == 0 and out.read_bytes() == new
    assert sorted(f.name for f in folder.iterdir()) == ["out.json"]


def test_ctrl_c_while_planning_writes_the_partial_motion_and_exits_130(tmp_path):
    out = tmp_path / "long.json"
    # an hour of flips: far longer than the second before the Ctrl-C (600 s now plan in 2 s)
    # as from a terminal, even when the tests run where SIGINT is ignored (nohup, a background job)
    p = subprocess.Popen([sys.executable, "-m", "tumble", "plan", "flip", "--seconds", "3600", "--progress",
                          "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    wait_for(p, b"flip")  # the progress bar: the search is running
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr.decode()
    assert b"interrupted" in stdout and b"Traceback" not in stderr
    m = tumble.Motion.load(out)
    assert m.status == "interrupted" and 0 < m.duration < 3600
    assert temps(tmp_path) == []


def test_ctrl_c_while_the_motion_is_written_still_writes_all_of_it(tmp_path):
    out = tmp_path / "out.json"
    ref = tmp_path / "ref.json"
    assert cli.main(["plan", "flip", "--seconds", "4", "--seed", "3", "-o", str(ref), "--quiet"]) == 0
    p = slow("plan", "flip", "--seconds", "4", "--seed", "3", "-o", str(out), "--quiet")
    assert wait_for(p, b"writing")
    time.sleep(0.03)
    p.send_signal(signal.SIGINT)  # a second Ctrl-C, say, after the plan ended
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr.decode()
    assert b"Traceback" not in stderr
    assert out.read_bytes() == ref.read_bytes() and temps(tmp_path) == []
    assert json.loads(out.read_text())["plan"]["status"] == "complete"

