"""Figs 9-11 and 15: the box task from the starts of a vertical line, with RL
alone (Fig 9) and with the dynamical system (Fig 15)."""

from __future__ import annotations

import time

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Settings, figures, finish, selected_starts, settings_dict, statistics, sweep


def box_sweep(s: Settings, mode: str) -> dict:
    """Box task from the starts of a vertical line, ``sweep_runs`` learners
    each, in ``mode`` ("rl": Figs 9-11; "ds+rl": Fig 15)."""
    e = s.experiment
    cfg = s.nac.replace(mode=mode)
    name = "fig9" if mode == "rl" else "fig15"
    starts = tasks.box_starts(e.starts)
    t0 = time.perf_counter()
    groups, task_list = sweep(s, name, lambda st: tasks.box_task(start=st, config=s.config), starts, e.sweep_runs, cfg)
    per_start = [statistics(g, cfg.max_trials) for g in groups]
    sel = selected_starts(len(starts))
    key = "modulation_hand" if mode == "rl" else "ds_hand"
    figures().sweep_statistics(groups, title=f"box task, {mode}: trials to a solution", path=s.out / name)
    figures().trajectory_panels(
        task_list, groups, sel, key, title=f"box task, {mode}", path=s.out / ("fig10" if mode == "rl" else "fig15_paths")
    )
    figures().histograms(groups, sel, cfg.max_trials, path=s.out / ("fig11" if mode == "rl" else "fig15_hist"))
    clears = [bool(not t.rollout().blocked.any()) for t in task_list]
    all_recs = [r for g in groups for r in g]
    summary = {
        "mode": mode,
        "starts": starts.tolist(),
        "per_start": per_start,
        "unlearned_path_clears_plate": clears,
        "overall": statistics(all_recs, cfg.max_trials),
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    arrays = {
        "trials": np.array([[r["trials"] for r in g] for g in groups]),
        "success": np.array([[bool(r["success"]) for r in g] for g in groups]),
    }
    return finish(s.out, name, summary, arrays)


def fig9(s: Settings) -> dict:
    """RL alone from every start (Figs 9-11)."""
    return box_sweep(s, "rl")


def fig15(s: Settings) -> dict:
    """The dynamical system and RL from every start (Fig 15)."""
    return box_sweep(s, "ds+rl")


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """The selected starts (the paper's six): label -> (task, key of the first learner's result)."""
    starts = tasks.box_starts(s.experiment.starts)
    return {
        f"start {i}": (tasks.box_task(start=starts[i - 1], config=s.config), f"start{i:02d}_000")
        for i in selected_starts(len(starts))
    }
