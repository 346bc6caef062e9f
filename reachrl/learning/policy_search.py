"""Black-box policy search over the GMM means, beside the paper's NAC.

The same task, rollouts, reward and success test as the NAC learner
(:func:`reachrl.learn`), with another rule for moving the means:

- ``pibb``: PI-BB, the formulation of Stulp's dmpbbo: each update draws
  ``samples`` means ``theta + eps``, ``eps ~ N(0, Sigma)``, weights them by
  their exponentiated, normalised costs ``w = exp(-h (J - min J) / (max J -
  min J))``, moves the means to the weighted average and shrinks ``Sigma``
  by ``covariance_decay``.
- ``power``: episodic PoWER (Kober & Peters): the means move by the
  importance-weighted average of the exploration of the ``best`` rollouts
  so far, with a constant exploration ``Sigma``.
- ``cmaes``: CMA-ES through the ``cma`` package's ask/tell interface, in
  coordinates whitened by ``Sigma``, so its search starts with the NAC's
  exploration.

``Sigma`` starts as the NAC's episode exploration, block-diagonal with
``sigma_scale^2 S_k + sigma_min^2 I`` per component, times each method's
``exploration_scale`` (CMA-ES: ``sigma0``), so every method explores where
the demonstrations vary. Those methods move the means by averages of
samples, a few exploration deviations at most, where the NAC's natural
step is ``alpha_learn = 8`` of them: the scale is their main setting.

In ``ds+rl`` mode the success test rolls out the dynamical system, but the
paper's reward (eq 16) scores the modulation-only rollout; a method that
optimises that reward faithfully drives the modulation alone to the goal
and the dynamical-system path stays blocked (3, 1 and 0 of 12 box-task
runs for PI-BB, PoWER and CMA-ES in ``reachrl experiment optimisers``). Give them the reward term of the dynamical-system
path (``NACConfig(ds_weight=1)``), as the ``optimisers`` experiment does
for every method. Every sample is one trial, rolled
out with the modulation alone and scored by the task exactly as a NAC trial
is (a NAC trial with exploration ``eps`` scores the means ``theta + eps``);
trial 1 is the demonstrated means. After each update the success test of
the NAC runs on the new means (not counted as a trial, as in the NAC), and
the same stops apply: distance, convergence of the noise-free reward of the
means, the trial budget. Each generation's samples are scored in one call,
in parallel in the core with the GIL released; the random draws come from
``(seed, learner)`` alone, so results do not depend on threads.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np

from .._defaults import DEFAULTS
from .nac_config import NACConfig
from .result import Interrupted, LearningResult
from .task import Task

Method = Literal["nac", "pibb", "power", "cmaes"]
#: Every method, the paper's first.
METHODS: tuple[str, ...] = ("nac", "pibb", "power", "cmaes")


def _check(cls: str, name: str, value: Any, ok: bool, what: str) -> None:
    if isinstance(value, bool) or not ok:
        raise ValueError(f"{cls}.{name} must be {what}, got {value!r}")


@dataclass(frozen=True)
class PIBBConfig:
    """PI-BB's settings.

    Attributes
    ----------
    samples : int
        Samples per update (default 10).
    exploration_scale : float
        Factor on the NAC's exploration standard deviations for the first
        update (default 3).
    eliteness : float
        ``h`` of the cost weighting (default 10, dmpbbo's).
    covariance_decay : float
        Factor on the exploration covariance after each update, in (0, 1]
        (default 0.98).
    """

    samples: int = 10
    exploration_scale: float = 3.0
    eliteness: float = 10.0
    covariance_decay: float = 0.98

    def __post_init__(self) -> None:
        c = "PIBBConfig"
        _check(
            c, "samples", self.samples, isinstance(self.samples, int) and 2 <= self.samples <= 10_000, "an integer in [2, 10000]"
        )
        _check(
            c,
            "exploration_scale",
            self.exploration_scale,
            _num(self.exploration_scale) and 0 < self.exploration_scale <= 1e3,
            "a number in (0, 1000]",
        )
        _check(c, "eliteness", self.eliteness, _num(self.eliteness) and 0 < self.eliteness <= 1e3, "a number in (0, 1000]")
        _check(
            c,
            "covariance_decay",
            self.covariance_decay,
            _num(self.covariance_decay) and 0 < self.covariance_decay <= 1,
            "in (0, 1]",
        )


@dataclass(frozen=True)
class PoWERConfig:
    """PoWER's settings.

    Attributes
    ----------
    samples : int
        Samples per update (default 10).
    exploration_scale : float
        Factor on the NAC's exploration standard deviations (default 3).
    best : int
        How many of the best rollouts so far the update averages over (default 10).
    temperature : float
        The rewards of those rollouts become weights ``exp((R - R_max) /
        (temperature (R_max - R_min)))`` (default 0.1): positive, as PoWER's
        importance sampling needs, whatever the sign of the task's reward.
    """

    samples: int = 10
    exploration_scale: float = 3.0
    best: int = 10
    temperature: float = 0.1

    def __post_init__(self) -> None:
        c = "PoWERConfig"
        _check(
            c, "samples", self.samples, isinstance(self.samples, int) and 1 <= self.samples <= 10_000, "an integer in [1, 10000]"
        )
        _check(
            c,
            "exploration_scale",
            self.exploration_scale,
            _num(self.exploration_scale) and 0 < self.exploration_scale <= 1e3,
            "a number in (0, 1000]",
        )
        _check(c, "best", self.best, isinstance(self.best, int) and 1 <= self.best <= 10_000, "an integer in [1, 10000]")
        _check(
            c, "temperature", self.temperature, _num(self.temperature) and 0 < self.temperature <= 1e3, "a number in (0, 1000]"
        )


@dataclass(frozen=True)
class CMAESConfig:
    """CMA-ES's settings (the ``cma`` package does the rest).

    Attributes
    ----------
    popsize : int or None
        Samples per generation (None: cma's default, ``4 + 3 ln(K s)``).
    sigma0 : float
        Initial step size in units of the NAC's exploration standard deviations (default 3).
    """

    popsize: int | None = None
    sigma0: float = 3.0

    def __post_init__(self) -> None:
        c = "CMAESConfig"
        p = self.popsize
        _check(c, "popsize", p, p is None or (isinstance(p, int) and 2 <= p <= 10_000), "None or an integer in [2, 10000]")
        _check(c, "sigma0", self.sigma0, _num(self.sigma0) and 0 < self.sigma0 <= 1e3, "a number in (0, 1000]")


MethodConfig = PIBBConfig | PoWERConfig | CMAESConfig
#: Each black-box method's settings class.
CONFIGS: dict[str, type[PIBBConfig] | type[PoWERConfig] | type[CMAESConfig]] = {
    "pibb": PIBBConfig,
    "power": PoWERConfig,
    "cmaes": CMAESConfig,
}


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def method_config(method: str, data: dict[str, Any] | None = None) -> MethodConfig:
    """The settings of ``method`` from a mapping (a TOML table); unknown keys are an error.

    Returns
    -------
    PIBBConfig, PoWERConfig or CMAESConfig
    """
    if method not in CONFIGS:
        raise ValueError(f"method must be one of {list(CONFIGS)} for settings, got {method!r}")
    cls = CONFIGS[method]
    data = dict(data or {})
    unknown = sorted(set(data) - {f.name for f in fields(cls)})
    if unknown:
        raise ValueError(f"unknown {cls.__name__} key(s) {unknown}; known: {[f.name for f in fields(cls)]}")
    return cls(**data)


def check_method(method: str, config: Any, settings: MethodConfig | None = None) -> MethodConfig:
    """``settings`` (default: the method's defaults) after checking that the
    black-box ``method`` can run with the NAC settings ``config``: it
    explores the means once a trial and has no gamma to learn.

    Returns
    -------
    PIBBConfig, PoWERConfig or CMAESConfig
    """
    if method not in CONFIGS:
        raise ValueError(f"method must be one of {list(METHODS)}, got {method!r}")
    settings = CONFIGS[method]() if settings is None else settings
    if not isinstance(settings, CONFIGS[method]):
        raise ValueError(f"settings of {method} must be a {CONFIGS[method].__name__}, got {type(settings).__name__}")
    if config.exploration != "episode":
        raise ValueError(
            f"black-box methods explore the means (episode exploration); {method} with exploration = 'step' is undefined"
        )
    if config.learn_gamma:
        raise ValueError(f"learn_gamma is the NAC's (a critic steps gamma's exponent); {method} cannot learn it")
    return settings


def exploration_factor(task: Task, config: Any) -> np.ndarray:
    """Lower Cholesky factors (K, s, s) of the NAC's episode exploration,
    ``sigma_scale^2 S_k + sigma_min^2 I``.

    Returns
    -------
    (K, s, s) array
    """

    floor = config.sigma_min
    if floor is None:
        floor = DEFAULTS["bounds"]["ds_rl_sigma_min"] if config.mode == "ds+rl" else 0.0
    cov = np.asarray(task.basis.component_cov, dtype=float)
    s = cov.shape[1]
    cov = 0.5 * (cov + np.transpose(cov, (0, 2, 1))) * config.sigma_scale**2 + floor**2 * np.eye(s)
    return np.linalg.cholesky(cov)


def _rng(seed: int, learner: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, learner, 0x5EA2C4])))


def _converged(evaluations: list[float], window: int, epsilon: float) -> bool:
    """The NAC's reward-convergence criterion on the means' noise-free rewards."""
    if len(evaluations) <= window:
        return False
    last = evaluations[-1]
    return float(np.mean([abs(last - r) for r in evaluations[-1 - window : -1]])) < epsilon


class _Run:
    """One black-box run's bookkeeping: the trial budget, the record, the stops."""

    def __init__(self, task: Task, config: Any, on_trials: Callable[[int], None] | None) -> None:
        self.task, self.config = task, config
        self.core, self.native = task._core(config), config._core()
        self.on_trials = on_trials
        self.clock = time.perf_counter()
        self.theta = np.array(task.basis.mu, dtype=float)
        self.success, r, ds = self.core.test(self.native, self.theta)
        self.rewards: list[float] = [r]
        self.evaluation_trials, self.evaluation_rewards, self.evaluation_ds = [1], [r], [ds]
        self.trials, self.updates = 1, 0
        self._tick(1)

    def _tick(self, n: int) -> None:
        if self.on_trials is not None:
            self.on_trials(n)

    @property
    def done(self) -> bool:
        return (self.success and self.config.stop == "distance") or self.trials >= self.config.max_trials

    def budget(self, wanted: int) -> int:
        return max(0, min(wanted, self.config.max_trials - self.trials))

    def score(self, thetas: np.ndarray) -> np.ndarray:
        rewards = np.asarray(self.core.score_many(self.native, np.ascontiguousarray(thetas, dtype=float)))
        self.rewards.extend(rewards.tolist())
        self.trials += len(rewards)
        self._tick(len(rewards))
        return rewards

    def moved(self, theta: np.ndarray) -> bool:
        """Takes ``theta`` as the means: the success test, the stops. True when learning ends."""
        self.theta = np.array(theta, dtype=float)
        self.updates += 1
        self.success, r, ds = self.core.test(self.native, self.theta)
        stop = self.config.stop
        if (self.success and stop == "distance") or stop == "convergence":
            self.evaluation_trials.append(self.trials)
            self.evaluation_rewards.append(r)
            self.evaluation_ds.append(ds)
        if stop == "convergence" and _converged(self.evaluation_rewards, self.config.h_r, self.config.epsilon_r):
            return True
        return self.done

    def result(self, seed: int, learner: int) -> LearningResult:
        core = self.core.result_of(
            self.native,
            self.theta,
            bool(self.success),
            self.rewards,
            self.evaluation_trials,
            self.evaluation_rewards,
            self.evaluation_ds,
            self.trials,
            self.updates,
            time.perf_counter() - self.clock,
        )
        return LearningResult._from_core(core, self.task, seed, learner)


def _pibb(run: _Run, rng: np.random.Generator, cfg: PIBBConfig, factor: np.ndarray) -> None:
    L = factor * cfg.exploration_scale
    K, s = run.theta.shape
    while not run.done:
        n = run.budget(cfg.samples)
        eps = np.einsum("kij,pkj->pki", L, rng.standard_normal((n, K, s)))
        samples = run.theta + eps
        costs = -run.score(samples)
        span = costs.max() - costs.min()
        w = np.exp(-cfg.eliteness * (costs - costs.min()) / span) if span > 0 else np.ones(n)
        w /= w.sum()
        L *= math.sqrt(cfg.covariance_decay)
        if run.moved(np.einsum("p,pks->ks", w, samples)):
            return


def _power(run: _Run, rng: np.random.Generator, cfg: PoWERConfig, factor: np.ndarray) -> None:
    K, s = run.theta.shape
    factor = factor * cfg.exploration_scale
    memory: list[tuple[float, np.ndarray]] = []  # (reward, means) of every rollout so far
    while not run.done:
        n = run.budget(cfg.samples)
        samples = run.theta + np.einsum("kij,pkj->pki", factor, rng.standard_normal((n, K, s)))
        for r, th in zip(run.score(samples), samples):
            memory.append((float(r), th))
        memory.sort(key=lambda m: -m[0])
        del memory[cfg.best :]
        R = np.array([m[0] for m in memory])
        span = R.max() - R.min()
        q = np.exp((R - R.max()) / (cfg.temperature * span)) if span > 0 else np.ones(len(R))
        step = np.einsum("j,jks->ks", q, np.stack([m[1] for m in memory]) - run.theta) / q.sum()
        if run.moved(run.theta + step):
            return


def _cmaes(run: _Run, seed: int, learner: int, cfg: CMAESConfig, factor: np.ndarray) -> None:
    import cma

    K, s = run.theta.shape
    origin = run.theta.copy()
    stream = np.random.SeedSequence([seed, learner, 0xC4A35]).generate_state(1)[0]
    options: dict[str, Any] = {"seed": int(stream % (2**31 - 2)) + 1, "verbose": -9, "maxiter": math.inf}
    if cfg.popsize is not None:
        options["popsize"] = cfg.popsize
    es = cma.CMAEvolutionStrategy(np.zeros(K * s), cfg.sigma0, options)

    def means(y: np.ndarray) -> np.ndarray:  # whitened coordinates -> means
        return origin + np.einsum("kij,kj->ki", factor, np.asarray(y).reshape(K, s))

    while not run.done:
        ys = es.ask()
        n = run.budget(len(ys))
        if n < len(ys):  # the budget ends inside a generation: score what it allows, then stop
            run.score(np.stack([means(y) for y in ys[:n]]))
            return
        rewards = run.score(np.stack([means(y) for y in ys]))
        es.tell(ys, (-rewards).tolist())
        if run.moved(means(es.mean)):
            return


def search(
    task: Task,
    config: Any,
    method: str,
    settings: MethodConfig | None = None,
    seed: int = 0,
    learner: int = 0,
    on_trials: Callable[[int], None] | None = None,
) -> LearningResult:
    """One black-box learner (``method`` "pibb", "power" or "cmaes") on ``task``.

    ``config`` (a :class:`~reachrl.NACConfig`) gives what the methods share
    with the NAC: mode, stop, success test, budget, reward weights and the
    exploration. ``settings`` is the method's own (default: its defaults).

    Returns
    -------
    LearningResult
    """
    settings = check_method(method, config, settings)
    run = _Run(task, config, on_trials)
    factor = exploration_factor(task, config)
    if not run.done:
        if isinstance(settings, PIBBConfig):
            _pibb(run, _rng(seed, learner), settings, factor)
        elif isinstance(settings, PoWERConfig):
            _power(run, _rng(seed, learner), settings, factor)
        else:
            _cmaes(run, seed, learner, settings, factor)
    return run.result(seed, learner)


def search_many(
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
    """Black-box learners one after another, each scoring a generation's
    samples in parallel on the core's pool; results in input order.

    Returns
    -------
    list of LearningResult

    Raises
    ------
    reachrl.Interrupted
        On Ctrl-C, with the results of the learners that finished.
    """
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
