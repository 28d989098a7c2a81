"""Broken motion files: truncated, corrupted, with missing keys, wrong shapes, NaN or infinite
values, or from a newer tumble. Each is one MotionError naming the file and what is wrong (JSON
and NPZ alike); through the command line, one line and exit status 2."""

from __future__ import annotations

import copy
import io
import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import traced_plan_with_a_pruned_trial

import tumble
from tumble.motion import ARRAYS


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """(JSON dict, path of the JSON file, path of the NPZ file) of a short traced flip."""
    folder = tmp_path_factory.mktemp("good")
    m = traced_plan_with_a_pruned_trial("flip", 1).motion
    m.save(folder / "m.json")
    m.save(folder / "m.npz")
    return json.loads((folder / "m.json").read_text()), folder / "m.json", folder / "m.npz"


def refused(path, *needles):
    """Motion.load(path) raises one MotionError, one line, that names the file and the needles."""
    with pytest.raises(tumble.MotionError) as e:
        tumble.Motion.load(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: "), msg
    assert "\n" not in msg
    for n in needles:
        assert n in msg, msg
    return msg


def write_json(tmp_path, d, name="bad.json", **dump):
    p = tmp_path / name
    p.write_text(json.dumps(d, **dump))
    return p


def write_npz(tmp_path, meta, arrays, name="bad.npz"):
    p = tmp_path / name
    buf = io.BytesIO()
    np.savez(buf, **({"metadata": np.array(json.dumps(meta))} if meta is not None else {}), **arrays)
    p.write_bytes(buf.getvalue())
    return p


def split(d):
    """(metadata, arrays) as an NPZ file holds them."""
    meta = copy.deepcopy({k: v for k, v in d.items() if k != "frames"})
    meta["frames"] = {k: v for k, v in d["frames"].items() if k not in ARRAYS}
    arrays = {k: np.asarray(d["frames"][k], dtype=bool if k == "contact" else np.float64) for k in ARRAYS}
    return meta, arrays


def test_good_files_load(good):
    d, pj, pn = good
    a, b = tumble.Motion.load(pj), tumble.Motion.load(pn)
    assert a.path == pj and b.path == pn
    assert np.array_equal(a.q, b.q) and a.inputs == b.inputs and a.meta["trace"] == b.meta["trace"]


@pytest.mark.parametrize("keep", [0.0, 0.01, 0.5, 0.999])
def test_a_truncated_json_file(tmp_path, good, keep):
    data = good[1].read_bytes()
    p = tmp_path / "cut.json"
    p.write_bytes(data[: int(len(data) * keep)])
    refused(p, "empty" if keep == 0 else "truncated")


@pytest.mark.parametrize("keep", [0.01, 0.5, 0.999])
def test_a_truncated_npz_file(tmp_path, good, keep):
    data = good[2].read_bytes()
    p = tmp_path / "cut.npz"
    p.write_bytes(data[: int(len(data) * keep)])
    refused(p, "NPZ")


def test_a_corrupted_npz_member(tmp_path, good):
    data = bytearray(good[2].read_bytes())
    # flip bytes inside the compressed data of the first member (after its 30-byte header + name)
    for i in range(60, 200):
        data[i] ^= 0x5A
    p = tmp_path / "flipped.npz"
    p.write_bytes(bytes(data))
    refused(p, "NPZ")


@pytest.mark.parametrize("content, needle", [
    (b"\x00\x01\x02garbage\xff", "neither UTF-8 JSON nor NPZ"),
    (b"hello, world", "not valid JSON"),
    (b"[1, 2, 3]", "a JSON object"),
    (b'{"format": "something-else", "version": 1}', "not a tumble motion file"),
    (b"{}", "not a tumble motion file"),
    (b"[" * 100_000, "JSON"),
])
def test_not_a_motion_file(tmp_path, content, needle):
    p = tmp_path / "x.json"
    p.write_bytes(content)
    refused(p, needle)


def test_not_an_npz_file(tmp_path, good):
    p = tmp_path / "x.npz"
    p.write_bytes(b"just some text")
    refused(p, "not an NPZ motion file")
    p.write_bytes(good[1].read_bytes())  # a JSON motion named .npz: not a zip archive
    refused(p, "not a zip archive")
    one = tmp_path / "one.npz"
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))  # a lone .npy, not an archive
    one.write_bytes(buf.getvalue())
    refused(one, "NPZ")


