"""Figs 6 and 7: the box task with one obstacle, learners stopped by distance
and by reward convergence, and RL alone."""

from __future__ import annotations

import time

import numpy as np

from ...learning.task import Task
from .. import tasks
from .framework import Job, Settings, figures, finish, run_jobs, settings_dict, statistics


# -- Fig 6 / 7 -----------------------------------------------------------------
def fig7(s: Settings) -> dict:
    """Box task, one obstacle, ``runs`` learners stopped by distance and as
    many by reward convergence (ds+rl), and ``runs`` learners of RL alone:
    Fig 6 (paths in 3D) and Fig 7 (mean reward curves with the mean trials
    of each stop)."""
    out = s.out
    task = tasks.box_task(config=s.config)
    e = s.experiment
    store = s.store()
    cfg_d = s.nac.replace(stop="distance")
    cfg_c = s.nac.replace(stop="convergence")
    cfg_rl = s.nac.replace(stop="distance", mode="rl")
    jobs = [Job(f"distance_{r:03d}", task, cfg_d, r) for r in range(e.runs)]
    jobs += [Job(f"convergence_{r:03d}", task, cfg_c, 1000 + r) for r in range(e.runs)]
    jobs += [Job(f"rl_{r:03d}", task, cfg_rl, 2000 + r) for r in range(e.runs)]
    t0 = time.perf_counter()
    recs = run_jobs(s, store, jobs, "fig7")
    dist, conv, rl = recs[: e.runs], recs[e.runs : 2 * e.runs], recs[2 * e.runs :]
    plate = tasks.default_plate(s.config)
    unlearned = task.hand_path(task.rollout().positions)
    figures().fig6(task, unlearned, dist[0], conv[0], path=out / "fig6")
    figures().fig7(dist, conv, cfg_c.success_distance, path=out / "fig7")
    summary = {
        "distance_stop": statistics(dist, cfg_d.max_trials),
        "convergence_stop": statistics(conv, cfg_c.max_trials),
        "rl_alone": statistics(rl, cfg_rl.max_trials),
        # the noise-free reward of the means at the stop, not the last noisy trial's
        "convergence_final_evaluation_mean": float(np.mean([r["evaluation_rewards"][-1] for r in conv])),
        "convergence_ds_within_d": int(sum(float(r["ds_distance"]) < cfg_c.success_distance for r in conv)),
        "convergence_modulation_within_d": int(sum(float(r["modulation_distance"]) < cfg_c.success_distance for r in conv)),
        "plate": {
            "center": list(map(float, plate.center)),
            "yaw_deg": float(np.degrees(plate.rpy[2])),
        },
        "wall_time_s": time.perf_counter() - t0,
        "settings": settings_dict(s),
    }
    arrays = {
        "distance_trials": np.array([r["trials"] for r in dist]),
        "convergence_trials": np.array([r["trials"] for r in conv]),
        "rl_trials": np.array([r["trials"] for r in rl]),
        "unlearned_hand": unlearned,
    }
    return finish(out, "fig7", summary, arrays)


def scenarios(s: Settings) -> dict[str, tuple[Task, str]]:
    """Label -> (task, key of the first learner's result) for a view."""
    box = tasks.box_task(config=s.config)
    return {"distance stop": (box, "distance_000"), "convergence stop": (box, "convergence_000"), "RL alone": (box, "rl_000")}
