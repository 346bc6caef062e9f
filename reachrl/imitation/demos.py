"""Demonstrated movements (paper section 2.1): joint-angle trajectories sampled
every ``dt``, time-normalised to a common duration, and their velocities, the
training data of the Gaussian mixture model."""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import Float
from .._io import read_bounded, read_npz, write_npz

FORMAT_VERSION = 1
#: The largest demonstration CSV read, bytes (a minute of 1 kHz joint states of 7 joints is about 10 MB).
MAX_CSV_BYTES = 512 << 20


class Demonstrations:
    """A set of demonstrations of one movement.

    Parameters
    ----------
    trajectories : sequence of (n_i, s) array_like
        Joint angles of each demonstration, one row per sample. Lengths may
        differ; the number of joints ``s`` may not.
    dt : float
        Sampling period in seconds, shared by all demonstrations.
    joint_names : sequence of str, optional
        Names of the ``s`` joints (used in files and plots).
    """

    def __init__(self, trajectories: Sequence[ArrayLike], dt: float, joint_names: Sequence[str] | None = None) -> None:
        dt = float(dt)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive and finite, got {dt}")
        if len(trajectories) == 0:
            raise ValueError("at least one demonstration is needed")
        arrays: list[Float] = []
        for i, traj in enumerate(trajectories):
            try:
                a = np.array(traj, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"demonstration {i} is not a numeric (n, s) array (ragged rows?): {exc}") from None
            if a.ndim == 1:
                a = a[:, None]
            if a.ndim != 2:
                raise ValueError(f"demonstration {i} must be an (n, s) array, got shape {a.shape}")
            if a.shape[0] < 2:
                raise ValueError(f"demonstration {i} has {a.shape[0]} sample(s); at least 2 are needed")
            if arrays and a.shape[1] != arrays[0].shape[1]:
                raise ValueError(f"demonstration {i} has {a.shape[1]} joints but demonstration 0 has {arrays[0].shape[1]}")
            bad = np.argwhere(~np.isfinite(a))
            if len(bad):
                r, c = bad[0]
                raise ValueError(f"demonstration {i} has a non-finite value at sample {r}, joint {c}: {a[r, c]}")
            arrays.append(a)
        s = arrays[0].shape[1]
        if joint_names is not None and len(joint_names) != s:
            raise ValueError(f"joint_names has {len(joint_names)} names for {s} joints")
        self.trajectories: list[Float] = arrays
        self.dt = dt
        self.joint_names = list(joint_names) if joint_names is not None else [f"q{j + 1}" for j in range(s)]

    # -- description ---------------------------------------------------------
    def __len__(self) -> int:
        return len(self.trajectories)

    def __repr__(self) -> str:
        return f"Demonstrations({len(self)} demos, {self.dof} joints, dt={self.dt}, T~{self.mean_duration:.3g} s)"

    @property
    def dof(self) -> int:
        """Number of joints ``s``."""
        return self.trajectories[0].shape[1]

    @property
    def durations(self) -> Float:
        """Duration of each demonstration, ``(n_i - 1) dt``."""
        return np.array([(len(t) - 1) * self.dt for t in self.trajectories])

    @property
    def mean_duration(self) -> float:
        """The default common duration T."""
        return float(self.durations.mean())

    def n_samples(self, duration: float | None = None) -> int:
        """``N = round(T / dt) + 1`` samples of a normalised demonstration."""
        T = self.mean_duration if duration is None else float(duration)
        return int(round(T / self.dt)) + 1

    # -- time normalisation --------------------------------------------------
    def normalized(self, duration: float | None = None) -> Float:
        """All demonstrations resampled to ``N`` samples over the common
        duration ``T`` (default: the mean duration) by linear interpolation on
        normalised time. Shape ``(n_demos, N, s)``."""
        T = self.mean_duration if duration is None else float(duration)
        if not (np.isfinite(T) and T > 0):
            raise ValueError(f"duration must be positive, got {T}")
        N = self.n_samples(T)
        grid = np.linspace(0.0, 1.0, N)
        out = np.empty((len(self), N, self.dof))
        for d, traj in enumerate(self.trajectories):
            src = np.linspace(0.0, 1.0, len(traj))
            for j in range(self.dof):
                out[d, :, j] = np.interp(grid, src, traj[:, j])
        return out

    def times(self, duration: float | None = None) -> Float:
        """The common time grid ``n * dt``, shape (N,)."""
        return np.arange(self.n_samples(duration), dtype=np.float64) * self.dt

    def velocities(self, duration: float | None = None) -> Float:
        """Joint velocities of the normalised demonstrations by
        ``numpy.gradient`` along time, shape ``(n_demos, N, s)``."""
        return np.gradient(self.normalized(duration), self.dt, axis=1)

    def training_data(self, duration: float | None = None) -> Float:
        """Rows ``[t, xi_dot_1 .. xi_dot_s]`` of all demonstrations: the data
        the GMM is fitted on, shape ``(n_demos * N, 1 + s)``."""
        v = self.velocities(duration)
        t = self.times(duration)
        return np.concatenate([np.column_stack([t, vd]) for vd in v])

    def mean_start(self) -> Float:
        """The demonstrated mean start configuration."""
        return np.mean([t[0] for t in self.trajectories], axis=0)

    def mean_goal(self) -> Float:
        """The demonstrated mean goal configuration (last samples)."""
        return np.mean([t[-1] for t in self.trajectories], axis=0)

    # -- files ---------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``.npz`` (lossless) or ``.csv`` (columns ``demo, t,`` joint
        names), chosen by the suffix; atomically."""
        path = Path(path)
        if path.suffix == ".npz":
            arrays = {f"demo_{i:04d}": t for i, t in enumerate(self.trajectories)}
            return write_npz(
                path,
                format_version=np.array(FORMAT_VERSION),
                dt=np.array(self.dt),
                joint_names=np.array(self.joint_names),
                **arrays,
            )
        if path.suffix == ".csv":
            tmp = path.with_name(f".{path.name}.tmp")
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["demo", "t", *self.joint_names])
                for i, traj in enumerate(self.trajectories):
                    for n, row in enumerate(traj):
                        w.writerow([i, repr(n * self.dt), *(repr(float(x)) for x in row)])
            os.replace(tmp, path)
            return path
        raise ValueError(f"unknown demonstration file type {path.suffix!r}: use .npz or .csv")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Demonstrations:
        """Read a file written by :meth:`save` (``.npz`` or ``.csv``)."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"no demonstration file {str(path)!r}")
        if path.suffix == ".npz":
            z = read_npz(path, "demonstration file")
            version = int(z["format_version"]) if "format_version" in z else None
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: demonstration format version {version}, this reachrl reads {FORMAT_VERSION}")
            missing = [k for k in ("dt", "joint_names") if k not in z]
            if missing:
                raise ValueError(f"{path}: no {missing} in this demonstration file")
            keys = sorted(k for k in z if k.startswith("demo_"))
            return cls([z[k] for k in keys], float(z["dt"]), [str(n) for n in np.atleast_1d(z["joint_names"])])
        if path.suffix == ".csv":
            return cls._from_csv(path)
        raise ValueError(f"unknown demonstration file type {path.suffix!r}: use .npz or .csv")

    @classmethod
    def _from_csv(cls, path: Path) -> Demonstrations:
        try:
            text = read_bounded(path, "demonstration file", MAX_CSV_BYTES).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        rows = list(csv.reader(io.StringIO(text, newline="")))
        if not rows or rows[0][:2] != ["demo", "t"] or len(rows[0]) < 3:
            raise ValueError(f"{path}: the first line must be 'demo,t,<joint names>'")
        names = rows[0][2:]
        try:
            data = np.array([[float(x) for x in r] for r in rows[1:]])
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None
        if data.ndim != 2 or data.shape[1] != 2 + len(names):
            raise ValueError(f"{path}: every row needs {2 + len(names)} values")
        demos, steps = [], []
        for d in np.unique(data[:, 0]):
            block = data[data[:, 0] == d]
            demos.append(block[:, 2:])
            steps.extend(np.diff(block[:, 1]))
        dts = np.asarray(steps)
        if len(dts) == 0 or dts.min() <= 0 or np.ptp(dts) > 1e-9 * max(1.0, dts.max()):
            raise ValueError(f"{path}: the column t must advance by one constant dt in every demonstration")
        return cls(demos, float(dts.mean()), names)

    @classmethod
    def concatenate(cls, groups: Iterable[Demonstrations]) -> Demonstrations:
        """One set from several sets with the same ``dt`` and joints."""
        groups = list(groups)
        if not groups or any(g.dt != groups[0].dt or g.dof != groups[0].dof for g in groups):
            raise ValueError("demonstration sets to concatenate need the same dt and number of joints")
        return cls([t for g in groups for t in g.trajectories], groups[0].dt, groups[0].joint_names)
