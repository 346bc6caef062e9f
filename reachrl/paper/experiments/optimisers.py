"""The optimisers experiment: the NAC beside PI-BB, PoWER and CMA-ES on the
same tasks, rollouts, reward, success test and budget (beyond the paper)."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ...learning.policy_search import METHODS, method_config
from ...learning.run_store import RunStore
from ...learning.task import Task
from .. import tasks
from ..config import default_config
from .framework import Job, Settings, figures, finish, run_jobs, settings_dict, statistics

#: The main setting of each black-box method and the values the tuning tries.
OPTIMISER_GRID: dict[str, tuple[str, tuple[float, ...]]] = {
    "pibb": ("exploration_scale", (1.0, 3.0, 8.0)),
    "power": ("exploration_scale", (1.0, 3.0, 8.0)),
    "cmaes": ("sigma0", (1.0, 3.0, 8.0)),
}
#: The Fig 9 starts (1-based) the comparison uses, and the chess task's right-hand ones.
OPTIMISER_BOX_STARTS = (1, 5, 9, 13, 17, 21)
OPTIMISER_CHESS_STARTS = (19, 21, 23)
OPTIMISER_BUDGET = 3000


def _method_settings(method: str, value: float | None) -> Any:

    if method == "nac" or value is None:
        return None
    return method_config(method, {OPTIMISER_GRID[method][0]: value})


def optimisers(s: Settings) -> dict[str, Any]:
    """The NAC beside PI-BB, PoWER and CMA-ES on the same task, rollouts,
    reward, success test and budget (3000 trials): the box task in ds+rl and
    rl (``runs`` learners each), six starts of the Fig 9 line (rl, ``runs``
    of 8), and the chess task's right-hand starts (ds+rl). In ds+rl mode
    every method also scores each sample's dynamical-system path
    (``ds_weight = 1``); one group keeps the paper's reward. Each black-box
    method's main setting (its exploration scale) is first chosen from a
    small grid on the box task with other seeds (``seed + 1``): most solved,
    then fewest mean trials."""

    e = s.experiment
    t0 = time.perf_counter()
    # every method, the NAC included, also scores each sample's dynamical-system path in ds+rl mode
    cfg = s.nac.replace(max_trials=min(s.nac.max_trials, OPTIMISER_BUDGET), ds_weight=1.0)
    box = tasks.box_task(config=s.config)
    tune_runs = min(e.runs, 6)
    tuning: dict[str, dict[str, Any]] = {}
    chosen: dict[str, float | None] = {"nac": None}
    tune_store = RunStore(s.out / "tuning", s.marker)
    for method, (name, values) in OPTIMISER_GRID.items():
        jobs = [
            Job(
                f"{method}_{v}_{mode}_{r:03d}",
                box,
                cfg.replace(mode=mode),
                900_000 + i * 1000 + m * 100 + r,
                method,
                _method_settings(method, v),
            )
            for i, v in enumerate(values)
            for m, mode in enumerate(("ds+rl", "rl"))
            for r in range(tune_runs)
        ]
        recs = run_jobs(replace(s, seed=s.seed + 1), tune_store, jobs, f"tuning {method}")
        per = len(recs) // len(values)
        scores = {v: statistics(recs[i * per : (i + 1) * per], cfg.max_trials) for i, v in enumerate(values)}
        best = max(values, key=lambda v: (scores[v]["solved"], -scores[v]["mean_trials"]))
        chosen[method] = best
        tuning[method] = {"setting": name, "values": {str(v): scores[v] for v in values}, "chosen": best}

    groups: dict[str, tuple[Task, str, int]] = {
        "box ds+rl": (box, "ds+rl", e.runs),
        "box ds+rl, the paper's reward": (box, "ds+rl", e.runs),
        "box rl": (box, "rl", e.runs),
    }
    starts = tasks.box_starts(23)
    for i in OPTIMISER_BOX_STARTS:
        groups[f"box start {i} rl"] = (tasks.box_task(start=starts[i - 1], config=s.config), "rl", min(e.runs, 8))
    chess_cfg = default_config("chess") if s.config.task != "chess" else s.config
    chess_starts = tasks.chess_starts(23)
    for i in OPTIMISER_CHESS_STARTS:
        groups[f"chess start {i} ds+rl"] = (
            tasks.chess_task(start=chess_starts[i - 1], config=chess_cfg),
            "ds+rl",
            min(e.runs, 8),
        )
    chess_nac = chess_cfg.nac.replace(max_trials=cfg.max_trials, ds_weight=1.0)
    jobs, layout = [], []
    for m, method in enumerate(METHODS):
        for g, (label, (task, mode, runs)) in enumerate(groups.items()):
            base = chess_nac if label.startswith("chess") else cfg
            if label.endswith("the paper's reward"):
                base = base.replace(ds_weight=0.0)
            keys = [f"{method}_g{g:02d}_{r:03d}" for r in range(runs)]
            jobs += [
                Job(
                    k, task, base.replace(mode=mode), m * 100_000 + g * 1000 + r, method, _method_settings(method, chosen[method])
                )
                for r, k in enumerate(keys)
            ]
            layout.append((method, label, runs))
    recs = run_jobs(s, s.store(), jobs, "optimisers")
    table: dict[str, dict[str, Any]] = {}
    it = iter(recs)
    for method, label, runs in layout:
        group = [next(it) for _ in range(runs)]
        table.setdefault(label, {})[method] = statistics(group, cfg.max_trials)
    figures().optimiser_bars(table, path=s.out / "optimisers")
    summary = {
        "groups": table,
        "tuning": tuning,
        "chosen": chosen,
        "budget": cfg.max_trials,
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    return finish(s.out, "optimisers", summary, {"trials": np.array([int(r["trials"]) for r in recs])})


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """One scenario a method on the box task (ds+rl): label -> (task, key of its first learner's result)."""
    box = tasks.box_task(config=s.config)
    return {f"{m}, box ds+rl": (box, f"{m}_g00_000") for m in METHODS}
