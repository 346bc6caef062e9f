"""The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
eq 15-32), run by the Rust core.

:class:`NACConfig` holds every constant of the learner; :func:`learn` runs
one learner on a :class:`~reachrl.task.Task` and :func:`learn_many` a batch in
parallel with the GIL released, each giving a
:class:`~reachrl.learning_result.LearningResult`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from . import _core
from ._defaults import DEFAULTS, OPTIONS
from .learning_result import LearningResult
from .task import RewardKind, Task

if TYPE_CHECKING:
    from .policy_search import Method, MethodConfig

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
        ``episode``: one draw ``eps_k ~ N(0, sigma_scale^2 S_k + sigma_min^2 I)`` per component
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
    sigma_min : float or None
        Floor of the exploration, rad/s (m/s for a prismatic joint): each
        exploration covariance becomes ``sigma_scale^2 S + sigma_min^2 I``,
        so a robot whose demonstrations barely vary still explores. 0 is the
        paper's exploration, the demonstrations' spread alone (the paper's
        two tasks set it). None (default): 0.1 in ``ds+rl`` mode, 0 in ``rl``
        mode, where the modulation alone must land within ``success_distance`` and the
        floor's noise keeps it from settling.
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
    success_distance : float
        The tested path must end this close to the goal in joint space,
        radians (default 0.05; ``hand_tolerance`` adds a test in metres).
    max_trials : int
        Trial budget (default 10 000).
    gamma_d : float
        Discount of the step-exploration basis (eq 25), default 1.
    h_r, epsilon_r : int, float
        Window (in updates, default 20) and threshold (default 5.0) of the
        reward-convergence stop. It watches the noise-free reward of the
        current means, evaluated after every update (the paper's
        ``r_q(xi^s)``); the trials' own rewards carry the exploration noise.
    ds_weight : float or None
        Weight ``w`` of a reward term beyond the paper,
        ``-w * c ||xs_T - xg||`` (``c`` the task's distance weight), for the
        dynamical-system rollout of each trial's command and of the means'
        noise-free evaluation. None (default): 0 with the distance stop (the
        paper's reward) and 1 with the convergence stop, which without it
        optimises the modulation alone and loses the reproduction.
    learn_gamma : bool
        Learn gamma's exponent ``p`` (``gamma(t) = ((T - t)/T)^p``, eq 11:
        2) together with the means (default False): each trial explores
        ``ln p' = ln p + gamma_sigma z``, a critic of its own steps ``ln p``
        like the means' critics, within [0.25, 16]. Needs ``ds+rl`` mode and
        ``ds_weight > 0``: gamma shapes only the dynamical-system path.
    gamma_sigma : float
        The deviation of that exploration of ``ln p`` (default 0.3).
    hand_tolerance : float or None
        With a robot, success also needs the hand within this many metres of
        the goal configuration's hand (None: off, the paper's rule).
    clearance : float or None
        With a robot, success also needs the tested path to have no blocked
        step and to keep at least this many metres from every obstacle, so
        the arm never slides along one (default 0: no blocked step; None:
        off, the paper's rule, which accepts a path that slides along an
        obstacle).
    c1, c2, c3 : float or None
        Reward weights (eq 16: c1, c2; eq 33: c1, c2, c3); None takes the task
        kind's default (reach: 1, 100; forbidden: 1, 1000, 1000).
    c4 : float
        Weight of a reward term beyond the paper, ``-c4`` per blocked step of
        the trial's rollout: it steers the learner away from paths that slide
        along an obstacle (default 10; 0 is the paper's reward).
    """

    exploration: ExplorationKind = _NAC["exploration"]
    step: StepRule = _NAC["step"]
    critic: CriticKind = _NAC["critic"]
    mode: LearnMode = _NAC["mode"]
    stop: StopRule = _NAC["stop"]
    sigma_scale: float = _NAC["sigma_scale"]
    sigma_min: float | None = _NAC["sigma_min"]
    alpha_learn: float = _NAC["alpha_learn"]
    step_decay: float = _NAC["step_decay"]
    beta_f: float = _NAC["beta_f"]
    h: int = _NAC["h"]
    epsilon: float = _NAC["epsilon"]
    success_distance: float = _NAC["success_distance"]
    max_trials: int = _NAC["max_trials"]
    gamma_d: float = _NAC["gamma_d"]
    h_r: int = _NAC["h_r"]
    epsilon_r: float = _NAC["epsilon_r"]
    ds_weight: float | None = _NAC["ds_weight"]
    learn_gamma: bool = _NAC["learn_gamma"]
    gamma_sigma: float = _NAC["gamma_sigma"]
    hand_tolerance: float | None = _NAC["hand_tolerance"]
    clearance: float | None = _NAC["clearance"]
    c1: float | None = None
    c2: float | None = None
    c3: float | None = None
    c4: float = _NAC["c4"]

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _OPTION_FIELDS:
                if not isinstance(v, str):
                    raise ValueError(f"NACConfig.{f.name} must be one of {OPTIONS[f.name]}, got {v!r}")
            elif f.name in _INTEGER_FIELDS:
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (1 <= v <= _MAX_COUNT):
                    raise ValueError(f"NACConfig.{f.name} must be a positive integer of at most {_MAX_COUNT}, got {v!r}")
            elif f.name == "learn_gamma":
                if not isinstance(v, (bool, np.bool_)):
                    raise ValueError(f"NACConfig.learn_gamma must be True or False, got {v!r}")
            elif f.name in ("hand_tolerance", "clearance", "ds_weight", "sigma_min"):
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
            sigma_min=None if self.sigma_min is None else float(self.sigma_min),
            alpha_learn=float(self.alpha_learn),
            step_decay=float(self.step_decay),
            beta_f=float(self.beta_f),
            h=int(self.h),
            epsilon=float(self.epsilon),
            success_distance=float(self.success_distance),
            max_trials=int(self.max_trials),
            gamma_d=float(self.gamma_d),
            h_r=int(self.h_r),
            epsilon_r=float(self.epsilon_r),
            hand_tolerance=None if self.hand_tolerance is None else float(self.hand_tolerance),
            clearance=None if self.clearance is None else float(self.clearance),
            ds_weight=None if self.ds_weight is None else float(self.ds_weight),
            learn_gamma=bool(self.learn_gamma),
            gamma_sigma=float(self.gamma_sigma),
        )

    def _core(self) -> _core.NacConfig:
        native: _core.NacConfig = self.__dict__["_native"]
        return native


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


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


