"""One learner's result per file, written as it finishes: what makes the
experiments and ``reachrl learn`` resumable."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json
from .result import LearningResult

#: One learner's stored result: the arrays of ``LearningResult.to_arrays``.
Record = dict[str, np.ndarray]


class RunStore:
    """One learner result per ``.npz`` file under ``directory``.

    ``marker`` (a path and its JSON content) records what produced the
    results; it is written just before the first result, so a command that
    fails before any learner finishes leaves nothing that would refuse its
    corrected rerun.
    """

    def __init__(self, directory: str | os.PathLike[str], marker: tuple[Path, dict[str, Any]] | None = None) -> None:
        self.directory = Path(directory)
        self.marker = marker

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def has(self, key: str) -> bool:
        return self.path(key).is_file()

    def save(self, key: str, result: LearningResult) -> None:
        """Store every field of ``result`` (atomically)."""
        if self.marker is not None and not self.marker[0].exists():
            write_json(*self.marker)
        result.save(self.path(key))

    def load(self, key: str) -> dict[str, np.ndarray]:
        with np.load(self.path(key)) as z:
            return {k: z[k] for k in z.files}
