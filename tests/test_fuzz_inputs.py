"""Generated bad input for the loaders and the command line (Hypothesis, derandomized so every
run is the same): every outcome is a clean result, a TumbleError, or a clean exit status
(0, 2, 3); never another exception, never a traceback."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import tumble
from tumble import _core, cli

FUZZ = settings(derandomize=True, database=None, deadline=None, print_blob=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


def fuzz(examples: int) -> settings:
    """FUZZ with a bound on the examples, so the whole module runs in well under a minute."""
    return settings(FUZZ, max_examples=examples)

#: Numbers and near-numbers that have broken parsers before.
NASTY = ["0", "-0", "1", "-1", "-5", "0.5", "2.5", "25", "1e9", "1e-9", "1e308", "1e999", "-1e999", "nan", "NaN",
         "inf", "-inf", "18446744073709551615", "18446744073709551616", "99999999999999999999999", "1_000", " 3 ",
         "0x10", "1e", "", "abc", "10x10", "720x400", "99999x1", "-3x-3", "\u0663", "1.5e+3"]

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


class Files(dict):
    def __repr__(self) -> str:  # short, in Hypothesis' reports
        return "<motion files>"


@pytest.fixture(scope="module")
def motions(work) -> Files:
    """A short traced flip's motion file, as JSON and as NPZ bytes."""
    m = tumble.plan("flip", seconds=0.6, seed=1, trace=True).motion
    m.save(work / "m.json")
    m.save(work / "m.npz")
    return Files(json=(work / "m.json").read_bytes(), npz=(work / "m.npz").read_bytes())


# -- TOML loaders ----------------------------------------------------------------------------

SOURCES = {
    "figures": [src for _, src in _core.builtins("figures")],
    "tasks": [src for _, src in _core.builtins("tasks")],
    "terrains": [src for _, src in _core.builtins("terrains")],
}
LOADERS = {"figures": tumble.load_figure, "tasks": tumble.load_task, "terrains": tumble.load_terrain}
NUMBER = re.compile(r"-?\d+(\.\d+)?(e-?\d+)?")


@st.composite
def mutated_source(draw, kind: str) -> str:
    """A built-in source with a few edits: a number replaced, a line dropped, doubled or
    garbled, or the whole cut short."""
    src = draw(st.sampled_from(SOURCES[kind]))
    for _ in range(draw(st.integers(1, 3))):
        lines = src.splitlines(keepends=True)
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        edit = draw(st.sampled_from(["number", "drop", "double", "garble", "cut"]))
        if edit == "number":
            hits = list(NUMBER.finditer(src))
            if hits:
                m = hits[draw(st.integers(0, len(hits) - 1))]
                src = src[: m.start()] + draw(st.sampled_from(NASTY + ["-10", "0.0", "1e-300", '"x"', "[]"])) + src[m.end():]
        elif edit == "drop" and lines:
            src = "".join(lines[:i] + lines[i + 1:])
        elif edit == "double" and lines:
            src = "".join(lines[: i + 1] + lines[i:])
        elif edit == "garble" and lines:
            lines[i] = draw(st.text(max_size=30)) + "\n"
            src = "".join(lines)
        else:
            src = src[: draw(st.integers(0, len(src)))]
    return src


def load_cleanly(kind: str, path: Path) -> None:
    try:
        LOADERS[kind](str(path))
    except tumble.TumbleError as e:
        assert str(e), "an error says something"
        event("refused")
        return
    event("loaded")


@pytest.mark.parametrize("kind", ["figures", "tasks", "terrains"])
@fuzz(100)
@given(data=st.data())
def test_loaders_take_any_text_or_bytes(work, kind, data):
    p = work / f"in-{kind}.toml"
    content = data.draw(st.one_of(mutated_source(kind), st.text(max_size=200), st.binary(max_size=200)), label="content")
    if isinstance(content, str):
        p.write_text(content, encoding="utf-8")
    else:
        p.write_bytes(content)
    load_cleanly(kind, p)


# -- motion files ----------------------------------------------------------------------------

JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=8,
)