def learn(
    task: Task,
    config: NACConfig | None = None,
    seed: int = 0,
    learner: int = 0,
    method: Method = "nac",
    settings: MethodConfig | None = None,
) -> LearningResult:
    """Run one learner on ``task`` with the GIL released.

    Randomness comes from per-trial streams seeded by ``(seed, learner,
    trial)``: the same arguments give the same result bit for bit.

    ``method`` is the paper's episodic Natural Actor-Critic ("nac") or a
    black-box policy search over the same means, rollouts, reward and
    success test ("pibb", "power", "cmaes"; see :mod:`reachrl.policy_search`),
    configured by ``settings`` (its ``PIBBConfig``, ``PoWERConfig`` or
    ``CMAESConfig``; default: the method's defaults).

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
    if method != "nac":
        from .policy_search import search

        return search(task, config, method, settings, seed, learner)
    if settings is not None:
        raise ValueError("settings are for the black-box methods; the NAC's are its NACConfig")
    r = _core.learn(task._core(config), config._core(), seed, learner)
    return LearningResult._from_core(r, task, seed, learner)


def _search_many(
    task_list: list[Task],
    cfg_list: list[NACConfig],
    seed_list: list[int],
    ids: list[int],
    method: Method,
    settings: MethodConfig | None,
    progress: bool,
    description: str,
    on_result: Callable[[int, LearningResult], None] | None,
) -> list[LearningResult]:
    from .policy_search import search

    results: list[LearningResult | None] = [None] * len(task_list)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(task_list), desc=description, unit="learner", leave=False)
    trials = [0]

    def tick(n: int) -> None:
        trials[0] += n
        if bar is not None:
            bar.set_postfix(trials=trials[0], refresh=True)

    try:
        for i, (t, c, s, learner) in enumerate(zip(task_list, cfg_list, seed_list, ids)):
            results[i] = search(t, c, method, settings, s, learner, on_trials=tick)
            if on_result is not None:
                on_result(i, results[i])  # type: ignore[arg-type]
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt:
        raise Interrupted(results) from None
    finally:
        if bar is not None:
            bar.close()
    return [r for r in results if r is not None]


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
    method: Method = "nac",
    settings: MethodConfig | None = None,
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

    ``method`` and ``settings`` choose the learner as in :func:`learn`. The
    black-box methods run their learners one after another here, each
    scoring a generation's samples in parallel on the core's pool (all
    cores, or ``RAYON_NUM_THREADS``; ``threads`` does not apply and warns).

    Returns
    -------
    list of LearningResult
    """
    task_list, cfg_list, seed_list, ids = _learners(tasks, config, runs, seed, learners, seeds, allow_duplicates)
    if method != "nac":
        if executor is not None:
            raise ValueError(f"only the NAC runs on a Dask cluster for now, not {method!r}")
        if threads is not None:
            import warnings

            warnings.warn(
                f"threads applies to the NAC's batch; {method} scores each generation on the core's pool "
                "(all cores, or RAYON_NUM_THREADS)",
                stacklevel=2,
            )
        return _search_many(task_list, cfg_list, seed_list, ids, method, settings, progress, description, on_result)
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
