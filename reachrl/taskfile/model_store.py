"""Fit once: a task file's fitted mixture kept on disk under a key of all it
is fitted from (the demonstrations' numbers, the ``[model]`` settings, the
movement's duration, and the versions of reachrl, scikit-learn and NumPy),
so ``check``, ``learn``, ``view`` and a rerun load it instead of running EM
again, and never import scikit-learn for it. A changed demonstration or
setting is another key, so it refits.

The store is ``$REACHRL_CACHE/models`` (default:
``$XDG_CACHE_HOME/reachrl/models``, else ``~/.cache/reachrl/models``); a
store that cannot be written only costs the refit.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from importlib import metadata
from pathlib import Path
from typing import Any

from ..imitation.demos import Demonstrations
from ..imitation.gmr import FORMAT_VERSION, GMR


def store_dir() -> Path:
    """Where fitted models are kept."""
    root = os.environ.get("REACHRL_CACHE")
    if not root:
        root = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "reachrl")
    return Path(root) / "models"


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "none"


def model_key(demos: Demonstrations, settings: dict[str, Any], duration: float) -> str:
    """SHA-256 of everything the fit depends on."""
    h = hashlib.sha256()
    stamp = {
        "settings": settings,
        "duration": repr(float(duration)),
        "dt": repr(float(demos.dt)),
        "joints": list(demos.joint_names or []),
        "format": FORMAT_VERSION,
        "versions": [_version(p) for p in ("reachrl", "scikit-learn", "numpy")],
    }
    h.update(json.dumps(stamp, sort_keys=True).encode())
    for d in demos.trajectories:
        h.update(str(d.shape).encode())
        h.update(d.astype("<f8").tobytes())
    return h.hexdigest()


def load_model(key: str) -> GMR | None:
    """The stored model of ``key``, or None (never stored, or unreadable)."""
    path = store_dir() / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        return GMR.load(path)
    except (OSError, ValueError, KeyError) as exc:
        warnings.warn(f"the stored model {path} does not read back ({exc}); fitting again", stacklevel=2)
        return None


def store_model(key: str, model: GMR) -> None:
    """Keep ``model`` under ``key`` (atomically); a store that cannot be
    written is skipped with a warning."""
    try:
        model.save(store_dir() / f"{key}.npz")
    except OSError as exc:
        warnings.warn(f"cannot keep the fitted model in {store_dir()} ({exc}); it will be fitted again", stacklevel=2)
