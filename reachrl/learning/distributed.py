"""Learners on a Dask cluster (``dask.distributed``): the same sweep as a
local ``learn_many``, spread over many machines.

The learners are cut into chunks; each chunk is one Dask task that runs a
local NAC batch (:func:`reachrl.learning.nac.run_many`) in its worker's process (the Rust core with
its own threads, the GIL released, so the worker stays responsive). Every
learner keeps its seed and learner index, so the results are those of a
local run bit for bit, whatever the chunks, the workers or the retries. Dask
re-runs the chunk of a worker that dies on another one; a chunk's results are
taken once, when its future completes, so nothing is lost or counted twice.
"""

from __future__ import annotations

import math
import os
import uuid
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from . import nac
from .result import Interrupted

if TYPE_CHECKING:
    from distributed import Client

    from .nac_config import NACConfig
    from .result import LearningResult
    from .task import Task

INSTALL_HINT = "Dask is an optional dependency of reachrl: pip install 'reachrl[dask]'"


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ImportError(INSTALL_HINT) from None
    return distributed


def connect(address: str, timeout: float = 10.0) -> Client:
    """A client of the scheduler at ``address`` (``tcp://host:port``), or of
    a new local cluster of N worker processes for ``local:N``.

    A local cluster's workers take one Dask thread each; its learners share
    the machine's cores (``threads_for`` gives each chunk its share).

    Returns
    -------
    distributed.Client

    Raises
    ------
    ImportError
        Without Dask, with the command that installs it.
    OSError
        When no scheduler answers at ``address`` within ``timeout`` seconds.
    """
    distributed = _distributed()
    if address.startswith("local:"):
        try:
            n = int(address.split(":", 1)[1])
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"--dask local:N needs a positive number of worker processes, got {address!r}")
        cluster = distributed.LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
        return distributed.Client(cluster)
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in ("tcp", "tls", "ws", "wss", "inproc"):
        raise ValueError(f"--dask {address!r}: reachrl does not connect over {scheme!r} (tcp://host:port, or local:N)")
    try:
        return distributed.Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise OSError(f"no Dask scheduler answered at {address!r} within {timeout:g} s ({exc})") from None
    except (TypeError, ValueError) as exc:
        # tls:// without a security context, and other addresses Dask cannot use
        raise ValueError(f"--dask {address!r}: Dask cannot connect to this address ({type(exc).__name__}: {exc})") from None


def threads_for(client: Client) -> int:
    """Threads a chunk's learners may use: the worker machine's cores shared
    by the workers that run on it (1 when the cluster cannot tell)."""
    info = client.scheduler_info().get("workers", {})
    hosts: dict[str, int] = {}
    for w in info.values():
        host = str(w.get("host", ""))
        hosts[host] = hosts.get(host, 0) + 1
    per_host = max(hosts.values()) if hosts else 1
    return max(1, (os.cpu_count() or 1) // per_host)


def chunks(n: int, workers: int, chunk_size: int | None = None) -> list[range]:
    """Learner index ranges of about ``chunk_size`` learners (default: four
    chunks a worker, so a slow chunk does not leave the others idle at the
    end, and a chunk's overhead is paid rarely).

    Returns
    -------
    list of range
    """
    if chunk_size is None:
        chunk_size = max(1, math.ceil(n / (4 * max(1, workers))))
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    return [range(i, min(n, i + chunk_size)) for i in range(0, n, chunk_size)]


def run_chunk(
    indices: Sequence[int],
    tasks: Sequence[Task],
    configs: Sequence[NACConfig],
    seeds: Sequence[int],
    learners: Sequence[int],
    threads: int | None,
    cancel: str | None = None,
) -> list[tuple[int, LearningResult]]:
    """One chunk, on a worker: the learners ``indices`` of a sweep, run by a
    local NAC batch, which stops when the sweep's Dask ``Event`` named
    ``cancel`` is set (Dask cancels the futures of an interrupted sweep, but
    not a chunk that is already running). A stopped chunk returns the
    learners it finished.

    Returns
    -------
    list of (index, LearningResult)
    """
    should_stop = None
    if cancel is not None:
        should_stop = _distributed().Event(cancel).is_set
    try:
        results = nac.run_many(tasks, configs, seeds, learners, threads, should_stop=should_stop)
    except Interrupted as stopped:
        return [(i, r) for i, r in zip(indices, stopped.results, strict=True) if r is not None]
    return list(zip(indices, results, strict=True))


def run(
    client: Client,
    tasks: Sequence[Task],
    configs: Sequence[NACConfig],
    seeds: Sequence[int],
    learners: Sequence[int],
    *,
    chunk_size: int | None,
    threads: int | None,
    progress: bool,
    description: str,
    on_result: Callable[[int, LearningResult], None] | None,
) -> list[LearningResult | None]:
    """Run the learners on ``client``'s cluster; results in input order
    (None for learners not finished when interrupted).

    Returns
    -------
    list of LearningResult or None

    Raises
    ------
    reachrl.Interrupted
        On Ctrl-C, after cancelling the chunks not finished, with the results
        of those that were.
    """
    distributed = _distributed()

    n = len(tasks)
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    threads = threads_for(client) if threads is None else threads
    cancel = f"reachrl-cancel-{uuid.uuid4().hex}"
    stop = distributed.Event(cancel, client=client)
    futures = []
    for r in chunks(n, workers, chunk_size):
        idx = list(r)
        futures.append(
            client.submit(
                run_chunk,
                idx,
                [tasks[i] for i in idx],
                [configs[i] for i in idx],
                [seeds[i] for i in idx],
                [learners[i] for i in idx],
                threads,
                cancel,
                pure=False,
            )
        )
    results: list[LearningResult | None] = [None] * n
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, desc=description, unit="learner", leave=False)
    try:
        for future in distributed.as_completed(futures):
            for i, result in future.result():
                results[i] = result
                if on_result is not None:
                    on_result(i, result)
            if bar is not None:
                bar.n = sum(r is not None for r in results)
                bar.refresh()
    except KeyboardInterrupt:
        stop.set()  # the running chunks stop too, not only the queued ones
        client.cancel(futures)
        raise Interrupted(results) from None
    except BaseException:
        stop.set()  # e.g. on_result failed: stop the rest, then report it
        client.cancel(futures)
        raise
    finally:
        if bar is not None:
            bar.close()
    return results
