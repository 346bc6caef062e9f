"""The paper's figures (Figs 3-15) and those of our experiments beyond it,
drawn with matplotlib.

Every function returns the ``Figure`` (for notebooks) and, given ``path``,
saves it as PNG and PDF next to each other (``path`` with either suffix, or
none). Nothing here opens a window.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse
from numpy.typing import ArrayLike

from ..imitation.demos import Demonstrations
from ..imitation.gmr import GMR
from ..world.ds import DynamicalSystem, gamma, joint_limit_factor
from .drawing import PathArg, Record, draw_arm, plt, save_figure, scene_axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..learning.task import Task


def _ellipse(ax: Axes, mean: np.ndarray, cov: np.ndarray, **kw: Any) -> None:
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, 0)
    angle = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))
    # one standard deviation along each principal axis
    centre = (float(mean[0]), float(mean[1]))
    ax.add_patch(Ellipse(centre, 2 * np.sqrt(vals[1]), 2 * np.sqrt(vals[0]), angle=angle, **kw))


def fig3(
    demos: Demonstrations,
    model: GMR,
    ds: DynamicalSystem | None = None,
    starts: ArrayLike | None = None,
    goal: ArrayLike | None = None,
    path: PathArg = None,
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
    _, means, covs = model._fitted()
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
            _ellipse(ax, means[k, idx], covs[k][np.ix_(idx, idx)], fc="tab:orange", ec="tab:red", alpha=0.35)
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


def fig4(duration: float = 2.0, path: PathArg = None) -> Figure:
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


def fig5(qmin: float = -1.0, qmax: float = 1.0, path: PathArg = None) -> Figure:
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


# -- the experiments' figures (section 3) --------------------------------------
def fig6(
    task: Task, unlearned_hand: np.ndarray, distance_run: Record, convergence_run: Record | None, path: PathArg = None
) -> Figure:
    """The paper's Fig 6: left, the unlearned dynamical-system hand path
    (dotted), the learned one (thick) and the learned modulation's path
    (thin) of a distance-stopped learner; right (when given), the same for a
    learner stopped by reward convergence."""
    panels = [(distance_run, "distance stop")]
    if convergence_run is not None:
        panels.append((convergence_run, "convergence stop"))
    fig = plt.figure(figsize=(5.5 * len(panels), 5))
    for i, (run, title) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d")
        scene_axes(ax, task, f"{title}: {int(run['trials'])} trials")
        ax.plot(*unlearned_hand.T, ":", color="0.3", label="DS alone (unlearned)")
        ax.plot(*run["ds_hand"].T, color="tab:blue", lw=2.5, label=r"learned $\xi^s$")
        ax.plot(*run["modulation_hand"].T, color="tab:green", lw=1, label=r"learned $\xi^m$")
        draw_arm(ax, task, run["ds_positions"])
        ax.view_init(elev=20, azim=-60)
        if i == 0:
            ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _padded_mean(rewards: Sequence[np.ndarray]) -> np.ndarray:
    n = max(len(r) for r in rewards)
    return np.mean([np.pad(r, (0, n - len(r)), mode="edge") for r in rewards], axis=0)


def _evaluation_curve(run: Record, n: int) -> np.ndarray:
    """The noise-free reward of a run's means at every trial 1..n (a step
    function between evaluations, held after the last)."""
    trials, values = run["evaluation_trials"], run["evaluation_rewards"]
    idx = np.searchsorted(trials, np.arange(1, n + 1), side="right") - 1
    return values[np.clip(idx, 0, len(values) - 1)]


def fig7(distance_runs: Sequence[Record], convergence_runs: Sequence[Record], d: float, path: PathArg = None) -> Figure:
    """The paper's Fig 7: the reward during learning, mean over learners:
    the trials' rewards (thin, each run padded with its last) and the
    noise-free reward of the current means (thick, convergence-stopped
    runs), with the mean trials of the distance stop (a) and of the
    convergence stop (b). Right: the dynamical-system test of the
    convergence-stopped runs' means at every update (each run a line; the
    success distance ``d`` dashed)."""
    fig, (ax, ax_ds) = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [3, 2]})
    conv = _padded_mean([r["rewards"] for r in convergence_runs])
    n = len(conv)
    means = np.mean([_evaluation_curve(r, n) for r in convergence_runs], axis=0)
    ax.plot(np.arange(1, n + 1), conv, color="tab:blue", lw=0.5, alpha=0.5, label="trial reward (convergence stop)")
    ax.plot(np.arange(1, n + 1), means, color="tab:blue", lw=2, label="reward of the means (convergence stop)")
    dist = _padded_mean([r["rewards"] for r in distance_runs])
    ax.plot(np.arange(1, len(dist) + 1), dist, color="tab:green", lw=1, label="trial reward (distance stop)")
    a = np.mean([r["trials"] for r in distance_runs])
    b = np.mean([r["trials"] for r in convergence_runs])
    ax.axvline(a, color="k", ls="--", lw=1)
    ax.axvline(b, color="k", ls=":", lw=1)
    ax.text(a, ax.get_ylim()[0], " (a)", va="bottom")
    ax.text(b, ax.get_ylim()[0], " (b)", va="bottom")
    ax.set_xlabel("trial")
    ax.set_ylabel("reward (mean over runs)")
    ax.set_title(f"reward during learning; (a) {a:.0f}, (b) {b:.0f} mean trials")
    ax.legend()
    for r in convergence_runs:
        ax_ds.plot(r["evaluation_trials"], r["evaluation_ds_distances"], color="tab:blue", lw=0.7, alpha=0.6)
    ax_ds.axhline(d, color="k", ls="--", lw=1)
    ax_ds.set_yscale("log")
    ax_ds.set_xlabel("trial")
    ax_ds.set_ylabel("DS path's distance to the goal [rad]")
    ax_ds.set_title("DS test of the means at every update (convergence stop)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def fig8(side: np.ndarray, up: np.ndarray, mean_trials: np.ndarray, solved: np.ndarray, path: PathArg = None) -> Figure:
    """The paper's Fig 8: mean trials to a solution for each plate position
    (grey: the position is not usable), with the solved fraction written in."""
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    step = (side[0, 1] - side[0, 0]) if side.shape[1] > 1 else 0.01
    extent = (
        100 * float(side.min() - step / 2),
        100 * float(side.max() + step / 2),
        100 * float(up.min() - step / 2),
        100 * float(up.max() + step / 2),
    )
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    im = ax.imshow(np.ma.masked_invalid(mean_trials), origin="lower", extent=extent, cmap=cmap)
    for i in range(side.shape[0]):
        for j in range(side.shape[1]):
            if np.isfinite(solved[i, j]):
                ax.text(100 * side[i, j], 100 * up[i, j], f"{solved[i, j]:.0%}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=ax, label="mean trials")
    ax.set_xlabel("plate offset across the path [cm]")
    ax.set_ylabel("plate offset up [cm]")
    ax.set_title("trials to a solution by plate position")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def sweep_statistics(groups: Sequence[Sequence[Record]], title: str, path: PathArg = None) -> Figure:
    """Figs 9, 13, 15: mean and standard deviation of the trials to a
    solution for each start (failures count as the trial budget)."""
    trials = [np.array([r["trials"] for r in g]) for g in groups]
    x = np.arange(1, len(groups) + 1)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.errorbar(x, [t.mean() for t in trials], yerr=[t.std() for t in trials], fmt="o-", capsize=3)
    ax.set_xticks(x)
    ax.set_xlabel("start position")
    ax.set_ylabel("trials")
    ax.set_title(title)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def trajectory_panels(
    task_list: Sequence[Task],
    groups: Sequence[Sequence[Record]],
    selected: Sequence[int],
    key: str,
    title: str,
    path: PathArg = None,
) -> Figure:
    """Figs 10 and 12: the solved learners' final hand paths for selected
    starts (1-based), in 3D with the scene."""
    cols = 3
    rows = int(np.ceil(len(selected) / cols))
    fig = plt.figure(figsize=(4.2 * cols, 3.8 * rows))
    for i, start in enumerate(selected):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        task, group = task_list[start - 1], groups[start - 1]
        solved = [r for r in group if bool(r["success"])]
        scene_axes(ax, task, f"{title}: start {start:02d} ({len(solved)}/{len(group)})")
        for r in solved:
            ax.plot(*r[key].T, lw=0.8)
        if solved:
            draw_arm(ax, task, solved[0][key.replace("_hand", "_positions")], instants=3)
        ax.view_init(elev=20, azim=-60)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def histograms(groups: Sequence[Sequence[Record]], selected: Sequence[int], max_trials: int, path: PathArg = None) -> Figure:
    """Figs 11 and 14: histograms of the trials of every run for selected starts."""
    cols = 3
    rows = int(np.ceil(len(selected) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.flat[len(selected) :]:
        ax.set_visible(False)
    for ax, start in zip(axes.flat, selected):
        t = [r["trials"] for r in groups[start - 1]]
        ax.hist(t, bins=np.linspace(0, max_trials, 21), color="tab:blue")
        ax.set_title(f"start {start:02d}")
        ax.set_xlabel("trials")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def variant_bars(rows: Mapping[str, Mapping[str, Any]], path: PathArg = None) -> Figure:
    """Solved learners and median trials of each variant of the learner."""
    names = list(rows)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
    a.barh(names, [rows[n]["solved"] / rows[n]["runs"] for n in names], color="tab:green")
    a.set_xlabel("solved fraction")
    a.set_xlim(0, 1)
    b.barh(names, [rows[n]["median_trials"] for n in names], color="tab:blue")
    b.set_xlabel("median trials")
    b.set_xscale("log")
    b.set_yticklabels([])
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def optimiser_bars(
    table: Mapping[str, Mapping[str, Mapping[str, Any]]],
    title: str = "policy search methods on the same task, rollouts and budget (labels: runs solved)",
    path: PathArg = None,
) -> Figure:
    """Median trials (bars) and runs solved (labels) per learner and task:
    ``table[task][learner]`` holds ``median_trials``, ``solved`` and ``runs``
    (the comparison of the NAC with the black-box methods, of fixed and
    learned gamma).

    Returns
    -------
    Figure
    """
    groups = list(table)
    methods = list(next(iter(table.values())))
    fig, ax = plt.subplots(figsize=(max(8, 1.1 * len(groups)), 4))
    width = 0.8 / len(methods)
    for m, method in enumerate(methods):
        x = np.arange(len(groups)) + (m - (len(methods) - 1) / 2) * width
        med = [table[g][method]["median_trials"] for g in groups]
        bars = ax.bar(x, med, width, label=method)
        for b, g in zip(bars, groups):
            st = table[g][method]
            ax.text(
                b.get_x() + b.get_width() / 2,
                b.get_height(),
                f"{st['solved']}/{st['runs']}",
                ha="center",
                va="bottom",
                fontsize=6,
            )
    ax.set_xticks(np.arange(len(groups)), groups, rotation=30, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("median trials (log)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def late_obstacle_screen(
    rows: Sequence[Mapping[str, Any]], chosen: Sequence[Mapping[str, Any]], late_fraction: float, path: PathArg = None
) -> Figure:
    """The late-obstacle screen: for every late candidate, the time of its
    first contact with the unlearned path against the median trials fixed
    gamma needed (colour: the fraction of learners that solved it); the
    chosen candidates circled.

    Returns
    -------
    Figure
    """
    fig, ax = plt.subplots(figsize=(7, 4))
    first = np.array([r["first_contact"] for r in rows])
    med = np.array([r["median_trials"] for r in rows])
    frac = np.array([r["solved"] / r["runs"] for r in rows])
    sc = ax.scatter(100 * first, med, c=frac, cmap="RdYlGn", vmin=0, vmax=1, s=12, alpha=0.8)
    fig.colorbar(sc, ax=ax, label="fixed gamma: fraction solved")
    ax.scatter(
        [100 * c["first_contact"] for c in chosen],
        [c["median_trials"] for c in chosen],
        s=90,
        facecolors="none",
        edgecolors="k",
        label="chosen for the comparison",
    )
    ax.axvline(100 * late_fraction, color="0.5", ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("first contact of the unlearned path [% of the movement time]")
    ax.set_ylabel("fixed gamma: median trials (log)")
    ax.set_title(f"{len(rows)} late obstacles on the box task", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


#: Colours of the learners in :func:`late_obstacle_paths`, in order: the bar chart's (matplotlib's cycle).
_MODE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def late_obstacle_paths(
    panels: Sequence[tuple[str, Task, np.ndarray, Mapping[str, tuple[np.ndarray, Record]]]], path: PathArg = None
) -> Figure:
    """One 3D panel per late obstacle: the unlearned hand path (dotted) and
    the final tested hand path of one learner of each kind.

    Parameters
    ----------
    panels : sequence of (title, task, unlearned hand path, {learner kind: (its hand path, its record)})

    Returns
    -------
    Figure
    """
    cols = min(2, len(panels))
    rows = (len(panels) + cols - 1) // cols
    fig = plt.figure(figsize=(5.5 * cols, 4.8 * rows))
    for i, (title, task, unlearned, runs) in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        scene_axes(ax, task, title)
        ax.plot(*unlearned.T, ":", color="0.3", label="unlearned")
        for colour, (kind, (hand, run)) in zip(_MODE_COLOURS, runs.items()):
            ok = "solved" if bool(run["success"]) else "failed"
            ax.plot(*hand.T, color=colour, lw=1.8, label=f"{kind} ({ok}, {int(run['trials'])} trials)")
        ax.view_init(elev=25, azim=-50)
        ax.legend(loc="upper left", fontsize=6)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
