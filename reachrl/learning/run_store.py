"""One learner's result per file, written as it finishes: what makes the
experiments and ``reachrl learn`` resumable."""

from __future__ import annotations

import os
import warnings
import zipfile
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
        """Whether ``key``'s result is stored whole (see :meth:`read`)."""
        return self.read(key) is not None

    def read(self, key: str) -> Record | None:
        """``key``'s stored record, or None when there is none. Results are
        written atomically, so a file that does not read back whole was
        damaged after it was written: it is named in a warning, None is
        returned and its learner runs again."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path) as z:
                return {name: z[name] for name in z.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            warnings.warn(f"{path} is not a whole result ({type(exc).__name__}: {exc}); its learner runs again", stacklevel=2)
            return None

    def save(self, key: str, result: LearningResult) -> None:
        """Store every field of ``result`` (atomically)."""
        if self.marker is not None and not self.marker[0].exists():
            write_json(*self.marker)
        result.save(self.path(key))

    @staticmethod
    def record(result: LearningResult) -> Record:
        """The record :meth:`load` reads back after :meth:`save` of ``result``
        (the same arrays), without the round trip through the file."""
        return {k: np.asarray(v) for k, v in result.to_arrays().items()}
