"""Type stubs for tumble._core, the Rust extension (conversion only; see tumble-core)."""

from typing import Any, Callable, Mapping, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class TumbleError(ValueError): ...
class FigureError(TumbleError): ...
class TerrainError(TumbleError): ...
class TaskError(TumbleError): ...
class MotionError(TumbleError): ...
class InputError(TumbleError): ...
class InternalError(TumbleError): ...

class Figure:
    @staticmethod
    def from_toml(src: str, file: str) -> Figure: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def coord_names(self) -> list[str]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def point_names(self) -> list[str]: ...
    @property
    def contact_names(self) -> list[str]: ...
    @property
    def pinned(self) -> tuple[float, float] | None: ...
    def to_dict(self) -> dict[str, Any]: ...

class Terrain:
    @staticmethod
    def from_toml(src: str, file: str) -> Terrain: ...
    @staticmethod
    def flat(y: float) -> Terrain: ...
    @staticmethod
    def from_points(
        name: str,
        points: Sequence[tuple[float, float]],
        stiffness: float | None = None,
        damping: float | None = None,
        friction: float | None = None,
    ) -> Terrain: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def points(self) -> list[tuple[float, float]]: ...
    @property
    def ground(self) -> dict[str, float]: ...
    def height(self, x: float) -> float: ...

class State:
    def __init__(self, step: int, t: float, q: list[float], qd: list[float], anchors: list[tuple[bool, float, float]]) -> None: ...
    step: int
    t: float
    q: npt.NDArray[np.float64]
    qd: npt.NDArray[np.float64]
    anchors: list[tuple[bool, float, float]]

class Simulator:
    def __init__(
        self,
        figure: Figure,
        terrain: Terrain,
        dt: float = 0.001,
        integrator: str = "euler",
        kp: float | None = None,
        kd: float | None = None,
        implicit: bool = True,
    ) -> None: ...
    @property
    def dt(self) -> float: ...
    @property
    def implicit(self) -> bool: ...
    def mass_matrix(self, q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def start(self, q: npt.NDArray[np.float64], qd: npt.NDArray[np.float64]) -> State: ...
    @property
    def integrator(self) -> str: ...
    @property
    def gains(self) -> list[tuple[float, float]]: ...
    def rollout(self, state: State, targets: npt.NDArray[np.float64]) -> dict[str, Any]: ...
    def measure(self, q: npt.NDArray[np.float64], qd: npt.NDArray[np.float64]) -> dict[str, npt.NDArray[np.float64]]: ...
    def accelerations(
        self,
        q: npt.NDArray[np.float64],
        qd: npt.NDArray[np.float64],
        targets: npt.NDArray[np.float64],
        torque: npt.NDArray[np.float64] | None = None,
    ) -> npt.NDArray[np.float64]: ...

class Task:
    @staticmethod
    def from_toml(
        src: str,
        file: str,
        base_dir: str | None = None,
        figure: tuple[str, str] | None = None,
        terrain: tuple[str, str] | None = None,
    ) -> Task: ...
    name: str
    description: str
    file: str
    source: str
    figure: Figure
    terrain: Terrain
    dt: float
    integrator: str
    gains: tuple[float | None, float | None]
    q0: list[float]
    qd0: list[float]
    stage: float
    depth_max: int
    trials: int | None
    commit: str
    planner: str
    space: str
    space_settings: str
    poses: list[tuple[str, list[float]]]
    v_retry: float
    duration: float
    score: str
    prune: list[tuple[str, str]]
    lets: list[tuple[str, str]]
    variables: list[str]
    input_joints: list[str]
    primitives: list[str]
    primitive_phases: list[tuple[str, list[tuple[float, list[float]]]]]
    has_goal: bool
    has_bound: bool
    control_space: str
    def stages_for(self, seconds: float) -> int: ...

def builtins(kind: str) -> list[tuple[str, str]]: ...
def plan(
    task: Task,
    seconds: float,
    seed: int = 0,
    trials: int | None = None,
    time_limit: float | None = None,
    trace: bool = False,
    progress: Callable[[dict[str, Any]], bool | None] | None = None,
    score: Callable[[Mapping[str, float]], float] | None = None,
    prune: Sequence[Callable[[Mapping[str, float]], bool]] | None = None,
    goal: Callable[[Mapping[str, float]], bool] | None = None,
    bound: Callable[[Mapping[str, float]], float] | None = None,
    max_nodes: int | None = 2_000_000,
    planner: str | None = None,
    planner_settings: str | None = None,
    space: str | None = None,
    space_settings: str | None = None,
    engine: object | None = None,
    max_steps: int | None = None,
) -> dict[str, Any]: ...
def replay(
    task: Task,
    inputs: str,
    score: Callable[[Mapping[str, float]], float] | None = None,
    prune: Sequence[Callable[[Mapping[str, float]], bool]] | None = None,
    goal: Callable[[Mapping[str, float]], bool] | None = None,
    bound: Callable[[Mapping[str, float]], float] | None = None,
    file: str = "<inputs>",
) -> dict[str, Any]: ...
def clause_cost(task: Task, inputs: str, repeat: int = 20, file: str = "<inputs>") -> dict[str, Any]: ...
def _force_internal_error(message: str) -> None: ...
def analyze(
    task: Task,
    t: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
    qd: npt.NDArray[np.float64],
    contact: npt.NDArray[np.bool_],
    settings: str | None = None,
    targets: npt.NDArray[np.float64] | None = None,
) -> str: ...
