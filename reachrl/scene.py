"""The world around the arm: blocking obstacles and
forbidden volumes, each a primitive with a pose in the robot's base frame.

Cylinders and capsules run along their local z axis (the URDF convention);
``rpy`` is roll-pitch-yaw in radians, as in URDF ``origin`` tags.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence, Union

import numpy as np

from . import _core


def _vec3(value: Sequence[float], name: str) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


@dataclass(frozen=True)
class Box:
    """A box of full edge lengths ``size`` centred at ``center``."""

    center: Sequence[float]
    size: Sequence[float]
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "box"

    def _spec(self) -> tuple[str, str, list[float], tuple[float, ...], tuple[float, ...]]:
        size = _vec3(self.size, f"{self.name}: size")
        for s in size:
            _positive(s, f"{self.name}: size")
        return (self.name, "box", list(size), _vec3(self.center, f"{self.name}: center"), _vec3(self.rpy, f"{self.name}: rpy"))

    @property
    def half_extents(self) -> np.ndarray:
        return np.asarray(self.size, dtype=float) / 2


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` centred at ``center``."""

    center: Sequence[float]
    radius: float
    name: str = "sphere"

    def _spec(self):
        return (self.name, "sphere", [_positive(self.radius, f"{self.name}: radius")], _vec3(self.center, f"{self.name}: center"), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Cylinder:
    """A cylinder of ``radius`` and ``length`` along its local z axis."""

    center: Sequence[float]
    radius: float
    length: float
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "cylinder"

    def _spec(self):
        dims = [_positive(self.radius, f"{self.name}: radius"), _positive(self.length, f"{self.name}: length")]
        return (self.name, "cylinder", dims, _vec3(self.center, f"{self.name}: center"), _vec3(self.rpy, f"{self.name}: rpy"))


@dataclass(frozen=True)
class Capsule:
    """A capsule: a segment of ``length`` along local z, swept by ``radius``."""

    center: Sequence[float]
    radius: float
    length: float
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "capsule"

    def _spec(self):
        radius = _positive(self.radius, f"{self.name}: radius")
        length = float(self.length)
        if not (np.isfinite(length) and length >= 0):
            raise ValueError(f"{self.name}: length must be non-negative and finite, got {self.length!r}")
        return (self.name, "capsule", [radius, length], _vec3(self.center, f"{self.name}: center"), _vec3(self.rpy, f"{self.name}: rpy"))


Shape = Union[Box, Sphere, Cylinder, Capsule]


@dataclass(frozen=True)
class Scene:
    """Obstacles that block the arm's links, and forbidden volumes that the
    hand point must not enter (they do not block; the chess task penalises
    them, eq 33-34)."""

    obstacles: Sequence[Shape] = field(default_factory=tuple)
    forbidden: Sequence[Shape] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        for group in ("obstacles", "forbidden"):
            object.__setattr__(self, group, tuple(getattr(self, group)))
            for item in getattr(self, group):
                if not isinstance(item, (Box, Sphere, Cylinder, Capsule)):
                    raise ValueError(f"Scene {group} must be Box, Sphere, Cylinder or Capsule, got {type(item).__name__}")
        core = _core.Scene([o._spec() for o in self.obstacles], [f._spec() for f in self.forbidden])
        object.__setattr__(self, "_core", core)

    def with_obstacles(self, *extra: Shape) -> "Scene":
        """A copy with more obstacles."""
        return Scene(tuple(self.obstacles) + tuple(extra), tuple(self.forbidden))

    def in_forbidden(self, point: Sequence[float]) -> bool:
        """Whether a point lies inside a forbidden volume."""
        return bool(self._core.in_forbidden(_vec3(point, "point")))