@pytest.mark.parametrize("version, needle", [
    (2, "upgrade tumble"),
    (99, "version 99 is not supported"),
    (0, "version 0 is not supported"),
    ("1", "version '1' is not supported"),
    (None, "version None is not supported"),
])
def test_other_format_versions_are_refused(tmp_path, good, version, needle):
    d = copy.deepcopy(good[0])
    d["version"] = version
    refused(write_json(tmp_path, d), needle)
    meta, arrays = split(good[0])
    meta["version"] = version
    refused(write_npz(tmp_path, meta, arrays), needle)


@pytest.mark.parametrize("key", ["task", "figure", "plan", "inputs", "stats"])
def test_missing_metadata_keys(tmp_path, good, key):
    d = copy.deepcopy(good[0])
    del d[key]
    refused(write_json(tmp_path, d), f"{key}: missing")
    meta, arrays = split(good[0])
    del meta[key]
    refused(write_npz(tmp_path, meta, arrays), f"{key}: missing")


@pytest.mark.parametrize("path", [("task", "source"), ("task", "figure", "source"), ("figure", "coord_names"),
                                  ("frames", "fps"), ("frames", "every"), ("plan", "status"),
                                  ("task", "settings", "dt")])
def test_missing_nested_keys(tmp_path, good, path):
    d = copy.deepcopy(good[0])
    node = d
    for k in path[:-1]:
        node = node[k]
    del node[path[-1]]
    refused(write_json(tmp_path, d), ".".join(path) + ": missing")


@pytest.mark.parametrize("name", ARRAYS)
def test_missing_arrays(tmp_path, good, name):
    d = copy.deepcopy(good[0])
    del d["frames"][name]
    refused(write_json(tmp_path, d), f"frames.{name}: missing")
    meta, arrays = split(good[0])
    del arrays[name]
    refused(write_npz(tmp_path, meta, arrays), f"no array {name}")


def test_an_npz_without_metadata(tmp_path, good):
    _, arrays = split(good[0])
    refused(write_npz(tmp_path, None, arrays), "no array metadata")
    p = tmp_path / "m2.npz"
    buf = io.BytesIO()
    np.savez(buf, metadata=np.zeros(3), **arrays)
    p.write_bytes(buf.getvalue())
    refused(p, "metadata: expected a JSON string")


@pytest.mark.parametrize("name, change, needle", [
    ("q", lambda a: a[:, :3], "expected shape"),
    ("qd", lambda a: a[:-1], "expected shape"),
    ("targets", lambda a: a[:, None], "expected shape"),
    ("t", lambda a: a[::-1], "times must increase"),
    ("t", lambda a: a[:0], "no frames"),
    ("contact", lambda a: a.astype(np.float64) * 2, "expected 0 or 1"),
])
def test_wrong_shapes_and_values(tmp_path, good, name, change, needle):
    meta, arrays = split(good[0])
    arrays[name] = change(arrays[name])
    refused(write_npz(tmp_path, meta, arrays), f"frames.{name}", needle)
    d = copy.deepcopy(good[0])
    d["frames"][name] = np.asarray(change(np.asarray(good[0]["frames"][name], dtype=np.float64))).tolist()
    refused(write_json(tmp_path, d), f"frames.{name}")


def test_ragged_and_textual_arrays(tmp_path, good):
    d = copy.deepcopy(good[0])
    d["frames"]["q"][3] = d["frames"]["q"][3][:2]
    refused(write_json(tmp_path, d), "frames.q", "rectangular")
    d = copy.deepcopy(good[0])
    d["frames"]["t"] = [str(x) for x in d["frames"]["t"]]
    refused(write_json(tmp_path, d), "frames.t", "strings")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_nan_or_infinity_in_the_inputs(tmp_path, good, value):
    # the case: a NaN target gave "inputs: expected value at line 1 column 123"
    d = copy.deepcopy(good[0])
    d["inputs"][0]["targets"][0] = value
    refused(write_json(tmp_path, d), "not allowed in a motion file")
    meta, arrays = split(good[0])
    meta["inputs"][0]["targets"][0] = value
    refused(write_npz(tmp_path, meta, arrays), "metadata", "not allowed")


