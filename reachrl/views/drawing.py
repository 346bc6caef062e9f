"""What the matplotlib figures share: the backend (Agg unless a notebook
or ``MPLBACKEND`` chose another), saving a figure atomically in several
formats, and the 3D pieces (boxes and round shapes, the scene's axes, the arm
as a polyline). Nothing here opens a window."""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

if os.environ.get("MPLBACKEND") is None and "ipykernel" not in sys.modules:
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..world.scene import Box, Capsule, Cylinder, Sphere, rotation  # noqa: E402

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d import Axes3D

    from ..learning.task import Task

#: One learner's stored result (the arrays of ``LearningResult.to_arrays``).
Record = Mapping[str, Any]
PathArg = str | os.PathLike[str] | None


def close_all() -> None:
    """Close every open figure (after saving them)."""
    plt.close("all")


def save_figure(
    fig: Figure, path: str | os.PathLike[str], formats: Sequence[str] = ("png", "pdf"), tight: bool = True
) -> list[Path]:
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
        # a tight box lays the figure out once more per file: figures that
        # lay themselves out (tight_layout) skip it, at half the saving time
        fig.savefig(tmp, format=fmt, dpi=130, bbox_inches="tight" if tight else None)
        os.replace(tmp, target)
        written.append(target)
    return written


def draw_box(ax: Axes3D, box: Box, color: str, alpha: float = 0.25) -> None:
    """A (possibly yawed) box as translucent faces on a 3D axis."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    h = np.asarray(box.size, dtype=float) / 2
    R = rotation(box.rpy)
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * h
    pts = corners @ R.T + np.asarray(box.center)
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    ax.add_collection3d(Poly3DCollection([pts[f] for f in faces], facecolor=color, edgecolor="k", linewidths=0.3, alpha=alpha))


def scene_axes(ax: Axes3D, task: Task, title: str) -> None:
    if task.scene is None or task.robot is None:
        raise ValueError(f"a figure of task {task.name!r} needs its robot and scene")
    for box in task.scene.obstacles:
        if not isinstance(box, Box) or box.name in ("table", "torso"):
            continue
        draw_box(ax, box, "tab:orange" if box.name == "plate" else "tab:brown")
    for box in task.scene.forbidden:
        if isinstance(box, Box):
            draw_box(ax, box, "tab:red", alpha=0.15)
    goal = task.robot.hand_position(task.goal)
    ax.scatter(goal[0], goal[1], goal[2], color="k", s=25)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)


def draw_arm(ax: Axes3D, task: Task, positions: np.ndarray, instants: int = 4) -> None:
    """The arm as a line through its joints at ``instants`` evenly spaced
    samples of ``positions``, darker later (the paper's Figs 6, 10, 12)."""
    for j, n in enumerate(np.linspace(0, len(positions) - 1, instants).round().astype(int)):
        pts = arm_points(task, positions[n])
        ax.plot(*pts.T, "-o", color="0.45", alpha=0.25 + 0.6 * j / max(instants - 1, 1), ms=1.5, lw=1.2)


def draw_shape(ax: Axes3D, shape: Any, color: str, alpha: float) -> None:
    """Any obstacle or forbidden volume: boxes as faces, round shapes as surfaces."""
    if isinstance(shape, Box):
        draw_box(ax, shape, color, alpha)
        return
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 20), np.linspace(0, 1, 10))
    if isinstance(shape, Sphere):
        th = v * np.pi
        pts = np.stack([np.cos(u) * np.sin(th), np.sin(u) * np.sin(th), np.cos(th)], axis=-1) * shape.radius
        R = np.eye(3)
    elif isinstance(shape, (Cylinder, Capsule)):
        pts = np.stack([shape.radius * np.cos(u), shape.radius * np.sin(u), (v - 0.5) * shape.length], axis=-1)
        R = rotation(shape.rpy)
    else:
        return
    w = pts @ R.T + np.asarray(shape.center)
    ax.plot_surface(w[..., 0], w[..., 1], w[..., 2], color=color, alpha=alpha, linewidth=0)


def arm_points(task: Task, q: np.ndarray) -> np.ndarray:
    """The chain's joint positions and the hand point at ``q``: the arm as a polyline."""
    assert task.robot is not None
    poses = task.robot.link_poses(q)
    return np.vstack([poses[:, :3, 3], task.robot.hand_position(q)])
