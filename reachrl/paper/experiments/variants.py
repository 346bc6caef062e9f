"""The paper's literal rules, each alone on the box task, beside the defaults."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Job, Settings, figures, finish, run_jobs, settings_dict, statistics

# -- the paper's literal rules beside the defaults -------------------------------
#: name: (NACConfig changes, DS changes). The paper gives alpha_learn only as
#: a number in [0, 1], so the plain step is tried at four decades of it. Each
#: variant's position here fixes its learners' random streams, so new
#: variants are appended.
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "default": ({}, {}),
    "per-step noise (eq 15)": ({"exploration": "step"}, {}),
    "plain step (eq 30), alpha_learn 0.1": ({"step": "plain", "alpha_learn": 0.1}, {}),
    "freezing contact": ({}, {"contact": "freeze"}),
    "plain step (eq 30), alpha_learn 0.001": ({"step": "plain", "alpha_learn": 0.001}, {}),
    "plain step (eq 30), alpha_learn 0.01": ({"step": "plain", "alpha_learn": 0.01}, {}),
    "plain step (eq 30), alpha_learn 1": ({"step": "plain", "alpha_learn": 1.0}, {}),
}


def variants(s: Settings) -> dict:
    """Each literal paper rule alone on the box task (ds+rl, ``runs``
    learners), beside the defaults, so a reader sees what each choice does."""
    e = s.experiment
    t0 = time.perf_counter()
    jobs, names = [], []
    for v, (name, (nac_changes, ds_changes)) in enumerate(VARIANTS.items()):
        cfg = s.config if not ds_changes else s.config.replace(ds=replace(s.config.ds, **ds_changes))
        task = tasks.box_task(config=cfg)
        nac = s.nac.replace(**nac_changes)
        names.append(name)
        jobs += [Job(f"variant{v}_{r:03d}", task, nac, v * 1000 + r) for r in range(e.runs)]
    recs = run_jobs(s, s.store(), jobs, "variants")
    rows = {name: statistics(recs[i * e.runs : (i + 1) * e.runs], s.nac.max_trials) for i, name in enumerate(names)}
    figures().variant_bars(rows, path=s.out / "variants")
    summary = {
        "variants": rows,
        "changes": {k: {"nac": a, "ds": b} for k, (a, b) in VARIANTS.items()},
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    return finish(
        s.out,
        "variants",
        summary,
        {"trials": np.array([[r["trials"] for r in recs[i * e.runs : (i + 1) * e.runs]] for i in range(len(names))])},
    )


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """One scenario a variant: label -> (task, key of its first learner's result)."""
    out = {}
    for v, (label, (_, ds_changes)) in enumerate(VARIANTS.items()):
        c = s.config if not ds_changes else s.config.replace(ds=replace(s.config.ds, **ds_changes))
        out[label] = (tasks.box_task(config=c), f"variant{v}_000")
    return out
