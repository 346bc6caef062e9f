"""Figures for docs/distributed.md: what a Dask chunk costs, and one sweep run
by plain threads, a 1-process local cluster and a 2-process local cluster.

    python benches/dask_sweep.py

Needs ``pip install 'reachrl[dask]'``. Cluster start-up is timed apart from
the sweeps. Every variant's results are checked to equal the threaded run's.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from reachrl import NACConfig, Scene, learn_many
from reachrl.learning.distributed import connect
from reachrl.paper import tasks

#: Learners solved at trial 1, one a chunk: such a chunk is almost all overhead.
CHUNKS = 40


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main() -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    box = tasks.box_task()
    free = box.__class__(box.basis, box.start, box.goal, box.ds, box.robot, Scene([]), name="free")
    # A sweep: the box task (ds+rl) from the 8 lowest Fig 9 starts, 6 runs each.
    sweep = [tasks.box_task(start=s) for s in tasks.box_starts()[:8]]
    sweep_tasks = [t for t in sweep for _ in range(6)]
    ids = list(range(len(sweep_tasks)))
    cfg = NACConfig()

    t_local, ref = timed(lambda: learn_many(sweep_tasks, cfg, learners=ids, threads=2, progress=False))
    print(f"sweep of {len(ids)} learners, {sum(r.trials for r in ref)} trials")
    print(f"  threads=2 on this machine:        {t_local:6.2f} s")
    for n in (1, 2):
        t_up, client = timed(lambda n=n: connect(f"local:{n}"))
        try:
            t, got = timed(lambda c=client: learn_many(sweep_tasks, cfg, learners=ids, progress=False, executor=c))
            assert all(np.array_equal(a.rewards, b.rewards) for a, b in zip(ref, got, strict=True))
            print(f"  Dask local:{n} ({n} process{'es' if n > 1 else ''}):      {t:6.2f} s  (cluster start {t_up:.1f} s)")
            if n == 1:
                t_plain, _ = timed(lambda: learn_many(free, cfg, runs=CHUNKS, threads=1, progress=False))
                t_chunks, _ = timed(lambda c=client: learn_many(free, cfg, runs=CHUNKS, progress=False, executor=c, chunk_size=1))
                per_chunk = 1e3 * (t_chunks - t_plain) / CHUNKS
                print(f"  overhead per chunk (local:1, {CHUNKS} one-learner chunks): {per_chunk:.1f} ms")
        finally:
            client.close()
            client.cluster.close()


if __name__ == "__main__":
    main()
