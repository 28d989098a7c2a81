"""The Python face of the simulator: numpy in, numpy out; all the work happens in Rust."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tumble import _core
from tumble.errors import InputError
from tumble.resources import PathLike, as_figure, as_terrain


@dataclass(frozen=True)
class Rollout:
    """States recorded by :meth:`Simulator.rollout`: ``steps + 1`` rows, the first is the start.

    Attributes:
        t: times, s, shape (rows,)
        q: generalized coordinates, shape (rows, nq)
        qd: generalized velocities, shape (rows, nq)
        contact: which contact points are below the ground, shape (rows, n_contacts)
        fault: None, or (step, reason) when a step was rejected (NaN or runaway); the rows
            recorded before it are valid
        final: the whole state after the last row (step count and contact anchors included):
            ``sim.rollout(r.final, more)`` continues this rollout exactly. None after a fault.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    contact: np.ndarray
    fault: tuple[int, str] | None
    final: "_core.State | None" = None

    @property
    def ok(self) -> bool:
        return self.fault is None


@dataclass(frozen=True)
class Measures:
    """Measurements of a batch of states (see :meth:`Simulator.measure`)."""

    points: dict[str, np.ndarray]  # name -> (rows, 4): x, y, vx, vy
    com: np.ndarray  # (rows, 4): x, y, vx, vy of the centre of mass
    angular_momentum: np.ndarray  # (rows,), about the centre of mass, counter-clockwise
    kinetic_energy: np.ndarray  # (rows,), J
    potential_energy: np.ndarray  # (rows,), J, zero at y = 0


class Simulator:
    """Steps a planar figure on terrain. Deterministic: the same inputs give identical states.

    Args:
        figure: a Figure, a built-in figure name or a path to a figure TOML file.
        terrain: a Terrain, a built-in name, a path, or None for flat ground at y = 0.
        dt: time step, s (the paper's 0.001).
        integrator: ``"euler"`` (semi-implicit, the default) or ``"rk4"``.
        kp, kd: when given, override every servo's gains (N m/rad, N m s/rad).

    >>> import numpy as np, tumble
    >>> sim = tumble.Simulator("acrobot")
    >>> q0 = np.array([0.0, 0.0, np.pi / 2, 0.0]); qd0 = np.zeros(4)
    >>> traj = sim.rollout(q0, qd0, np.zeros((200, 1)))
    >>> traj.q.shape
    (201, 4)
    """

    def __init__(
        self,
        figure: _core.Figure | PathLike = "acrobot",
        *,
        terrain: _core.Terrain | PathLike | None = None,
        dt: float = 0.001,
        integrator: str = "euler",
        kp: float | None = None,
        kd: float | None = None,
        implicit: bool = True,
    ) -> None:
        for name, g in (("kp", kp), ("kd", kd)):
            if g is not None and not (np.isfinite(g) and g >= 0):
                raise InputError(f"{name} must be a finite number of zero or more, got {g}")
        self.figure = as_figure(figure)
        self.terrain = as_terrain(terrain)
        self._sim = _core.Simulator(self.figure, self.terrain, dt, integrator, kp, kd, bool(implicit))

    @property
    def dt(self) -> float:
        return self._sim.dt

    @property
    def integrator(self) -> str:
        return self._sim.integrator

    @property
    def implicit(self) -> bool:
        """Whether the servos' and limit springs' damping is implicit over each step (the
        default; docs/physics.md): stable for light links under strong servos."""
        return self._sim.implicit

    @property
    def gains(self) -> list[tuple[float, float]]:
        """(kp, kd) of each joint's servo, after overrides."""
        return self._sim.gains

    @property
    def coord_names(self) -> list[str]:
        return self.figure.coord_names

    def _vec(self, x: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
        a = np.ascontiguousarray(x, dtype=np.float64)
        if a.shape != (self.figure.nq,):
            names = ", ".join(self.figure.coord_names)
            raise InputError(f"{what} must have shape ({self.figure.nq},) for ({names}), got {a.shape}")
        return a

    def start(self, q, qd=None) -> _core.State:
        """The whole state at step 0 (t = 0, no contact anchors) from ``q`` and ``qd`` (default
        at rest): what :meth:`rollout` starts from and returns as ``.final``."""
        q = self._vec(q, "q")
        return self._sim.start(q, np.zeros_like(q) if qd is None else self._vec(qd, "qd"))

    def rollout(self, *args) -> Rollout:
        """``rollout(state, targets)`` or ``rollout(q0, qd0, targets)``: simulate one step per
        row of ``targets`` (shape (steps, n_joints); a 1-D array of length steps is taken as one
        joint's targets) from a whole state (see :meth:`start`, ``Rollout.final``), or from
        (q0, qd0) at t = 0 with no contact anchors. Releases the GIL while it runs.

        Rolling 300 steps and then 1700 more from ``.final`` gives the 2000-step rollout bit
        for bit (anchors and the step count travel in the state)."""
        if len(args) == 2 and isinstance(args[0], _core.State):
            state, targets = args
        elif len(args) == 3:
            state = self._sim.start(self._vec(args[0], "q0"), self._vec(args[1], "qd0"))
            targets = args[2]
        else:
            raise InputError("rollout takes (state, targets) or (q0, qd0, targets)")
        tg = np.asarray(targets, dtype=np.float64)
        if tg.ndim == 1:
            if len(self.figure.joint_names) > 1:
                raise InputError(
                    f"targets must be a 2-D array (steps, {len(self.figure.joint_names)}) for a figure with several joints"
                )
            tg = tg.reshape(-1, 1)
        if tg.ndim != 2:
            raise InputError(f"targets must be a 2-D array (steps, n_joints), got shape {tg.shape}")
        r = self._sim.rollout(state, np.ascontiguousarray(tg))
        return Rollout(t=r["t"], q=r["q"], qd=r["qd"], contact=r["contact"], fault=r["fault"], final=r["final"])

    def measure(self, q, qd) -> Measures:
        """Named points, centre of mass, angular momentum and energies of states: ``q`` and
        ``qd`` of shape (nq,) or (rows, nq)."""
        q2 = np.atleast_2d(np.ascontiguousarray(q, dtype=np.float64))
        qd2 = np.atleast_2d(np.ascontiguousarray(qd, dtype=np.float64))
        m = self._sim.measure(q2, qd2)
        names = self.figure.point_names
        pts = {n: m["points"][:, i, :] for i, n in enumerate(names)}
        return Measures(pts, m["com"], m["L"], m["kinetic"], m["potential"])

    def mass_matrix(self, q) -> np.ndarray:
        """The mass matrix M(q), shape (nq, nq): kg for x and y, kg m^2 for the angles."""
        return self._sim.mass_matrix(self._vec(q, "q"))

    def accelerations(self, q, qd, targets, torque=None) -> np.ndarray:
        """Generalized accelerations at (q, qd) under the servo targets (one per joint) plus
        optional extra joint torques, N m. Contact is included."""
        t = np.atleast_1d(np.asarray(targets, dtype=np.float64))
        tq = None if torque is None else np.atleast_1d(np.asarray(torque, dtype=np.float64))
        return self._sim.accelerations(self._vec(q, "q"), self._vec(qd, "qd"), t, tq)
