"""Figs 12-14: the chess task from the starts of a horizontal line."""

from __future__ import annotations

import time

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Settings, figures, finish, selected_starts, settings_dict, statistics, sweep


def chess_sweep(s: Settings) -> dict:
    """Chess task from the starts of a horizontal line, ``chess_runs``
    learners each (ds+rl): Figs 12-14."""
    e = s.experiment
    cfg = s.nac
    starts = tasks.chess_starts(e.starts)
    t0 = time.perf_counter()
    groups, task_list = sweep(s, "fig13", lambda st: tasks.chess_task(start=st, config=s.config), starts, e.chess_runs, cfg)
    sel = selected_starts(len(starts))
    figures().sweep_statistics(groups, title="chess task, ds+rl: trials to a solution", path=s.out / "fig13")
    figures().trajectory_panels(task_list, groups, sel, "ds_hand", title="chess task", path=s.out / "fig12")
    figures().histograms(groups, sel, cfg.max_trials, path=s.out / "fig14")
    above = [[bool(r["success"]) and float(np.max(r["ds_hand"][:, 2])) > tasks.WALL_TOP for r in g] for g in groups]
    all_recs = [r for g in groups for r in g]
    summary = {
        "starts": starts.tolist(),
        "per_start": [{**statistics(g, cfg.max_trials), "from_above": int(sum(a))} for g, a in zip(groups, above)],
        "overall": statistics(all_recs, cfg.max_trials),
        "success_rate": float(np.mean([bool(r["success"]) for r in all_recs])),
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    arrays = {
        "trials": np.array([[r["trials"] for r in g] for g in groups]),
        "success": np.array([[bool(r["success"]) for r in g] for g in groups]),
    }
    return finish(s.out, "fig13", summary, arrays)


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """The selected starts (the paper's six): label -> (task, key of the first learner's result)."""
    starts = tasks.chess_starts(s.experiment.starts)
    return {
        f"start {i}": (tasks.chess_task(start=starts[i - 1], config=s.config), f"start{i:02d}_000")
        for i in selected_starts(len(starts))
    }
