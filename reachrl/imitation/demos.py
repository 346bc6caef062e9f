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


def read_table(path: str | os.PathLike[str]) -> tuple[list[str], list[tuple[str, Float, Float, np.ndarray]]]:
    """A demonstration CSV's columns: the header names ``demo``, ``t`` and
    the others (joints, or hand-pose coordinates) in any order.

    Returns
    -------
    names : list of str
        The columns besides ``demo`` and ``t``, in the file's order.
    blocks : list of (demo, times, values, lines)
        Each demonstration's id, its rows' times ``(n,)`` and values
        ``(n, len(names))``, and the file's line numbers of its rows, in the
        order the ids first appear.

    Raises
    ------
    ValueError
        Naming the file, line and column of anything not a number.
    """
    path = Path(path)
    try:
        text = read_bounded(path, "demonstration file", MAX_CSV_BYTES).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    rows = list(csv.reader(io.StringIO(text, newline="")))
    header = [h.strip() for h in rows[0]] if rows else []
    if "demo" not in header or "t" not in header or len(header) < 3:
        raise ValueError(f"{path}: the first line must name the columns demo, t and one per joint, got {header}")
    duplicated = sorted({h for h in header if header.count(h) > 1})
    if duplicated:
        raise ValueError(f"{path}: column(s) {duplicated} named more than once")
    names = [h for h in header if h not in ("demo", "t")]
    cols = [header.index("t"), *(header.index(n) for n in names)]
    i_demo = header.index("demo")
    ids: list[str] = []
    data = np.empty((len(rows) - 1, len(cols)))
    for r, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError(f"{path}: line {r + 2} has {len(row)} values, the header {len(header)}")
        ids.append(row[i_demo].strip())
        for c, k in enumerate(cols):
            try:
                data[r, c] = float(row[k])
            except ValueError:
                raise ValueError(f"{path}: line {r + 2}, column {header[k]}: {row[k]!r} is not a number") from None
    if not ids:
        raise ValueError(f"{path}: no rows after the header")
    order: dict[str, list[int]] = {}
    for r, d in enumerate(ids):
        order.setdefault(d, []).append(r)
    blocks = [(d, data[idx, 0], data[idx, 1:], np.asarray(idx) + 2) for d, idx in order.items()]
    return names, blocks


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
        names, blocks = read_table(path)
        ref: float | None = None
        for d, t, _, lines in blocks:
            bad = np.flatnonzero(~np.isfinite(t))
            if len(bad):
                raise ValueError(f"{path}: demonstration {d}, line {lines[bad[0]]}: t = {t[bad[0]]} is not a finite number")
            steps = np.diff(t)
            if len(steps) == 0:
                continue  # refused below, as a demonstration of one sample
            ref = float(steps[0]) if ref is None else ref
            off = np.flatnonzero(~(np.abs(steps - ref) <= 1e-9 * max(1.0, abs(ref))))
            if not ref > 0 or len(off):
                i = int(off[0]) if len(off) else 0
                raise ValueError(
                    f"{path}: demonstration {d}, line {lines[i + 1]}: t advances by {steps[i]:.6g} s where the first "
                    f"step is {ref:.6g} s: not sampled at one constant dt. A recording is resampled by "
                    "reachrl.Recording.from_csv(path).resample() (a task file's [demonstrations] does it)"
                )
        if ref is None:
            raise ValueError(f"{path}: no demonstration has two samples")
        return cls([q for _, _, q, _ in blocks], ref, names)

    @classmethod
    def concatenate(cls, groups: Iterable[Demonstrations]) -> Demonstrations:
        """One set from several sets with the same ``dt`` and joints."""
        groups = list(groups)
        if not groups or any(g.dt != groups[0].dt or g.dof != groups[0].dof for g in groups):
            raise ValueError("demonstration sets to concatenate need the same dt and number of joints")
        return cls([t for g in groups for t in g.trajectories], groups[0].dt, groups[0].joint_names)
