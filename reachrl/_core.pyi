"""Type stubs for the Rust extension ``reachrl._core``.

The typed, documented API is the Python package (``reachrl.DynamicalSystem``,
``reachrl.Robot``, ``reachrl.Scene``, ``reachrl.learn`` ...); these are the
thin bindings it wraps. Every function raises ``ValueError`` (or its subclass
``URDFError``) on bad input. ``python -m mypy.stubtest reachrl._core`` checks
this file against the built extension.
"""

from typing import Any, Literal, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DynamicalSystem",
    "Robot",
    "Scene",
    "NacConfig",
    "Task",
    "LearningResult",
    "BatchRun",
    "learn",
    "URDFError",
    "gamma",
    "joint_limit_factor",
    "convex_hull",
    "defaults",
    "options",
]

_F64 = NDArray[np.float64]
_Contact = Literal["slide", "freeze"]
_RolloutMode = Literal["ds", "modulation"]
_RewardKind = Literal["reach", "forbidden"]

class URDFError(ValueError): ...

@final
class DynamicalSystem:
    def __new__(
        cls,
        alpha: float,
        beta: float,
        dt: float,
        duration: float,
        lower: list[float],
        upper: list[float],
        contact: _Contact,
        gamma_power: float = ...,
        velocity_limits: list[float] | None = ...,
        acceleration_limits: list[float] | None = ...,
    ) -> DynamicalSystem: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def dof(self) -> int: ...
    def rollout(
        self,
        start: _F64,
        goal: _F64,
        modulation: _F64,
        mode: _RolloutMode,
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[_F64, _F64, NDArray[np.bool_]]: ...
    def settle(
        self,
        x: _F64,
        v: _F64,
        goal: _F64,
        rest_speed: float,
        max_steps: int,
        robot: Robot | None = ...,
        scene: Scene | None = ...,
    ) -> tuple[_F64, _F64, NDArray[np.bool_]]: ...
    def rollout_many(
        self,
        starts: _F64,
        goals: _F64,
        modulations: _F64,
        mode: _RolloutMode,
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[_F64, NDArray[np.bool_]]: ...

@final
class Robot:
    @staticmethod
    def from_urdf_string(
        text: str,
        base_link: str | None,
        tip_link: str | None,
        tip_offset: tuple[float, float, float],
        ignore_meshes: bool,
        base_dir: str | None,
        package_dirs: list[str],
        self_collision: bool,
        fixed_joints: list[tuple[str, float]] = ...,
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
    def collision_shapes(self) -> list[tuple[int, str, list[float], list[float], list[list[float]]]]: ...
    @property
    def self_collision(self) -> bool: ...
    @property
    def ignored_mesh_links(self) -> list[str]: ...
    @property
    def lower(self) -> list[float]: ...
    @property
    def upper(self) -> list[float]: ...
    @property
    def tip_offset(self) -> tuple[float, float, float]: ...
    def fk(self, q: _F64) -> _F64: ...
    def link_poses(self, q: _F64) -> _F64: ...
    def hand_positions(self, qs: _F64) -> _F64: ...
    def jacobian(self, q: _F64) -> _F64: ...
    def ik(
        self,
        target: tuple[float, float, float],
        q0: _F64,
        tolerance: float,
        max_iterations: int,
        damping: float,
        restarts: int,
    ) -> tuple[_F64, bool, float, int]: ...
    def ik_posture(
        self,
        target: tuple[float, float, float],
        q0: _F64,
        rest: _F64,
        gain: float,
        tolerance: float,
        max_iterations: int,
        damping: float,
    ) -> tuple[_F64, bool, float, int]: ...
    def ik_pose(
        self,
        position: tuple[float, float, float],
        orientation: tuple[float, float, float, float],
        q0: _F64,
        rest: _F64 | None,
        tolerance: float,
        angle_tolerance: float,
        orientation_weight: float,
        gain: float,
        max_iterations: int,
        damping: float,
        restarts: int,
    ) -> tuple[_F64, bool, float, float, int]: ...
    def in_collision(self, qs: _F64, scene: Scene) -> NDArray[np.bool_]: ...
    def distance(self, qs: _F64, scene: Scene) -> _F64: ...
    def hand_in_forbidden(self, qs: _F64, scene: Scene) -> NDArray[np.bool_]: ...
    def touches(self, q: _F64, scene: Scene) -> list[tuple[str, str]]: ...
    def link_distances(self, qs: _F64, scene: Scene) -> _F64: ...
    @property
    def attached_links(self) -> list[tuple[str, str, list[tuple[str, float]]]]: ...
    @property
    def base_links(self) -> list[str]: ...
    @property
    def velocity_limits(self) -> list[float]: ...
    def base_touches(self, scene: Scene) -> list[tuple[str, str]]: ...

_BodySpec = tuple[str, str, list[float], tuple[float, float, float], tuple[float, float, float]]

@final
class Scene:
    def __new__(cls, obstacles: list[_BodySpec], forbidden: list[_BodySpec]) -> Scene: ...
    def in_forbidden(self, point: tuple[float, float, float]) -> bool: ...
    def forbidden_distances(self, points: _F64) -> _F64: ...

@final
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
        sigma_min: float | None,
        alpha_learn: float,
        step_decay: float,
        beta_f: float,
        h: int,
        epsilon: float,
        success_distance: float,
        max_trials: int,
        gamma_d: float,
        h_r: int,
        epsilon_r: float,
        hand_tolerance: float | None,
        clearance: float | None,
        settle: bool,
        ds_weight: float | None,
        learn_gamma: bool,
        gamma_sigma: float,
    ) -> NacConfig: ...

@final
class Task:
    def __new__(
        cls,
        ds: DynamicalSystem,
        robot: Robot | None,
        scene: Scene | None,
        h: _F64,
        c: _F64,
        sigma: _F64,
        mu: _F64,
        component_cov: _F64,
        start: list[float],
        goal: list[float],
        reward: _RewardKind,
        weights: tuple[float, float, float] | list[float],
        contact_weight: float,
    ) -> Task: ...
    def probe_trial(self, config: NacConfig, normals: _F64) -> tuple[_F64, float, list[_F64]]: ...
    def score_many(self, config: NacConfig, means: _F64) -> _F64: ...
    def test(self, config: NacConfig, means: _F64) -> tuple[bool, float, float]: ...
    def result_of(
        self,
        config: NacConfig,
        means: _F64,
        success: bool,
        rewards: list[float],
        evaluation_trials: list[int],
        evaluation_rewards: list[float],
        evaluation_ds_distances: list[float],
        trials: int,
        updates: int,
        wall_time: float,
    ) -> LearningResult: ...

@final
class LearningResult:
    @property
    def success(self) -> bool: ...
    @property
    def trials(self) -> int: ...
    @property
    def updates(self) -> int: ...
    @property
    def rewards(self) -> _F64: ...
    @property
    def evaluation_trials(self) -> NDArray[np.int64]: ...
    @property
    def evaluation_rewards(self) -> _F64: ...
    @property
    def evaluation_ds_distances(self) -> _F64: ...
    @property
    def means(self) -> _F64: ...
    @property
    def ds_positions(self) -> _F64: ...
    @property
    def ds_velocities(self) -> _F64: ...
    @property
    def ds_blocked(self) -> NDArray[np.bool_]: ...
    @property
    def modulation_positions(self) -> _F64: ...
    @property
    def modulation_velocities(self) -> _F64: ...
    @property
    def modulation_blocked(self) -> NDArray[np.bool_]: ...
    @property
    def ds_hand(self) -> _F64 | None: ...
    @property
    def modulation_hand(self) -> _F64 | None: ...
    @property
    def ds_clearance(self) -> float: ...
    @property
    def modulation_clearance(self) -> float: ...
    @property
    def ds_distance(self) -> float: ...
    @property
    def modulation_distance(self) -> float: ...
    @property
    def wall_time(self) -> float: ...
    @property
    def gamma_power(self) -> float: ...

def learn(task: Task, config: NacConfig, seed: int, learner: int, threads: int | None = None) -> LearningResult: ...

@final
class BatchRun:
    def __new__(
        cls,
        tasks: list[Task],
        configs: list[NacConfig],
        seeds: list[int],
        learners: list[int],
        threads: int | None = None,
        race: bool = False,
    ) -> BatchRun: ...
    def __len__(self) -> int: ...
    @property
    def trials_done(self) -> int: ...
    @property
    def learners_done(self) -> int: ...
    def is_done(self) -> bool: ...
    def wait(self, timeout: float) -> bool: ...
    def cancel(self) -> None: ...
    def winner(self) -> int | None: ...
    def take_finished(self) -> list[tuple[int, LearningResult]]: ...
    def join(self) -> list[tuple[int, LearningResult]]: ...

def gamma(t: float, duration: float, power: float = ...) -> float: ...
def joint_limit_factor(q: float, qmin: float, qmax: float) -> float: ...
def convex_hull(points: NDArray[np.float64]) -> list[list[int]]: ...
def defaults() -> dict[str, dict[str, Any]]: ...
def options() -> dict[str, list[str]]: ...