def test_nan_or_infinity_in_the_frames(tmp_path, good):
    d = copy.deepcopy(good[0])
    d["frames"]["q"][5][1] = 1e999  # json writes inf; a literal 1e999 reads back as infinity
    p = write_json(tmp_path, d)
    p.write_text(p.read_text().replace("Infinity", "1e999"))
    refused(p, "frames.q", "NaN or infinite")
    meta, arrays = split(good[0])
    arrays["qd"][2, 0] = np.nan
    refused(write_npz(tmp_path, meta, arrays), "frames.qd", "NaN or infinite")
    meta, arrays = split(good[0])
    meta["frames"]["fps"] = 1e999
    p = write_npz(tmp_path, meta, arrays)
    refused(p, "metadata")


@pytest.mark.parametrize("inputs, needle", [
    ([{"targets": [0.1, 0.2]}], "expected 1 finite target"),
    ([{"targets": "up"}], "expected 1 finite target"),
    ([{"primitive": 0}], "the task has no primitives"),
    ([{"torque": [1.0]}], "expected"),
    (["waist"], "expected"),
    ({"targets": [0.1]}, "inputs: expected a list"),
])
def test_malformed_inputs(tmp_path, good, inputs, needle):
    d = copy.deepcopy(good[0])
    d["inputs"] = inputs
    refused(write_json(tmp_path, d), "inputs", needle)


def test_a_primitive_out_of_range(tmp_path):
    m = tumble.plan("luxo", seconds=1, seed=1, trials=30).motion
    d = json.loads(m.to_json())
    n = len(d["task"]["primitives"])
    d["inputs"][0] = {"primitive": n}
    refused(write_json(tmp_path, d), "inputs[0]", f"primitive must be 0 to {n - 1}")


def test_a_trace_whose_parents_loop_is_refused(tmp_path, good):
    d = copy.deepcopy(good[0])
    trials = d["trace"]["trials"]
    survivor = next(t for t in trials if t["outcome"]["kind"] == "survived")
    survivor["parent"] = survivor["outcome"]["child"]  # its own parent: the viewer would loop forever
    refused(write_json(tmp_path, d), "trace.trials", "made by no earlier trial")
    d = copy.deepcopy(good[0])
    pruned = next(t for t in d["trace"]["trials"] if t["outcome"]["kind"] == "pruned")
    pruned["outcome"]["clause"] = 7
    refused(write_json(tmp_path, d), "outcome.clause")


def test_a_carried_task_that_does_not_load(tmp_path, good):
    d = copy.deepcopy(good[0])
    d["task"]["source"] = "name = \n"
    refused(write_json(tmp_path, d), "the task it carries does not load")
    d = copy.deepcopy(good[0])
    d["task"]["figure"]["source"] = d["task"]["figure"]["source"].replace("mass = 10.0", "mass = -10.0")
    refused(write_json(tmp_path, d), "the task it carries does not load", "mass must be positive")


def test_names_that_disagree_with_the_carried_task(tmp_path, good):
    d = copy.deepcopy(good[0])
    d["figure"]["coord_names"] = ["a", "b", "c", "d"]
    refused(write_json(tmp_path, d), "figure.coord_names", "not the carried figure's")


def test_missing_and_directory_and_unreadable(tmp_path, good, monkeypatch):
    refused(tmp_path / "none.json", "cannot read", "No such file")
    refused(tmp_path, "is a directory")
    p = tmp_path / "locked.json"
    p.write_bytes(good[1].read_bytes())

    def denied(self):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(type(p), "read_bytes", denied)
    refused(p, "cannot read", "Permission denied")


def test_the_command_line_says_it_in_one_line(tmp_path, good):
    d = copy.deepcopy(good[0])
    d["inputs"][0]["targets"][0] = float("nan")
    nan = write_json(tmp_path, d, "nan.json")
    future = tmp_path / "future.npz"
    meta, arrays = split(good[0])
    meta["version"] = 3
    write_npz(tmp_path, meta, arrays, "future.npz")
    cut = tmp_path / "cut.json"
    cut.write_bytes(good[1].read_bytes()[:5000])
    for f in (nan, future, cut):
        for cmd in (["replay"], ["analyze"], ["view"], ["render", "-o", str(tmp_path / "x.png")],
                    ["plot", "--what", "energy", "-o", str(tmp_path / "x.png")]):
            r = subprocess.run([sys.executable, "-m", "tumble", cmd[0], str(f), *cmd[1:]], capture_output=True,
                               text=True)
            lines = r.stderr.splitlines()
            assert r.returncode == 2 and len(lines) == 1, (cmd, f, r.stderr)
            assert lines[0].startswith(f"tumble: error: {f}: "), lines
    assert not (tmp_path / "x.png").exists()
