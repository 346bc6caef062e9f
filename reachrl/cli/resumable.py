"""What the learning commands share: their learners on this machine or on a
Dask cluster (``--dask``), and Ctrl-C answered with where the finished
learners are and how to resume."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")

#: The exit code of a command stopped by Ctrl-C (128 + SIGINT).
INTERRUPTED = 130


def run_resumably(dask: str | None, out: Path, work: Callable[[Any], T]) -> T | None:
    """``work(executor)`` with the Dask client of ``dask`` (None: this
    machine), closed afterwards; None when Ctrl-C stopped it, after saying
    that the finished learners are kept in ``out``."""
    from ..learning.result import Interrupted

    executor = None
    if dask:
        from ..learning.distributed import connect

        executor = connect(dask)
    try:
        return work(executor)
    except Interrupted as exc:
        print(
            f"reachrl: interrupted ({exc}); finished learners are saved in {out}, run the same command to resume", file=sys.stderr
        )
        return None
    finally:
        if executor is not None:
            executor.close()
