"""Recorded demonstrations: joint states as a robot's driver publishes them,
stamped at a rate that jitters, and their resampling to the uniform grid the
paper's time normalisation (section 2.1) starts from.

A :class:`Recording` holds each demonstration's time stamps and samples as
recorded. :meth:`Recording.resample` checks them (refusing, with the
demonstration, row and value named, time that goes backwards, gaps, NaN,
positions outside the joint limits, too few samples and demonstrations whose
ends disagree), interpolates the positions linearly onto a grid of step
``dt``, and trims the rest before and after the movement. Velocities are
then taken on that grid by differentiation, as for any demonstration
(:meth:`Demonstrations.velocities`); docs/design.md says why.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from .._arrays import Float
from .demos import Demonstrations, read_table


@dataclass(frozen=True)
class ResampleOptions:
    """How recorded demonstrations are made uniform.

    Attributes
    ----------
    dt : float
        Step of the uniform grid, seconds (the reproduction's step).
    rest_speed : float
        Joint speed (rad/s, the fastest joint) below which the arm counts as
        at rest: samples at rest before the movement starts and after it
        ends are trimmed, keeping one at each end.
    max_gap : float
        The longest gap between two samples that is bridged by interpolation, s.
    min_samples : int
        The fewest samples a demonstration may have, after trimming.
    max_end_spread : float
        How far (rad, on any joint) a demonstration's start or end may lie
        from the median of all demonstrations' starts or ends.
    limit_margin : float
        How far (rad or m) a sample may lie outside a joint's limits (the
        encoders' resolution) before it is refused; such samples are clamped.
    """

    dt: float = 0.02
    rest_speed: float = 0.02
    max_gap: float = 0.1
    min_samples: int = 5
    max_end_spread: float = 0.5
    limit_margin: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("dt", "rest_speed", "max_gap", "max_end_spread"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if not (isinstance(self.limit_margin, (int, float)) and np.isfinite(self.limit_margin) and self.limit_margin >= 0):
            raise ValueError(f"limit_margin must be a non-negative number, got {self.limit_margin!r}")
        if not (isinstance(self.min_samples, int) and self.min_samples >= 2):
            raise ValueError(f"min_samples must be an integer of at least 2, got {self.min_samples!r}")
        if self.max_gap < self.dt:
            raise ValueError(f"max_gap ({self.max_gap} s) must be at least dt ({self.dt} s)")


@dataclass(frozen=True)
class RecordedDemo:
    """One demonstration as recorded.

    Attributes
    ----------
    times : (n,) ndarray
        Time stamps, seconds.
    positions : (n, s) ndarray
        The joints' values at those times.
    rows : (n,) ndarray of int
        Where each sample came from (the file's line, or the message's index).
    label : str
        How messages name it ("demonstration 2", "teach_03.bag").
    """

    times: Float
    positions: Float
    rows: np.ndarray
    label: str


class Recording:
    """Demonstrations as recorded: time stamps and joint values.

    Parameters
    ----------
    demos : sequence of RecordedDemo
    joint_names : sequence of str
        The names of the columns of every demonstration's positions.
    source : str
        The file (or files) they came from, for messages.
    row_kind : str
        What a row is in the source ("line", "message").
    """

    def __init__(self, demos: Sequence[RecordedDemo], joint_names: Sequence[str], source: str, row_kind: str = "line") -> None:
        if len(demos) == 0:
            raise ValueError(f"{source}: no demonstrations")
        self.demos = list(demos)
        self.joint_names = list(joint_names)
        self.source = source
        self.row_kind = row_kind
        for d in self.demos:
            if d.positions.ndim != 2 or d.positions.shape != (len(d.times), len(self.joint_names)):
                raise ValueError(
                    f"{source}: {d.label}: {d.positions.shape} samples for {len(d.times)} times "
                    f"and {len(self.joint_names)} joints"
                )

    @classmethod
    def from_arrays(
        cls, times: Sequence[ArrayLike], positions: Sequence[ArrayLike], joint_names: Sequence[str], source: str = "arrays"
    ) -> Recording:
        """A recording from each demonstration's time stamps ``(n_i,)`` and samples ``(n_i, s)``."""
        demos = []
        for i, (t, q) in enumerate(zip(times, positions, strict=True)):
            t = np.asarray(t, dtype=float)
            q = np.asarray(q, dtype=float)
            if q.ndim == 1:
                q = q[:, None]
            demos.append(RecordedDemo(t, q, np.arange(len(t)), f"demonstration {i}"))
        return cls(demos, joint_names, source, "sample")

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Recording:
        """Read a CSV whose header names the columns ``demo``, ``t`` and one
        per joint, in any order. Rows of one demonstration need not be
        consecutive in time steps of one size."""
        names, blocks = read_table(path)
        demos = [RecordedDemo(t, q, lines, f"demonstration {d}") for d, t, q, lines in blocks]
        return cls(demos, names, str(path), "line")

    def __len__(self) -> int:
        return len(self.demos)

    def __repr__(self) -> str:
        return f"Recording({len(self)} demos, joints {self.joint_names}, from {self.source})"

    # -- joints ----------------------------------------------------------------
    def select(self, joint_names: Sequence[str]) -> Recording:
        """The same recording with the columns ``joint_names``, in that order
        (e.g. a URDF chain's); other columns are dropped.

        Raises
        ------
        ValueError
            When a joint is not recorded.
        """
        missing = [n for n in joint_names if n not in self.joint_names]
        if missing:
            raise ValueError(
                f"{self.source}: no column for the joint(s) {missing} (recorded: {self.joint_names}); name the columns "
                "as the URDF names the joints, in any order"
            )
        idx = [self.joint_names.index(n) for n in joint_names]
        demos = [RecordedDemo(d.times, d.positions[:, idx], d.rows, d.label) for d in self.demos]
        return Recording(demos, joint_names, self.source, self.row_kind)

    def uniform_step(self, rtol: float = 1e-9) -> float | None:
        """The one sampling step of every demonstration, or None when the
        steps differ (a recording that needs resampling)."""
        steps = np.concatenate([np.diff(d.times) for d in self.demos])
        if len(steps) == 0 or steps.min() <= 0 or np.ptp(steps) > rtol * max(1.0, float(steps.max())):
            return None
        return float(steps.mean())

    def as_demonstrations(
        self, limits: ArrayLike | None = None, options: ResampleOptions | None = None, trim: bool = False
    ) -> Demonstrations:
        """The demonstrations as they are, for a recording sampled at one
        step (:meth:`uniform_step`): checked like :meth:`resample`, neither
        resampled nor trimmed.

        Raises
        ------
        ValueError
            When the steps differ (naming the first sample off the step), or
            for what :meth:`check` refuses.
        """
        step = self.uniform_step()
        if step is None:
            raise ValueError(self._irregular() + "; resample it (Recording.resample, or a task file's [demonstrations])")
        base = options or ResampleOptions()
        options = replace(base, dt=step, max_gap=max(base.max_gap, step))
        self.check(options, limits)
        trajectories = [d.positions for d in self.demos]
        if trim:
            spans = [movement_span(q, step, options.rest_speed) for q in trajectories]
            trajectories = [q[lo : hi + 1] for q, (lo, hi) in zip(trajectories, spans, strict=True)]
        self._check_ends(trajectories, options)
        return Demonstrations(trajectories, step, self.joint_names)

    def _irregular(self) -> str:
        ref: float | None = None
        for d in self.demos:
            steps = np.diff(d.times)
            if len(steps) == 0:
                continue
            ref = float(steps[0]) if ref is None else ref
            off = np.flatnonzero(~(np.abs(steps - ref) <= 1e-9 * max(1.0, abs(ref))))
            if len(off):
                return (
                    f"{self._where(d, int(off[0]) + 1)}: t advances by {steps[off[0]]:.6g} s where the first step is "
                    f"{ref:.6g} s: not sampled at one constant dt"
                )
        return f"{self.source}: not sampled at one constant dt"

    # -- checks ----------------------------------------------------------------
    def _where(self, d: RecordedDemo, i: int) -> str:
        return f"{self.source}: {d.label}, {self.row_kind} {int(d.rows[i])}"

    def check(self, options: ResampleOptions, limits: ArrayLike | None = None) -> None:
        """Refuse what cannot be resampled, naming the demonstration, row and value.

        Raises
        ------
        ValueError
        """
        lim = None if limits is None else np.asarray(limits, dtype=float)
        for d in self.demos:
            if len(d.times) < options.min_samples:
                raise ValueError(
                    f"{self.source}: {d.label} has {len(d.times)} sample(s); at least {options.min_samples} are needed"
                )
            bad = np.flatnonzero(~np.isfinite(d.times))
            if len(bad):
                raise ValueError(f"{self._where(d, bad[0])}: time {d.times[bad[0]]} is not a finite number")
            bad_q = np.argwhere(~np.isfinite(d.positions))
            if len(bad_q):
                i, j = bad_q[0]
                raise ValueError(f"{self._where(d, i)}: joint {self.joint_names[j]} is {d.positions[i, j]}")
            steps = np.diff(d.times)
            back = np.flatnonzero(steps <= 0)
            if len(back):
                i = back[0] + 1
                raise ValueError(
                    f"{self._where(d, i)}: time {d.times[i]!r} s does not advance past the previous sample's {d.times[i - 1]!r} s"
                )
            gap = np.flatnonzero(steps > options.max_gap)
            if len(gap):
                i = gap[0] + 1
                raise ValueError(
                    f"{self._where(d, i)}: a gap of {steps[gap[0]]:.4g} s after t = {d.times[i - 1]:.6g} s "
                    f"(at most max_gap = {options.max_gap} s is bridged)"
                )
            if lim is not None:
                lo, hi = lim[:, 0] - options.limit_margin, lim[:, 1] + options.limit_margin
                out = np.argwhere((d.positions < lo) | (d.positions > hi))
                if len(out):
                    i, j = out[0]
                    raise ValueError(
                        f"{self._where(d, i)}: joint {self.joint_names[j]} = {d.positions[i, j]:.6g} is outside its "
                        f"limits [{lim[j, 0]:.6g}, {lim[j, 1]:.6g}]"
                    )

    # -- resampling ------------------------------------------------------------
    def uniform(self, options: ResampleOptions, limits: ArrayLike | None = None) -> list[tuple[Float, Float]]:
        """Each demonstration on a grid of step ``options.dt`` from its first
        stamp, positions linearly interpolated and clamped into ``limits``,
        before trimming: ``(times, positions)`` pairs."""
        self.check(options, limits)
        out = []
        for d in self.demos:
            n = int(np.floor((d.times[-1] - d.times[0]) / options.dt + 1e-9)) + 1
            grid = d.times[0] + options.dt * np.arange(n)
            q = np.column_stack([np.interp(grid, d.times, d.positions[:, j]) for j in range(len(self.joint_names))])
            if limits is not None:
                lim = np.asarray(limits, dtype=float)
                q = np.clip(q, lim[:, 0], lim[:, 1])
            out.append((grid, q))
        return out

    def resample(
        self, options: ResampleOptions | None = None, limits: ArrayLike | None = None, trim: bool = True
    ) -> Demonstrations:
        """Uniform demonstrations of step ``options.dt``: checked, resampled,
        trimmed of the rest before and after the movement.

        Parameters
        ----------
        options : ResampleOptions, optional
            The grid and the checks (default: :class:`ResampleOptions`'s).
        limits : (s, 2) array_like, optional
            Each joint's ``[lower, upper]``; samples outside are refused.
        trim : bool
            Whether the rest before and after the movement is cut.

        Returns
        -------
        Demonstrations

        Raises
        ------
        ValueError
            Naming the demonstration, row and value of what is refused.
        """
        options = options or ResampleOptions()
        trimmed = []
        for d, (_, q) in zip(self.demos, self.uniform(options, limits), strict=True):
            lo, hi = movement_span(q, options.dt, options.rest_speed) if trim else (0, len(q) - 1)
            if trim and lo == 0 and hi == len(q) - 1 and not _moves(q, options):
                raise ValueError(f"{self.source}: {d.label} never moves faster than rest_speed = {options.rest_speed} rad/s")
            if hi - lo + 1 < options.min_samples:
                raise ValueError(
                    f"{self.source}: {d.label}: the arm moves faster than rest_speed = {options.rest_speed} rad/s for "
                    f"{(hi - lo) * options.dt:.3g} s only ({hi - lo + 1} samples of {options.dt} s); at least "
                    f"{options.min_samples} samples are needed"
                )
            trimmed.append(q[lo : hi + 1])
        self._check_ends(trimmed, options)
        return Demonstrations(trimmed, options.dt, self.joint_names)

    def _check_ends(self, trajectories: list[Float], options: ResampleOptions) -> None:
        for end, k in (("start", 0), ("end", -1)):
            points = np.array([t[k] for t in trajectories])
            median = np.median(points, axis=0)
            off = np.abs(points - median)
            worst = np.unravel_index(np.argmax(off), off.shape)
            if off[worst] > options.max_end_spread:
                i, j = int(worst[0]), int(worst[1])
                raise ValueError(
                    f"{self.source}: {self.demos[i].label} {end}s with {self.joint_names[j]} = {points[i, j]:.4g}, "
                    f"{off[worst]:.3g} from the demonstrations' median {end} {median[j]:.4g} (at most max_end_spread "
                    f"= {options.max_end_spread}): is it a demonstration of another movement?"
                )


def _moves(q: Float, options: ResampleOptions) -> bool:
    return len(q) > 1 and bool((np.abs(np.gradient(q, options.dt, axis=0)).max(axis=1) > options.rest_speed).any())


def movement_span(q: Float, dt: float, rest_speed: float) -> tuple[int, int]:
    """The first and last sample of the movement on a uniform grid: from the
    last sample at rest before the fastest joint first exceeds
    ``rest_speed`` to the first at rest after it last does (the whole
    trajectory when it never moves)."""
    speed = np.abs(np.gradient(q, dt, axis=0)).max(axis=1) if len(q) > 1 else np.zeros(len(q))
    moving = np.flatnonzero(speed > rest_speed)
    if len(moving) == 0:
        return 0, len(q) - 1
    return max(int(moving[0]) - 1, 0), min(int(moving[-1]) + 1, len(q) - 1)
