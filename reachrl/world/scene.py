"""The world around the arm: blocking obstacles and forbidden volumes, each a
primitive with a pose in the robot's base frame.

Cylinders and capsules run along their local z axis (the URDF convention);
``rpy`` is roll-pitch-yaw in radians, as in URDF ``origin`` tags. Every shape
checks its fields when it is made: a non-finite number or a non-positive size
is refused at the line that writes it, with the field named.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from .._arrays import Float
from .._defaults import DEFAULTS

#: The smallest size, radius or length of a shape, metres (the core's).
MIN_SIZE: float = DEFAULTS["bounds"]["min_size"]

Vec3 = tuple[float, float, float]
BodySpec = tuple[str, str, list[float], Vec3, Vec3]


def rotation(rpy: Sequence[float]) -> np.ndarray:
    """The rotation matrix of URDF roll-pitch-yaw angles, ``Rz(yaw) Ry(pitch) Rx(roll)``.

    Returns
    -------
    (3, 3) array
    """
    r, p, y = rpy
    cz, sz, cy, sy, cx, sx = np.cos(y), np.sin(y), np.cos(p), np.sin(p), np.cos(r), np.sin(r)
    return (
        np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    )


#: The largest coordinate or size of a shape, metres: far beyond any robot's
#: reach, and far below where the squared distances of the collision tests
#: overflow (about 1e154 m, where a NaN distance once read as contact).
MAX_EXTENT: float = 1e6


def _vec3(value: Sequence[float], name: str, bound: float | None = MAX_EXTENT) -> Vec3:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    if bound is not None and np.any(np.abs(arr) > bound):
        raise ValueError(f"{name} must lie within {bound:g} m of the origin, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _positive(value: float, name: str, zero_ok: bool = False) -> float:
    """A size: finite and at least the core's smallest size (or 0 when ``zero_ok``)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (np.isfinite(v) and (v >= MIN_SIZE or (zero_ok and v == 0)) and v <= MAX_EXTENT):
        least = f"0 or at least {MIN_SIZE:g} m" if zero_ok else f"positive (at least {MIN_SIZE:g} m)"
        raise ValueError(f"{name} must be {least}, at most {MAX_EXTENT:g} m and finite, got {value!r}")
    return v


def _set(obj: object, **values: object) -> None:
    for k, v in values.items():
        object.__setattr__(obj, k, v)


@dataclass(frozen=True)
class Box:
    """A box of full edge lengths ``size`` centred at ``center``."""

    center: Sequence[float]
    size: Sequence[float]
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "box"

    def __post_init__(self) -> None:
        size = _vec3(self.size, f"{self.name}: size", bound=None)  # each is checked as a size below
        for s in size:
            _positive(s, f"{self.name}: size")
        _set(self, center=_vec3(self.center, f"{self.name}: center"), size=size, rpy=_vec3(self.rpy, f"{self.name}: rpy"))

    def _spec(self) -> BodySpec:
        return (self.name, "box", list(self.size), _vec3(self.center, ""), _vec3(self.rpy, ""))

    @property
    def half_extents(self) -> np.ndarray:
        """Half the edge lengths."""
        return np.asarray(self.size, dtype=float) / 2


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` centred at ``center``."""

    center: Sequence[float]
    radius: float
    name: str = "sphere"

    def __post_init__(self) -> None:
        _set(self, center=_vec3(self.center, f"{self.name}: center"), radius=_positive(self.radius, f"{self.name}: radius"))

    def _spec(self) -> BodySpec:
        return (self.name, "sphere", [self.radius], _vec3(self.center, ""), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Cylinder:
    """A cylinder of ``radius`` and ``length`` along its local z axis."""

    center: Sequence[float]
    radius: float
    length: float
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "cylinder"

    def __post_init__(self) -> None:
        _set(
            self,
            center=_vec3(self.center, f"{self.name}: center"),
            radius=_positive(self.radius, f"{self.name}: radius"),
            length=_positive(self.length, f"{self.name}: length"),
            rpy=_vec3(self.rpy, f"{self.name}: rpy"),
        )

    def _spec(self) -> BodySpec:
        return (self.name, "cylinder", [self.radius, self.length], _vec3(self.center, ""), _vec3(self.rpy, ""))


@dataclass(frozen=True)
class Capsule:
    """A capsule: a segment of ``length`` along local z, swept by ``radius``
    (``length`` 0 is a sphere)."""

    center: Sequence[float]
    radius: float
    length: float
    rpy: Sequence[float] = (0.0, 0.0, 0.0)
    name: str = "capsule"

    def __post_init__(self) -> None:
        _set(
            self,
            center=_vec3(self.center, f"{self.name}: center"),
            radius=_positive(self.radius, f"{self.name}: radius"),
            length=_positive(self.length, f"{self.name}: length", zero_ok=True),
            rpy=_vec3(self.rpy, f"{self.name}: rpy"),
        )

    def _spec(self) -> BodySpec:
        return (self.name, "capsule", [self.radius, self.length], _vec3(self.center, ""), _vec3(self.rpy, ""))


Shape = Box | Sphere | Cylinder | Capsule


@dataclass(frozen=True)
class Scene:
    """Obstacles that block the arm's links, and forbidden volumes that the
    hand point must not enter (they do not block; the chess task penalises
    them, eq 33-34)."""

    obstacles: Sequence[Shape] = field(default_factory=tuple)
    forbidden: Sequence[Shape] = field(default_factory=tuple)
    _core: _core.Scene = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for group in ("obstacles", "forbidden"):
            items = tuple(getattr(self, group))
            for item in items:
                if not isinstance(item, (Box, Sphere, Cylinder, Capsule)):
                    raise ValueError(f"Scene {group} must be Box, Sphere, Cylinder or Capsule, got {type(item).__name__}")
            _set(self, **{group: items})
        _set(self, _core=_core.Scene([o._spec() for o in self.obstacles], [f._spec() for f in self.forbidden]))

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        return (Scene, (self.obstacles, self.forbidden))

    def with_obstacles(self, *extra: Shape) -> Scene:
        """A copy with more obstacles.

        Returns
        -------
        Scene
        """
        return Scene(tuple(self.obstacles) + tuple(extra), tuple(self.forbidden))

    def in_forbidden(self, point: Sequence[float]) -> bool:
        """Whether a point lies inside a forbidden volume.

        Returns
        -------
        bool
        """
        return bool(self._core.in_forbidden(_vec3(point, "point")))

    def forbidden_distances(self, points: ArrayLike) -> Float:
        """Distance of each point ``(M, 3)`` to each forbidden volume, 0
        inside: an ``(M, n_forbidden)`` array.

        Returns
        -------
        ndarray
        """
        p = np.asarray(points, dtype=np.float64)
        if p.ndim == 1:
            p = p[None, :]
        if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
            raise ValueError(f"points must be a finite (M, 3) array, got shape {p.shape}")
        return self._core.forbidden_distances(p)
