"""Figures of a user's task (``reachrl learn``): the hand paths in the
scene with the arm at a few instants, and the joint angles over time beside
the demonstrations. Each returns the ``Figure`` and, given ``path``, saves it
as PNG and PDF."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from .drawing import PathArg, arm_points, draw_shape, plt, save_figure

if TYPE_CHECKING:
    from ..imitation.demos import Demonstrations
    from ..learning.task import Task


def task_paths(
    task: Task,
    unlearned: Any,
    learned: Any,
    instants: int = 5,
    title: str | None = None,
    path: PathArg = None,
) -> Figure:
    """Hand paths in 3D in the task's scene: the unlearned movement (dotted)
    and the learned one (thick), with the arm drawn along the learned one at
    ``instants`` evenly spaced times.

    Parameters
    ----------
    task : Task
        With its robot and scene.
    unlearned, learned : Trajectory
        Dynamical-system rollouts of the demonstrated and the learned means.

    Returns
    -------
    Figure
    """
    if task.robot is None:
        raise ValueError(f"a figure of task {task.name!r} needs its robot")
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    scene = task.scene
    if scene is not None:
        for shape in scene.obstacles:
            draw_shape(ax, shape, "tab:brown", 0.25)
        for shape in scene.forbidden:
            draw_shape(ax, shape, "tab:red", 0.15)
    before = task.robot.hand_position(unlearned.positions)
    after = task.robot.hand_position(learned.positions)
    ax.plot(*before.T, ":", color="0.3", label="unlearned")
    ax.plot(*after.T, color="tab:blue", lw=2.5, label="learned")
    for j, n in enumerate(np.linspace(0, len(after) - 1, instants).round().astype(int)):
        arm = arm_points(task, learned.positions[n])
        ax.plot(*arm.T, "-o", color="tab:gray", alpha=0.3 + 0.6 * j / max(instants - 1, 1), ms=2, lw=1.5)
    goal = task.robot.hand_position(task.goal)
    ax.scatter(*goal, color="k", s=25, label="goal")
    pts = np.vstack([before, after, arm_points(task, learned.positions[0])])
    centre, half = (pts.max(0) + pts.min(0)) / 2, (pts.max(0) - pts.min(0)).max() / 2 + 0.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or f"{task.name}: hand paths")
    ax.legend(loc="upper left", fontsize=8)
    # matplotlib draws 3D lines and surfaces in one order whatever the
    # depth, so a path passing behind an obstacle is drawn over it: say in
    # words which side the learned path passes each obstacle on
    notes = passing_notes(task, learned.positions)
    if notes:
        fig.text(0.01, 0.01, "\n".join(notes), fontsize=7, va="bottom", ha="left")
    # a fixed layout (tight_layout would render the figure once more to measure it)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.04 + 0.018 * len(notes), top=0.94)
    if path is not None:
        save_figure(fig, path, tight=False)
    return fig


def passing_notes(task: Task, positions: np.ndarray) -> list[str]:
    """For each obstacle, where the hand is when the arm comes closest to it
    along ``positions``: above, below, or beside it (the side along x or
    y), with the clearance and the nearest link."""
    robot, scene = task.robot, task.scene
    if robot is None or scene is None or not scene.obstacles or not robot.collision_links:
        return []
    d = robot.link_distances(positions, scene)  # (N, links, obstacles)
    hands = robot.hand_position(positions)
    notes = []
    for o, ob in enumerate(scene.obstacles):
        n, link = np.unravel_index(int(np.argmin(d[:, :, o])), d[:, :, o].shape)
        # the hand's offset from the centre, in units of the obstacle's half-size along each axis
        offset = (hands[n] - np.asarray(ob.center, dtype=float)) / _half_size(ob)
        axis = int(np.argmax(np.abs(offset)))
        side = {2: ("above it", "below it"), 0: ("on its +x side", "on its -x side"), 1: ("on its +y side", "on its -y side")}
        where = side[axis][0 if offset[axis] > 0 else 1]
        gap = f"{1000 * d[n, link, o]:.1f} mm ({robot.collision_links[int(link)]})"
        notes.append(f"learned path nearest {ob.name}: {gap}, t = {n * task.ds.dt:.2f} s, the hand {where}")
    return notes


def _half_size(shape: Any) -> np.ndarray:
    """Half the extent of an obstacle along x, y and z (unrotated)."""
    if hasattr(shape, "size"):
        return np.asarray(shape.size, dtype=float) / 2
    r = float(shape.radius)
    return np.array([r, r, r + float(getattr(shape, "length", 0.0)) / 2])


def joint_angles(
    task: Task,
    demos: Demonstrations,
    unlearned: Any,
    learned: Any,
    joint_names: Sequence[str] | None = None,
    path: PathArg = None,
) -> Figure:
    """Each joint's angle against time: the demonstrations (grey), the
    unlearned movement (dotted) and the learned one (blue).

    Returns
    -------
    Figure
    """
    s = task.ds.dof
    names = list(joint_names) if joint_names is not None else [f"joint {i + 1}" for i in range(s)]
    cols = min(s, 4)
    rows = -(-s // cols)
    width, height = 3.2 * cols, 2.4 * rows
    fig, axes = plt.subplots(rows, cols, figsize=(width, height), squeeze=False, sharex=True)
    # margins fixed in inches: tight_layout would render the figure once
    # more only to measure its labels (a third of the figure's time)
    fig.subplots_adjust(
        left=0.7 / width, right=1 - 0.1 / width, bottom=0.5 / height, top=1 - 0.3 / height, wspace=0.35, hspace=0.35
    )
    t = task.ds.times
    for i in range(rows * cols):
        ax = axes[i // cols][i % cols]
        if i >= s:
            ax.axis("off")
            continue
        # the demonstrations as one collection: one artist to draw, not one a demonstration
        lines = [np.column_stack([np.arange(len(traj)) * demos.dt, traj[:, i]]) for traj in demos.trajectories]
        ax.add_collection(LineCollection(lines, colors="0.75", linewidths=0.8))
        ax.plot(t, unlearned.positions[:, i], ":", color="0.3")
        ax.plot(t, learned.positions[:, i], color="tab:blue", lw=1.8)
        ax.axhline(task.goal[i], color="k", lw=0.5)
        ax.set_title(names[i], fontsize=9)
        if i // cols == rows - 1:
            ax.set_xlabel("t [s]")
        if i % cols == 0:
            ax.set_ylabel("angle [rad]")
    if path is not None:
        save_figure(fig, path, tight=False)
    return fig
