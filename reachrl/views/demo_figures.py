"""The figure of ``reachrl demos inspect``: every demonstration's joint
curves as the model will see them and, with a robot, its hand paths."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from .drawing import PathArg, plt, save_figure


def demonstrations(
    curves: Sequence[np.ndarray],
    dt: float,
    joint_names: Sequence[str],
    labels: Sequence[str],
    hands: Sequence[np.ndarray] | None = None,
    title: str = "",
    path: PathArg = None,
) -> Figure:
    """Joint angles over time, one panel a joint and one line a
    demonstration, and the hand paths in 3D when ``hands`` are given.

    Returns
    -------
    Figure
    """
    s = len(joint_names)
    cols = 4 if hands is not None else 3
    rows = int(np.ceil((s + (hands is not None)) / cols))
    fig = plt.figure(figsize=(3.2 * cols, 2.4 * rows))
    for j, name in enumerate(joint_names):
        ax = fig.add_subplot(rows, cols, j + 1)
        for q, label in zip(curves, labels, strict=True):
            ax.plot(dt * np.arange(len(q)), q[:, j], lw=1, label=label)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("t (s)", fontsize=8)
        ax.tick_params(labelsize=7)
    if hands is not None:
        ax3 = fig.add_subplot(rows, cols, s + 1, projection="3d")
        for h in hands:
            ax3.plot(*np.asarray(h).T, lw=1)
        ax3.set_title("hand paths (m)", fontsize=9)
        ax3.tick_params(labelsize=6)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, formats=("png",), tight=False)
    return fig
