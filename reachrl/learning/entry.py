"""The one entry to learning: :func:`learn` runs one learner and
:func:`learn_many` a batch, choosing the method (the paper's NAC, or PI-BB,
PoWER and CMA-ES over the same means, rollouts and reward) and the executor
(the core's thread pool, or a Dask cluster). Every argument is checked here;
the methods and executors below take checked lists.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._arrays import as_count
from . import distributed, nac, policy_search
from .nac_config import NACConfig
from .policy_search import Method, MethodConfig
from .result import LearningResult
from .task import Task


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
    race: int | None = None,
    threads: int | None = None,
) -> LearningResult:
    """Run one learner on ``task`` with the GIL released.

    Randomness comes from per-trial streams seeded by ``(seed, learner,
    trial)``: the same arguments give the same result bit for bit.

    ``method`` is the paper's episodic Natural Actor-Critic ("nac") or a
    black-box policy search over the same means, rollouts, reward and
    success test ("pibb", "power", "cmaes"; see :mod:`reachrl.learning.policy_search`),
    configured by ``settings`` (its ``PIBBConfig``, ``PoWERConfig`` or
    ``CMAESConfig``; default: the method's defaults).

    With ``race=N`` (NAC only), learners ``learner .. learner + N - 1`` run
    in parallel on ``threads`` threads (None: all cores) and each stops once
    it can no longer be the first to succeed; the result is the success of
    fewest trials, ties to the lowest learner index, so it does not depend
    on the threads or their timing: the quickest way to a clear path.
    Without a success, the learner ending nearest the goal.

    A NAC learner also runs its next trials ahead on the threads a race
    leaves free (one learner: all but its own, up to four lanes), as if
    the means did not move; a trial run ahead of an update is dropped and
    run again, so the result is the same on any number of threads. The
    black-box methods score each generation on the core's pool and warn
    that ``threads`` is not theirs.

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
    if threads is not None:
        threads = as_count(threads, "threads", 1, 4096, what="None or a number of threads")
    if race is not None:
        race = as_count(race, "race", 1, 100_000, what="a number of learners")
        if method != "nac" or settings is not None:
            raise ValueError("race runs NAC learners; the black-box methods run one learner each")
        if learner + race > 2**32:
            raise ValueError(f"a race numbers its learners below 2**32; learner {learner} + race {race} is beyond")
        return nac.race(task, config, seed, list(range(learner, learner + race)), threads)
    if method != "nac":
        if threads is not None:
            warnings.warn(
                f"threads applies to the NAC's learners; {method} scores each generation on the core's pool "
                "(all cores, or RAYON_NUM_THREADS)",
                stacklevel=2,
            )
        return policy_search.search(task, config, method, settings, seed, learner)
    if settings is not None:
        raise ValueError("settings are for the black-box methods; the NAC's are its NACConfig")
    return nac.run(task, config, seed, learner, threads)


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
            warnings.warn(
                f"threads applies to the NAC's batch; {method} scores each generation on the core's pool "
                "(all cores, or RAYON_NUM_THREADS)",
                stacklevel=2,
            )
        return policy_search.search_many(task_list, cfg_list, seed_list, ids, method, settings, progress, description, on_result)
    if threads is not None:
        threads = as_count(threads, "threads", 1, 4096, what="None or a number of threads")
    if executor is not None:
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
    return nac.run_many(task_list, cfg_list, seed_list, ids, threads, progress, description, on_result)
