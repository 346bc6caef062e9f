"""The paper's experiments by name: what each runs and shows, how one is
run into a folder (and resumed there), and how a folder's settings are read
back to look at its results again."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from types import ModuleType
from typing import Any

from ..._io import read_json, write_json
from ...learning.task import Task
from ..catalogue import EXPERIMENT_TASKS, TaskName
from ..config import Config, default_config, merge
from . import chess, clearance, convergence, fig7, fig8, late_obstacle, optimisers, sweeps, variants
from .framework import Settings

Runner = Callable[[Settings], dict[str, Any]]

#: Experiment name -> (the function that runs it, the module whose ``scenarios`` a view shows).
_PARTS: dict[str, tuple[Runner, ModuleType]] = {
    "fig7": (fig7.fig7, fig7),
    "fig8": (fig8.fig8, fig8),
    "fig9": (sweeps.fig9, sweeps),
    "fig15": (sweeps.fig15, sweeps),
    "fig13": (chess.chess_sweep, chess),
    "variants": (variants.variants, variants),
    "clearance": (clearance.clearance, clearance),
    "convergence": (convergence.convergence, convergence),
    "optimisers": (optimisers.optimisers, optimisers),
    "late-obstacle": (late_obstacle.late_obstacle, late_obstacle),
}

#: Experiment name -> (its task, the function that runs it), in report order.
EXPERIMENTS: dict[str, tuple[TaskName, Runner]] = {name: (task, _PARTS[name][0]) for name, task in EXPERIMENT_TASKS.items()}


def run(name: str, out: str | os.PathLike[str], config: Config | None = None, **kw: Any) -> dict[str, Any]:
    """Run experiment ``name`` (a key of :data:`EXPERIMENTS`, or "all")
    writing under ``out``; ``config`` defaults to the task's shipped one.
    Keyword arguments go to :class:`Settings` (seed, threads, runs, quick,
    progress)."""
    if name == "all":
        t0 = time.perf_counter()
        parts = {
            n: run(n, Path(out) / n, config if config is None or config.task == EXPERIMENTS[n][0] else None, **kw)
            for n in EXPERIMENTS
        }
        summary = {
            "experiment": "all",
            "wall_time_s": time.perf_counter() - t0,
            "parts": {n: p["wall_time_s"] for n, p in parts.items()},
        }
        write_json(Path(out) / "summary.json", summary)
        return summary
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {sorted([*EXPERIMENTS, 'all'])}")
    task_name, fn = EXPERIMENTS[name]
    cfg = default_config(task_name) if config is None else config
    if cfg.task != task_name:
        raise ValueError(f"experiment {name} runs the {task_name} task but the config is for {cfg.task!r}")
    settings = Settings(config=cfg, out=Path(out), **kw)
    return fn(_claim(settings, name))


def scenarios(name: str, s: Settings) -> dict[str, tuple[Task, str]]:
    """What a view of experiment ``name`` can show: label -> (its task, the
    key of its first learner's result). Sweeps give their selected starts
    (the paper's figures' six), Fig 8 every usable plate position, the
    comparisons one scenario per rule."""
    if name not in _PARTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {sorted(EXPERIMENTS)}")
    found: dict[str, tuple[Task, str]] = _PARTS[name][1].scenarios(s)
    return found


def stored_settings(out: str | os.PathLike[str]) -> tuple[str, Settings]:
    """The experiment name and settings that wrote the results in ``out``
    (its ``settings.json``), to look at them again.

    Returns
    -------
    (str, Settings)
    """
    path = Path(out) / "settings.json"
    marker = read_json(path)
    kinds = {"experiment": str, "seed": int, "quick": bool, "config": dict}
    if not isinstance(marker, dict) or any(not isinstance(marker.get(k), t) for k, t in kinds.items()):
        raise ValueError(f"{path}: not the settings of an experiment (expected {sorted(kinds)})")
    if marker["experiment"] not in EXPERIMENTS or not (marker.get("runs") is None or isinstance(marker["runs"], int)):
        raise ValueError(f"{path}: unknown experiment {marker['experiment']!r} or runs {marker.get('runs')!r}")
    data = dict(marker["config"])
    base = default_config(data["task"]) if data.get("task") in ("box", "chess") else Config()
    config = merge(base, data)
    return marker["experiment"], Settings(
        config=config, out=Path(out), seed=marker["seed"], quick=marker["quick"], runs=marker["runs"]
    )


def _claim(s: Settings, name: str) -> Settings:
    """What produced the results in ``s.out``, as the marker its store
    writes with the first result; refuse to mix in results of other
    settings (resuming needs the same ones)."""
    marker = s.out / "settings.json"
    mine = {"experiment": name, "seed": s.seed, "quick": s.quick, "runs": s.runs, "config": _jsonable_config(s.config)}
    if marker.exists() and read_json(marker) != mine:
        raise ValueError(f"{s.out} holds results of other settings ({marker}); resume with the same ones or choose another --out")
    return replace(s, marker=(marker, mine))


def _jsonable_config(c: Config) -> dict:
    return json.loads(json.dumps(asdict(c), default=str))


def load_summary(out: str | os.PathLike[str]) -> dict:
    """Read an experiment's ``summary.json``."""
    return read_json(Path(out) / "summary.json")
