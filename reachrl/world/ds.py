"""The modulated dynamical system of the paper (section 2.2, eq 8-14).

The computation runs in the Rust core (``reachrl._core``); this module holds
the typed, documented Python face of it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._arrays import Float, as_array
from .._defaults import DEFAULTS
from .._io import write_text

if TYPE_CHECKING:
    from .robot import Robot
    from .scene import Scene

Mode = Literal["ds", "modulation"]
ContactModel = Literal["slide", "freeze"]

_DS = DEFAULTS["ds"]


def gamma(t: float, duration: float, power: float = _DS["gamma_power"]) -> float:
    """Weight of the modulation at time ``t``: ``((T - t) / T)^p``, eq 11
    with ``p = 2`` (the default); other ``p`` in [0.25, 16] give the family
    the paper's discussion asks for (smaller ``p``: the modulation keeps
    control longer).

    1 at the start, 0 at the end; times outside ``[0, T]`` are clamped.

    Returns
    -------
    float
    """
    return _core.gamma(float(t), float(duration), float(power))


def joint_limit_factor(q: float, qmin: float, qmax: float) -> float:
    """The joint-limit factor ``L`` (eq 13-14).

    ``1 - |artanh(1.52 (q - qmean) / (qmax - qmin))|^10`` inside the limits
    (1 at the centre, about 0.037 at a limit), 0 outside.
    """
    return _core.joint_limit_factor(float(q), float(qmin), float(qmax))


@dataclass(frozen=True)
class Trajectory:
    """A rollout of the dynamical system.

    Attributes
    ----------
    times : (N,) array
        ``n * dt`` for every sample.
    positions : (N, s) array
        Joint angles, ``positions[0]`` the start.
    velocities : (N, s) array
        Executed joint velocities (``velocities[0]`` is the rest at the start).
    blocked : (N - 1,) bool array
        Whether step ``n`` (from sample n to n + 1) was blocked by an obstacle.
    goal : (s,) array
        The attractor's goal.
    """

    times: Float
    positions: Float
    velocities: Float
    blocked: NDArray[np.bool_]
    goal: Float

    @property
    def final_position(self) -> Float:
        """The last state ``xs_T``."""
        return self.positions[-1]

    @property
    def final_distance(self) -> float:
        """Joint-space Euclidean distance from ``xs_T`` to the goal."""
        return float(np.linalg.norm(self.positions[-1] - self.goal))

    def to_csv(self, path: str | os.PathLike[str], joint_names: Sequence[str] | None = None) -> Path:
        """Write the trajectory as a controller takes it: columns ``t``, then
        each joint's position and velocity (``<name>``, ``<name>_velocity``;
        names default to ``q1 .. qs``), one row a sample, atomically.

        Returns
        -------
        Path
            The file written.
        """
        s = self.positions.shape[1]
        names = [f"q{i + 1}" for i in range(s)] if joint_names is None else [str(n) for n in joint_names]
        if len(names) != s or len(set(names)) != s or any(not n or "," in n for n in names):
            raise ValueError(f"joint_names must be {s} distinct names without commas, got {names!r}")
        header = ",".join(["t", *names, *(f"{n}_velocity" for n in names)])
        table = np.column_stack([self.times, self.positions, self.velocities])
        lines = [header] + [",".join(repr(float(v)) for v in row) for row in table]
        return write_text(path, "\n".join(lines) + "\n")


#: A joint slower than this counts as at rest, rad/s (m/s): a controller's
#: "stopped" threshold is of this order, far below what the examples'
#: demonstrations move at (0.24-0.66 rad/s). The core's, which the
#: learners' ``settle`` success test uses too.
REST_SPEED: float = DEFAULTS["settle"]["rest_speed"]
#: The longest tail :meth:`DynamicalSystem.settle` adds, seconds.
MAX_SETTLE_TIME: float = DEFAULTS["settle"]["max_time"]


def _bounds(value: ArrayLike | float | None, name: str, s: int) -> Float | None:
    """Per-joint positive bounds from one value or ``s`` (``inf``: none)."""
    if value is None:
        return None
    a = np.asarray(value, dtype=np.float64)
    a = np.full(s, float(a)) if a.ndim == 0 else a
    if a.shape != (s,) or not bool(np.all(a > 0)):  # NaN fails too
        raise ValueError(f"{name} must be one positive number or {s} (inf: none), got {np.asarray(value).tolist()}")
    return a


class DynamicalSystem:
    """The modulated spring-damper system that reproduces a reaching movement.

    Parameters
    ----------
    alpha, beta : float
        Attractor rates in 1/s (eq 8); ``alpha = 4 beta`` is critically damped.
        The defaults (16, 4) are the weakest such pair that converges within
        the movement for the shipped tasks.
    dt : float
        Time step in seconds.
    duration : float
        Movement duration ``T`` in seconds; rollouts have
        ``N = round(T / dt) + 1`` samples.
    joint_limits : (s, 2) array_like or None
        ``[lower, upper]`` per joint in radians for eq 14 and the clamp. None
        takes the limits of ``robot`` if given, else means unlimited (then
        ``L = 1``), which needs ``dof``.
    contact : {"slide", "freeze"}
        What a blocked step does: ``slide`` moves the largest free subset of
        the joints, ``freeze`` stops the arm; only matters with obstacles.
    dof : int, optional
        Number of joints when neither ``joint_limits`` nor ``robot`` is given.
    robot : Robot, optional
        Supplies the joint limits by default.
    gamma_power : float
        Exponent ``p`` of the modulation's weight ``((T - t)/T)^p`` (eq 11:
        2, the default), in [0.25, 16].
    velocity_limits : (s,) array_like, optional
        Each joint's largest executed speed (rad/s; ``inf``: none). The
        paper's system has none; a robot's are its URDF's
        (:attr:`Robot.velocity_limits`).
    acceleration_limits : float or (s,) array_like, optional
        Each joint's largest executed acceleration (rad/s^2), one value for
        all or one per joint. With it a movement from rest starts at most
        ``a dt`` fast. Both bound the velocity the system executes, inside
        the rollout: ``v = clamp(L vd, v_prev -+ a dt)``, then ``clamp(v,
        -+ v_max)``, so collision tests, rewards and the exported
        trajectory see the movement a controller would follow.
    """

    def __init__(
        self,
        alpha: float = _DS["alpha"],
        beta: float = _DS["beta"],
        dt: float = _DS["dt"],
        duration: float = _DS["duration"],
        joint_limits: ArrayLike | None = None,
        contact: ContactModel = _DS["contact"],
        dof: int | None = None,
        robot: Robot | None = None,
        gamma_power: float = _DS["gamma_power"],
        velocity_limits: ArrayLike | None = None,
        acceleration_limits: ArrayLike | float | None = None,
    ) -> None:
        if joint_limits is None and robot is not None:
            joint_limits = robot.joint_limits
        if joint_limits is None:
            if dof is None or int(dof) < 1:
                raise ValueError("give joint_limits of shape (s, 2) or a positive dof")
            lower = np.full(int(dof), -np.inf)
            upper = np.full(int(dof), np.inf)
        else:
            lim = np.asarray(joint_limits, dtype=np.float64)
            if lim.ndim != 2 or lim.shape[1] != 2 or np.isnan(lim).any():
                raise ValueError(f"joint_limits must have shape (s, 2) of [lower, upper], got {lim.shape}")
            if dof is not None and int(dof) != lim.shape[0]:
                raise ValueError(f"dof={dof} disagrees with joint_limits of {lim.shape[0]} joints")
            lower, upper = lim[:, 0], lim[:, 1]
        s = len(lower)
        vel = _bounds(velocity_limits, "velocity_limits", s)
        acc = _bounds(acceleration_limits, "acceleration_limits", s)
        self._core = _core.DynamicalSystem(
            float(alpha),
            float(beta),
            float(dt),
            float(duration),
            list(lower),
            list(upper),
            contact,
            float(gamma_power),
            None if vel is None else vel.tolist(),
            None if acc is None else acc.tolist(),
        )
        self.velocity_limits: Float | None = vel
        self.acceleration_limits: Float | None = acc
        self.gamma_power = float(gamma_power)
        self.alpha, self.beta, self.dt, self.duration = float(alpha), float(beta), float(dt), float(duration)
        self.contact: ContactModel = contact
        self.joint_limits: Float = np.column_stack([lower, upper])
        self._times = np.arange(self._core.n_samples, dtype=np.float64) * self.dt
        self._times.flags.writeable = False

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        # The core object stays in this process; another one rebuilds it.
        return (
            DynamicalSystem,
            (
                self.alpha,
                self.beta,
                self.dt,
                self.duration,
                self.joint_limits,
                self.contact,
                None,
                None,
                self.gamma_power,
                self.velocity_limits,
                self.acceleration_limits,
            ),
        )

    @property
    def dof(self) -> int:
        """Number of joints ``s``."""
        return int(self._core.dof)

    @property
    def n_samples(self) -> int:
        """Samples per rollout, ``N = round(T / dt) + 1``."""
        return int(self._core.n_samples)

    @property
    def times(self) -> Float:
        """The time grid ``n * dt`` of a rollout, shape (N,) (read-only)."""
        return self._times

    def rollout(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        modulation: ArrayLike | None = None,
        mode: Mode = "ds",
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> Trajectory:
        """Reproduce a movement from rest at ``start``.

        Parameters
        ----------
        start, goal : (s,) array_like
            Initial joint angles (inside the limits) and the attractor's goal.
        modulation : (N, s) array_like, optional
            The modulation speed ``xi_dot_m`` at every sample (for example
            ``GMR.predict(ds.times)[0]``); zeros when omitted.
        mode : {"ds", "modulation"}
            ``"ds"`` blends attractor and modulation (eq 10); ``"modulation"``
            integrates the modulation alone (gamma = 1).
        robot, scene : Robot and Scene, optional
            With both, every step is collision-tested against the scene's
            obstacles and a blocked step follows the contact model.
        """
        s, n = self.dof, self.n_samples
        start_a = as_array(start, "start", (s,))
        goal_a = as_array(goal, "goal", (s,))
        mod = np.zeros((n, s)) if modulation is None else as_array(modulation, "modulation", (n, s))
        if scene is not None and robot is None:
            raise ValueError("a scene needs the robot whose links it tests: pass robot=")
        positions, velocities, blocked = self._core.rollout(
            start_a, goal_a, mod, mode, None if robot is None else robot._core, None if scene is None else scene._core
        )
        return Trajectory(self.times, positions, velocities, blocked, goal_a)

    def settle(
        self,
        traj: Trajectory,
        rest_speed: float = REST_SPEED,
        max_time: float = MAX_SETTLE_TIME,
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> Trajectory:
        """``traj`` brought to rest: at its end the modulation's weight is 0
        and the attractor alone acts, but the arm may still move; the tail
        continues eq 8-9 (joint-limit factor, clamp and motion limits
        included, collision-tested with ``robot`` and ``scene``) until every
        joint is slower than ``rest_speed`` (rad/s), for at most
        ``max_time`` seconds. A blocked step stops the arm there.

        Returns
        -------
        Trajectory
            ``traj`` with the tail appended (times continue by ``dt``).
        """
        if scene is not None and robot is None:
            raise ValueError("a scene needs the robot whose links it tests: pass robot=")
        if not (np.isfinite(max_time) and max_time >= 0):
            raise ValueError(f"max_time must be a non-negative number of seconds, got {max_time!r}")
        steps = int(round(max_time / self.dt))
        p, v, b = self._core.settle(
            np.ascontiguousarray(traj.positions[-1]),
            np.ascontiguousarray(traj.velocities[-1]),
            np.ascontiguousarray(traj.goal),
            float(rest_speed),
            steps,
            None if robot is None else robot._core,
            None if scene is None else scene._core,
        )
        n = len(traj.times)
        times = np.arange(n + len(p), dtype=np.float64) * self.dt
        return Trajectory(
            times,
            np.vstack([traj.positions, p]),
            np.vstack([traj.velocities, v]),
            np.concatenate([traj.blocked, b]),
            traj.goal,
        )

    def rollout_many(
        self,
        starts: ArrayLike,
        goals: ArrayLike,
        modulations: ArrayLike | None = None,
        mode: Mode = "ds",
        robot: Robot | None = None,
        scene: Scene | None = None,
    ) -> tuple[Float, NDArray[np.bool_]]:
        """Many rollouts in one call (the GIL released, no Python per rollout).

        ``starts`` is ``(M, s)``; ``goals`` ``(M, s)`` or one goal ``(s,)``;
        ``modulations`` ``(M, N, s)`` or one ``(N, s)`` for all (zeros when
        omitted). Returns the positions ``(M, N, s)`` and the blocked flags
        ``(M, N - 1)``, each row as :meth:`rollout` would give it.
        """
        s, n = self.dof, self.n_samples
        st = as_array(starts, "starts", (None, s))
        g = np.asarray(goals, dtype=np.float64)
        g = as_array(g, "goals", (s,) if g.ndim == 1 else (len(st), s))
        if modulations is None:
            mods = np.zeros((n, s))
        else:
            mods = np.asarray(modulations, dtype=np.float64)
            mods = as_array(mods, "modulations", (n, s) if mods.ndim == 2 else (len(st), n, s))
        if scene is not None and robot is None:
            raise ValueError("a scene needs the robot whose links it tests: pass robot=")
        return self._core.rollout_many(
            st, g, mods, mode, None if robot is None else robot._core, None if scene is None else scene._core
        )
