"""Fig 8: the plate moved over a grid of positions around its default."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ...learning.task import Task
from ...world.scene import Box
from .. import tasks
from .framework import Job, Settings, figures, finish, run_jobs, settings_dict


# -- Fig 8 ---------------------------------------------------------------------
def fig8_positions(plate: Box, grid: int, step: float) -> list[tuple[float, float, Box]]:
    """Plate positions on a ``grid`` x ``grid`` lattice (``step`` metres) in the
    vertical plane through the plate across the path: (across, up, plate)."""
    yaw = plate.rpy[2]
    across = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    offsets = (np.arange(grid) - (grid - 1) / 2) * step
    out = []
    for up in offsets:
        for side in offsets:
            centre = np.asarray(plate.center) + side * across + np.array([0.0, 0.0, up])
            out.append((float(side), float(up), replace(plate, center=tuple(map(float, centre)))))
    return out


def fig8(s: Settings) -> dict:
    """The plate moved over a grid in the vertical plane across the path,
    ``grid_runs`` learners per position (ds+rl): a heat map of mean trials."""
    out = s.out
    e = s.experiment
    cfg = s.config
    positions = fig8_positions(tasks.default_plate(cfg), e.grid, e.grid_step)
    jobs, valid = [], []
    for p, (_, _, plate) in enumerate(positions):
        try:
            task = tasks.box_task(obstacle=plate, config=cfg)
        except ValueError:  # the start is inside the moved plate
            valid.append(False)
            continue
        if task.in_collision(task.goal):
            valid.append(False)
            continue
        valid.append(True)
        jobs += [Job(f"pos{p:03d}_{r:03d}", task, s.nac, p * 1000 + r) for r in range(e.grid_runs)]
    t0 = time.perf_counter()
    recs = run_jobs(s, s.store(), jobs, "fig8")
    mean = np.full(len(positions), np.nan)
    solved = np.full(len(positions), np.nan)
    it = iter(recs)
    for p, ok in enumerate(valid):
        if ok:
            chunk = [next(it) for _ in range(e.grid_runs)]
            mean[p] = np.mean([r["trials"] for r in chunk])
            solved[p] = np.mean([bool(r["success"]) for r in chunk])
    side = np.array([p[0] for p in positions]).reshape(e.grid, e.grid)
    up = np.array([p[1] for p in positions]).reshape(e.grid, e.grid)
    figures().fig8(side, up, mean.reshape(e.grid, e.grid), solved.reshape(e.grid, e.grid), path=out / "fig8")
    summary = {
        "positions": len(positions),
        "valid_positions": int(sum(valid)),
        "mean_trials": [None if np.isnan(m) else float(m) for m in mean],
        "solved_fraction": [None if np.isnan(x) else float(x) for x in solved],
        "positions_mostly_solved": int(np.nansum(solved >= 0.5)),
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    return finish(out, "fig8", summary, {"side": side, "up": up, "mean_trials": mean, "solved": solved})


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """Every usable plate position: label -> (task, key of its first learner's result)."""
    e, cfg = s.experiment, s.config
    out = {}
    for p, (side, up, plate) in enumerate(fig8_positions(tasks.default_plate(cfg), e.grid, e.grid_step)):
        try:
            task = tasks.box_task(obstacle=plate, config=cfg)
        except ValueError:
            continue
        if not task.in_collision(task.goal):
            out[f"plate {100 * side:+.0f} cm sideways, {100 * up:+.0f} cm up"] = (task, f"pos{p:03d}_000")
    return out
