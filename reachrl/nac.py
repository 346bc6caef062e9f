"""The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
eq 15-32; SPEC sections 4 and 6), run by the Rust core.

:class:`NACConfig` holds every constant of the learner, :class:`Task` one
learning problem, :func:`learn` runs one learner and :func:`learn_many` a
batch in parallel with the GIL released.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Callable, Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._arrays import Float, as_array
from .ds import DynamicalSystem, Trajectory
from .gmr import ModulationBasis
from .robot import Robot
from .scene import Scene

RewardKind = Literal["reach", "forbidden"]

#: Reward weights of each task kind when the config leaves them unset (SPEC 4).
DEFAULT_WEIGHTS: dict[str, tuple[float, float, float]] = {
    "reach": (1.0, 100.0, 0.0),
    "forbidden": (1.0, 1000.0, 1000.0),
}


@dataclass(frozen=True)
class NACConfig:
    """Every constant of the learner (SPEC section 4), with its default.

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
    c1, c2, c3 : float or None
        Reward weights (eq 16: c1, c2; eq 33: c1, c2, c3); None takes the task
        kind's default (reach: 1, 100; forbidden: 1, 1000, 1000).
    """

    exploration: Literal["episode", "step"] = "episode"
    step: Literal["fisher", "plain"] = "fisher"
    critic: Literal["component", "joint"] = "component"
    mode: Literal["ds+rl", "rl"] = "ds+rl"
    stop: Literal["distance", "convergence"] = "distance"
    sigma_scale: float = 1.0
    alpha_learn: float = 8.0
    step_decay: float = 100.0
    beta_f: float = 0.01
    h: int = 5
    epsilon: float = 0.1
    d: float = 0.05
    max_trials: int = 10_000
    gamma_d: float = 1.0
    h_r: int = 20
    epsilon_r: float = 5.0
    c1: float | None = None
    c2: float | None = None
    c3: float | None = None

    def __post_init__(self) -> None:
        choices = {
            "exploration": ("episode", "step"),
            "step": ("fisher", "plain"),
            "critic": ("component", "joint"),
            "mode": ("ds+rl", "rl"),
            "stop": ("distance", "convergence"),
        }
        for name, options in choices.items():
            if getattr(self, name) not in options:
                raise ValueError(f"NACConfig.{name} must be one of {options}, got {getattr(self, name)!r}")
        for name in ("h", "max_trials", "h_r"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"NACConfig.{name} must be a positive integer, got {v!r}")
        for name in ["sigma_scale", "alpha_learn", "epsilon", "d", "epsilon_r"]:
            v = getattr(self, name)
            if not _is_number(v) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"NACConfig.{name} must be a positive number, got {v!r}")
        if not _is_number(self.step_decay) or not self.step_decay > 0:
            raise ValueError(f"NACConfig.step_decay must be positive (inf: constant step), got {self.step_decay!r}")
        for name in ("beta_f", "gamma_d"):
            v = getattr(self, name)
            if not _is_number(v) or not (0 < v <= 1):
                raise ValueError(f"NACConfig.{name} must lie in (0, 1], got {v!r}")
        for name in ("c1", "c2", "c3"):
            v = getattr(self, name)
            if v is not None and (not _is_number(v) or not (math.isfinite(v) and v >= 0)):
                raise ValueError(f"NACConfig.{name} must be a non-negative number or None, got {v!r}")

    def replace(self, **changes: Any) -> "NACConfig":
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "NACConfig":
        """From a mapping (a TOML table); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown NACConfig key(s) {unknown}; known: {sorted(known)}")
        return cls(**data)

    def weights(self, reward: RewardKind) -> tuple[float, float, float]:
        """Reward weights (c1, c2, c3) for a task of kind ``reward``."""
        default = DEFAULT_WEIGHTS[reward]
        return tuple(default[i] if v is None else float(v) for i, v in enumerate((self.c1, self.c2, self.c3)))  # type: ignore[return-value]

    def _core(self) -> "_core.NacConfig":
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
            window=int(self.h),
            epsilon=float(self.epsilon),
            d=float(self.d),
            max_trials=int(self.max_trials),
            gamma_d=float(self.gamma_d),
            conv_window=int(self.h_r),
            conv_epsilon=float(self.epsilon_r),
        )


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass
class Task:
    """One learning problem: reach ``goal`` from ``start`` with the
    dynamical system ``ds`` modulated by the GMR tables ``basis``, the arm
    ``robot`` in ``scene``.

    ``reward`` is ``"reach"`` (eq 16, the box task) or ``"forbidden"`` (eq 33,
    the chess task: the hand must stay out of the scene's forbidden volumes).
    ``basis`` must have ``ds.n_samples`` rows (sample it at ``ds.times``).
    """

    basis: ModulationBasis
    start: ArrayLike
    goal: ArrayLike
    ds: DynamicalSystem
    robot: Robot | None = None
    scene: Scene | None = None
    reward: RewardKind = "reach"
    name: str = "task"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.reward not in DEFAULT_WEIGHTS:
            raise ValueError(f"Task.reward must be 'reach' or 'forbidden', got {self.reward!r}")
        s = self.ds.dof
        self.start = as_array(self.start, "start", (s,))
        self.goal = as_array(self.goal, "goal", (s,))
        if self.basis.h.shape[0] != self.ds.n_samples:
            raise ValueError(
                f"basis has {self.basis.h.shape[0]} rows but the dynamical system needs N = {self.ds.n_samples} "
                "(build it with gmr.modulation_basis(ds.times))"
            )

    def _core(self, config: NACConfig) -> "_core.Task":
        key = config.weights(self.reward)
        if key not in self._cache:
            b = self.basis
            self._cache[key] = _core.Task(
                self.ds._core,
                None if self.robot is None else self.robot._core,
                None if self.scene is None else self.scene._core,
                np.ascontiguousarray(b.h),
                np.ascontiguousarray(b.c),
                np.ascontiguousarray(b.sigma),
                np.ascontiguousarray(b.mu),
                np.ascontiguousarray(b.component_cov),
                list(map(float, self.start)),
                list(map(float, self.goal)),
                self.reward,
                *key,
            )
        return self._cache[key]

    def modulation(self, means: ArrayLike | None = None) -> Float:
        """The modulation ``xi_dot_m`` of ``means`` (default: the demonstrated ones)."""
        return self.basis.modulation(means)

    def rollout(self, means: ArrayLike | None = None, mode: Literal["ds", "modulation"] = "ds") -> Trajectory:
        """A deterministic rollout of the task with ``means`` (default: demonstrated)."""
        return self.ds.rollout(self.start, self.goal, self.modulation(means), mode=mode, robot=self.robot, scene=self.scene)


