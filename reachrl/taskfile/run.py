"""What ``reachrl check`` and ``reachrl learn`` do with a task file.

:func:`check_task` rolls out the unlearned movement and reports where it is
blocked, where the hand enters a forbidden volume and how close the arm
comes to the obstacles. :func:`learn_task` runs the learners, storing each
as it finishes under ``OUT/runs/`` so that an interrupted run resumes, and
writes what a user takes to the robot and to a paper: ``summary.json``, the
best learned joint trajectory as ``trajectory.csv`` (columns ``t``, then each
joint's position and velocity), the fitted ``model.npz``, every learner's
arrays in ``learners.npz``, and, when asked, the figures ``paths`` and
``joints`` (PNG and PDF). The figures are off by default: matplotlib's import
and the two figures cost about 2 s, more than the rest of a command around its
learning, and ``reachrl view`` shows the same interactively.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import read_json, write_json, write_npz
from ..learning.entry import learn_many
from ..learning.result import LearningResult
from ..learning.run_store import RunStore
from ..world.ds import Trajectory
from ..world.scene import Scene
from .load import TaskSetup


@dataclass(frozen=True)
class PathReport:
    """How one dynamical-system path meets the scene.

    Attributes
    ----------
    blocked_steps : int
        Steps at which the arm was blocked (it slid or stopped at an obstacle).
    first_blocked_time : float or None
        When the first blocked step happened (s).
    nearest_obstacle : str or None
        The obstacle nearest the arm at that step.
    nearest_link : str or None
        The link nearest it there.
    forbidden_steps : int
        Samples with the hand inside a forbidden volume.
    first_forbidden_time : float or None
    min_clearance : float
        The arm's smallest distance to an obstacle along the path (m; 0 touching).
    min_clearance_time : float
    final_distance : float
        Joint-space distance of the end to the goal (rad).
    hand_distance : float
        Distance of the end's hand point to the goal's (m).
    clearances : list of dict
        One per obstacle and forbidden volume: ``name``, ``kind``
        ("obstacle", or "forbidden" for the hand point's distance to a
        forbidden volume), and for the ``path`` (every sample after the
        start), the ``start`` posture and the ``goal`` posture apart, the
        smallest ``distance_m``, the nearest ``link`` and, on the path, the
        ``time_s`` it happens.
    """

    blocked_steps: int
    first_blocked_time: float | None
    nearest_obstacle: str | None
    nearest_link: str | None
    forbidden_steps: int
    first_forbidden_time: float | None
    min_clearance: float
    min_clearance_time: float
    final_distance: float
    hand_distance: float
    clearances: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)

    def nearest(self) -> dict[str, Any] | None:
        """The obstacle the path comes closest to, with its figures."""
        obstacles = [c for c in self.clearances if c["kind"] == "obstacle"]
        return min(obstacles, key=lambda c: c["path"]["distance_m"]) if obstacles else None


def path_report(setup: TaskSetup, traj: Trajectory) -> PathReport:
    """How ``traj`` (a rollout of ``setup.task``) meets the task's scene.

    Returns
    -------
    PathReport
    """
    task = setup.task
    robot, scene = task.robot, task.scene or Scene()
    assert robot is not None
    times = task.ds.times
    blocked = np.flatnonzero(traj.blocked)
    nearest = nearest_link = None
    if len(blocked) and scene.obstacles and robot.collision_links:
        d = robot.link_distances(traj.positions[blocked[0]], scene)[0]  # (links, obstacles)
        link, ob = (int(i) for i in np.unravel_index(int(np.argmin(d)), d.shape))
        nearest, nearest_link = scene.obstacles[ob].name, robot.collision_links[link]
    hands = robot.hand_position(traj.positions)
    inside = np.array([scene.in_forbidden(h) for h in hands]) if scene.forbidden else np.zeros(len(hands), bool)
    clearance = np.asarray(robot.distance(traj.positions, scene)) if scene.obstacles else np.full(len(hands), np.inf)
    i = int(np.argmin(clearance))
    goal_hand = robot.hand_position(task.goal)
    clearances = per_obstacle(robot, scene, traj.positions, task.goal, times)
    return PathReport(
        blocked_steps=len(blocked),
        first_blocked_time=float(times[blocked[0]]) if len(blocked) else None,
        nearest_obstacle=nearest,
        nearest_link=nearest_link,
        forbidden_steps=int(inside.sum()),
        first_forbidden_time=float(times[np.argmax(inside)]) if inside.any() else None,
        min_clearance=float(clearance[i]),
        min_clearance_time=float(times[i]),
        final_distance=float(traj.final_distance),
        hand_distance=float(np.linalg.norm(hands[-1] - goal_hand)),
        clearances=clearances,
    )


def per_obstacle(robot: Any, scene: Scene, positions: np.ndarray, goal: np.ndarray, times: np.ndarray) -> list[dict[str, Any]]:
    """Each obstacle's and forbidden volume's clearance along ``positions``
    (the samples after the start), at the start and at the goal posture:
    the distance, the nearest link and, along the path, when."""
    out: list[dict[str, Any]] = []
    links = robot.collision_links
    if scene.obstacles and links:
        d = robot.link_distances(positions, scene)  # (N, links, obstacles)
        at_goal = robot.link_distances(goal, scene)[0]
        for o, ob in enumerate(scene.obstacles):
            path = d[1:, :, o]
            n, link = np.unravel_index(int(np.argmin(path)), path.shape)
            out.append(
                {
                    "name": ob.name,
                    "kind": "obstacle",
                    "path": {"distance_m": float(path[n, link]), "link": links[link], "time_s": float(times[n + 1])},
                    "start": {"distance_m": float(d[0, :, o].min()), "link": links[int(np.argmin(d[0, :, o]))]},
                    "goal": {"distance_m": float(at_goal[:, o].min()), "link": links[int(np.argmin(at_goal[:, o]))]},
                }
            )
    if scene.forbidden:
        hands = robot.hand_position(positions)
        f = scene.forbidden_distances(hands)
        fg = scene.forbidden_distances(robot.hand_position(goal))[0]
        for k, vol in enumerate(scene.forbidden):
            i = int(np.argmin(f[1:, k])) + 1
            out.append(
                {
                    "name": vol.name,
                    "kind": "forbidden",
                    "path": {"distance_m": float(f[i, k]), "link": "hand", "time_s": float(times[i])},
                    "start": {"distance_m": float(f[0, k]), "link": "hand"},
                    "goal": {"distance_m": float(fg[k]), "link": "hand"},
                }
            )
    return out


def check_task(setup: TaskSetup) -> PathReport:
    """The report of the unlearned movement (the demonstrated means' rollout).

    Returns
    -------
    PathReport
    """
    return path_report(setup, setup.task.rollout())


def best_learner(results: list[LearningResult]) -> int:
    """The learner whose movement goes to the robot: of the successful ones,
    the one keeping the largest clearance (the safest path); without a
    success, the one ending nearest the goal.

    Returns
    -------
    int
    """
    solved = [i for i, r in enumerate(results) if r.success]
    if solved:
        return max(solved, key=lambda i: (results[i].ds_clearance, -i))
    return min(range(len(results)), key=lambda i: (results[i].ds_distance, i))


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("reachrl")
    except PackageNotFoundError:
        return "unknown"


#: What ``learn_task`` writes in its folder (with ``runs/``).
OUTPUTS = ("settings.json", "summary.json", "trajectory.csv", "trajectory.json", "model.npz", "learners.npz")
FIGURES = ("paths.png", "paths.pdf", "joints.png", "joints.pdf")


def companion(setup: TaskSetup, chosen: LearningResult, traj: Trajectory, report: dict[str, Any]) -> dict[str, Any]:
    """What ``trajectory.csv`` holds and how good it is, for whoever sends it
    to a robot: its columns and units, step, joint limits, the motion limits
    it keeps, the tail that brings it to rest, whether it solved the task,
    the hand's final distance and the clearance per obstacle."""
    robot = setup.task.robot
    assert robot is not None
    names = setup.joint_names
    ds = setup.task.ds
    tail = len(traj.times) - len(chosen.ds_trajectory.times)
    dt = float(ds.dt)
    return {
        "file": "trajectory.csv",
        "columns": ["t", *names, *(f"{n}_velocity" for n in names)],
        "units": "s; rad and rad/s (m and m/s for prismatic joints)",
        "dt_s": float(setup.task.ds.dt),
        "duration_s": float(traj.times[-1]),
        "samples": len(traj.times),
        "joint_names": names,
        "joint_limits": robot.joint_limits.tolist(),
        "velocity_limits": None if ds.velocity_limits is None else [_finite(v) for v in ds.velocity_limits],
        "acceleration_limits": None if ds.acceleration_limits is None else [_finite(a) for a in ds.acceleration_limits],
        "settle_time_s": tail * dt,
        "settle_blocked_steps": int(traj.blocked[len(chosen.ds_trajectory.blocked) :].sum()),
        "final_speed": float(np.abs(traj.velocities[-1]).max()),
        "peak_acceleration": float(np.abs(np.diff(traj.velocities, axis=0)).max() / dt),
        "success": bool(chosen.success),
        "final_distance_rad": report["final_distance_rad"],
        "hand_distance_m": report["hand_distance_m"],
        "blocked_steps": report["blocked_steps"],
        "clearances": report["clearances"],
        "peak_velocity": np.abs(traj.velocities).max(axis=0).tolist(),
    }


def _finite(v: float) -> float | None:
    """A bound for JSON: None where there is none."""
    return float(v) if np.isfinite(v) else None


def _check_outputs(setup: TaskSetup, out: Path, figures: bool) -> None:
    """Refuse to write over an input of the task, or over files of a folder
    that ``reachrl learn`` did not write (it has no settings.json)."""
    names = OUTPUTS + (FIGURES if figures else ())
    from .load import input_files

    demos = setup.settings["demonstrations"]["file"]
    named = [
        setup.path,
        Path(setup.settings["robot"]["urdf"]),
        *(Path(d) for d in ([demos] if isinstance(demos, str) else demos)),
    ]
    inputs = {p.resolve() for p in input_files(named)}
    for name in names:
        target = (out / name).resolve()
        if target in inputs:
            raise ValueError(f"--out {out} would write {name} over an input of the task ({target}); choose another folder")
    if not (out / "settings.json").exists():
        foreign = [n for n in names if (out / n).exists()] + (["runs/"] if (out / "runs").exists() else [])
        if foreign:
            raise ValueError(
                f"{out} already holds {foreign} but no settings.json: not results of reachrl learn, so nothing there is "
                "replaced; choose another --out"
            )


def _difference(theirs: Any, mine: dict[str, Any]) -> str:
    """What differs between the stored settings and these, in words."""
    if not isinstance(theirs, dict) or not isinstance(theirs.get("settings"), dict):
        return "another kind (its settings.json is not one reachrl learn wrote)"
    old, new = theirs["settings"].get("inputs", {}), mine["settings"].get("inputs", {})
    if not old:
        return "an earlier version, which did not record its inputs' contents"
    changed = [k for k in new if old.get(k) != new[k]]
    if changed:
        return f"other inputs: the contents of {', '.join(changed)} changed since they were learned"
    return "other settings; resume with the same ones"


def learn_task(
    setup: TaskSetup,
    out: str | os.PathLike[str],
    progress: bool = True,
    executor: Any = None,
    figures: bool = False,
    on_result: Callable[[int, LearningResult], None] | None = None,
) -> dict[str, Any]:
    """Run the task file's learners and write their results under ``out``.

    Each learner is saved as it finishes (``out/runs/learner_NNNN.npz``),
    so the same call after an interruption runs only the missing ones; a
    folder holding results of other settings is refused.

    Parameters
    ----------
    figures : bool
        Also draw the figures ``paths`` and ``joints`` (PNG and PDF), after
        the results are written. A finished folder without them gets them
        without learning again.

    Returns
    -------
    dict
        The summary also written to ``out/summary.json``.
    """
    out = Path(out)
    marker = out / "settings.json"
    mine = {"task_file": str(setup.path), "settings": setup.settings}
    _check_outputs(setup, out, figures)
    if marker.exists():
        theirs = read_json(marker)
        if theirs != mine:
            raise ValueError(f"{out} holds results of {_difference(theirs, mine)} ({marker}); choose another --out")
    store = RunStore(out / "runs", (marker, mine))
    keys = [f"learner_{i:04d}" for i in range(setup.learners)]
    pending = [i for i, k in enumerate(keys) if not store.has(k)]
    if not pending and marker.exists() and all((out / n).is_file() for n in OUTPUTS):
        # a finished folder of these inputs and settings: nothing to learn again
        done: dict[str, Any] = read_json(out / "summary.json")
        if figures and not all((out / n).is_file() for n in FIGURES):
            best = int(done["best_learner"])
            _draw_figures(setup, out, best, LearningResult.load(store.path(keys[best])), setup.task.rollout())
            done["files"]["figures"] = list(FIGURES)
            write_json(out / "summary.json", done, strict=True)
        return done
    t0 = time.perf_counter()

    def saved(j: int, r: LearningResult) -> None:
        store.save(keys[pending[j]], r)
        if on_result is not None:
            on_result(pending[j], r)

    if pending:
        learn_many(
            setup.task,
            setup.config,
            seed=setup.seed,
            learners=pending,
            threads=setup.threads if setup.method == "nac" else None,
            progress=progress,
            description=f"learning {setup.task.name}",
            on_result=saved,
            executor=executor,
            method=setup.method,  # type: ignore[arg-type]
            settings=setup.method_settings,
        )
    wall = time.perf_counter() - t0
    results = [LearningResult.load(store.path(k)) for k in keys]
    best = best_learner(results)
    chosen = results[best]
    names = setup.joint_names
    # what goes to the robot ends at rest: the attractor's tail after T
    exported = setup.task.ds.settle(chosen.ds_trajectory, robot=setup.task.robot, scene=setup.task.scene)
    exported.to_csv(out / "trajectory.csv", names)
    setup.model.save(out / "model.npz")
    write_npz(
        out / "learners.npz",
        success=np.array([r.success for r in results]),
        trials=np.array([r.trials for r in results]),
        means=np.stack([r.means for r in results]),
        ds_positions=np.stack([r.ds_trajectory.positions for r in results]),
        ds_blocked=np.stack([r.ds_trajectory.blocked for r in results]),
        ds_clearance=np.array([r.ds_clearance for r in results]),
        ds_distance=np.array([r.ds_distance for r in results]),
        joint_names=np.array(names),
        times=setup.task.ds.times,
    )
    unlearned = setup.task.rollout()
    per = []
    for r in results:
        rep = path_report(setup, r.ds_trajectory)
        per.append(
            {
                "success": r.success,
                "trials": r.trials,
                "updates": r.updates,
                "final_distance_rad": rep.final_distance,
                "hand_distance_m": rep.hand_distance,
                "min_clearance_m": rep.min_clearance,
                "clearances": rep.clearances,
                "blocked_steps": rep.blocked_steps,
                "learning_time_s": r.wall_time,
            }
        )
    trials = np.array([p["trials"] for p in per])
    summary: dict[str, Any] = {
        "task": setup.task.name,
        "task_file": str(setup.path),
        "reachrl_version": _version(),
        "success": bool(chosen.success),
        "solved": int(sum(r.success for r in results)),
        "learners": len(results),
        "median_trials": float(np.median(trials)),
        "best_learner": best,
        "best": per[best],
        "unlearned": path_report(setup, unlearned).to_dict(),
        "per_learner": per,
        "wall_time_s": wall,
        "files": {
            "trajectory": "trajectory.csv",
            "model": "model.npz",
            "learners": "learners.npz",
            "figures": list(FIGURES) if figures else [],
        },
        "settings": setup.settings,
    }
    write_json(out / "trajectory.json", companion(setup, chosen, exported, per[best]), strict=True)
    write_json(out / "summary.json", summary, strict=True)  # the results are safe before the figures
    if figures:
        _draw_figures(setup, out, best, chosen, unlearned)
    return summary


def _draw_figures(setup: TaskSetup, out: Path, best: int, chosen: LearningResult, unlearned: Trajectory) -> None:
    """The figures ``paths`` and ``joints`` of learner ``best`` (PNG and PDF)
    beside the ``unlearned`` movement."""
    from ..views import drawing, task_figures

    title = f"{setup.task.name}: learner {best}, {chosen.trials} trials"
    task_figures.task_paths(setup.task, unlearned, chosen.ds_trajectory, title=title, path=out / "paths")
    task_figures.joint_angles(
        setup.task, setup.demonstrations, unlearned, chosen.ds_trajectory, joint_names=setup.joint_names, path=out / "joints"
    )
    drawing.close_all()