def paths_of(d, prefix=()):
    """Every (path, value) inside a JSON document, lists sampled to a few items."""
    yield prefix, d
    if isinstance(d, dict):
        for k, v in d.items():
            yield from paths_of(v, prefix + (k,))
    elif isinstance(d, list):
        for i in sorted({0, len(d) // 2, len(d) - 1}) if d else []:
            yield from paths_of(d[i], prefix + (i,))


@st.composite
def mutated_document(draw, doc: dict) -> dict:
    """The document with one to three values replaced, removed or retyped."""
    d = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 3))):
        spots = [p for p, _ in paths_of(d) if p]
        path = draw(st.sampled_from(spots))
        node = d
        for k in path[:-1]:
            node = node[k]
        how = draw(st.sampled_from(["replace", "delete", "negate", "nudge", "number", "number"]))
        key = path[-1]
        if how == "number" and isinstance(node[key], (int, float)) and not isinstance(node[key], bool):
            # another plausible number: the file often still loads, and is then used
            node[key] = draw(st.sampled_from([0, 1, -1, 2, 0.5, 1e-3, 1e6, -2.5, node[key] * 1.001]))
        elif how == "delete" and isinstance(node, dict):
            del node[key]
        elif how == "negate" and isinstance(node[key], (int, float)) and not isinstance(node[key], bool):
            node[key] = -node[key] - 1
        elif how == "nudge" and isinstance(node[key], list) and node[key]:
            node[key] = node[key][:-1] if draw(st.booleans()) else node[key] + node[key][-1:]
        else:
            node[key] = draw(JSON_VALUES)
    return d


def use(m: tumble.Motion) -> None:
    """What the commands do with a loaded motion: replay, analyse, draw the player's data."""
    from tumble.analysis import analyze
    from tumble.render.player import player_data

    tumble.replay(m)
    analyze(m)
    player_data(m, ghosts=2)


def load_and_use(p: Path) -> None:
    try:
        m = tumble.Motion.load(p)
    except tumble.MotionError as e:
        assert str(e).startswith(f"{p}: "), str(e)
        event("refused")
        return
    event("loaded")
    use(m)


@fuzz(200)
@given(data=st.data())
def test_mutated_json_motions_load_or_are_refused(work, motions, data):
    doc = json.loads(motions["json"])
    p = work / "fuzz.json"
    if data.draw(st.booleans(), label="structural"):
        p.write_text(json.dumps(data.draw(mutated_document(doc), label="doc")))
    else:
        raw = bytearray(motions["json"])
        for _ in range(data.draw(st.integers(1, 4), label="edits")):
            i = data.draw(st.integers(0, len(raw) - 1), label="at")
            what = data.draw(st.sampled_from(["flip", "cut", "insert"]), label="edit")
            if what == "flip":
                raw[i] = data.draw(st.integers(0, 255))
            elif what == "cut":
                raw = raw[:i]
                break
            else:
                raw[i:i] = data.draw(st.sampled_from([b"NaN", b"-Infinity", b"1e999", b"]", b"{", b'"', b",", b"\xff"]))
        p.write_bytes(bytes(raw))
    load_and_use(p)


def npz_bytes(meta, arrays) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, metadata=np.array(json.dumps(meta)), **arrays)
    return buf.getvalue()


@fuzz(150)
@given(data=st.data())
def test_mutated_npz_motions_load_or_are_refused(work, motions, data):
    p = work / "fuzz.npz"
    how = data.draw(st.sampled_from(["bytes", "metadata", "array"]), label="how")
    with np.load(io.BytesIO(motions["npz"])) as z:
        arrays = {k: z[k] for k in z.files if k != "metadata"}
        meta = json.loads(str(z["metadata"]))
    if how == "bytes":
        raw = bytearray(motions["npz"])
        i = data.draw(st.integers(0, len(raw) - 1), label="at")
        if data.draw(st.booleans(), label="cut"):
            raw = raw[:i]
        else:
            for j in range(i, min(len(raw), i + data.draw(st.integers(1, 16)))):
                raw[j] ^= data.draw(st.integers(1, 255))
        p.write_bytes(bytes(raw))
    elif how == "metadata":
        p.write_bytes(npz_bytes(data.draw(mutated_document(meta), label="meta"), arrays))
    else:
        name = data.draw(st.sampled_from(sorted(arrays)), label="array")
        a = arrays[name]
        change = data.draw(st.sampled_from(["nan", "shape", "dtype", "empty", "scalar"]), label="change")
        if change == "nan" and a.dtype.kind == "f" and a.size:
            a = a.copy()
            a.flat[data.draw(st.integers(0, a.size - 1))] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        elif change == "shape":
            a = a.reshape(-1)
        elif change == "dtype":
            a = a.astype(data.draw(st.sampled_from(["U3", "complex128", "int8", "bool"])))
        elif change == "empty":
            a = a[:0]
        else:
            a = np.array(1.0)
        arrays[name] = a
        p.write_bytes(npz_bytes(meta, arrays))
    load_and_use(p)


def test_a_zip_that_is_not_a_motion(work):
    p = work / "other.npz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("readme.txt", "hello")
    with pytest.raises(tumble.MotionError, match="no array metadata"):
        tumble.Motion.load(p)


# -- the command line ------------------------------------------------------------------------

