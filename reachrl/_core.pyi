"""Type stubs for the Rust extension ``reachrl._core``.

The typed, documented API is the Python package (``reachrl.DynamicalSystem``,
``reachrl.Robot``, ``reachrl.Scene``, ``reachrl.learn`` ...); these are the
thin bindings it wraps. Every function raises ``ValueError`` (or its subclass
``URDFError``) on bad input.
"""

from typing import Any

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

class URDFError(ValueError): ...

class DynamicalSystem:
    def __init__(
        self,
        alpha: float,
        beta: float,
        dt: float,
        duration: float,
        lower: list[float],
        upper: list[float],
        contact: str = "slide",
    ) -> None: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def dof(self) -> int: ...
    def rollout(
        self,
        start: F64,
        goal: F64,
        modulation: F64,
        mode: str = "ds",
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[F64, F64, NDArray[np.bool_]]: ...
    def rollout_many(
        self,
        starts: F64,
        goals: F64,
        modulations: F64,
        mode: str = "ds",
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[F64, NDArray[np.bool_]]: ...

class Robot:
    @staticmethod
    def from_urdf_string(
        text: str,
        base_link: str | None = None,
        tip_link: str | None = None,
        tip_offset: list[float] = ...,
        ignore_meshes: bool = False,
    ) -> Robot: ...
    @staticmethod
    def hoap3_urdf() -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def collision_links(self) -> list[str]: ...
    @property
    def ignored_mesh_links(self) -> list[str]: ...
    @property
    def lower(self) -> list[float]: ...
    @property
    def upper(self) -> list[float]: ...
    @property
    def tip_offset(self) -> list[float]: ...
    def fk(self, q: F64) -> F64: ...
    def link_poses(self, q: F64) -> F64: ...
    def hand_positions(self, qs: F64) -> F64: ...
    def jacobian(self, q: F64) -> F64: ...
    def ik(
        self,
        target: tuple[float, float, float],
        q0: F64,
        tolerance: float = 1e-5,
        max_iterations: int = 200,
        damping: float = 1e-3,
        restarts: int = 16,
    ) -> tuple[F64, bool, float, int]: ...
    def ik_posture(
        self,
        target: tuple[float, float, float],
        q0: F64,
        rest: F64,
        gain: float = 0.2,
        tolerance: float = 1e-6,
        max_iterations: int = 500,
        damping: float = 1e-3,
    ) -> tuple[F64, bool, float, int]: ...
    def in_collision(self, qs: F64, scene: Scene) -> NDArray[np.bool_]: ...
    def distance(self, qs: F64, scene: Scene) -> F64: ...
    def hand_in_forbidden(self, qs: F64, scene: Scene) -> NDArray[np.bool_]: ...
    def touches(self, q: F64, scene: Scene) -> list[tuple[str, str]]: ...

BodySpec = tuple[str, str, list[float], tuple[float, float, float], tuple[float, float, float]]

class Scene:
    def __init__(self, obstacles: list[BodySpec], forbidden: list[BodySpec]) -> None: ...
    def in_forbidden(self, point: tuple[float, float, float]) -> bool: ...

class NacConfig:
    def __init__(
        self,
        *,
        exploration: str,
        step: str,
        critic: str,
        mode: str,
        stop: str,
        sigma_scale: float,
        alpha_learn: float,
        step_decay: float,
        beta_f: float,
        window: int,
        epsilon: float,
        d: float,
        max_trials: int,
        gamma_d: float,
        conv_window: int,
        conv_epsilon: float,
    ) -> None: ...

class Task:
    def __init__(
        self,
        ds: DynamicalSystem,
        robot: Robot | None,
        scene: Scene | None,
        h: F64,
        c: F64,
        sigma: F64,
        mu: F64,
        component_cov: F64,
        start: list[float],
        goal: list[float],
        reward: str,
        c1: float,
        c2: float,
        c3: float,
    ) -> None: ...
    def probe_trial(self, config: NacConfig, normals: F64) -> tuple[F64, float, list[F64]]: ...

def learn(task: Task, config: NacConfig, seed: int, learner: int = 0) -> dict[str, Any]: ...

class BatchRun:
    def __init__(
        self, tasks: list[Task], configs: list[NacConfig], seeds: list[int], learners: list[int], threads: int | None = None
    ) -> None: ...
    def __len__(self) -> int: ...
    @property
    def trials_done(self) -> int: ...
    @property
    def learners_done(self) -> int: ...
    def is_done(self) -> bool: ...
    def wait(self, timeout: float) -> bool: ...
    def cancel(self) -> None: ...
    def take_finished(self) -> list[tuple[int, dict[str, Any]]]: ...
    def join(self) -> list[tuple[int, dict[str, Any]]]: ...

def gamma(t: float, duration: float) -> float: ...
def joint_limit_factor(q: float, qmin: float, qmax: float) -> float: ...
