"""One learning problem: the GMR tables, the start and goal, the dynamical
system, the robot and its scene, and the reward kind (eq 16 or 33). A task is
a value: immutable, with read-only copies of its arrays."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from .._arrays import Float, as_array
from .._defaults import OPTIONS
from ..imitation.gmr import ModulationBasis
from ..world.ds import DynamicalSystem, Trajectory
from ..world.ds import Mode as RolloutMode
from ..world.robot import Robot
from ..world.scene import Scene
from .nac_config import NACConfig, RewardKind


@dataclass(frozen=True, eq=False)
class Task:
    """One learning problem: reach ``goal`` from ``start`` with the
    dynamical system ``ds`` modulated by the GMR tables ``basis``, the arm
    ``robot`` in ``scene``.

    ``reward`` is ``"reach"`` (eq 16, the box task) or ``"forbidden"`` (eq 33,
    the chess task: the hand must stay out of the scene's forbidden volumes).
    ``basis`` must have ``ds.n_samples`` rows (sample it at ``ds.times``).

    A task is immutable: it keeps read-only float64 copies of the arrays it
    is given, so the problem a learner solves is always the one its fields
    show. Build a new task (``dataclasses.replace(task, scene=...)``) to
    change one.
    """

    basis: ModulationBasis
    start: Float
    goal: Float
    ds: DynamicalSystem
    robot: Robot | None = None
    scene: Scene | None = None
    reward: RewardKind = "reach"
    name: str = "task"

    def __post_init__(self) -> None:
        if self.reward not in OPTIONS["reward"]:
            raise ValueError(f"Task.reward must be one of {OPTIONS['reward']}, got {self.reward!r}")
        s = self.ds.dof
        object.__setattr__(self, "start", _frozen(as_array(self.start, "start", (s,))))
        object.__setattr__(self, "goal", _frozen(as_array(self.goal, "goal", (s,))))
        b = self.basis
        frozen = ModulationBasis(*(_frozen(np.array(getattr(b, f.name), dtype=np.float64)) for f in fields(b)))
        object.__setattr__(self, "basis", frozen)
        if frozen.h.shape[0] != self.ds.n_samples:
            raise ValueError(
                f"basis has {frozen.h.shape[0]} rows but the dynamical system needs N = {self.ds.n_samples} "
                "(build it with gmr.modulation_basis(ds.times))"
            )
        object.__setattr__(self, "_natives", {})

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        fields_ = (self.basis, self.start, self.goal, self.ds, self.robot, self.scene, self.reward, self.name)
        return (Task, fields_)

    def _core(self, config: NACConfig) -> _core.Task:
        """The core's task for ``config``'s reward weights (built once per weights)."""
        key = (*config.weights(self.reward), float(config.c4))
        natives: dict[tuple[float, ...], _core.Task] = self.__dict__["_natives"]
        if key not in natives:
            b = self.basis
            natives[key] = _core.Task(
                self.ds._core,
                None if self.robot is None else self.robot._core,
                None if self.scene is None else self.scene._core,
                b.h,
                b.c,
                b.sigma,
                b.mu,
                b.component_cov,
                self.start.tolist(),
                self.goal.tolist(),
                self.reward,
                list(key[:3]),
                key[3],
            )
        return natives[key]

    def modulation(self, means: ArrayLike | None = None) -> Float:
        """The modulation ``xi_dot_m`` of ``means`` (default: the demonstrated ones).

        Returns
        -------
        (N, s) array
        """
        return self.basis.modulation(means)

    def hand_path(self, positions: ArrayLike) -> Float:
        """The hand points of joint ``positions`` (N, s), shape (N, 3).

        Returns
        -------
        (N, 3) array
        """
        if self.robot is None:
            raise ValueError(f"task {self.name!r} has no robot, so no hand")
        out = self.robot.hand_position(np.atleast_2d(np.asarray(positions, dtype=np.float64)))
        assert isinstance(out, np.ndarray)
        return out

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether the arm at ``q`` touches an obstacle of the task's scene.

        Returns
        -------
        bool
        """
        if self.robot is None or self.scene is None:
            return False
        return bool(self.robot.in_collision(as_array(q, "q", (self.ds.dof,)), self.scene))

    def rollout(self, means: ArrayLike | None = None, mode: RolloutMode = "ds") -> Trajectory:
        """A deterministic rollout of the task with ``means`` (default: demonstrated).

        Returns
        -------
        Trajectory
        """
        return self.ds.rollout(self.start, self.goal, self.modulation(means), mode=mode, robot=self.robot, scene=self.scene)


def _frozen(a: Float) -> Float:
    a = np.array(a, dtype=np.float64, order="C")
    a.flags.writeable = False
    return a
