"""Motion files: a planned motion's states sampled at a frame rate, its inputs, and the resolved
task that produced it, so a motion file alone is enough to replay, view, analyse and export it.

JSON is the default (``.json``; no NaN ever); NPZ (``.npz``) holds the arrays natively with the
metadata as a JSON string. Both round-trip. A ``version`` field guards the format: an unknown
version is refused with a clear message, never misread. See docs/motion-format.md.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from tumble import _core
from tumble.errors import MotionError, TumbleError
from tumble.resources import PathLike, write_atomic

FORMAT = "tumble-motion"
VERSION = 1
DEFAULT_FPS = 100.0


class Motion:
    """A motion: ``t`` (frames,), ``q`` and ``qd`` (frames, nq), ``targets`` (frames, joints,
    the commanded servo targets), ``contact`` (frames, contact points), the plan's ``inputs``
    and the metadata ``meta`` (task sources, settings, seed, status, statistics).

    >>> import tumble
    >>> plan = tumble.plan("flip", seconds=1, seed=1)
    >>> m = plan.motion
    >>> m.q.shape[1], m.point("head").shape[1]
    (4, 2)
    """

    def __init__(self, meta: dict, t, q, qd, targets, contact) -> None:
        self.meta = meta
        self.t = np.asarray(t, dtype=np.float64)
        self.q = np.asarray(q, dtype=np.float64).reshape(len(self.t), -1)
        self.qd = np.asarray(qd, dtype=np.float64).reshape(len(self.t), -1)
        self.targets = np.asarray(targets, dtype=np.float64).reshape(len(self.t), -1)
        self.contact = np.asarray(contact, dtype=bool).reshape(len(self.t), -1)
        self._task: _core.Task | None = None
        self._measures = None
        #: The file it was loaded from (None for a motion just planned).
        self.path: Path | None = None

    # -- metadata ---------------------------------------------------------------------------
    @property
    def inputs(self) -> list[dict]:
        """The plan's inputs, one per stage: ``{"targets": [...]}`` or ``{"primitive": k}``."""
        return self.meta["inputs"]

    @property
    def input_array(self) -> np.ndarray:
        """Inputs as an array: (stages, n_inputs) targets, or (stages,) primitive indices."""
        ins = self.inputs
        if ins and "primitive" in ins[0]:
            return np.array([i["primitive"] for i in ins], dtype=np.int64)
        n = len(self.meta["task"]["input_joints"])
        return np.array([i["targets"] for i in ins], dtype=np.float64).reshape(len(ins), n)

    @property
    def status(self) -> str:
        return self.meta["plan"]["status"]

    @property
    def stats(self) -> dict:
        return self.meta["stats"]

    @property
    def name(self) -> str:
        return self.meta["task"]["name"]

    @property
    def coord_names(self) -> list[str]:
        return self.meta["figure"]["coord_names"]

    @property
    def point_names(self) -> list[str]:
        return self.meta["figure"]["point_names"]

    @property
    def contact_names(self) -> list[str]:
        return self.meta["figure"]["contact_names"]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def fps(self) -> float:
        return self.meta["frames"]["fps"]

    @property
    def task(self) -> _core.Task:
        """The resolved task, rebuilt from the sources this file carries."""
        if self._task is None:
            from tumble.task import task_from_sources

            tk = self.meta["task"]
            fig = (tk["figure"]["label"], tk["figure"]["source"])
            ter = tk.get("terrain")
            terrain = (ter["label"], ter["source"]) if ter and ter.get("source") else None
            self._task = task_from_sources(tk["source"], tk["file"], fig, terrain, tk.get("engine"))
        return self._task

    @property
    def figure(self) -> _core.Figure:
        return self.task.figure

    @property
    def terrain(self) -> _core.Terrain:
        """The ground it moved on: the task's, or for a tracked motion its world's."""
        world = (self.meta.get("track") or {}).get("world")
        if world is not None:
            if getattr(self, "_world_terrain", None) is None:
                self._world_terrain = _core.world_terrain(self.task, json.dumps(world))
            return self._world_terrain
        return self.task.terrain

    def simulator(self):
        from tumble.simulator import Simulator

        tk = self.task
        kp, kd = tk.gains
        return Simulator(tk.figure, terrain=tk.terrain, dt=tk.dt, integrator=tk.integrator, kp=kp, kd=kd)

    def measures(self):
        """Points, centre of mass, angular momentum and energies of every frame (cached)."""
        if self._measures is None:
            self._measures = self.simulator().measure(self.q, self.qd)
        return self._measures

    def stage_state(self, k: int) -> _core.State:
        """The whole simulator state (anchors and step count included) where stage `k` begins:
        a rollout or a replan resumed from it continues the motion exactly."""
        states = self.meta.get("stage_states")
        if not states:
            raise MotionError(f"{self.name}: this motion file keeps no stage states (written by an older tumble)")
        return state_from_dict(states[k])

    def point(self, name: str) -> np.ndarray:
        """Positions (frames, 2) of a named point (``"foot"``, ``"head"``, ...) or ``"com"``."""
        m = self.measures()
        if name == "com":
            return m.com[:, :2].copy()
        if name not in m.points:
            raise MotionError(f"no point '{name}' (points: {', '.join(self.point_names)}, com)")
        return m.points[name][:, :2].copy()

    def velocity(self, name: str) -> np.ndarray:
        m = self.measures()
        return (m.com if name == "com" else m.points[name])[:, 2:4].copy()

    # -- files ------------------------------------------------------------------------------
    def export(self, path: PathLike, to: str | None = None) -> Path:
        """Write the motion as BVH, CSV, glTF (.glb) or a MuJoCo model with a keyframe per
        frame (`to`: "bvh", "csv", "gltf", "mjcf"; default from the suffix of `path`); see
        docs/exports.md."""
        from tumble.export import export

        return export(self, path, to)

    def to_dict(self) -> dict:
        d = dict(self.meta)
        d["frames"] = dict(self.meta["frames"])
        d["frames"].update(
            t=self.t.tolist(),
            q=self.q.tolist(),
            qd=self.qd.tolist(),
            targets=self.targets.tolist(),
            contact=self.contact.astype(int).tolist(),
        )
        return d

    def _check_finite(self) -> None:
        for a in (self.t, self.q, self.qd, self.targets):
            if not np.all(np.isfinite(a)):
                raise MotionError("a motion with non-finite values cannot be written")

    def to_json(self) -> str:
        self._check_finite()
        return json.dumps(self.to_dict(), allow_nan=False, separators=(",", ":"))

    def save(self, path: PathLike) -> Path:
        """Write to ``.json`` (default) or ``.npz``, by the file's extension. The write is
        atomic: `path` holds its old content or the whole new file, never part of one."""
        p = Path(path)
        if p.suffix == ".npz":
            self._check_finite()
            meta = json.dumps(self.meta, allow_nan=False)
            buf = io.BytesIO()
            np.savez_compressed(
                buf, metadata=np.array(meta), t=self.t, q=self.q, qd=self.qd, targets=self.targets,
                contact=self.contact, inputs=self.input_array,
            )
            write_atomic(p, buf.getvalue())
        else:
            write_atomic(p, self.to_json())
        return p

    @classmethod
    def load(cls, path: PathLike) -> "Motion":
        """Read a motion file (``.json`` or ``.npz``). Anything wrong with it (unreadable,
        truncated, not a motion file, a newer format version, missing or malformed fields,
        non-finite numbers, a task that does not load) is a :class:`MotionError` naming the file."""
        p = Path(path)
        if p.is_dir():
            raise MotionError(f"{p}: is a directory, not a motion file")
        try:
            data = p.read_bytes()
        except OSError as e:
            raise MotionError(f"{p}: cannot read: {e.strerror or e}") from None
        if not data:
            raise MotionError(f"{p}: empty file, not a motion file")
        if data[:2] == b"PK":
            meta, arrays = _read_npz(data, p)
        elif p.suffix == ".npz":
            raise MotionError(f"{p}: not an NPZ motion file (not a zip archive)")
        else:
            try:
                d = json.loads(data.decode("utf-8"), parse_constant=_no_constant)
            except UnicodeDecodeError:
                raise MotionError(f"{p}: not a motion file (neither UTF-8 JSON nor NPZ)") from None
            except json.JSONDecodeError as e:
                what = "truncated" if e.pos >= len(e.doc.rstrip()) else "not valid JSON"
                raise MotionError(f"{p}: {what} (line {e.lineno} column {e.colno}: {e.msg})") from None
            except (ValueError, RecursionError) as e:
                raise MotionError(f"{p}: not valid JSON: {e}") from None
            return cls.from_dict(d, p)
        return cls._checked(meta, arrays, p)

    @classmethod
    def from_dict(cls, d: Any, where: Any = "<motion>") -> "Motion":
        """A motion from a motion file's JSON object (checked as :meth:`load` does)."""
        if not isinstance(d, dict):
            raise MotionError(f"{where}: not a motion file (a motion file is a JSON object)")
        _check_version(d, where)
        fr = d.get("frames")
        if not isinstance(fr, dict):
            raise MotionError(f"{where}: frames: missing or not an object")
        meta = {k: v for k, v in d.items() if k != "frames"}
        meta["frames"] = {k: v for k, v in fr.items() if k not in ARRAYS}
        arrays = {}
        for k in ARRAYS:
            if k not in fr:
                raise MotionError(f"{where}: frames.{k}: missing")
            arrays[k] = fr[k]
        return cls._checked(meta, arrays, where)

    @classmethod
    def _checked(cls, meta: dict, arrays: dict, where: Any) -> "Motion":
        c = _Checker(where)
        arr = c.motion(meta, arrays)
        m = cls(meta, arr["t"], arr["q"], arr["qd"], arr["targets"], arr["contact"])
        m.path = where if isinstance(where, Path) else None
        # The task it carries must load and agree with the figure and inputs it describes.
        try:
            task = m.task
        except MotionError:
            raise
        except TumbleError as e:
            raise MotionError(f"{where}: the task it carries does not load: {e}") from None
        c.agrees(meta, task)
        return m


