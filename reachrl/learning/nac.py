"""The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
eq 15-32), run by the Rust core: one learner, or a batch of learners in
parallel on the core's rayon pool with the GIL released.

The inputs are checked by :mod:`reachrl.learning.entry`, which chooses this
learner or a black-box one and a local or a Dask executor.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .. import _core
from .nac_config import NACConfig
from .result import Interrupted, LearningResult
from .task import Task


def run(task: Task, config: NACConfig, seed: int, learner: int, threads: int | None = None) -> LearningResult:
    """One NAC learner on ``task``, its random streams seeded by ``(seed, learner, trial)``.
    On ``threads`` threads (None: all cores) it runs its next trials ahead
    on the spare ones, up to four at once; the result is the same.

    Returns
    -------
    LearningResult
    """
    r = _core.learn(task._core(config), config._core(), seed, learner, threads)
    return LearningResult._from_core(r, task, seed, learner)


def race(task: Task, config: NACConfig, seed: int, learners: Sequence[int], threads: int | None) -> LearningResult:
    """NAC learners ``learners`` on ``task`` advanced in parallel, each
    stopping once it can no longer be the first to succeed: the success of
    fewest trials, ties to the lowest learner index (the same whatever the
    threads or timing). Without a success, the learner ending nearest the
    goal.

    Returns
    -------
    LearningResult
    """
    n = len(learners)
    batch = _core.BatchRun(
        [task._core(config)] * n,
        [config._core()] * n,
        [seed] * n,
        list(learners),
        threads,  # beyond one a learner, the spare threads run its trials ahead
        True,
    )
    try:
        while not batch.wait(0.1):
            pass
    except KeyboardInterrupt:
        batch.cancel()
        batch.join()
        raise Interrupted([]) from None
    finished = dict(batch.join())
    winner = batch.winner()
    if winner is None:
        winner = min(finished, key=lambda i: (finished[i].ds_distance, i))
    return LearningResult._from_core(finished[winner], task, seed, learners[winner])


def run_many(
    tasks: Sequence[Task],
    configs: Sequence[NACConfig],
    seeds: Sequence[int],
    learners: Sequence[int],
    threads: int | None,
    progress: bool = False,
    description: str = "learners",
    on_result: Callable[[int, LearningResult], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> list[LearningResult]:
    """NAC learners ``i`` of ``(tasks[i], configs[i], seeds[i], learners[i])``
    in parallel on ``threads`` threads (None: all cores); results in input
    order, ``on_result(i, result)`` as each finishes. ``should_stop``, asked
    about every quarter second, cancels the batch when it answers True (a
    Dask worker's chunk asks its sweep's cancel flag).

    Returns
    -------
    list of LearningResult

    Raises
    ------
    reachrl.Interrupted
        On Ctrl-C, with the results of the learners that finished.
    """
    n = len(tasks)
    if n == 0:
        return []
    batch = _core.BatchRun(
        [t._core(c) for t, c in zip(tasks, configs, strict=True)],
        [c._core() for c in configs],
        list(seeds),
        list(learners),
        threads,  # beyond one a learner, the spare threads run its trials ahead
    )
    results: list[LearningResult | None] = [None] * n

    def collect(pairs: list[tuple[int, _core.LearningResult]]) -> None:
        for i, r in pairs:
            result = LearningResult._from_core(r, tasks[i], seeds[i], learners[i])
            results[i] = result
            if on_result is not None:
                on_result(i, result)

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=description, unit="learner", leave=False)
    polls = 0
    try:
        while not batch.wait(0.1):
            collect(batch.take_finished())
            if bar is not None:
                bar.n = batch.learners_done
                bar.set_postfix(trials=batch.trials_done, refresh=False)
                bar.refresh()
            polls += 1
            if should_stop is not None and polls % 3 == 0 and should_stop():
                raise KeyboardInterrupt
        collect(batch.join())
    except KeyboardInterrupt:
        batch.cancel()
        collect(batch.join())
        raise Interrupted(results) from None
    except BaseException:
        batch.cancel()  # e.g. on_result failed: stop the workers, then report it
        batch.join()
        raise
    finally:
        if bar is not None:
            bar.close()
    return [r for r in results if r is not None]
