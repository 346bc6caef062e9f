"""Settings in TOML files, read with the standard library's ``tomllib``
and validated key by key: the reader, the error every file kind raises, and
the tables that both the paper's configuration files and task files have
(``[ds]``, the learner's table). Every message names the table and key."""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, TypeVar

from .._defaults import DEFAULTS, OPTIONS
from .._io import read_bounded
from ..learning.nac_config import NACConfig
from ..world.ds import ContactModel

T = TypeVar("T")

#: The largest TOML file read, bytes (ours are kilobytes).
MAX_TOML_BYTES = 4 << 20
#: The most dotted parts a key or table name may have.
MAX_KEY_PARTS = 16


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


def build_table(cls: type[T], section: str, data: dict[str, Any]) -> T:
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


def require_positive(section: str, obj: Any, *names: str) -> None:
    for n in names:
        v = getattr(obj, n)
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"[{section}] {n} must be positive, got {v!r}")


@dataclass(frozen=True)
class DSConfig:
    """The dynamical system's rates (1/s) and contact model (eq 8-14)."""

    alpha: float = DEFAULTS["ds"]["alpha"]
    beta: float = DEFAULTS["ds"]["beta"]
    contact: ContactModel = DEFAULTS["ds"]["contact"]
    gamma_power: float = DEFAULTS["ds"]["gamma_power"]  # eq 11's exponent

    def __post_init__(self) -> None:
        require_positive("ds", self, "alpha", "beta", "gamma_power")
        if self.contact not in OPTIONS["contact"]:
            raise ConfigError(f"[ds] contact must be one of {OPTIONS['contact']}, got {self.contact!r}")


#: Learner settings that are switches.
BOOLEAN_NAC = ("learn_gamma", "settle")
#: Success tests that can be switched off: None in Python, ``false`` in TOML (which has no null).
OPTIONAL_NAC = ("hand_tolerance", "clearance")


def _expected(name: str) -> str:
    """What the learner's key ``name`` takes, in words (never a boolean)."""
    default = getattr(NACConfig(), name)
    if isinstance(default, str):
        return f"one of the names {OPTIONS.get(name, [default])}"
    return "an integer" if isinstance(default, int) else "a number"


def nac_table(data: dict[str, Any], base: NACConfig, section: str = "nac") -> NACConfig:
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
            what = "a number or false (off)" if name in OPTIONAL_NAC else _expected(name)
            raise ConfigError(f"[{section}] {name} must be {what}, got {value!r}")
    try:
        return replace(base, **data)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"[{section}] {exc}") from None


def read_toml(path: str | os.PathLike[str], what: str, error: type[ConfigError] = ConfigError) -> dict[str, Any]:
    """The tables of a TOML file; a missing file is a FileNotFoundError
    naming it as ``what``, invalid TOML an ``error``.

    Returns
    -------
    dict
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no {what} {os.fspath(path)!r}")
    try:
        text = read_bounded(p, what, MAX_TOML_BYTES).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:
        raise error(str(exc)) from None
    deep = _deepest_key(text)
    if deep > MAX_KEY_PARTS:
        raise error(f"{p}: a key or table name of {deep} dotted parts; at most {MAX_KEY_PARTS}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{p}: values nested too deeply to read") from None


def _deepest_key(text: str) -> int:
    """The most dotted parts of a key or table name on any line: the part
    before ``=`` or inside ``[...]`` at the start of a line. (tomllib takes
    time quadratic in them; no table of ours nests deeper than three.)
    Strings with dots in values do not count; a quoted key with dots
    counts more parts than it has, which only errs toward refusing keys
    no reachrl file has."""
    deepest = 0
    for line in text.splitlines():
        line = line.strip()
        key = line.strip("[]") if line.startswith("[") else line.split("=", 1)[0] if "=" in line else ""
        deepest = max(deepest, key.count(".") + 1 if key else 0)
    return deepest
