"""Figures of the paper, drawn with matplotlib and saved as files.

Every function returns the ``Figure`` (for notebooks) and, given ``path``,
saves it as PNG and PDF next to each other (``path`` with either suffix, or
none). Nothing here opens a window.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import matplotlib

if os.environ.get("MPLBACKEND") is None and "ipykernel" not in __import__("sys").modules:
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from .demos import Demonstrations  # noqa: E402
from .ds import DynamicalSystem, gamma, joint_limit_factor  # noqa: E402
from .gmr import GMR  # noqa: E402


def save_figure(fig: Figure, path: str | os.PathLike[str], formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """Save ``fig`` as ``path`` in every format of ``formats`` (same stem);
    each file is written to a temporary name and moved into place."""
    base = Path(path)
    if base.suffix.lower() in (".png", ".pdf", ".svg"):
        base = base.with_suffix("")
    base.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        target = base.with_suffix(f".{fmt}")
        tmp = target.with_name(f".{target.name}.tmp")
        fig.savefig(tmp, format=fmt, dpi=130, bbox_inches="tight")
        os.replace(tmp, target)
        written.append(target)
    return written


def _ellipse(ax, mean, cov, **kw) -> None:
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, 0)
    angle = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))
    # one standard deviation along each principal axis
    ax.add_patch(Ellipse(mean, 2 * np.sqrt(vals[1]), 2 * np.sqrt(vals[0]), angle=angle, **kw))


def fig3(
    demos: Demonstrations,
    model: GMR,
    ds: DynamicalSystem | None = None,
    starts: ArrayLike | None = None,
    goal: ArrayLike | None = None,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """The paper's Fig 3.

    Left, one panel per joint: the demonstrations' velocities (thin lines),
    the GMM components as one-standard-deviation ellipses in the
    (t, velocity) plane and the GMR mean with its standard-deviation band.
    Right, one panel per joint: dynamical-system reproductions (dash-dotted)
    from ``starts`` (default: each demonstration's start) toward ``goal``
    (default: the mean demonstrated goal), beside the modulation trajectory
    (solid), the modulation integrated from the mean start.
    """
    s = demos.dof
    t = demos.times()
    vel = demos.velocities()
    mean, cov = model.predict(t)
    std = np.sqrt(np.maximum(np.einsum("nii->ni", cov), 0))
    if ds is None:
        ds = DynamicalSystem(dt=demos.dt, duration=demos.mean_duration, dof=s)
    goal = demos.mean_goal() if goal is None else np.asarray(goal, dtype=float)
    starts = np.array([d[0] for d in demos.trajectories]) if starts is None else np.atleast_2d(starts)
    mod_t = ds.times
    mod_mean, _ = model.predict(mod_t)
    fig, axes = plt.subplots(s, 2, figsize=(10, 2.2 * s), squeeze=False, sharex="col")
    for j in range(s):
        ax = axes[j, 0]
        for v in vel:
            ax.plot(t, v[:, j], color="0.75", lw=0.7)
        for k in range(model.n_components):
            idx = [0, 1 + j]
            _ellipse(ax, model.means[k, idx], model.covariances[k][np.ix_(idx, idx)], fc="tab:orange", ec="tab:red", alpha=0.35)
        ax.fill_between(t, mean[:, j] - std[:, j], mean[:, j] + std[:, j], color="tab:blue", alpha=0.2)
        ax.plot(t, mean[:, j], color="tab:blue", lw=2)
        ax.set_ylabel(f"$\\dot\\xi_{j + 1}$ [rad/s]")
        ax = axes[j, 1]
        for st in starts:
            traj = ds.rollout(st, goal, mod_mean)
            ax.plot(mod_t, traj.positions[:, j], "-.", color="tab:green", lw=1)
        alone = ds.rollout(demos.mean_start(), goal, mod_mean, mode="modulation")
        ax.plot(mod_t, alone.positions[:, j], color="k", lw=1.8)
        ax.axhline(goal[j], color="tab:red", lw=0.6, ls=":")
        ax.set_ylabel(f"$\\xi_{j + 1}$ [rad]")
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[0, 0].set_title("demonstrations, GMM and GMR")
    axes[0, 1].set_title("reproductions (-.) and modulation (—)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def fig4(duration: float = 2.0, path: str | os.PathLike[str] | None = None) -> Figure:
    """The paper's Fig 4: gamma(t) of eq 11 over a movement."""
    t = np.linspace(0, duration, 201)
    fig, ax = plt.subplots(figsize=(4.5, 3))
    ax.plot(t, [gamma(x, duration) for x in t], color="tab:blue")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\gamma(t)$")
    ax.set_title(r"$\gamma(t) = ((T - t)/T)^2$")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def fig5(qmin: float = -1.0, qmax: float = 1.0, path: str | os.PathLike[str] | None = None) -> Figure:
    """The paper's Fig 5: the joint-limit factor L of eq 14 across a joint's range."""
    q = np.linspace(qmin, qmax, 401)
    fig, ax = plt.subplots(figsize=(4.5, 3))
    ax.plot(q, [joint_limit_factor(x, qmin, qmax) for x in q], color="tab:blue")
    ax.set_xlabel(r"$\xi^d$ [rad]")
    ax.set_ylabel("L")
    ax.set_ylim(0, 1.05)
    ax.set_title("joint-limit factor (eq 14)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
