"""Gymnasium environments for tumble's tasks (optional extra ``tumble[gym]``).

``import tumble.gym`` registers ``tumble/<Task>-v0`` for every built-in task (``tumble/Flip-v0``,
``tumble/LuxoGaps-v0``, ...); :func:`make_env` makes one for any task file. One step is one stage
of the task, simulated by the search's own stage in the core:

- observation: the state (q, then qd) and every named point's (x, y), float64;
- action: the servo targets of the task's input joints (a Box over its input ranges; an action
  outside it is clipped) or a primitive's index (Discrete);
- reward: the change of the task's score over the stage;
- terminated: a prune clause held (``info["clause"]`` names it) or the simulation failed;
- truncated: the task's duration is reached.

The environments are deterministic: the start is the task's, and nothing is random.
:class:`TumbleVectorEnv` (``gymnasium.make_vec(id, num_envs=N)``) steps N figures in one call
into the core, without the GIL; it resets a finished environment on its next step
(Gymnasium's next-step autoreset).

>>> import gymnasium, tumble.gym
>>> env = gymnasium.make("tumble/Flip-v0")
>>> obs, info = env.reset(seed=1)
>>> obs.shape
(14,)
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - the extra is missing
    raise ImportError("tumble.gym needs Gymnasium: pip install 'tumble[gym]'") from e

from tumble import _core
from tumble.resources import PathLike
from tumble.task import load_task


def env_id(task_name: str) -> str:
    """``flip`` -> ``tumble/Flip-v0``, ``luxo-gaps`` -> ``tumble/LuxoGaps-v0``."""
    return "tumble/" + "".join(part.capitalize() for part in task_name.replace("_", "-").split("-")) + "-v0"


def _spaces(tk: _core.Task, names: list[str]) -> tuple[spaces.Space, spaces.Space]:
    obs = spaces.Box(-np.inf, np.inf, shape=(len(names),), dtype=np.float64)
    cs = json.loads(tk.control_space)
    if "discrete" in cs:
        act: spaces.Space = spaces.Discrete(cs["discrete"]["count"])
    else:
        lo = np.asarray(cs["continuous"]["lo"], dtype=np.float64)
        hi = np.asarray(cs["continuous"]["hi"], dtype=np.float64)
        act = spaces.Box(lo, hi, dtype=np.float64)
    return obs, act


def _action_rows(act_space: spaces.Space, actions: Any, n: int) -> np.ndarray:
    a = np.asarray(actions, dtype=np.float64)
    if isinstance(act_space, spaces.Discrete):
        return a.reshape(n, 1)
    return a.reshape(n, -1)


class TumbleEnv(gymnasium.Env):
    """One figure on one task; see the module's docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, task: str | PathLike = "flip", seconds: float | None = None, render_mode: str | None = None) -> None:
        self.task = load_task(task)
        self.seconds = self.task.duration if seconds is None else float(seconds)
        self._envs = _core.Envs(self.task, 1, self.seconds)
        self.obs_names = self._envs.obs_names
        self.observation_space, self.action_space = _spaces(self.task, self.obs_names)
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / self.task.stage)))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs = self._envs.reset()
        return obs[0].copy(), {}

    def step(self, action):
        r = self._envs.step(_action_rows(self.action_space, action, 1))
        info = {"clause": r["clause"][0]} if r["clause"][0] else {}
        return r["obs"][0].copy(), float(r["reward"][0]), bool(r["terminated"][0]), bool(r["truncated"][0]), info

    def state(self) -> _core.State:
        """The whole simulator state (a replan or a rollout resumes from it)."""
        return self._envs.state(0)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return _frame(self.task, self._envs.state(0), self._envs.depth(0))


class _Snapshot:
    """One state as the drawing code reads a motion."""

    def __init__(self, task: _core.Task, state: _core.State) -> None:
        from tumble.simulator import Simulator

        self.task, self.figure, self.terrain, self.name, self.meta = task, task.figure, task.terrain, task.name, {}
        self.t = np.array([state.t])
        self.q = np.asarray(state.q)[None, :]
        self.contact = np.array([[bool(a) for a, _, _ in state.anchors]])
        kp, kd = task.gains
        m = Simulator(task.figure, terrain=task.terrain, dt=task.dt, kp=kp, kd=kd).measure(self.q, np.asarray(state.qd)[None, :])
        self._com = m.com[:, :2]

    def point(self, name: str) -> np.ndarray:
        return self._com


def _frame(task: _core.Task, state: _core.State, depth: int, size: tuple[int, int] = (480, 320)) -> np.ndarray:
    """An RGB picture (H, W, 3) of the figure at `state`, as the animations draw it."""
    from tumble.render.anim import _Painter, make_camera
    from tumble.render.scene import Scene

    scene = Scene.of(_Snapshot(task, state))
    cam = make_camera(scene, np.array([0]), *size)
    img = _Painter(scene, cam, task.name).frame(0, 0, f"t = {state.t:5.2f} s, stage {depth}")
    return np.asarray(img.convert("RGB"))


class TumbleVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` figures on one task stepped in one call into the core, without the GIL."""

    metadata = {"autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, task: str | PathLike = "flip", num_envs: int = 1, seconds: float | None = None, **kwargs: Any) -> None:
        self.task = load_task(task)
        self.num_envs = int(num_envs)
        self.seconds = self.task.duration if seconds is None else float(seconds)
        self._envs = _core.Envs(self.task, self.num_envs, self.seconds)
        self.obs_names = self._envs.obs_names
        self.single_observation_space, self.single_action_space = _spaces(self.task, self.obs_names)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._done = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        self._done[:] = False
        return self._envs.reset(), {}

    def step(self, actions):
        done = self._done.copy()
        if done.any():
            self._envs.reset(done)
        r = self._envs.step(_action_rows(self.single_action_space, actions, self.num_envs), done)
        term = np.asarray(r["terminated"], dtype=bool)
        trunc = np.asarray(r["truncated"], dtype=bool)
        self._done = term | trunc
        infos: dict[str, Any] = {}
        clauses = np.array([c or "" for c in r["clause"]], dtype=object)
        if term.any():
            infos = {"clause": clauses, "_clause": term.copy()}
        return r["obs"], np.asarray(r["reward"], dtype=np.float64), term, trunc, infos


def make_env(task: str | PathLike, seconds: float | None = None, render_mode: str | None = None) -> TumbleEnv:
    """The environment of any task: a built-in name or a task file."""
    return TumbleEnv(task, seconds=seconds, render_mode=render_mode)


def make_vec_env(task: str | PathLike, num_envs: int, seconds: float | None = None) -> TumbleVectorEnv:
    """``num_envs`` environments of any task, stepped together."""
    return TumbleVectorEnv(task, num_envs=num_envs, seconds=seconds)


def register_all() -> list[str]:
    """Register ``tumble/<Task>-v0`` for every built-in task on the native engine; returns
    the ids."""
    ids = []
    for name, _ in _core.builtins("tasks"):
        if load_task(name).engine != "native":
            continue
        eid = env_id(name)
        if eid not in gymnasium.registry:
            gymnasium.register(id=eid, entry_point="tumble.gym:TumbleEnv", kwargs={"task": name},
                               vector_entry_point="tumble.gym:TumbleVectorEnv")
        ids.append(eid)
    return ids


IDS = register_all()

__all__ = ["TumbleEnv", "TumbleVectorEnv", "make_env", "make_vec_env", "env_id", "IDS"]
