"""Argument checking for array and count inputs: one place that turns
"whatever the user passed" into a contiguous float64 array of the expected
shape, or a whole number in its range, or raises a ``ValueError`` that names
the argument and what it expected."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Float = NDArray[np.float64]


def as_count(value: Any, name: str, lowest: int, highest: int, what: str = "a whole number") -> int:
    """Return ``value`` as an int in [lowest, highest]; booleans and floats
    (even integral ones) are refused, naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not lowest <= value <= highest:
        raise ValueError(f"{name} must be {what} from {lowest} to {highest}, got {value!r}")
    return int(value)


def as_array(value: Any, name: str, shape: tuple[int | None, ...]) -> Float:
    """Return ``value`` as a C-contiguous, finite float64 array of ``shape``.

    ``None`` in ``shape`` accepts any length along that axis.
    """
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape {_fmt(shape)}: {exc}") from None
    if arr.ndim != len(shape) or any(e is not None and e != a for e, a in zip(shape, arr.shape)):
        raise ValueError(f"{name} must have shape {_fmt(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name}{list(bad)} is not finite ({arr[bad]})")
    return arr


def _fmt(shape: tuple[int | None, ...]) -> str:
    inner = ", ".join("n" if e is None else str(e) for e in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"
