"""Every default and option name of the package, read once from the Rust
core, which is their one source: the Python classes, the configuration files
and the command line all take them from here."""

from __future__ import annotations

from typing import Any

from . import _core

#: Defaults by section ("nac", "ds", "ik", "ik_posture", "reward") and field.
DEFAULTS: dict[str, dict[str, Any]] = _core.defaults()

#: The names each option takes, the default first.
OPTIONS: dict[str, list[str]] = _core.options()
