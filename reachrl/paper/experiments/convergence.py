"""Beyond the paper: the convergence stop with the reward's dynamical-system
term, weight by weight."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Job, Settings, finish, run_jobs, settings_dict, statistics

#: The weights of the dynamical-system term the convergence experiment compares.
CONVERGENCE_WEIGHTS = (0.0, 1.0, 2.0, 4.0)


def convergence(s: Settings) -> dict[str, Any]:
    """The box task with the convergence stop (ds+rl, ``runs`` learners a
    weight) for each weight of the reward's dynamical-system term: whether
    the dynamical-system path still succeeds when learning stops, and when
    it stops."""
    e = s.experiment
    t0 = time.perf_counter()
    task = tasks.box_task(config=s.config)
    cfgs = [s.nac.replace(stop="convergence", ds_weight=w) for w in CONVERGENCE_WEIGHTS]
    jobs = [Job(f"w{v}_{r:03d}", task, cfg, v * 1000 + r) for v, cfg in enumerate(cfgs) for r in range(e.runs)]
    recs = run_jobs(s, s.store(), jobs, "convergence")
    rows = {}
    for i, w in enumerate(CONVERGENCE_WEIGHTS):
        group = recs[i * e.runs : (i + 1) * e.runs]
        rows[f"{w:g}"] = {
            **statistics(group, s.nac.max_trials),
            "ds_within_d": int(sum(float(r["ds_distance"]) < s.nac.success_distance for r in group)),
            "modulation_within_d": int(sum(float(r["modulation_distance"]) < s.nac.success_distance for r in group)),
            "median_ds_distance": float(np.median([float(r["ds_distance"]) for r in group])),
        }
    summary = {"weights": rows, "wall_time_s": time.perf_counter() - t0, "settings": settings_dict(s)}
    return finish(s.out, "convergence", summary, {"trials": np.array([int(r["trials"]) for r in recs])})


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """One scenario a weight: label -> (task, key of its first learner's result)."""
    box = tasks.box_task(config=s.config)
    return {f"w = {w:g}": (box, f"w{v}_000") for v, w in enumerate(CONVERGENCE_WEIGHTS)}