#: The per-frame arrays of a motion file.
ARRAYS = ("t", "q", "qd", "targets", "contact")
STATUSES = ("complete", "budget_exhausted", "interrupted", "infeasible",
            # how a tracked motion's run in its world ended (tumble track)
            "pruned", "failed", "incomplete", "out_of_inputs")


def _no_constant(name: str):
    raise ValueError(f"{name} is not allowed in a motion file")


def _read_npz(data: bytes, p: Path) -> tuple[dict, dict]:
    """(metadata, arrays) of an NPZ motion file; a broken archive is a MotionError."""
    try:
        z = np.load(io.BytesIO(data), allow_pickle=False)
    except Exception as e:  # noqa: BLE001 - numpy raises many kinds for a broken archive
        raise MotionError(f"{p}: truncated or corrupted NPZ archive ({_reason(e)})") from None
    if not isinstance(z, np.lib.npyio.NpzFile):
        raise MotionError(f"{p}: not an NPZ motion file (a single array, not an archive)")
    with z:
        missing = [k for k in ("metadata", *ARRAYS) if k not in z.files]
        if missing:
            raise MotionError(f"{p}: not a tumble NPZ motion file: no array {', '.join(missing)}")
        try:
            raw = z["metadata"]
            arrays = {k: z[k] for k in ARRAYS}
        except Exception as e:  # noqa: BLE001 - truncated or corrupted members
            raise MotionError(f"{p}: corrupted NPZ motion file ({_reason(e)})") from None
    if raw.shape != () or raw.dtype.kind != "U":
        raise MotionError(f"{p}: metadata: expected a JSON string")
    try:
        meta = json.loads(str(raw), parse_constant=_no_constant)
    except (ValueError, RecursionError) as e:
        raise MotionError(f"{p}: metadata: not valid JSON ({_reason(e)})") from None
    if not isinstance(meta, dict):
        raise MotionError(f"{p}: metadata: expected a JSON object")
    _check_version(meta, p)
    if not isinstance(meta.get("frames"), dict):
        raise MotionError(f"{p}: frames: missing or not an object")
    return meta, arrays


