"""Bad input through the command line, as a user meets it: every bad argument, file or missing
package is exactly one line on stderr, ``tumble: error: ...`` naming what and where, exit status
2, and never a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import tumble
from tumble import cli

ROOT = Path(__file__).resolve().parent.parent
U64_MAX = 2**64 - 1


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tumble", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def one_line(r, *needles):
    """r ended with exit status 2 and one line on stderr, `tumble: error: ...` with the needles."""
    lines = r.stderr.splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and lines[0].startswith("tumble: error: "), r.stderr
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def main_line(capsys, argv, *needles):
    """cli.main(argv) in this process: exit status 2, one line on stderr with the needles."""
    try:
        status = cli.main([str(a) for a in argv])
    except SystemExit as e:  # argparse
        status = e.code
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert status == 2, (argv, status, err)
    assert len(lines) == 1 and lines[0].startswith("tumble: error: "), err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def motion(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("m") / "flip.json"
    tumble.plan("flip", seconds=1, seed=1).motion.save(p)
    return p


# -- numbers ---------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", ["-5", "99999999999999999999999", str(2**64), "1.5", "ten", "", "0x10"])
def test_a_seed_is_an_unsigned_64_bit_integer(seed):
    # the case: an OverflowError traceback and exit status 1
    one_line(run("plan", "flip", "--seed", seed), "--seed", f"from 0 to {U64_MAX}")


def test_the_largest_seed_plans(tmp_path):
    out = tmp_path / "m.json"
    r = run("plan", "flip", "--seed", U64_MAX, "--seconds", "0.4", "-o", out)
    assert r.returncode == 0, r.stderr
    assert tumble.Motion.load(out).meta["plan"]["seed"] == U64_MAX


BAD_NUMBERS = [
    (["plan", "flip", "--trials", "-1"], "--trials"),
    (["plan", "flip", "--trials", str(2**64)], "--trials"),
    (["plan", "flip", "--trials", "3.0"], "--trials"),
    (["plan", "flip", "--seconds", "0"], "--seconds"),
    (["plan", "flip", "--seconds", "-2"], "--seconds"),
    (["plan", "flip", "--seconds", "nan"], "--seconds"),
    (["plan", "flip", "--seconds", "inf"], "--seconds"),
    (["plan", "flip", "--seconds", "1e999"], "--seconds"),
    (["plan", "flip", "--time-limit", "0"], "--time-limit"),
    (["plan", "flip", "--time-limit", "-inf"], "--time-limit"),
    (["plan", "flip", "--time-limit", "soon"], "--time-limit"),
    (["terrain", "--seed", "-1"], "--seed"),
    (["terrain", "--seed", str(2**64)], "--seed"),
    (["terrain", "--seed", "1", "--length", "0"], "--length"),
    (["terrain", "--seed", "1", "--length", "nan"], "--length"),
    (["render", "M", "-o", "x.gif", "--fps", "0"], "--fps"),
    (["render", "M", "-o", "x.gif", "--fps", "inf"], "--fps"),
    (["render", "M", "-o", "x.gif", "--speed", "-1"], "--speed"),
    (["render", "M", "-o", "x.gif", "--size", "0x400"], "--size"),
    (["render", "M", "-o", "x.gif", "--size", "100000x400"], "--size"),
    (["render", "M", "-o", "x.gif", "--size", "big"], "--size"),
    (["render", "M", "-o", "x.png", "--every", "0"], "--every"),
    (["render", "M", "-o", "x.png", "--every", "nan"], "--every"),
    (["render", "M", "-o", "x.png", "--scale", "-3"], "--scale"),
    (["render", "M", "-o", "x.png", "--group", "0"], "--group"),
    (["render", "M", "-o", "x.png", "--columns", "-2"], "--columns"),
    (["view", "M", "--ghosts", "-1"], "--ghosts"),
    (["view", "M", "--ghosts", "many"], "--ghosts"),
    (["reproduce", "--seeds", "0"], "--seeds"),
    (["reproduce", "--seeds", "99999999999999999999"], "--seeds"),
]


@pytest.mark.parametrize("argv, flag", BAD_NUMBERS, ids=[" ".join(a) for a, _ in BAD_NUMBERS])
def test_every_numeric_argument_is_checked(capsys, motion, tmp_path, argv, flag):
    argv = [str(motion) if a == "M" else str(tmp_path / a) if a.startswith("x.") else a for a in argv]
    main_line(capsys, argv, f"argument {flag}")


@pytest.mark.parametrize("argv, needle", [
    (["render", "M", "-o", "x.png", "--every", "1e-9"], "poses"),
    (["render", "M", "-o", "x.png", "--scale", "1e9"], "smaller scale"),
    (["render", "M", "-o", "x.png", "--strobe", "--scale", "1e300"], "smaller scale"),
    (["render", "M", "-o", "x.gif", "--speed", "1e-300"], "frames"),
    (["render", "M", "-o", "x.gif", "--fps", "33"], "100 / n"),
    (["terrain", "--seed", "1", "--length", "1e12"], "at most"),
])
def test_numbers_that_parse_but_cannot_be_drawn(capsys, motion, tmp_path, argv, needle):
    argv = [str(motion) if a == "M" else str(tmp_path / a) if a.startswith("x.") else a for a in argv]
    main_line(capsys, argv, needle)
    assert not any(tmp_path.iterdir())


# -- files -----------------------------------------------------------------------------------

def test_a_malformed_figure_task_terrain_and_motion(tmp_path, motion):
    fig = tmp_path / "fig.toml"
    fig.write_text((ROOT / "figures" / "acrobot.toml").read_text().replace("mass = 10.0", "mass = -10.0", 1))
    flip = (ROOT / "tasks" / "flip.toml").read_text()
    task_fig = tmp_path / "task-fig.toml"
    task_fig.write_text(flip.replace('figure = "acrobot"', 'figure = "fig.toml"'))
    one_line(run("plan", task_fig, "-o", tmp_path / "m.json"), "fig.toml:", "mass must be positive")

    task = tmp_path / "task.toml"
    task.write_text(flip.replace('score = "-10 * abs(cm_offset) + depth"', 'score = "depth +"'))
    one_line(run("plan", task, "-o", tmp_path / "m.json"), f"{task}:")

    ter = tmp_path / "ter.toml"
    ter.write_text('name = "t"\npoints = [[0, 0], [-1, 0]]\n')
    one_line(run("plan", "flip", "--terrain", ter, "-o", tmp_path / "m.json"), f"{ter}:2:", "x must never decrease")
    task_ter = tmp_path / "task-ter.toml"
    task_ter.write_text(flip.replace('terrain = "flat"', 'terrain = "ter.toml"'))
    one_line(run("plan", task_ter, "-o", tmp_path / "m.json"), "ter.toml:2:")
    assert not (tmp_path / "m.json").exists()

    bad = tmp_path / "bad.json"
    bad.write_text(motion.read_text().replace('"version":1', '"version":5', 1))
    one_line(run("replay", bad), f"{bad}:", "version 5")


@pytest.mark.parametrize("command", [["view"], ["analyze"], ["replay"], ["render", "-o", "x.png"],
                                     ["plot", "--what", "controls", "-o", "x.png"]])
def test_motion_commands_on_a_missing_file_or_a_directory(tmp_path, command):
    cmd, rest = command[0], [str(tmp_path / a) if a.startswith("x.") else a for a in command[1:]]
    one_line(run(cmd, tmp_path / "missing.json", *rest), "missing.json: cannot read")
    one_line(run(cmd, tmp_path, *rest), f"{tmp_path}: is a directory")
    empty = tmp_path / "empty.json"
    empty.write_text("")
    one_line(run(cmd, empty, *rest), "empty.json: empty file")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads any file")
@pytest.mark.parametrize("cmd", ["view", "analyze", "replay"])
def test_motion_commands_on_an_unreadable_file(tmp_path, motion, cmd):
    p = tmp_path / "locked.json"
    p.write_bytes(motion.read_bytes())
    p.chmod(0)
    one_line(run(cmd, p), "locked.json: cannot read", "ermission denied")


@pytest.mark.parametrize("cmd", [["view"], ["analyze"], ["replay"], ["render", "-o", "x.png"]])
def test_motion_commands_on_an_unreadable_file_in_process(capsys, tmp_path, motion, monkeypatch, cmd):
    # root reads any file, so the refusal is simulated
    p = tmp_path / "locked.json"
    p.write_bytes(motion.read_bytes())
    real = Path.read_bytes

    def read_bytes(self):
        if self.name == "locked.json":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self)

    monkeypatch.setattr(Path, "read_bytes", read_bytes)
    rest = [str(tmp_path / a) if a.startswith("x.") else a for a in cmd[1:]]
    main_line(capsys, [cmd[0], p, *rest], f"{p}: cannot read: Permission denied")


@pytest.mark.parametrize("content, needle", [
    ("", "empty file"),
    ("   \n\n", "empty file"),
    ("# just a comment\nx, y\n", "no points"),
    ("0 0\n1 0\n2 zero\n", ":3: expected two numbers"),
    ("0 0\n1 0 5\n", ":2: expected two numbers 'x y', got 3"),
    ("0 0\n1 nan\n", ":2: a point must be finite"),
    ("0 0\ninf 0\n", ":2: a point must be finite"),
    ("0 0\n2 0\n\n1 0\n", ":4: x goes back, from 2 to 1"),
])
def test_terrain_points_files_say_what_is_wrong(tmp_path, content, needle):
    p = tmp_path / "course.txt"
    p.write_text(content)
    line = one_line(run("terrain", "--points", p), f"{p}", needle)
    assert "no built-in" not in line  # the file exists: say what is wrong with it
    one_line(run("plan", "luxo", "--terrain", p, "-o", tmp_path / "m.json"), f"{p}", needle)


def test_terrain_points_on_a_directory_an_empty_toml_and_a_missing_file(tmp_path):
    one_line(run("terrain", "--points", tmp_path), f"{tmp_path}: is a directory")
    e = tmp_path / "e.toml"
    e.write_text("")
    one_line(run("terrain", "--points", e), f"{e}: empty file")
    one_line(run("terrain", "--points", tmp_path / "none.txt"), "no built-in terrain or file named", "none.txt")
    bad = tmp_path / "b.csv"
    bad.write_bytes(b"\xff\xfe0 0\n")
    one_line(run("terrain", "--points", bad), f"{bad}: not a text file")


def test_a_drawn_course_is_written_and_named(tmp_path):
    p = tmp_path / "course.csv"
    p.write_text("x,y\n0,0\n1,0\n1,0.1\n3,0.1\n")
    out = tmp_path / "c" / "course.toml"
    r = run("terrain", "--points", p, "-o", out)
    assert r.returncode == 0, r.stderr
    assert tumble.load_terrain(out).points == [(0.0, 0.0), (1.0, 0.0), (1.0, 0.1), (3.0, 0.1)]


def test_outputs_that_cannot_be_written(tmp_path, motion):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    one_line(run("plan", "flip", "--seconds", "0.4", "-o", blocker / "m.json"), "m.json: cannot write")
    one_line(run("plan", "flip", "--seconds", "0.4", "-o", tmp_path), "is a directory")
    one_line(run("render", motion, "-o", blocker / "x.png"), "x.png: cannot write")
    one_line(run("view", motion, "-o", blocker / "x.html"), "x.html: cannot write")
    one_line(run("terrain", "--seed", "1", "-o", blocker / "t.toml"), "t.toml: cannot write")


def test_a_closed_stdout_is_a_quiet_exit(tmp_path):
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([sys.executable, "-m", "tumble", "tasks"], stdout=w, stderr=subprocess.PIPE, text=True)
    finally:
        os.close(w)
    assert p.returncode == 141 and p.stderr == ""


# -- missing packages ------------------------------------------------------------------------

def hide(monkeypatch, *names):
    """Make `names` (and their submodules) impossible to import, as if not installed."""
    for name in list(sys.modules):
        if any(name == n or name.startswith(n + ".") for n in names):
            monkeypatch.setitem(sys.modules, name, None)
    for n in names:
        monkeypatch.setitem(sys.modules, n, None)


@pytest.mark.parametrize("argv, hidden, package", [
    (["render", "M", "-o", "x.png"], ["matplotlib"], "matplotlib"),
    (["render", "M", "-o", "x.svg", "--strobe"], ["matplotlib"], "matplotlib"),
    (["plot", "M", "--what", "all", "-o", "x.png"], ["matplotlib"], "matplotlib"),
    (["render", "M", "-o", "x.gif"], ["PIL"], "Pillow"),
    (["render", "M", "-o", "x.mp4"], ["imageio_ffmpeg"], "imageio-ffmpeg"),
])
def test_a_missing_package_names_the_extra_to_install(capsys, monkeypatch, motion, tmp_path, argv, hidden, package):
    hide(monkeypatch, *hidden)
    argv = [str(motion) if a == "M" else str(tmp_path / a) if a.startswith("x.") else a for a in argv]
    main_line(capsys, argv, package, "not installed", "pip install 'tumble[render]'")
    assert not any(tmp_path.iterdir())


def test_require_is_the_one_place_optional_imports_fail():
    from tumble.resources import MissingDependency, require

    assert require("json").dumps([1]) == "[1]"
    with pytest.raises(MissingDependency, match=r"^MP4 needs no_such_pkg_xyz, which is not installed: pip install 'tumble\[render\]'$"):
        require("no_such_pkg_xyz", "render", purpose="MP4")
    assert issubclass(MissingDependency, tumble.InputError)


def test_the_default_install_draws_pictures():
    # matplotlib and Pillow are default dependencies: the main job draws a GIF and a film strip
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    deps = " ".join(meta["dependencies"]).lower()
    assert "matplotlib" in deps and "pillow" in deps
    assert any("imageio-ffmpeg" in d for d in meta["optional-dependencies"]["render"])
