"""Reading one table of a task file key by key: each value checked for
its type and range, every error naming the file, the table and the key,
and any key left unread refused."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._arrays import Float
from ..settings.toml import ConfigError


class TaskFileError(ConfigError):
    """A task file that cannot be used; the message names the file, the table and the key."""


class Table:
    """One table of a task file, read key by key; what is left unread is an error."""

    def __init__(self, file: Path, name: str, data: Any, label: str | None = None) -> None:
        self.label = f"[{name}]" if label is None else label
        if not isinstance(data, dict):
            raise TaskFileError(f"{file}: {self.label} must be a table, got {type(data).__name__}")
        self.file, self.name, self.data = file, name, dict(data)
        self.read: set[str] = set()

    def error(self, key: str, message: str) -> TaskFileError:
        return TaskFileError(f"{self.file}: {self.label} {key}: {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str) -> Any:
        self.read.add(key)
        return self.data[key]

    def get(self, key: str, kind: type, default: Any = None, required: bool = False) -> Any:
        if key not in self.data:
            if required:
                raise self.error(key, f"missing; expected {kind_name(kind)}")
            return default
        value = self.raw(key)
        ok = (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            if kind is float
            else isinstance(value, int) and not isinstance(value, bool)
            if kind is int
            else isinstance(value, kind)
        )
        if not ok:
            raise self.error(key, f"expected {kind_name(kind)}, got {value!r}")
        return float(value) if kind is float else value

    def positive(self, key: str, default: float | None = None) -> float:
        """A positive number; without ``default`` the key is required."""
        v = self.get(key, float, default, required=default is None)
        if not v > 0:
            raise self.error(key, f"expected a positive number, got {v!r}")
        return float(v)

    def vector(self, key: str, length: int, default: Sequence[float] | None = None, what: str = "") -> Float:
        """A list of ``length`` finite numbers; without ``default`` the key is required."""
        if key not in self.data:
            if default is None:
                raise self.error(key, f"missing; expected a list of {length} numbers{what}")
            return np.asarray(default, dtype=float)
        value = self.raw(key)
        expected = f"a list of {length} numbers{what}"
        if not isinstance(value, list) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
        ):
            raise self.error(key, f"expected {expected}, got {value!r}")
        if len(value) != length:
            raise self.error(key, f"expected {expected}, got {len(value)}: {value!r}")
        return np.asarray(value, dtype=float)

    def path(self, key: str) -> Path:
        """A required file name, relative to the task file's folder."""
        value = self.get(key, str, required=True)
        p = Path(value) if Path(value).is_absolute() else (self.file.parent / value)
        return p.resolve()

    def existing(self, key: str, p: Path, what: str) -> Path:
        if not p.exists():
            raise self.error(key, f"no {what} {str(p)!r}")
        return p

    def finish(self, also: Sequence[str] = ()) -> None:
        unknown = sorted(set(self.data) - self.read - set(also))
        if unknown:
            raise TaskFileError(f"{self.file}: {self.label} unknown key(s) {unknown}")


def kind_name(kind: type) -> str:
    names = {float: "a number", int: "an integer", str: "a string", bool: "true or false", list: "a list", dict: "a table"}
    return names.get(kind, kind.__name__)