def _reason(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}".splitlines()[0][:200]


def _check_version(d: dict, where: Any) -> None:
    if d.get("format") != FORMAT:
        raise MotionError(f"{where}: not a tumble motion file (format is {_short(d.get('format'))})")
    v = d.get("version")
    if _is_int(v) and v > VERSION:
        raise MotionError(
            f"{where}: motion format version {v} is not supported by this tumble (reads version {VERSION}): "
            "the file is from a newer tumble; upgrade tumble to read it")
    if v != VERSION:
        raise MotionError(
            f"{where}: motion format version {_short(v)} is not supported by this tumble (reads version {VERSION})")


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    """A finite JSON number (not a bool)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond any float
        return False


class _Checker:
    """Checks a motion file's fields; each problem is a MotionError naming the file and field."""

    def __init__(self, where: Any) -> None:
        self.where = where

    def fail(self, field: str, what: str):
        raise MotionError(f"{self.where}: {field}: {what}")

    def get(self, d: dict, key: str, field: str) -> Any:
        if not isinstance(d, dict):
            self.fail(field.rsplit(".", 1)[0], "expected an object")
        if key not in d:
            self.fail(field, "missing")
        return d[key]

    def obj(self, d: dict, key: str, field: str) -> dict:
        v = self.get(d, key, field)
        if not isinstance(v, dict):
            self.fail(field, f"expected an object, got {_short(v)}")
        return v

    def string(self, d: dict, key: str, field: str) -> str:
        v = self.get(d, key, field)
        if not isinstance(v, str):
            self.fail(field, f"expected a string, got {_short(v)}")
        return v

    def names(self, d: dict, key: str, field: str) -> list[str]:
        v = self.get(d, key, field)
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.fail(field, f"expected a list of names, got {_short(v)}")
        return v

    def number(self, d: dict, key: str, field: str, positive: bool = False) -> float:
        v = self.get(d, key, field)
        if not _is_num(v) or (positive and not v > 0):
            self.fail(field, f"expected a {'positive' if positive else 'finite'} number, got {_short(v)}")
        return float(v)

    def count(self, d: dict, key: str, field: str, least: int = 0) -> int:
        v = self.get(d, key, field)
        if not _is_int(v) or v < least:
            self.fail(field, f"expected a whole number >= {least}, got {_short(v)}")
        return v

    def array(self, v: Any, field: str, shape: tuple, kind: str = "f") -> np.ndarray:
        """An array of `shape` (None: any length) of finite numbers (kind "f") or 0/1 ("b")."""
        try:
            a = np.asarray(v)
        except (ValueError, TypeError, OverflowError):
            self.fail(field, "not a rectangular array of numbers")
        if a.dtype.kind not in "biuf" or (a.dtype.kind == "b" and kind == "f"):
            got = "strings" if a.dtype.kind in "US" else f"a {a.dtype} array"
            self.fail(field, f"expected numbers, got {got}")
        want = tuple("N" if n is None else n for n in shape)
        if a.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, a.shape)):
            self.fail(field, f"expected shape {want}, got {a.shape}")
        if kind == "f":
            a = a.astype(np.float64)
            if not np.all(np.isfinite(a)):
                self.fail(field, "holds NaN or infinite values")
        elif a.size and not np.all((a == 0) | (a == 1)):
            self.fail(field, "expected 0 or 1 values")
        return a

    def input(self, v: Any, field: str, n_targets: int, n_primitives: int) -> None:
        if not isinstance(v, dict) or len(v) != 1 or not ({"targets", "primitive"} & v.keys()):
            self.fail(field, f"expected {{\"targets\": [...]}} or {{\"primitive\": k}}, got {_short(v)}")
        if "primitive" in v:
            k = v["primitive"]
            if not n_primitives:
                self.fail(field, "a primitive input, but the task has no primitives")
            if not _is_int(k) or not 0 <= k < n_primitives:
                self.fail(field, f"primitive must be 0 to {n_primitives - 1}, got {_short(k)}")
        else:
            u = v["targets"]
            if n_primitives:
                self.fail(field, "targets, but the task's inputs are primitives")
            if not isinstance(u, list) or len(u) != n_targets or not all(_is_num(x) for x in u):
                self.fail(field, f"expected {n_targets} finite target(s), got {_short(u)}")

    def motion(self, meta: dict, arrays: dict) -> dict[str, np.ndarray]:
        task = self.obj(meta, "task", "task")
        for k in ("name", "file", "source"):
            self.string(task, k, f"task.{k}")
        fig = self.obj(task, "figure", "task.figure")
        self.string(fig, "label", "task.figure.label")
        self.string(fig, "source", "task.figure.source")
        ter = self.get(task, "terrain", "task.terrain")
        if ter is not None:
            if not isinstance(ter, dict):
                self.fail("task.terrain", f"expected an object or null, got {_short(ter)}")
            self.string(ter, "label", "task.terrain.label")
            if ter.get("source") is not None:
                self.string(ter, "source", "task.terrain.source")
        joints = self.names(task, "input_joints", "task.input_joints")
        prims = self.names(task, "primitives", "task.primitives")
        settings = self.obj(task, "settings", "task.settings")
        self.number(settings, "dt", "task.settings.dt", positive=True)
        self.number(settings, "stage", "task.settings.stage", positive=True)
        figure = self.obj(meta, "figure", "figure")
        coords = self.names(figure, "coord_names", "figure.coord_names")
        fjoints = self.names(figure, "joint_names", "figure.joint_names")
        self.names(figure, "point_names", "figure.point_names")
        contacts = self.names(figure, "contact_names", "figure.contact_names")
        plan = self.obj(meta, "plan", "plan")
        if self.get(plan, "status", "plan.status") not in STATUSES:
            self.fail("plan.status", f"expected one of {', '.join(STATUSES)}, got {_short(plan['status'])}")
        inputs = self.get(meta, "inputs", "inputs")
        if not isinstance(inputs, list):
            self.fail("inputs", f"expected a list, got {_short(inputs)}")
        for i, inp in enumerate(inputs):
            self.input(inp, f"inputs[{i}]", len(joints), len(prims))
        starts = meta.get("stage_starts", [])
        if not isinstance(starts, list) or not all(_is_num(x) for x in starts):
            self.fail("stage_starts", f"expected a list of times, got {_short(starts)}")
        stats = self.obj(meta, "stats", "stats")
        depths = stats.get("trial_depths", [])
        if not isinstance(depths, list) or not all(_is_int(x) and x >= 0 for x in depths):
            self.fail("stats.trial_depths", "expected a list of whole numbers >= 0")
        frames = meta["frames"]
        self.number(frames, "fps", "frames.fps", positive=True)
        self.count(frames, "every", "frames.every", least=1)
        self.count(frames, "steps", "frames.steps")
        if meta.get("trace") is not None:
            self.trace(meta["trace"], len(joints), len(prims), len(self.get(task, "prune", "task.prune") or []))
        t = self.array(arrays["t"], "frames.t", (None,))
        if len(t) == 0:
            self.fail("frames.t", "no frames")
        if np.any(np.diff(t) <= 0):
            self.fail("frames.t", "times must increase")
        n = len(t)
        return {
            "t": t,
            "q": self.array(arrays["q"], "frames.q", (n, len(coords))),
            "qd": self.array(arrays["qd"], "frames.qd", (n, len(coords))),
            "targets": self.array(arrays["targets"], "frames.targets", (n, len(fjoints))),
            "contact": self.array(arrays["contact"], "frames.contact", (n, len(contacts)), kind="b"),
        }

    def trace(self, tr: Any, n_targets: int, n_primitives: int, n_clauses: int) -> None:
        """The search trace the player's ghost branches replay: every parent is the start (0)
        or a node an earlier trial made, so following parents always ends at the start."""
        if not isinstance(tr, dict) or not isinstance(tr.get("trials"), list):
            self.fail("trace", "expected an object with a list of trials")
        made = {0}
        for i, t in enumerate(tr["trials"]):
            f = f"trace.trials[{i}]"
            self.count(t, "trial", f"{f}.trial")
            parent = self.count(t, "parent", f"{f}.parent")
            self.count(t, "parent_depth", f"{f}.parent_depth")
            if parent not in made:
                self.fail(f"{f}.parent", f"node {parent} is made by no earlier trial")
            self.input(self.get(t, "input", f"{f}.input"), f"{f}.input", n_targets, n_primitives)
            out = self.obj(t, "outcome", f"{f}.outcome")
            kind = self.get(out, "kind", f"{f}.outcome.kind")
            if kind == "survived":
                child = self.count(out, "child", f"{f}.outcome.child", least=1)
                if child in made:
                    self.fail(f"{f}.outcome.child", f"node {child} is made twice")
                made.add(child)
                if out.get("score") is not None and not _is_num(out["score"]):
                    self.fail(f"{f}.outcome.score", f"expected a number, got {_short(out['score'])}")
            elif kind == "pruned":
                k = self.get(out, "clause", f"{f}.outcome.clause")
                if not _is_int(k) or not 0 <= k < n_clauses:
                    self.fail(f"{f}.outcome.clause", f"expected a clause number below {n_clauses}, got {_short(k)}")
            elif kind != "failed":
                self.fail(f"{f}.outcome.kind", f"expected survived, pruned or failed, got {_short(kind)}")

    def agrees(self, meta: dict, task: _core.Task) -> None:
        """The names the file lists are those of the task it carries."""
        fig = task.figure
        for key, have in (("coord_names", fig.coord_names), ("joint_names", fig.joint_names),
                          ("point_names", fig.point_names), ("contact_names", fig.contact_names)):
            if meta["figure"][key] != list(have):
                self.fail(f"figure.{key}", f"{_short(meta['figure'][key])} is not the carried figure's {_short(list(have))}")
        for key, have in (("input_joints", task.input_joints), ("primitives", task.primitives)):
            if meta["task"][key] != list(have):
                self.fail(f"task.{key}", f"{_short(meta['task'][key])} is not the carried task's {_short(list(have))}")
        prune = meta["task"].get("prune")
        if prune is not None and len(prune) != len(task.prune):
            self.fail("task.prune", f"{len(prune)} clauses, the carried task has {len(task.prune)}")


