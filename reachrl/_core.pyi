"""Type stubs for the Rust extension ``reachrl._core``.

The typed, documented API is the Python package (``reachrl.DynamicalSystem``,
``reachrl.Robot``, ``reachrl.Scene``, ``reachrl.learn`` ...); these are the
thin bindings it wraps. Every function raises ``ValueError`` (or its subclass
``URDFError``) on bad input. ``python -m mypy.stubtest reachrl._core`` checks
this file against the built extension.
"""

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
Contact = Literal["slide", "freeze"]
RolloutMode = Literal["ds", "modulation"]
RewardKind = Literal["reach", "forbidden"]

class URDFError(ValueError): ...

class DynamicalSystem:
    def __new__(
        cls,
        alpha: float,
        beta: float,
        dt: float,
        duration: float,
        lower: list[float],
        upper: list[float],
        contact: Contact,
    ) -> DynamicalSystem: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def dof(self) -> int: ...
    def rollout(
        self,
        start: F64,
        goal: F64,
        modulation: F64,
        mode: RolloutMode,
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[F64, F64, NDArray[np.bool_]]: ...
    def rollout_many(
        self,
        starts: F64,
        goals: F64,
        modulations: F64,
        mode: RolloutMode,
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[F64, NDArray[np.bool_]]: ...

class Robot:
    @staticmethod
    def from_urdf_string(
        text: str,
        base_link: str | None = None,
        tip_link: str | None = None,
        tip_offset: tuple[float, float, float] = ...,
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
    def tip_offset(self) -> tuple[float, float, float]: ...
    def fk(self, q: F64) -> F64: ...
    def link_poses(self, q: F64) -> F64: ...
    def hand_positions(self, qs: F64) -> F64: ...
    def jacobian(self, q: F64) -> F64: ...
    def ik(
        self,
        target: tuple[float, float, float],
        q0: F64,
        tolerance: float,
        max_iterations: int,
        damping: float,
        restarts: int,
    ) -> tuple[F64, bool, float, int]: ...
    def ik_posture(
        self,
        target: tuple[float, float, float],
        q0: F64,
        rest: F64,
        gain: float,
        tolerance: float,
        max_iterations: int,
        damping: float,
    ) -> tuple[F64, bool, float, int]: ...
    def in_collision(self, qs: F64, scene: Scene) -> NDArray[np.bool_]: ...
    def distance(self, qs: F64, scene: Scene) -> F64: ...
    def hand_in_forbidden(self, qs: F64, scene: Scene) -> NDArray[np.bool_]: ...
    def touches(self, q: F64, scene: Scene) -> list[tuple[str, str]]: ...

BodySpec = tuple[str, str, list[float], tuple[float, float, float], tuple[float, float, float]]

class Scene:
    def __new__(cls, obstacles: list[BodySpec], forbidden: list[BodySpec]) -> Scene: ...
    def in_forbidden(self, point: tuple[float, float, float]) -> bool: ...

class NacConfig:
    def __new__(
        cls,
        *,
        exploration: Literal["episode", "step"],
        step: Literal["fisher", "plain"],
        critic: Literal["component", "joint"],
        mode: Literal["ds+rl", "rl"],
        stop: Literal["distance", "convergence"],
        sigma_scale: float,
        alpha_learn: float,
        step_decay: float,
        beta_f: float,
        h: int,
        epsilon: float,
        d: float,
        max_trials: int,
        gamma_d: float,
        h_r: int,
        epsilon_r: float,
    ) -> NacConfig: ...

class Task:
    def __new__(
        cls,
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
        reward: RewardKind,
        weights: tuple[float, float, float] | list[float],
    ) -> Task: ...
    def probe_trial(self, config: NacConfig, normals: F64) -> tuple[F64, float, list[F64]]: ...

class LearningResult:
    @property
    def success(self) -> bool: ...
    @property
    def trials(self) -> int: ...
    @property
    def updates(self) -> int: ...
    @property
    def rewards(self) -> F64: ...
    @property
    def evaluation_trials(self) -> NDArray[np.int64]: ...
    @property
    def evaluation_rewards(self) -> F64: ...
    @property
    def means(self) -> F64: ...
    @property
    def ds_positions(self) -> F64: ...
    @property
    def ds_velocities(self) -> F64: ...
    @property
    def ds_blocked(self) -> NDArray[np.bool_]: ...
    @property
    def modulation_positions(self) -> F64: ...
    @property
    def modulation_velocities(self) -> F64: ...
    @property
    def modulation_blocked(self) -> NDArray[np.bool_]: ...
    @property
    def ds_hand(self) -> F64 | None: ...
    @property
    def modulation_hand(self) -> F64 | None: ...
    @property
    def ds_distance(self) -> float: ...
    @property
    def modulation_distance(self) -> float: ...
    @property
    def wall_time(self) -> float: ...

def learn(task: Task, config: NacConfig, seed: int, learner: int) -> LearningResult: ...

class BatchRun:
    def __new__(
        cls,
        tasks: list[Task],
        configs: list[NacConfig],
        seeds: list[int],
        learners: list[int],
        threads: int | None = None,
    ) -> BatchRun: ...
    def __len__(self) -> int: ...
    @property
    def trials_done(self) -> int: ...
    @property
    def learners_done(self) -> int: ...
    def is_done(self) -> bool: ...
    def wait(self, timeout: float) -> bool: ...
    def cancel(self) -> None: ...
    def take_finished(self) -> list[tuple[int, LearningResult]]: ...
    def join(self) -> list[tuple[int, LearningResult]]: ...

def gamma(t: float, duration: float) -> float: ...
def joint_limit_factor(q: float, qmin: float, qmax: float) -> float: ...
def defaults() -> dict[str, dict[str, Any]]: ...
def options() -> dict[str, list[str]]: ...
