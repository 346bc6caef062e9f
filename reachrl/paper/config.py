"""The configuration of the paper's experiments in TOML, every field
validated (the reader and the shared tables are :mod:`reachrl.settings`).

A file has up to four tables, each optional; a missing key keeps its
default. Each task's defaults ship with the package
(``reachrl/configs/box.toml`` and ``chess.toml``)::

    [demonstrations]   # the synthetic demonstrations and their GMM
    [ds]               # the dynamical system (eq 8-14)
    [nac]              # the learner: every NACConfig field
    [experiment]       # runs per point, sweep sizes
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from typing import Any

from .._defaults import DEFAULTS
from ..imitation.gmr import REG_COVAR
from ..learning.nac_config import NACConfig
from ..settings.toml import ConfigError, DSConfig, build_table, nac_table, read_toml, require_positive
from .catalogue import TaskName


@dataclass(frozen=True)
class DemoConfig:
    """Synthetic demonstrations of the paper's tasks and the GMM fitted to them."""

    count: int = 26  # the paper recorded 26 kinesthetic demonstrations
    seed: int = 0
    dt: float = DEFAULTS["ds"]["dt"]
    duration: float = DEFAULTS["ds"]["duration"]
    duration_jitter: float = 0.1  # relative spread of the durations
    n_components: int = 6  # K; 4 and 8 were worse on the box task
    reg_covar: float = REG_COVAR

    def __post_init__(self) -> None:
        require_positive("demonstrations", self, "dt", "duration")
        if self.count < 2:
            raise ConfigError(f"[demonstrations] count must be at least 2, got {self.count}")
        if self.n_components < 1:
            raise ConfigError(f"[demonstrations] n_components must be at least 1, got {self.n_components}")
        if not (0 <= self.duration_jitter < 0.5):
            raise ConfigError(f"[demonstrations] duration_jitter must lie in [0, 0.5), got {self.duration_jitter}")
        if not (math.isfinite(self.reg_covar) and self.reg_covar >= 0):
            raise ConfigError(f"[demonstrations] reg_covar must be non-negative, got {self.reg_covar}")
        if self.seed < 0:
            raise ConfigError(f"[demonstrations] seed must be non-negative, got {self.seed}")


@dataclass(frozen=True)
class ExperimentConfig:
    """Sizes of the paper's experiments (section 3)."""

    runs: int = 12  # Fig 6/7
    grid: int = 5  # Fig 8: grid x grid obstacle positions
    grid_step: float = 0.01  # Fig 8: metres between positions
    grid_runs: int = 4
    starts: int = 23  # Figs 9-15
    sweep_runs: int = 22  # Figs 9-11, 15 (box)
    chess_runs: int = 11  # Figs 12-14

    def __post_init__(self) -> None:
        for n in ("runs", "grid", "grid_runs", "starts", "sweep_runs", "chess_runs"):
            if getattr(self, n) < 1:
                raise ConfigError(f"[experiment] {n} must be at least 1, got {getattr(self, n)}")
        require_positive("experiment", self, "grid_step")


@dataclass(frozen=True)
class Config:
    """A task's whole configuration."""

    task: TaskName = "box"
    demonstrations: DemoConfig = field(default_factory=DemoConfig)
    ds: DSConfig = field(default_factory=DSConfig)
    nac: NACConfig = field(default_factory=NACConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)

    def replace(self, **changes: Any) -> Config:
        return replace(self, **changes)


SECTIONS = {"demonstrations": DemoConfig, "ds": DSConfig, "experiment": ExperimentConfig}


def merge(base: Config, data: dict[str, Any]) -> Config:
    """``base`` with the tables of ``data`` (a parsed TOML document) applied."""
    top = sorted(set(data) - set(SECTIONS) - {"nac", "task"})
    if top:
        raise ConfigError(f"unknown table(s) {top}; known: {sorted([*SECTIONS, 'nac', 'task'])}")
    changes: dict[str, Any] = {}
    if "task" in data:
        if data["task"] not in ("box", "chess"):
            raise ConfigError(f"task must be 'box' or 'chess', got {data['task']!r}")
        changes["task"] = data["task"]
    for name, cls in SECTIONS.items():
        if name in data:
            current = {f.name: getattr(getattr(base, name), f.name) for f in fields(cls)}
            if not isinstance(data[name], dict):
                raise ConfigError(f"[{name}] must be a table")
            current.update(data[name])
            changes[name] = build_table(cls, name, current)
    if "nac" in data:
        changes["nac"] = nac_table(data["nac"], base.nac)
    return replace(base, **changes)


def default_config(task: TaskName) -> Config:
    """The shipped defaults of ``task`` ("box" or "chess")."""
    if task not in ("box", "chess"):
        raise ConfigError(f"task must be 'box' or 'chess', got {task!r}")
    text = resources.files("reachrl").joinpath("configs", f"{task}.toml").read_text()
    return merge(Config(task=task), tomllib.loads(text))


def load_config(path: str | os.PathLike[str], task: TaskName | None = None) -> Config:
    """Read a TOML file over the defaults of its task (``task = ...`` in the
    file, else the ``task`` argument, else "box")."""
    data = read_toml(path, "config file")
    name = data.get("task", task or "box")
    return merge(default_config(name), data)