@dataclass(frozen=True)
class LearningResult:
    """What one learner reports (SPEC 6).

    ``trials`` counts rollouts evaluated: 1 when the demonstrated means
    succeed at once (then ``updates == 0``), otherwise 1 + the noisy trials.
    ``updates`` counts the trials after which a mean moved (each followed by a
    success test). ``rewards[q]`` is the reward of trial q + 1 (trial 1: the
    noiseless demonstrated command). ``evaluation_trials`` and
    ``evaluation_rewards`` hold the noise-free reward of the means at trial 1
    and, with the convergence stop, after every update. The trajectories are
    the final means'
    dynamical-system and modulation-only rollouts; ``*_hand`` their hand
    points (None without a robot).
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
    wall_time: float
    seed: int
    learner: int

    @classmethod
    def _from_core(cls, d: dict, task: Task, seed: int, learner: int) -> "LearningResult":
        def traj(prefix: str) -> Trajectory:
            pos = d[f"{prefix}_positions"]
            vel = np.vstack([np.zeros((1, pos.shape[1])), np.diff(pos, axis=0) / task.ds.dt])
            return Trajectory(task.ds.times, pos, vel, d[f"{prefix}_blocked"], np.asarray(task.goal))

        return cls(
            success=bool(d["success"]),
            trials=int(d["trials"]),
            updates=int(d["updates"]),
            rewards=d["rewards"],
            evaluation_trials=d["evaluation_trials"].astype(np.int64),
            evaluation_rewards=d["evaluation_rewards"],
            means=d["means"],
            ds_trajectory=traj("ds"),
            modulation_trajectory=traj("modulation"),
            ds_hand=d["ds_hand"],
            modulation_hand=d["modulation_hand"],
            wall_time=float(d["wall_time"]),
            seed=int(seed),
            learner=int(learner),
        )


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
    """Run one learner on ``task`` (SPEC 4 and 6).

    Randomness comes from per-trial streams seeded by ``(seed, learner,
    trial)``: the same arguments give the same result bit for bit.
    """
    config = NACConfig() if config is None else config
    if not isinstance(config, NACConfig):
        raise ValueError(f"config must be a NACConfig, got {type(config).__name__}")
    seed, learner = _seed(seed, "seed"), _seed(learner, "learner")
    d = _core.learn(task._core(config), config._core(), seed, learner)
    return LearningResult._from_core(d, task, seed, learner)


def learn_many(
    tasks: Task | Sequence[Task],
    config: NACConfig | Sequence[NACConfig] | None = None,
    seeds: Sequence[int] = (0,),
    threads: int | None = None,
    progress: bool = True,
    learners: Sequence[int] | None = None,
    description: str = "learners",
    on_result: Callable[[int, LearningResult], None] | None = None,
) -> list[LearningResult]:
    """Run many independent learners in parallel (rayon, GIL released).

    ``tasks`` and ``config`` are one for all or one per learner; ``seeds``
    has one seed per learner. ``learners`` (default: all 0) are the learner
    indices of the random streams; results depend only on each learner's
    ``(task, config, seed, learner)``, never on ``threads`` or on how a sweep
    is split into calls. Results come back in input order; ``on_result(i,
    result)`` is also called for each learner as it finishes (to save it at
    once). With ``progress`` a tqdm bar shows learners finished and trials
    run. Ctrl-C stops the batch and raises :class:`Interrupted` carrying the
    finished learners' results.
    """
    seeds = [_seed(s, "seeds[%d]" % i) for i, s in enumerate(seeds)]
    n = len(seeds)
    task_list = [tasks] * n if isinstance(tasks, Task) else list(tasks)
    config = NACConfig() if config is None else config
    cfg_list = [config] * n if isinstance(config, NACConfig) else list(config)
    ids = [0] * n if learners is None else [_seed(v, "learners[%d]" % i) for i, v in enumerate(learners)]
    if not (len(task_list) == len(cfg_list) == len(ids) == n):
        raise ValueError(
            f"tasks ({len(task_list)}), configs ({len(cfg_list)}), learners ({len(ids)}) and seeds ({n}) must match"
        )
    if threads is not None and (not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    if n == 0:
        return []
    core_cfgs = {id(c): c._core() for c in cfg_list}
    run = _core.BatchRun(
        [t._core(c) for t, c in zip(task_list, cfg_list)],
        [core_cfgs[id(c)] for c in cfg_list],
        seeds,
        ids,
        threads,
    )
    results: list[LearningResult | None] = [None] * n

    def collect(pairs) -> None:
        for i, d in pairs:
            results[i] = LearningResult._from_core(d, task_list[i], seeds[i], ids[i])
            if on_result is not None:
                on_result(i, results[i])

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
    return results  # type: ignore[return-value]  # every learner finished
