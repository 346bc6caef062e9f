"""Experiment configuration in TOML (read with the standard library's
``tomllib``), every field validated.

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
from pathlib import Path
from typing import Any, TypeVar

from ._defaults import DEFAULTS, OPTIONS
from .catalogue import TaskName
from .ds import ContactModel
from .gmr import REG_COVAR
from .nac import NACConfig

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration file or value that cannot be used; the message names the key."""


def _check_type(section: str, name: str, value: Any, expected: Any) -> None:
    ok = {
        int: isinstance(value, int) and not isinstance(value, bool),
        float: isinstance(value, (int, float)) and not isinstance(value, bool),
        str: isinstance(value, str),
        bool: isinstance(value, bool),
    }
    if not ok.get(expected, True):
        raise ConfigError(f"[{section}] {name} must be {expected.__name__}, got {type(value).__name__} {value!r}")


def _build(cls: type[T], section: str, data: dict[str, Any]) -> T:
    if not isinstance(data, dict):
        raise ConfigError(f"[{section}] must be a table")
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]  # every T here is a dataclass
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"[{section}] unknown key(s) {unknown}; known keys: {sorted(known)}")
    types = {"int": int, "float": float, "str": str, "bool": bool}
    for name, value in data.items():
        expected = types.get(str(known[name].type).split(" |")[0])
        _check_type(section, name, value, expected)
    try:
        return cls(**data)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(f"[{section}] {exc}") from None


def _positive(section: str, obj: Any, *names: str) -> None:
    for n in names:
        v = getattr(obj, n)
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"[{section}] {n} must be positive, got {v!r}")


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
        _positive("demonstrations", self, "dt", "duration")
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
class DSConfig:
    """The dynamical system's rates (1/s) and contact model (eq 8-14)."""

    alpha: float = DEFAULTS["ds"]["alpha"]
    beta: float = DEFAULTS["ds"]["beta"]
    contact: ContactModel = DEFAULTS["ds"]["contact"]
    gamma_power: float = DEFAULTS["ds"]["gamma_power"]  # eq 11's exponent

    def __post_init__(self) -> None:
        _positive("ds", self, "alpha", "beta", "gamma_power")
        if self.contact not in OPTIONS["contact"]:
            raise ConfigError(f"[ds] contact must be one of {OPTIONS['contact']}, got {self.contact!r}")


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
        _positive("experiment", self, "grid_step")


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


#: Learner settings that are switches.
BOOLEAN_NAC = ("learn_gamma",)
#: Success tests that can be switched off: None in Python, ``false`` in TOML (which has no null).
OPTIONAL_NAC = ("hand_tolerance", "clearance")


def _nac(data: dict[str, Any], base: NACConfig, section: str = "nac") -> NACConfig:
    if not isinstance(data, dict):
        raise ConfigError(f"[{section}] must be a table")
    known = {f.name for f in fields(NACConfig)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"[{section}] unknown key(s) {unknown}; known keys: {sorted(known)}")
    data = dict(data)
    for name, value in data.items():
        if value is False and name in OPTIONAL_NAC:
            data[name] = None
        elif isinstance(value, bool) and name not in BOOLEAN_NAC:
            what = "a number or false (off)" if name in OPTIONAL_NAC else "a number or a string, not a boolean"
            raise ConfigError(f"[{section}] {name} must be {what}, got {value!r}")
    try:
        return replace(base, **data)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"[{section}] {exc}") from None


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
            changes[name] = _build(cls, name, current)
    if "nac" in data:
        changes["nac"] = _nac(data["nac"], base.nac)
    return replace(base, **changes)


def default_config(task: TaskName) -> Config:
    """The shipped defaults of ``task`` ("box" or "chess")."""
    if task not in ("box", "chess"):
        raise ConfigError(f"task must be 'box' or 'chess', got {task!r}")
    text = resources.files("reachrl").joinpath("configs", f"{task}.toml").read_text()
    return merge(Config(task=task), tomllib.loads(text))


def read_toml(path: str | os.PathLike[str], what: str, error: type[ConfigError] = ConfigError) -> dict[str, Any]:
    """The tables of a TOML file; a missing file is a FileNotFoundError
    naming it as ``what``, invalid TOML an ``error``.

    Returns
    -------
    dict
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no {what} {os.fspath(path)!r}")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML: {exc}") from None


def load_config(path: str | os.PathLike[str], task: TaskName | None = None) -> Config:
    """Read a TOML file over the defaults of its task (``task = ...`` in the
    file, else the ``task`` argument, else "box")."""
    data = read_toml(path, "config file")
    name = data.get("task", task or "box")
    return merge(default_config(name), data)
