"""The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
eq 15-32), run by the Rust core.

:class:`NACConfig` holds every constant of the learner, :class:`Task` one
learning problem, :func:`learn` runs one learner and :func:`learn_many` a
batch in parallel with the GIL released.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._arrays import Float, as_array
from ._defaults import DEFAULTS, OPTIONS
from .ds import DynamicalSystem, Trajectory
from .ds import Mode as RolloutMode
from .gmr import ModulationBasis
from .results import write_npz
from .robot import Robot
from .scene import Scene

RewardKind = Literal["reach", "forbidden"]
ExplorationKind = Literal["episode", "step"]
StepRule = Literal["fisher", "plain"]
CriticKind = Literal["component", "joint"]
LearnMode = Literal["ds+rl", "rl"]
StopRule = Literal["distance", "convergence"]

_NAC = DEFAULTS["nac"]
_MAX_WEIGHT: float = DEFAULTS["bounds"]["reward_weight"]
#: The largest window or trial budget: far beyond any run, well inside every integer type.
_MAX_COUNT = 2**31 - 1

#: The type each field of :class:`NACConfig` must have (bool is never a number).
_INTEGER_FIELDS = ("h", "max_trials", "h_r")
_OPTION_FIELDS = ("exploration", "step", "critic", "mode", "stop")


@dataclass(frozen=True)
class NACConfig:
    """Every constant of the learner, with its default.

    The defaults come from the Rust core (the one source); ``docs/design.md``
    gives the reasons for each.

    Attributes
    ----------
    exploration : {"episode", "step"}
        ``episode``: one draw ``eps_k ~ N(0, sigma_scale^2 S_k)`` per component
        for the whole trial (default). ``step``: eq 15 literally, white noise
        ``N(0, sigma_scale^2 Sigma(t))`` at every step (kept for comparison:
        it does not find ways around obstacles).
    step : {"fisher", "plain"}
        ``fisher``: a step of ``alpha_learn`` exploration standard deviations
        in the Fisher metric, shrinking as ``1 / (1 + j / step_decay)`` with
        the component's update count j (default). ``plain``: eq 30 literally,
        ``theta += alpha_learn * w``.
    critic : {"component", "joint"}
        One critic per GMM component (the paper) or one over all K*s means.
    mode : {"ds+rl", "rl"}
        What the success test rolls out: the dynamical system modulated by
        the current means (the paper's whole system), or the modulation alone.
    stop : {"distance", "convergence"}
        Stop at the first successful test, or when the rewards converge
        (mean ``|R_q - R_{q-tau}|`` over ``tau = 1..h_r`` below ``epsilon_r``).
    sigma_scale : float
        Scale of the exploration covariance (default 1).
    alpha_learn : float
        Actor step (default 8): exploration standard deviations (fisher) or a
        plain learning rate.
    step_decay : float
        Update count at which the fisher step has halved (default 100);
        ``math.inf`` keeps it constant.
    beta_f : float
        Forgetting factor of eq 31-32 in (0, 1] (default 0.01).
    h : int
        Window of the gradient-angle test (default 5).
    epsilon : float
        Angle threshold of that test in radians (default 0.1).
    d : float
        Success distance in joint space, radians (default 0.05).
    max_trials : int
        Trial budget (default 10 000).
    gamma_d : float
        Discount of the step-exploration basis (eq 25), default 1.
    h_r, epsilon_r : int, float
        Window (in updates, default 20) and threshold (default 5.0) of the
        reward-convergence stop. It watches the noise-free reward of the
        current means, evaluated after every update (the paper's
        ``r_q(xi^s)``); the trials' own rewards carry the exploration noise.
    hand_tolerance : float or None
        With a robot, success also needs the hand within this many metres of
        the goal configuration's hand (None: off, the paper's rule).
    clearance : float or None
        With a robot, success also needs the tested path to have no blocked
        step and to keep at least this many metres from every obstacle, so
        the arm never slides along one (None: off, the paper's rule).
    c1, c2, c3 : float or None
        Reward weights (eq 16: c1, c2; eq 33: c1, c2, c3); None takes the task
        kind's default (reach: 1, 100; forbidden: 1, 1000, 1000).
    c4 : float
        Weight of a reward term beyond the paper, ``-c4`` per blocked step of
        the trial's rollout: it steers the learner away from paths that slide
        along an obstacle (default 0, off).
    """

    exploration: ExplorationKind = _NAC["exploration"]
    step: StepRule = _NAC["step"]
    critic: CriticKind = _NAC["critic"]
    mode: LearnMode = _NAC["mode"]
    stop: StopRule = _NAC["stop"]
    sigma_scale: float = _NAC["sigma_scale"]
    alpha_learn: float = _NAC["alpha_learn"]
    step_decay: float = _NAC["step_decay"]
    beta_f: float = _NAC["beta_f"]
    h: int = _NAC["h"]
    epsilon: float = _NAC["epsilon"]
    d: float = _NAC["d"]
    max_trials: int = _NAC["max_trials"]
    gamma_d: float = _NAC["gamma_d"]
    h_r: int = _NAC["h_r"]
    epsilon_r: float = _NAC["epsilon_r"]
    hand_tolerance: float | None = _NAC["hand_tolerance"]
    clearance: float | None = _NAC["clearance"]
    c1: float | None = None
    c2: float | None = None
    c3: float | None = None
    c4: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _OPTION_FIELDS:
                if not isinstance(v, str):
                    raise ValueError(f"NACConfig.{f.name} must be one of {OPTIONS[f.name]}, got {v!r}")
            elif f.name in _INTEGER_FIELDS:
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (1 <= v <= _MAX_COUNT):
                    raise ValueError(f"NACConfig.{f.name} must be a positive integer of at most {_MAX_COUNT}, got {v!r}")
            elif f.name in ("hand_tolerance", "clearance"):
                if v is not None and not _is_number(v):
                    raise ValueError(f"NACConfig.{f.name} must be a number of metres or None, got {v!r}")
            elif f.name in ("c1", "c2", "c3", "c4"):
                if v is not None and (not _is_number(v) or not (math.isfinite(v) and v >= 0)):
                    raise ValueError(f"NACConfig.{f.name} must be a non-negative number or None, got {v!r}")
                if v is not None and v > _MAX_WEIGHT:
                    raise ValueError(
                        f"NACConfig.{f.name} must be at most {_MAX_WEIGHT:g} (with the fisher step only the weights' "
                        f"ratios matter; larger ones overflow the critic), got {v!r}"
                    )
            elif not _is_number(v):
                raise ValueError(f"NACConfig.{f.name} must be a number, got {v!r}")
        try:
            core = self._make_core()
        except ValueError as exc:
            raise ValueError(f"NACConfig.{exc}") from None
        object.__setattr__(self, "_native", core)

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        return (NACConfig, tuple(getattr(self, f.name) for f in fields(self)))

    def replace(self, **changes: Any) -> NACConfig:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (for TOML, JSON and :meth:`from_dict`)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> NACConfig:
        """From a mapping (a TOML table); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown NACConfig key(s) {unknown}; known: {sorted(known)}")
        return cls(**data)

    def weights(self, reward: RewardKind) -> tuple[float, float, float]:
        """Reward weights (c1, c2, c3) for a task of kind ``reward``."""
        default = DEFAULTS["reward"][reward]
        c = (self.c1, self.c2, self.c3)
        return (
            float(default[0] if c[0] is None else c[0]),
            float(default[1] if c[1] is None else c[1]),
            float(default[2] if c[2] is None else c[2]),
        )

    def _make_core(self) -> _core.NacConfig:
        return _core.NacConfig(
            exploration=self.exploration,
            step=self.step,
            critic=self.critic,
            mode=self.mode,
            stop=self.stop,
            sigma_scale=float(self.sigma_scale),
            alpha_learn=float(self.alpha_learn),
            step_decay=float(self.step_decay),
            beta_f=float(self.beta_f),
            h=int(self.h),
            epsilon=float(self.epsilon),
            d=float(self.d),
            max_trials=int(self.max_trials),
            gamma_d=float(self.gamma_d),
            h_r=int(self.h_r),
            epsilon_r=float(self.epsilon_r),
            hand_tolerance=None if self.hand_tolerance is None else float(self.hand_tolerance),
            clearance=None if self.clearance is None else float(self.clearance),
        )

    def _core(self) -> _core.NacConfig:
        native: _core.NacConfig = self.__dict__["_native"]
        return native


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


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


#: Version of the file :meth:`LearningResult.save` writes.
RESULT_FORMAT = 2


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
    evaluation_trials, evaluation_rewards : arrays
        The noise-free reward of the means at trial 1 and, with the
        convergence stop, after every update (and at a distance stop's success).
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
    """

    success: bool
    trials: int
    updates: int
    rewards: Float
    evaluation_trials: NDArray[np.int64]
    evaluation_rewards: Float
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
        ):
            out[name] = np.array(getattr(self, name))
        for name in ("rewards", "evaluation_trials", "evaluation_rewards", "means"):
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
        version = int(arrays["format_version"]) if "format_version" in arrays else None
        if version != RESULT_FORMAT:
            raise ValueError(f"learning result of format version {version}; this reachrl reads version {RESULT_FORMAT}")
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
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the result to a compressed ``.npz``, atomically.

        Returns
        -------
        Path
            The file written.
        """
        return write_npz(path, **self.to_arrays())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LearningResult:
        """Read a result that :meth:`save` wrote.

        Returns
        -------
        LearningResult
        """
        with np.load(path) as z:
            return cls.from_arrays({k: z[k] for k in z.files})


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`learn_many`; ``results`` holds the learners that
    finished (None for the others), in input order."""

    def __init__(self, results: list[LearningResult | None]) -> None:
        super().__init__(f"interrupted: {sum(r is not None for r in results)} of {len(results)} learners finished")
        self.results = results


def _seed(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not (0 <= int(value) < 2**64):
        raise ValueError(f"{name} must be a non-negative integer below 2**64, got {value!r}")
    return int(value)


def learn(task: Task, config: NACConfig | None = None, seed: int = 0, learner: int = 0) -> LearningResult:
    """Run one learner on ``task`` with the GIL released.

    Randomness comes from per-trial streams seeded by ``(seed, learner,
    trial)``: the same arguments give the same result bit for bit.

    Returns
    -------
    LearningResult
    """
    config = NACConfig() if config is None else config
    if not isinstance(config, NACConfig):
        raise ValueError(f"config must be a NACConfig, got {type(config).__name__}")
    if not isinstance(task, Task):
        raise ValueError(f"task must be a reachrl.Task, got {type(task).__name__}")
    seed, learner = _seed(seed, "seed"), _seed(learner, "learner")
    r = _core.learn(task._core(config), config._core(), seed, learner)
    return LearningResult._from_core(r, task, seed, learner)


def _per_learner(value: Any, n: int, kind: type, name: str) -> list[Any]:
    """``value`` (one for all, or one per learner) as a list of ``n``."""
    items = [value] * n if isinstance(value, kind) else list(value)
    if len(items) != n:
        raise ValueError(f"{name} has {len(items)} entries for {n} learners")
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise ValueError(f"{name}[{i}] must be a {kind.__name__}, got {type(item).__name__}")
    return items


def _learners(
    tasks: Task | Sequence[Task],
    config: NACConfig | Sequence[NACConfig] | None,
    runs: int | None,
    seed: int,
    learners: Sequence[int] | None,
    seeds: Sequence[int] | None,
    allow_duplicates: bool,
) -> tuple[list[Task], list[NACConfig], list[int], list[int]]:
    """Every learner's task, config, seed and learner index, as
    :func:`learn_many` describes them; refuses counts that disagree and
    identical learners unless ``allow_duplicates``."""
    config = NACConfig() if config is None else config
    sizes = [len(x) for x in (tasks, config) if not isinstance(x, (Task, NACConfig))]
    sizes += [len(x) for x in (learners, seeds) if x is not None]
    if runs is not None:
        sizes.append(_seed(runs, "runs"))
    n = sizes[0] if sizes else 1
    if any(m != n for m in sizes):
        raise ValueError(f"runs, tasks, configs, learners and seeds disagree on the number of learners: {sizes}")
    task_list = _per_learner(tasks, n, Task, "tasks")
    cfg_list = _per_learner(config, n, NACConfig, "config")
    ids = list(range(n)) if learners is None else [_seed(v, f"learners[{i}]") for i, v in enumerate(learners)]
    seed_list = [_seed(seed, "seed")] * n if seeds is None else [_seed(v, f"seeds[{i}]") for i, v in enumerate(seeds)]
    if not allow_duplicates:
        seen: dict[tuple[int, NACConfig, int, int], int] = {}
        for i, key in enumerate(zip(map(id, task_list), cfg_list, seed_list, ids)):
            if key in seen:
                raise ValueError(
                    f"learners {seen[key]} and {i} have the same task, config, seed and learner index and would give "
                    "identical results; give distinct learners= or seeds=, or allow_duplicates=True"
                )
            seen[key] = i
    return task_list, cfg_list, seed_list, ids


def learn_many(
    tasks: Task | Sequence[Task],
    config: NACConfig | Sequence[NACConfig] | None = None,
    runs: int | None = None,
    seed: int = 0,
    *,
    learners: Sequence[int] | None = None,
    seeds: Sequence[int] | None = None,
    allow_duplicates: bool = False,
    threads: int | None = None,
    progress: bool = True,
    description: str = "learners",
    on_result: Callable[[int, LearningResult], None] | None = None,
    executor: Any = None,
    chunk_size: int | None = None,
) -> list[LearningResult]:
    """Run many independent learners in parallel (rayon, GIL released).

    The common call is ``learn_many(task, config, runs=8, seed=0)``: eight
    learners of one task, learner indices 0..7 under one seed, so each
    explores differently. ``tasks`` and ``config`` may also be one per
    learner; then ``runs`` defaults to their length.

    The advanced form names each learner's random streams: ``learners``
    (learner indices) and ``seeds`` (one seed per learner, instead of
    ``seed``). A result depends only on its ``(task, config, seed,
    learner)``, never on ``threads`` or on how a sweep is split into calls.
    Two learners with the same task, config, seed and learner index would
    give identical results; that is refused unless ``allow_duplicates``.

    Results come back in input order; ``on_result(i, result)`` is also
    called for each learner as it finishes (to save it at once). With
    ``progress`` a tqdm bar shows learners finished and trials run. Ctrl-C
    stops the batch and raises :class:`Interrupted` carrying the finished
    learners' results.

    ``executor``, a ``dask.distributed.Client``, runs the learners on its
    cluster instead, in chunks of ``chunk_size`` learners (default: about
    four chunks a worker), each chunk in one worker's process on the Rust
    core with ``threads`` threads (default: the worker machine's cores shared
    by its workers). The results are those of a local run bit for bit; a
    worker that dies has its chunk re-run elsewhere (see
    ``docs/distributed.md``).

    Returns
    -------
    list of LearningResult
    """
    task_list, cfg_list, seed_list, ids = _learners(tasks, config, runs, seed, learners, seeds, allow_duplicates)
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not (1 <= threads <= 4096)
    ):
        raise ValueError(f"threads must be a positive integer (at most 4096) or None, got {threads!r}")
    n = len(task_list)
    if n == 0:
        return []
    if executor is not None:
        from . import distributed

        found = distributed.run(
            executor,
            task_list,
            cfg_list,
            seed_list,
            ids,
            chunk_size=chunk_size,
            threads=threads,
            progress=progress,
            description=description,
            on_result=on_result,
        )
        return [r for r in found if r is not None]
    run = _core.BatchRun(
        [t._core(c) for t, c in zip(task_list, cfg_list)],
        [c._core() for c in cfg_list],
        seed_list,
        ids,
        threads,
    )
    results: list[LearningResult | None] = [None] * n

    def collect(pairs: list[tuple[int, _core.LearningResult]]) -> None:
        for i, r in pairs:
            result = LearningResult._from_core(r, task_list[i], seed_list[i], ids[i])
            results[i] = result
            if on_result is not None:
                on_result(i, result)

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=description, unit="learner", leave=False)
    try:
        while not run.wait(0.1):
            collect(run.take_finished())
            if bar is not None:
                bar.n = run.learners_done
                bar.set_postfix(trials=run.trials_done, refresh=False)
                bar.refresh()
        collect(run.join())
    except KeyboardInterrupt:
        run.cancel()
        collect(run.join())
        raise Interrupted(results) from None
    except BaseException:
        run.cancel()  # e.g. on_result failed: stop the workers, then report it
        run.join()
        raise
    finally:
        if bar is not None:
            bar.close()
    return [r for r in results if r is not None]
