"""Motion files: a planned motion's states sampled at a frame rate, its inputs, and the resolved
task that produced it, so a motion file alone is enough to replay, view, analyse and export it.

JSON is the default (``.json``; no NaN ever); NPZ (``.npz``) holds the arrays natively with the
metadata as a JSON string. Both round-trip. A ``version`` field guards the format: an unknown
version is refused with a clear message, never misread. See docs/motion-format.md.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from tumble import _core
from tumble.errors import MotionError
from tumble.resources import PathLike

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
            self._task = task_from_sources(tk["source"], tk["file"], fig, terrain)
        return self._task

    @property
    def figure(self) -> _core.Figure:
        return self.task.figure

    @property
    def terrain(self) -> _core.Terrain:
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

    def to_json(self) -> str:
        for a in (self.t, self.q, self.qd, self.targets):
            if not np.all(np.isfinite(a)):
                raise MotionError("a motion with non-finite values cannot be written")
        return json.dumps(self.to_dict(), allow_nan=False, separators=(",", ":"))

    def save(self, path: PathLike) -> Path:
        """Write to ``.json`` (default) or ``.npz``, by the file's extension."""
        p = Path(path)
        if p.suffix == ".npz":
            meta = json.dumps(self.meta, allow_nan=False)
            buf = io.BytesIO()
            np.savez_compressed(
                buf, metadata=np.array(meta), t=self.t, q=self.q, qd=self.qd, targets=self.targets,
                contact=self.contact, inputs=self.input_array,
            )
            p.write_bytes(buf.getvalue())
        else:
            p.write_text(self.to_json(), encoding="utf-8")
        return p

    @classmethod
    def load(cls, path: PathLike) -> "Motion":
        """Read a motion file (``.json`` or ``.npz``)."""
        p = Path(path)
        try:
            data = p.read_bytes()
        except OSError as e:
            raise MotionError(f"{p}: cannot read: {e.strerror or e}") from None
        if p.suffix == ".npz" or data[:2] == b"PK":
            try:
                z = np.load(io.BytesIO(data), allow_pickle=False)
                meta = json.loads(str(z["metadata"]))
                _check_version(meta, p)
                return cls(meta, z["t"], z["q"], z["qd"], z["targets"], z["contact"])
            except MotionError:
                raise
            except Exception as e:  # noqa: BLE001 - any malformed archive
                raise MotionError(f"{p}: not a tumble NPZ motion file: {e}") from None
        try:
            d = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise MotionError(f"{p}: not a JSON motion file: {e}") from None
        return cls.from_dict(d, p)

    @classmethod
    def from_dict(cls, d: Any, where: Any = "<motion>") -> "Motion":
        if not isinstance(d, dict):
            raise MotionError(f"{where}: a motion file is a JSON object")
        _check_version(d, where)
        try:
            fr = d["frames"]
            meta = {k: v for k, v in d.items() if k != "frames"}
            meta["frames"] = {k: v for k, v in fr.items() if k not in ("t", "q", "qd", "targets", "contact")}
            return cls(meta, fr["t"], fr["q"], fr["qd"], fr["targets"], fr["contact"])
        except (KeyError, TypeError, ValueError) as e:
            raise MotionError(f"{where}: malformed motion file: missing or bad {e}") from None


def _check_version(d: dict, where: Any) -> None:
    if d.get("format") != FORMAT:
        raise MotionError(f"{where}: not a tumble motion file (format is {d.get('format')!r})")
    v = d.get("version")
    if v != VERSION:
        raise MotionError(
            f"{where}: motion format version {v!r} is not supported by this tumble (reads version {VERSION})"
        )


def frame_rows(n_steps: int, every: int) -> np.ndarray:
    """Row indices (into a per-step replay of n_steps + 1 rows) that make the frames."""
    rows = np.arange(0, n_steps + 1, every)
    if rows[-1] != n_steps:
        rows = np.append(rows, n_steps)
    return rows


def frames_every(dt: float, fps: float) -> int:
    every = max(1, round(1.0 / (fps * dt)))
    return every


def build_motion(task: _core.Task, inputs_json: str, meta: dict, fps: float = DEFAULT_FPS) -> Motion:
    """Replay ``inputs`` from the task's start and sample the states at ``fps``."""
    r = _core.replay(task, inputs_json)
    if r["fault"] is not None:
        raise MotionError(f"the plan's inputs fail on replay at row {r['fault'][0]}: {r['fault'][1]}")
    every = frames_every(task.dt, fps)
    n_steps = len(r["t"]) - 1
    rows = frame_rows(n_steps, every)
    meta = dict(meta)
    meta["frames"] = {"fps": 1.0 / (every * task.dt), "every": every, "steps": n_steps}
    meta["stage_starts"] = [float(r["t"][i]) for i in r["stage_starts"]]
    t = np.round(rows * task.dt, 12)
    return Motion(meta, t, r["q"][rows], r["qd"][rows], r["targets"][rows], r["contact"][rows])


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
