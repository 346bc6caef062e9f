"""What one learner reports, and its file."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import _core
from .._arrays import Float
from .._io import read_npz, write_npz_uncompressed
from ..world.ds import Trajectory

if TYPE_CHECKING:
    from .task import Task


#: Version of the file :meth:`LearningResult.save` writes (4 added
#: ``gamma_power``; version 3 files, from before gamma could vary, read as 2).
RESULT_FORMAT = 4


@dataclass(frozen=True, eq=False)
class LearningResult:
    """What one learner reports.

    Attributes
    ----------
    success : bool
        Whether the last success test passed.
    trials : int
        Rollouts evaluated: 1 when the demonstrated means succeed at once
        (then ``updates == 0``), otherwise 1 + the noisy trials.
    updates : int
        Trials after which a mean moved (each followed by a success test).
    rewards : (trials,) array
        ``rewards[q]`` is the reward of trial q + 1 (trial 1: the noiseless
        demonstrated command).
    evaluation_trials, evaluation_rewards, evaluation_ds_distances : arrays
        The noise-free reward of the means at trial 1 and, with the
        convergence stop, after every update (and at a distance stop's
        success), with the dynamical system's distance to the goal under
        those means (the DS test).
    means : (K, s) array
        The learned GMM means.
    ds_trajectory, modulation_trajectory : Trajectory
        The final means' dynamical-system and modulation-only rollouts, with
        the core's velocities and per-step blocked flags.
    ds_hand, modulation_hand : (N, 3) arrays or None
        Their hand points (None without a robot).
    ds_distance, modulation_distance : float
        Joint-space distance of each final rollout's end to the goal.
    ds_clearance, modulation_clearance : float
        The arm's smallest distance to an obstacle along each final rollout
        (0 when it touches one; infinity without a robot or obstacles).
    wall_time : float
        Seconds the learner ran.
    seed, learner : int
        The random streams' seed and learner index: with the task and the
        config they determine the result bit for bit.
    gamma_power : float
        The exponent of gamma the final rollouts used: learned with
        ``NACConfig(learn_gamma=True)``, else the system's (eq 11: 2).
    """

    success: bool
    trials: int
    updates: int
    rewards: Float
    evaluation_trials: NDArray[np.int64]
    evaluation_rewards: Float
    evaluation_ds_distances: Float
    means: Float
    ds_trajectory: Trajectory
    modulation_trajectory: Trajectory
    ds_hand: Float | None
    modulation_hand: Float | None
    ds_distance: float
    modulation_distance: float
    ds_clearance: float
    modulation_clearance: float
    wall_time: float
    seed: int
    learner: int
    gamma_power: float = 2.0

    @classmethod
    def _from_core(cls, r: _core.LearningResult, task: Task, seed: int, learner: int) -> LearningResult:
        times, goal = task.ds.times, task.goal
        return cls(
            success=bool(r.success),
            trials=int(r.trials),
            updates=int(r.updates),
            rewards=r.rewards,
            evaluation_trials=r.evaluation_trials,
            evaluation_rewards=r.evaluation_rewards,
            evaluation_ds_distances=r.evaluation_ds_distances,
            means=r.means,
            ds_trajectory=Trajectory(times, r.ds_positions, r.ds_velocities, r.ds_blocked, goal),
            modulation_trajectory=Trajectory(times, r.modulation_positions, r.modulation_velocities, r.modulation_blocked, goal),
            ds_hand=r.ds_hand,
            modulation_hand=r.modulation_hand,
            ds_distance=float(r.ds_distance),
            modulation_distance=float(r.modulation_distance),
            ds_clearance=float(r.ds_clearance),
            modulation_clearance=float(r.modulation_clearance),
            wall_time=float(r.wall_time),
            seed=int(seed),
            learner=int(learner),
            gamma_power=float(r.gamma_power),
        )

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every field as named arrays (what :meth:`save` writes).

        Returns
        -------
        dict of str to ndarray
        """
        out: dict[str, np.ndarray] = {"format_version": np.array(RESULT_FORMAT)}
        for name in (
            "success",
            "trials",
            "updates",
            "ds_distance",
            "modulation_distance",
            "ds_clearance",
            "modulation_clearance",
            "wall_time",
            "seed",
            "learner",
            "gamma_power",
        ):
            out[name] = np.array(getattr(self, name))
        for name in ("rewards", "evaluation_trials", "evaluation_rewards", "evaluation_ds_distances", "means"):
            out[name] = getattr(self, name)
        out["times"] = self.ds_trajectory.times
        out["goal"] = self.ds_trajectory.goal
        for prefix, traj, hand in (
            ("ds", self.ds_trajectory, self.ds_hand),
            ("modulation", self.modulation_trajectory, self.modulation_hand),
        ):
            out[f"{prefix}_positions"] = traj.positions
            out[f"{prefix}_velocities"] = traj.velocities
            out[f"{prefix}_blocked"] = traj.blocked
            out[f"{prefix}_hand"] = np.zeros((0, 3)) if hand is None else hand
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> LearningResult:
        """The result :meth:`to_arrays` described.

        Returns
        -------
        LearningResult
        """
        stored = np.asarray(arrays.get("format_version"))
        version = int(stored) if stored.shape == () and stored.dtype.kind in "iu" else None
        if version not in (3, RESULT_FORMAT):
            raise ValueError(f"learning result of format version {version}; this reachrl reads version {RESULT_FORMAT}")
        _check_arrays(arrays, version == RESULT_FORMAT)
        times, goal = np.asarray(arrays["times"]), np.asarray(arrays["goal"])

        def traj(prefix: str) -> Trajectory:
            return Trajectory(
                times, arrays[f"{prefix}_positions"], arrays[f"{prefix}_velocities"], arrays[f"{prefix}_blocked"], goal
            )

        def hand(prefix: str) -> Float | None:
            h = np.asarray(arrays[f"{prefix}_hand"])
            return None if h.size == 0 else h

        return cls(
            success=bool(arrays["success"]),
            trials=int(arrays["trials"]),
            updates=int(arrays["updates"]),
            rewards=np.asarray(arrays["rewards"]),
            evaluation_trials=np.asarray(arrays["evaluation_trials"]).astype(np.int64),
            evaluation_rewards=np.asarray(arrays["evaluation_rewards"]),
            evaluation_ds_distances=np.asarray(arrays["evaluation_ds_distances"]),
            means=np.asarray(arrays["means"]),
            ds_trajectory=traj("ds"),
            modulation_trajectory=traj("modulation"),
            ds_hand=hand("ds"),
            modulation_hand=hand("modulation"),
            ds_distance=float(arrays["ds_distance"]),
            modulation_distance=float(arrays["modulation_distance"]),
            ds_clearance=float(arrays["ds_clearance"]),
            modulation_clearance=float(arrays["modulation_clearance"]),
            wall_time=float(arrays["wall_time"]),
            seed=int(arrays["seed"]),
            learner=int(arrays["learner"]),
            gamma_power=float(arrays["gamma_power"]) if version == RESULT_FORMAT else 2.0,
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the result to an ``.npz``, atomically. Uncompressed: its
        float arrays shrink by a tenth compressed, and a sweep writes one a
        learner on the thread that waits for the others (a Fig 9 learner's
        result: 4.9-5.1 ms compressed, 2.2-2.3 ms not, each synced to disk).

        Returns
        -------
        Path
            The file written.
        """
        return write_npz_uncompressed(path, **self.to_arrays())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LearningResult:
        """Read a result that :meth:`save` wrote.

        Returns
        -------
        LearningResult
        """
        arrays = read_npz(path, "learning result")
        try:
            return cls.from_arrays(arrays)
        except ValueError as exc:
            raise ValueError(f"{os.fspath(path)}: {exc}") from None


_SCALARS: tuple[str, ...] = ("success", "trials", "updates", "ds_distance", "modulation_distance", "ds_clearance")
_SCALARS += ("modulation_clearance", "wall_time", "seed", "learner")


def _check_arrays(arrays: Mapping[str, np.ndarray], with_gamma: bool) -> None:
    """Every array of a stored result is there with the shape and kind the
    others imply: a file edited by hand is an error naming the array, not a
    crash."""
    scalars = (*_SCALARS, "gamma_power") if with_gamma else _SCALARS
    need = [*scalars, "times", "goal", "means", "rewards", "evaluation_trials", "evaluation_rewards"]
    need += ["evaluation_ds_distances", "ds_hand", "modulation_hand"]
    need += [f"{p}_{k}" for p in ("ds", "modulation") for k in ("positions", "velocities", "blocked")]
    missing = [k for k in need if k not in arrays]
    if missing:
        raise ValueError(f"no {missing} in this learning result")
    shape = {k: np.shape(arrays[k]) for k in need}
    bad = [k for k in need if np.asarray(arrays[k]).dtype.kind not in "biuf"]
    bad += [k for k in scalars if shape[k] != ()]
    bad += [k for k in ("times", "goal", "rewards", "evaluation_trials", "evaluation_rewards") if len(shape[k]) != 1]
    if bad:
        raise ValueError(f"the arrays {bad} do not have the shapes of a learning result")
    n, s = shape["times"][0], shape["goal"][0]
    for p in ("ds", "modulation"):
        for k, want in (("positions", (n, s)), ("velocities", (n, s)), ("blocked", (max(n - 1, 0),))):
            if shape[f"{p}_{k}"] != want:
                raise ValueError(f"{p}_{k} has shape {shape[f'{p}_{k}']}, but times and goal give {want}")
    if len(shape["means"]) != 2 or shape["means"][1] != s:
        raise ValueError(f"means has shape {shape['means']}, but goal gives (K, {s})")
    if shape["evaluation_rewards"] != shape["evaluation_trials"]:
        raise ValueError("evaluation_trials and evaluation_rewards differ in length")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`learn_many`; ``results`` holds the learners that
    finished (None for the others), in input order."""

    def __init__(self, results: list[LearningResult | None]) -> None:
        super().__init__(f"interrupted: {sum(r is not None for r in results)} of {len(results)} learners finished")
        self.results = results