OPTIONS = {
    "plan": ["--seconds", "--seed", "--trials", "--time-limit", "--terrain", "-o", "--trace", "--quiet"],
    "replay": [],
    "analyze": ["--json", "--frames"],
    "tasks": [],
    "render": ["-o", "--every", "--group", "--columns", "--scale", "--strobe", "--link", "--whole", "--fps",
               "--speed", "--size"],
    "plot": ["--what", "-o"],
    "view": ["-o", "--ghosts"],
    "terrain": ["--seed", "--length", "--points", "-o"],
}
FLAGS = {"--trace", "--quiet", "--json", "--frames", "--strobe"}


@st.composite
def argument_lists(draw, work: Path) -> list[str]:
    """A command line: mostly well formed (the arguments a command needs, with real files),
    with options whose values are drawn from good numbers, nasty ones, files and any text."""
    motion_files = [str(work / "m.json"), str(work / "m.npz")]
    files = motion_files + [str(work / "none.json"), str(work), str(work / "in-tasks.toml")]
    outputs = [str(work / n) for n in ("o.png", "o.svg", "o.gif", "o.json", "o.npz", "o.txt", "o.html", "o.toml",
                                       "sub/o.png")] + [str(work), str(work / "m.json/x.png")]
    good = ["1", "2", "0.5", "0.1", "25", "12.5", "3", "720x400", "200x120", "0", "100"]
    value = st.one_of(st.sampled_from(good), st.sampled_from(NASTY), st.sampled_from(files), st.text(max_size=6))
    some_file = st.sampled_from(motion_files) | st.sampled_from(files)
    cmd = draw(st.sampled_from(sorted(OPTIONS)))
    argv = [cmd]
    if cmd == "plan":
        argv.append(draw(st.sampled_from(["flip", "hop", "luxo", "cartwheel", "nosuch", *files])))
    elif cmd == "render":
        argv += draw(st.lists(some_file, min_size=1, max_size=2))
        argv += ["-o", draw(st.sampled_from(outputs[:3]) | st.sampled_from(outputs))]
    elif cmd == "plot":
        argv += draw(st.lists(some_file, min_size=1, max_size=2))
        argv += ["--what", draw(st.sampled_from(["controls", "progress", "energy", "contacts", "all"]))]
        argv += ["-o", draw(st.sampled_from(outputs[:2]) | st.sampled_from(outputs))]
    elif cmd in ("replay", "analyze", "view"):
        argv.append(draw(some_file))
    elif cmd == "terrain":
        argv += draw(st.sampled_from([["--seed", "3"], ["--points", "gap"], []]))
    for _ in range(draw(st.integers(0, 3))):
        opt = draw(st.sampled_from(OPTIONS[cmd] or ["--bogus"]))
        if draw(st.integers(0, 15)) == 0:
            opt = draw(st.sampled_from(["--help", "--bogus", "-x", "--version"]))
        argv.append(opt)
        if opt in FLAGS or opt in ("--help", "--bogus", "-x", "--version"):
            continue
        if opt == "-o":
            argv.append(draw(st.sampled_from(outputs)))
        elif opt == "--what":
            argv.append(draw(st.sampled_from(["controls", "progress", "energy", "contacts", "all", "nothing"])))
        elif opt == "--whole":
            argv.append(draw(st.sampled_from(["ends", "stages", "middle"])))
        elif opt in ("--terrain", "--points"):
            argv.append(draw(st.sampled_from(["gap", "steps", *files])))
        elif opt == "--link":
            argv.append(draw(st.sampled_from(["leg", "body", "nose"])))
        else:
            argv.append(draw(value))
    if cmd == "plan":
        # keep every plan short, whatever budget was drawn (the last option wins)
        argv += ["--trials", "15", "--time-limit", "2"]
        if "-o" not in argv:
            argv += ["-o", str(work / "o.json")]
    return argv


def outcome(argv: list[str]) -> int:
    try:
        status = cli.main(argv)
    except SystemExit as e:  # argparse: --help, or a bad argument
        status = e.code
    return status


@fuzz(150)
@given(data=st.data())
def test_the_command_line_takes_any_arguments(work, motions, data, capsys):
    argv = data.draw(argument_lists(work), label="argv")
    with contextlib.chdir(work):
        status = outcome(argv)
    err = capsys.readouterr().err
    event(f"{argv[0]}: exit {status}")  # the spread: pytest --hypothesis-show-statistics
    assert status in (0, 2, 3), (argv, status, err)
    if status == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("tumble: error: "), (argv, err)


@fuzz(8)
@given(data=st.data())
def test_the_command_line_takes_any_arguments_in_a_process(work, motions, data):
    argv = data.draw(argument_lists(work), label="argv")
    r = subprocess.run([sys.executable, "-m", "tumble", *argv], capture_output=True, text=True, cwd=work, timeout=120)
    assert r.returncode in (0, 2, 3), (argv, r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, (argv, r.stderr)