def frame_rows(n_steps: int, every: int) -> np.ndarray:
    """Row indices (into a per-step replay of n_steps + 1 rows) that make the frames."""
    rows = np.arange(0, n_steps + 1, every)
    if rows[-1] != n_steps:
        rows = np.append(rows, n_steps)
    return rows


def frames_every(dt: float, fps: float) -> int:
    every = max(1, round(1.0 / (fps * dt)))
    return every


def state_to_dict(s: _core.State) -> dict:
    """A whole state as a motion file keeps it: step, t, q, qd, anchors ([active, x, y] each)."""
    return {"step": s.step, "t": s.t, "q": s.q.tolist(), "qd": s.qd.tolist(),
            "anchors": [[bool(a), x, y] for a, x, y in s.anchors]}


def state_from_dict(d: dict) -> _core.State:
    """The state `state_to_dict` wrote."""
    return _core.State(int(d["step"]), float(d["t"]), [float(x) for x in d["q"]], [float(x) for x in d["qd"]],
                       [(bool(a), float(x), float(y)) for a, x, y in d["anchors"]])


def build_motion(task: _core.Task, inputs_json: str, meta: dict, fps: float = DEFAULT_FPS) -> Motion:
    """Replay ``inputs`` from the task's start and sample the states at ``fps``: only the
    frames' states are kept, so that memory grows with the frames, not the steps."""
    from tumble.engines import engine_for

    r = _core.replay(task, inputs_json, engine=engine_for(task), every=frames_every(task.dt, fps))
    if r["fault"] is not None:
        raise MotionError(f"the plan's inputs fail on replay at row {r['fault'][0]}: {r['fault'][1]}")
    return motion_from_replay(task, r, meta, fps)


