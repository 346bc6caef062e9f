"""Beyond the paper: success rules that forbid sliding along the plate."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Job, Settings, finish, run_jobs, settings_dict, statistics

#: name: NACConfig changes of the clearance experiment, beyond the paper.
CLEARANCE_RULES: dict[str, dict[str, Any]] = {
    "distance only (the paper's rule)": {},
    "clearance 5 mm": {"clearance": 0.005},
    "clearance 5 mm, contact term c4 = 10": {"clearance": 0.005, "c4": 10.0},
    # what NACConfig() does on a new task: the paper's tasks switch these off
    "the package defaults: no blocked step, c4 = 10, floor 0.1 rad/s": {"clearance": 0.0, "c4": 10.0, "sigma_min": None},
}


def clearance(s: Settings) -> dict[str, Any]:
    """The box task (ds+rl, ``runs`` learners a rule) under success rules
    that forbid sliding along the plate: how often and how fast each learns
    a clear path, and how much room its final paths leave."""
    e = s.experiment
    t0 = time.perf_counter()
    task = tasks.box_task(config=s.config)
    jobs = [
        Job(f"rule{v}_{r:03d}", task, s.nac.replace(**changes), v * 1000 + r)
        for v, changes in enumerate(CLEARANCE_RULES.values())
        for r in range(e.runs)
    ]
    recs = run_jobs(s, s.store(), jobs, "clearance")
    rows = {}
    for i, name in enumerate(CLEARANCE_RULES):
        group = recs[i * e.runs : (i + 1) * e.runs]
        rows[name] = {
            **statistics(group, s.nac.max_trials),
            "median_clearance_mm": float(1000 * np.median([float(r["ds_clearance"]) for r in group])),
        }
    summary = {"rules": rows, "changes": CLEARANCE_RULES, "wall_time_s": time.perf_counter() - t0, "settings": settings_dict(s)}
    return finish(s.out, "clearance", summary, {"trials": np.array([[int(r["trials"]) for r in recs]])})


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """One scenario a rule: label -> (task, key of its first learner's result)."""
    box = tasks.box_task(config=s.config)
    return {label: (box, f"rule{v}_000") for v, label in enumerate(CLEARANCE_RULES)}
