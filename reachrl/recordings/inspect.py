"""What a set of recorded demonstrations holds, before anything is learned
from it: per demonstration its duration, rate and jitter, how it was made
uniform, its joints' ranges and its peak velocities and accelerations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..imitation.demos import Demonstrations
from ..imitation.recording import Recording


@dataclass(frozen=True)
class DemoReport:
    """One demonstration as recorded and as the model will see it.

    Attributes
    ----------
    label : str
    samples : int
        Samples recorded.
    duration : float
        Recorded duration, s.
    rate : float
        Median sampling rate, Hz.
    jitter : float
        Standard deviation of the sampling period, s.
    max_step : float
        The longest step between two samples, s.
    used_duration : float
        Duration after resampling and trimming, s.
    ranges : (s, 2) ndarray
        Each joint's smallest and largest value in the demonstration used.
    peak_velocity, peak_acceleration : (s,) ndarray
        Each joint's largest absolute velocity and acceleration on the
        uniform grid (rad/s, rad/s^2; m for prismatic joints).
    """

    label: str
    samples: int
    duration: float
    rate: float
    jitter: float
    max_step: float
    used_duration: float
    ranges: np.ndarray
    peak_velocity: np.ndarray
    peak_acceleration: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def inspect(recording: Recording, demos: Demonstrations) -> list[DemoReport]:
    """The report of each demonstration of ``recording``, made uniform as ``demos``.

    Returns
    -------
    list of DemoReport
    """
    out = []
    for d, q in zip(recording.demos, demos.trajectories, strict=True):
        steps = np.diff(d.times)
        v = np.gradient(q, demos.dt, axis=0)
        a = np.gradient(v, demos.dt, axis=0)
        out.append(
            DemoReport(
                label=d.label,
                samples=len(d.times),
                duration=float(d.times[-1] - d.times[0]),
                rate=float(1.0 / np.median(steps)),
                jitter=float(np.std(steps)),
                max_step=float(steps.max()),
                used_duration=(len(q) - 1) * demos.dt,
                ranges=np.column_stack([q.min(axis=0), q.max(axis=0)]),
                peak_velocity=np.abs(v).max(axis=0),
                peak_acceleration=np.abs(a).max(axis=0),
            )
        )
    return out