def motion_from_replay(task: _core.Task, r: dict, meta: dict, fps: float = DEFAULT_FPS) -> Motion:
    """A motion of a replay's rows (``_core.replay``'s dict, or a world's run), sampled at
    ``fps``. The replay holds every step's state, or (``r["every"]``, as ``_core.replay(...,
    every=)`` records) already the frames'."""
    every = frames_every(task.dt, fps)
    n_steps, recorded = int(r["steps"]), int(r["every"])
    if recorded == every:
        rows = np.arange(len(r["t"]))
    elif recorded == 1:
        rows = frame_rows(n_steps, every)
    else:
        raise MotionError(f"a replay recorded every {recorded} steps cannot give frames every {every}")
    meta = dict(meta)
    meta["frames"] = {"fps": 1.0 / (every * task.dt), "every": every, "steps": n_steps}
    # a stage starts at its state's time (the row of its step, when every step is recorded)
    meta["stage_starts"] = [float(s.t) for s in r["stage_states"]]
    meta["stage_states"] = [state_to_dict(s) for s in r["stage_states"]]
    t = r["t"][rows]  # the core's t = step * dt, exact
    return Motion(meta, t, r["q"][rows], r["qd"][rows], r["targets"][rows], r["contact"][rows])


def motion_header(task: _core.Task) -> dict:
    """The fields every motion file of `task` opens with: format, versions, task and figure."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "tumble_version": _core.__version__,
        "task": task_meta(task),
        "figure": figure_meta(task.figure),
    }


def task_meta(task: _core.Task) -> dict:
    fig = task.figure
    ter = task.terrain
    kp, kd = task.gains
    return {
        "name": task.name,
        "description": task.description,
        "file": task.file,
        "source": task.source,
        "figure": {"name": fig.name, "label": fig.name, "source": fig.source},
        "terrain": {"name": ter.name, "label": ter.name, "source": ter.source} if ter.source else None,
        "input_joints": task.input_joints,
        "primitives": task.primitives,
        "prune": [name for name, _ in task.prune],
        "score": task.score,
        "engine": task.engine,
        "settings": {
            "dt": task.dt, "integrator": task.integrator, "kp": kp, "kd": kd, "stage": task.stage,
            "depth_max": task.depth_max, "v_retry": task.v_retry, "commit": task.commit,
        },
    }


def figure_meta(fig: _core.Figure) -> dict:
    return {
        "name": fig.name,
        "coord_names": fig.coord_names,
        "joint_names": fig.joint_names,
        "point_names": fig.point_names,
        "contact_names": fig.contact_names,
    }


__all__ = ["Motion", "FORMAT", "VERSION", "build_motion"]
