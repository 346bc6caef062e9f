"""Learners of the committed experiment summaries (docs/results), run again
one by one from the pipeline as a user runs it (the experiments number a
learner ``1000 * start index + run``)."""

from __future__ import annotations

import json
from pathlib import Path

from reachrl import LearningResult, learn_many
from reachrl.paper import tasks
from reachrl.paper.config import default_config

RESULTS = Path(__file__).parent.parent / "docs" / "results"
EXPERIMENTS = ("fig7 distance stop", "fig9 start 23", "fig15 start 9")


def committed_experiment(experiment: str) -> tuple[list[LearningResult], dict]:
    """The learners of ``experiment`` run again, and its committed statistics."""
    nac = default_config("box").nac
    if experiment == "fig7 distance stop":
        st = json.loads((RESULTS / "fig7" / "summary.json").read_text())["distance_stop"]
        task, cfg, first = tasks.box_task(), nac.replace(stop="distance"), 0
    else:
        name, start = experiment.split(" start ")
        i = int(start) - 1
        st = json.loads((RESULTS / name / "summary.json").read_text())["per_start"][i]
        task = tasks.box_task(start=tasks.box_starts()[i])
        cfg, first = nac.replace(mode="rl" if name == "fig9" else "ds+rl"), 1000 * i
    runs = st["runs"]
    return learn_many(task, cfg, seed=0, learners=list(range(first, first + runs)), progress=False), st


def committed_experiments() -> dict[str, tuple[list[LearningResult], dict]]:
    return {name: committed_experiment(name) for name in EXPERIMENTS}
